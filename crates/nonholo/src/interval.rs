//! Interval arithmetic: enclosures [lo, hi] of a quantity over an interval of a path's
//! parameter, from which a timing law's bounds are made to hold between grid knots.
//!
//! Plain floating point (no directed rounding): an enclosure is exact up to a few ulps, which
//! the time scaling's relative tolerance of 1e-6 covers.

use std::ops::{Add, Mul, Sub};

/// A closed interval [lo, hi] of the reals, lo ≤ hi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// The interval of one value.
    pub const fn point(value: f64) -> Self {
        Interval { lo: value, hi: value }
    }

    /// The interval between a and b, in either order.
    pub fn between(a: f64, b: f64) -> Self {
        Interval { lo: a.min(b), hi: a.max(b) }
    }

    /// [centre − radius, centre + radius].
    pub fn around(centre: f64, radius: f64) -> Self {
        Interval { lo: centre - radius, hi: centre + radius }
    }

    /// The smallest interval holding both.
    pub fn hull(self, other: Interval) -> Self {
        Interval { lo: self.lo.min(other.lo), hi: self.hi.max(other.hi) }
    }

    /// The largest |value| in the interval.
    pub fn magnitude(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// {v² : v in the interval}.
    pub fn square(self) -> Self {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval { lo: 0.0, hi: a.max(b) }
        } else {
            Interval::between(a, b)
        }
    }

    /// {√v} of an interval of non-negative values.
    pub fn sqrt(self) -> Self {
        Interval { lo: self.lo.max(0.0).sqrt(), hi: self.hi.max(0.0).sqrt() }
    }

    /// {1/v} of an interval of positive values; `None` unless lo > 0.
    pub fn recip_positive(self) -> Option<Self> {
        (self.lo > 0.0).then(|| Interval { lo: 1.0 / self.hi, hi: 1.0 / self.lo })
    }

    /// Whether every value is finite.
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, other: Interval) -> Interval {
        Interval { lo: self.lo + other.lo, hi: self.hi + other.hi }
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, other: Interval) -> Interval {
        Interval { lo: self.lo - other.hi, hi: self.hi - other.lo }
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, other: Interval) -> Interval {
        let products = [self.lo * other.lo, self.lo * other.hi, self.hi * other.lo, self.hi * other.hi];
        Interval {
            lo: products.iter().copied().fold(f64::INFINITY, f64::min),
            hi: products.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    fn mul(self, k: f64) -> Interval {
        Interval::between(self.lo * k, self.hi * k)
    }
}

/// Enclosures of p, p′ and p″ over |τ| ≤ r for the polynomial p(c + τ) = Σ t_k τ^k given by its
/// Taylor coefficients t at the centre c: t_0 ± Σ_{k≥1} |t_k| r^k, and so on for the derivatives.
pub fn taylor(t: &[f64], r: f64) -> [Interval; 3] {
    std::array::from_fn(|order| {
        // The coefficients of the order-th derivative: t_k·k!/(k − order)!.
        let coefficient = |k: usize| t[k] * ((k - order + 1)..=k).map(|j| j as f64).product::<f64>();
        let spread: f64 = (order + 1..t.len()).map(|k| coefficient(k).abs() * r.powi((k - order) as i32)).sum();
        if order < t.len() {
            Interval::around(coefficient(order), spread)
        } else {
            Interval::point(0.0)
        }
    })
}

/// The range of sin over [a, b] (exact: its ends and every peak inside).
pub fn sin_range(a: f64, b: f64) -> Interval {
    let mut range = Interval::between(libm::sin(a), libm::sin(b));
    let quarter = std::f64::consts::FRAC_PI_2;
    // Peaks at π/2 + kπ: +1 for even k, −1 for odd k.
    let first = ((a - quarter) / std::f64::consts::PI).ceil();
    let mut k = first;
    while quarter + k * std::f64::consts::PI <= b && k < first + 2.0 {
        let peak = if (k as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
        range = range.hull(Interval::point(peak));
        k += 1.0;
    }
    range
}

/// The range of cos over [a, b].
pub fn cos_range(a: f64, b: f64) -> Interval {
    let quarter = std::f64::consts::FRAC_PI_2;
    sin_range(a + quarter, b + quarter)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(f: impl Fn(f64) -> f64, a: f64, b: f64) -> Interval {
        (0..=10_000)
            .map(|k| f(a + (b - a) * k as f64 / 10_000.0))
            .fold(Interval::point(f(a)), |r, v| r.hull(Interval::point(v)))
    }

    fn encloses(outer: Interval, inner: Interval) -> bool {
        let slack = 1e-12 * (1.0 + inner.magnitude());
        outer.lo <= inner.lo + slack && outer.hi >= inner.hi - slack
    }

    #[test]
    fn taylor_encloses_a_polynomial_and_its_derivatives() {
        // p(c + τ) = 1 − 2τ + 3τ² + 0.5τ³ on |τ| ≤ 0.7.
        let t = [1.0, -2.0, 3.0, 0.5];
        let [p, dp, ddp] = taylor(&t, 0.7);
        let f = |x: f64| 1.0 - 2.0 * x + 3.0 * x * x + 0.5 * x.powi(3);
        let df = |x: f64| -2.0 + 6.0 * x + 1.5 * x * x;
        let ddf = |x: f64| 6.0 + 3.0 * x;
        assert!(encloses(p, dense(f, -0.7, 0.7)), "{p:?}");
        assert!(encloses(dp, dense(df, -0.7, 0.7)), "{dp:?}");
        assert!(encloses(ddp, dense(ddf, -0.7, 0.7)) && ddp == Interval::around(6.0, 3.0 * 0.7));
        assert_eq!(taylor(&[2.0], 1.0), [Interval::point(2.0), Interval::point(0.0), Interval::point(0.0)]);
    }

    #[test]
    fn sin_and_cos_ranges_are_exact() {
        for (a, b) in [(0.1, 0.2), (1.0, 2.0), (-4.0, -1.0), (3.0, 10.0), (-0.5, 0.5), (1.5, 4.8)] {
            let (s, c) = (sin_range(a, b), cos_range(a, b));
            let (ds, dc) = (dense(f64::sin, a, b), dense(f64::cos, a, b));
            assert!(encloses(s, ds) && s.hi - s.lo <= ds.hi - ds.lo + 1e-6, "sin on [{a}, {b}]: {s:?} vs {ds:?}");
            assert!(encloses(c, dc) && c.hi - c.lo <= dc.hi - dc.lo + 1e-6, "cos on [{a}, {b}]: {c:?} vs {dc:?}");
        }
    }

    #[test]
    fn arithmetic_encloses_every_combination() {
        let (a, b) = (Interval::between(-1.0, 2.0), Interval::between(0.5, 3.0));
        assert_eq!(a * b, Interval::between(-3.0, 6.0));
        assert_eq!(a - b, Interval::between(-4.0, 1.5));
        assert_eq!(a.square(), Interval::between(0.0, 4.0));
        assert_eq!(b.recip_positive(), Some(Interval::between(1.0 / 3.0, 2.0)));
        assert_eq!(a.recip_positive(), None);
    }
}
