//! Cumulative integrals F(u) = ∫_{u0}^{u} f by Gauss–Legendre quadrature, and their inverse.
//!
//! Arc length (f = ds/du) and the clock of a timing law (f = dt/du) are both of this kind.
//! Their inversion, and every timing law's sample, finds the knot interval that holds a value
//! (`knot_interval`, and `KnotIndex` where it is searched at every sample).

/// Gauss–Legendre nodes on [-1, 1] and weights, 5 points (exact to degree 9).
const GAUSS_NODES: [f64; 5] =
    [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
const GAUSS_WEIGHTS: [f64; 5] =
    [0.236_926_885_056_189, 0.478_628_670_499_366, 0.568_888_888_888_889, 0.478_628_670_499_366, 0.236_926_885_056_189];

/// ∫_a^b f by 5-point Gauss–Legendre.
pub fn gauss_legendre(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    GAUSS_NODES.iter().zip(GAUSS_WEIGHTS).map(|(x, w)| w * f(mid + half * x)).sum::<f64>() * half
}

/// The interval of increasing knots (at least 2) that holds x: the last k < n with knots[k] ≤ x,
/// 0 below the first knot.
pub(crate) fn knot_interval(knots: &[f64], x: f64) -> usize {
    knots.partition_point(|&k| k <= x).clamp(1, knots.len() - 1) - 1
}

/// The interval of increasing knots x_0 ≤ … ≤ x_n that holds a value, from a table of n equal
/// buckets over [x_0, x_n] (the interval at each bucket's start) and a binary search between
/// one bucket's start and the next's: the interval a search of all knots finds, in a step or
/// two where the knots are spread evenly (a time-optimal law's knot times: 45 → 22 ns a
/// sample of a law of 14 105 knots; a cumulative integral's values).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct KnotIndex {
    origin: f64,
    /// Buckets per unit of x.
    density: f64,
    /// The interval at each bucket's start.
    first: Vec<u32>,
}

impl KnotIndex {
    /// The index of `knots` (at least 2, at most 2³² of them).
    pub(crate) fn new(knots: &[f64]) -> Self {
        let n = knots.len() - 1;
        let (origin, span) = (knots[0], knots[n] - knots[0]);
        let density = n as f64 / span;
        let mut k = 0;
        let first = (0..n)
            .map(|b| {
                let start = origin + b as f64 / density;
                while k + 1 < n && knots[k + 1] <= start {
                    k += 1;
                }
                k as u32
            })
            .collect();
        KnotIndex { origin, density, first }
    }

    /// The last k < n with knots[k] ≤ x (0 for x below x_0), `knots` those of [`KnotIndex::new`].
    pub(crate) fn interval(&self, knots: &[f64], x: f64) -> usize {
        let n = knots.len() - 1;
        let b = (((x - self.origin) * self.density) as usize).min(n - 1);
        let lo = self.first[b] as usize;
        let hi = self.first.get(b + 1).map_or(n - 1, |&k| k as usize);
        let k = lo + knots[lo + 1..=hi].partition_point(|&v| v <= x);
        // The bucket of x rounded to its neighbour's: the search over every knot.
        if knots[k] <= x && (k + 1 == n || x < knots[k + 1]) {
            k
        } else {
            knot_interval(knots, x)
        }
    }
}

/// `intervals + 1` uniform knots spanning `domain`, ends included.
pub fn uniform_knots(domain: (f64, f64), intervals: usize) -> impl Iterator<Item = f64> {
    let n = intervals.max(1);
    (0..=n).map(move |k| domain.0 + (domain.1 - domain.0) * k as f64 / n as f64)
}

/// The fewest uniform intervals an adaptive table starts from: the halving test cannot see a
/// feature that falls between the Gauss nodes of an interval and of its halves (a bound active
/// over a short stretch), so the start must resolve it.
pub const ADAPTIVE_START: usize = 1024;

/// F(u) = ∫_{u0}^{u} f for an integrand f ≥ 0, tabulated on knots with f there.
#[derive(Debug, Clone, PartialEq)]
pub struct Cumulative {
    knots: Vec<f64>,
    values: Vec<f64>,
    /// f at the knots: F's slopes, for the cubic Hermite model that starts an inversion.
    slopes: Vec<f64>,
    /// Where each value falls among F's values.
    index: KnotIndex,
}

impl Cumulative {
    /// Tabulates F on `intervals` uniform intervals of `domain`.
    pub fn new(f: &dyn Fn(f64) -> f64, domain: (f64, f64), intervals: usize) -> Self {
        let knots: Vec<f64> = uniform_knots(domain, intervals).collect();
        let mut values = Vec::with_capacity(knots.len());
        values.push(0.0);
        for (k, w) in knots.windows(2).enumerate() {
            values.push(values[k] + gauss_legendre(f, w[0], w[1]));
        }
        Cumulative::with_slopes(f, knots, values)
    }

    fn with_slopes(f: &dyn Fn(f64) -> f64, knots: Vec<f64>, values: Vec<f64>) -> Self {
        let slopes = knots.iter().map(|&u| f(u)).collect();
        let index = KnotIndex::new(&values);
        Cumulative { knots, values, slopes, index }
    }

    /// Tabulates F from `intervals` (at least [`ADAPTIVE_START`]) uniform intervals of
    /// `domain`, each halved until its 5-point Gauss–Legendre integral agrees with that of its
    /// halves to `tolerance` relative to the whole (its share of it): for an integrand with
    /// kinks, such as the minimum of several bounds, where a uniform table is off. At most
    /// [`crate::error::MAX_STEPS`] intervals.
    pub fn adaptive(f: &dyn Fn(f64) -> f64, domain: (f64, f64), intervals: usize, tolerance: f64) -> Self {
        let coarse: Vec<f64> = uniform_knots(domain, intervals.max(ADAPTIVE_START)).collect();
        let total: f64 = coarse.windows(2).map(|w| gauss_legendre(f, w[0], w[1])).sum();
        let per_length = tolerance * total.abs() / (domain.1 - domain.0);
        let (mut knots, mut values) = (vec![domain.0], vec![0.0]);
        for w in coarse.windows(2) {
            // Depth-first over halves, left first, so that knots come in order.
            let mut pending = vec![(w[0], w[1], gauss_legendre(f, w[0], w[1]))];
            while let Some((a, b, whole)) = pending.pop() {
                let m = 0.5 * (a + b);
                let (left, right) = (gauss_legendre(f, a, m), gauss_legendre(f, m, b));
                let settled = (whole - left - right).abs() <= per_length * (b - a)
                    || b - a <= 1e-12 * (domain.1 - domain.0)
                    || knots.len() + pending.len() >= crate::error::MAX_STEPS;
                if settled {
                    for (end, part) in [(m, left), (b, right)] {
                        let previous = values[values.len() - 1];
                        knots.push(end);
                        values.push(previous + part);
                    }
                } else {
                    pending.push((m, b, right));
                    pending.push((a, m, left));
                }
            }
        }
        Cumulative::with_slopes(f, knots, values)
    }

    /// F(u1), the whole integral.
    pub fn total(&self) -> f64 {
        *self.values.last().unwrap_or(&0.0)
    }

    /// F(u), u clamped to the domain.
    pub fn at(&self, f: &dyn Fn(f64) -> f64, u: f64) -> f64 {
        let u = u.clamp(self.knots[0], *self.knots.last().unwrap_or(&u));
        let k = knot_interval(&self.knots, u);
        self.values[k] + gauss_legendre(f, self.knots[k], u)
    }

    /// u with F(u) = value (clamped to [0, total]), by Newton's method safeguarded by
    /// bisection inside the knot interval that holds it, from the root of F's cubic Hermite
    /// model there (within O(h⁴) of it: one step usually ends it).
    pub fn inverse(&self, f: &dyn Fn(f64) -> f64, value: f64) -> f64 {
        let value = value.clamp(0.0, self.total());
        let k = self.index.interval(&self.values, value);
        let (mut lo, mut hi) = (self.knots[k], self.knots[k + 1]);
        let mut u = lo + self.hermite_root(k, value) * (hi - lo);
        let tolerance = 1e-14 * self.total().max(1.0);
        for _ in 0..60 {
            let residual = self.values[k] + gauss_legendre(f, self.knots[k], u) - value;
            if residual.abs() <= tolerance {
                break;
            }
            if residual > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let newton = u - residual / f(u);
            if newton > lo && newton < hi {
                // A step this small leaves an error of its square's order: done.
                let done = (newton - u).abs() <= 1e-8 * (self.knots[k + 1] - self.knots[k]);
                u = newton;
                if done {
                    break;
                }
            } else {
                u = 0.5 * (lo + hi);
            }
        }
        u
    }

    /// The fraction τ ∈ [0, 1] of knot interval k where F's cubic Hermite model (F and f at
    /// both knots) reaches `value`: Newton's method on the model from the linear fraction.
    fn hermite_root(&self, k: usize, value: f64) -> f64 {
        let (start, rise) = (self.values[k], self.values[k + 1] - self.values[k]);
        let width = self.knots[k + 1] - self.knots[k];
        let (d0, d1) = (self.slopes[k] * width, self.slopes[k + 1] * width);
        // H(τ) = start + d0 τ + c2 τ² + c3 τ³: H(1) = start + rise, H′(0) = d0, H′(1) = d1.
        let (c2, c3) = (3.0 * rise - 2.0 * d0 - d1, d0 + d1 - 2.0 * rise);
        let mut tau = if rise > 0.0 { ((value - start) / rise).clamp(0.0, 1.0) } else { 0.0 };
        for _ in 0..3 {
            let model = start + tau * (d0 + tau * (c2 + tau * c3)) - value;
            let slope = d0 + tau * (2.0 * c2 + tau * 3.0 * c3);
            // A model flat there (a rest end) or not finite: the fraction so far.
            if slope.is_nan() || slope <= 0.0 {
                break;
            }
            tau = (tau - model / slope).clamp(0.0, 1.0);
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// The index finds the interval a search of every knot finds, on knots spread evenly, in
    /// clusters, with repeats, at 2 and at 5000, at the knots, between them and outside.
    #[test]
    fn knot_index_is_a_search_of_every_knot() {
        let mut rng = StdRng::seed_from_u64(11);
        for case in 0..300 {
            let count = if case % 3 == 0 { 2 } else { rng.random_range(2..5000) };
            let mut knots = vec![rng.random_range(-10.0..10.0)];
            for i in 1..count {
                let step = match case % 4 {
                    0 => 1.0,
                    1 => rng.random_range(0.0..1.0f64).powi(8),
                    2 if i % 7 == 0 => 0.0,
                    _ => rng.random_range(1e-6..1.0),
                };
                knots.push(knots[i - 1] + step);
            }
            if knots[count - 1] == knots[0] {
                knots[count - 1] += 1.0;
            }
            let index = KnotIndex::new(&knots);
            let (lo, hi) = (knots[0], knots[count - 1]);
            let probes = (0..200)
                .map(|_| rng.random_range(lo - 1.0..hi + 1.0))
                .chain(knots.iter().copied())
                .chain(knots.iter().map(|&k| k - 1e-12));
            for x in probes {
                let expected = knots.partition_point(|&v| v <= x).clamp(1, count - 1) - 1;
                assert_eq!(index.interval(&knots, x), expected, "case {case}, x={x}");
            }
        }
    }
}
