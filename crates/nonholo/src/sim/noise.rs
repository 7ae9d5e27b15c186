//! The plant's noise: Gaussian, each draw a function of the run's seed, the period and the
//! channel, not of the draws before it. Runs side by side in lanes draw it in parallel; a run
//! whose other channels change (one noise source switched off in a sweep) keeps the same draws
//! on the rest (common random numbers).
//!
//! The bits are SplitMix64's sequence (Steele, Lea and Flood 2014, "Fast splittable
//! pseudorandom number generators"), its state the seed, taken at random indices; a pair of
//! them makes two standard normals by the Box–Muller transform (Box and Muller 1958).

use std::f64::consts::FRAC_PI_2;

use crate::elementary::{ln, sincos_in_quadrant, unit_interval};
use crate::error::{non_negative_each, Result};

/// Standard deviations of the Gaussian noise, 0 for none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Noise {
    /// On the motion: (σ_V [m/s], σ_ω [rad/s]) added to the limited command.
    pub input: [f64; 2],
    /// On the estimate: (σ_x, σ_y \[m\], σ_θ \[rad\], σ_V [m/s]).
    pub measurement: [f64; 4],
}

impl Noise {
    /// Every standard deviation finite and ≥ 0; the error names `input_noise[i]` or
    /// `measurement_noise[i]`.
    pub fn validate(&self) -> Result<()> {
        non_negative_each("input_noise", &self.input, "m/s, rad/s")?;
        non_negative_each("measurement_noise", &self.measurement, "m, m, rad, m/s")
    }

    /// Whether there is input noise (else its pair is not drawn).
    #[inline(always)]
    pub fn on_input(&self) -> bool {
        self.input.iter().any(|&s| s > 0.0)
    }

    /// Whether there is measurement noise.
    #[inline(always)]
    pub fn on_measurement(&self) -> bool {
        self.measurement.iter().any(|&s| s > 0.0)
    }
}

/// SplitMix64's increment, 2^64 over the golden ratio (odd).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The pairs of standard normals of a period: (x, y) and (θ, V) of the measurement, then the
/// input's (V, ω).
pub const PAIRS_PER_PERIOD: u64 = 3;

/// The pair of the input noise in a period.
pub const INPUT_PAIR: u64 = 2;

/// SplitMix64's n-th output (from 0) from state `seed`.
#[inline(always)]
pub fn splitmix64(seed: u64, n: u64) -> u64 {
    let mut z = seed.wrapping_add(n.wrapping_add(1).wrapping_mul(GAMMA));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The `pair`-th pair of independent standard normals of period `k` of the run seeded `seed`:
/// SplitMix64's outputs 2j and 2j + 1 (j = [`PAIRS_PER_PERIOD`]·k + pair) as a uniform u₁ in
/// (0, 1] (52 bits) and an angle φ uniform on the circle, then √(−2 ln u₁)·(cos φ, sin φ). The
/// angle is φ = (q + g − ½)·π/2: its quadrant q the draw's two high bits, g in [0, 1) the next
/// 52, so that it needs no reduction.
#[inline(always)]
pub fn normal_pair(seed: u64, k: u64, pair: u64) -> [f64; 2] {
    let j = k.wrapping_mul(PAIRS_PER_PERIOD).wrapping_add(pair);
    let (a, b) = (splitmix64(seed, 2 * j), splitmix64(seed, 2 * j + 1));
    let radius = (-2.0 * ln(1.0 - unit_interval(a))).sqrt();
    let (sin, cos) = sincos_in_quadrant((unit_interval(b << 2) - 0.5) * FRAC_PI_2, b >> 62);
    [radius * cos, radius * sin]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngCore, SeedableRng};
    use rand_xoshiro::SplitMix64;

    /// The draws are SplitMix64's outputs, as rand_xoshiro's generator gives them one after
    /// another from the same state.
    #[test]
    fn draws_are_splitmix64s_sequence() {
        for seed in [0, 1, 42, u64::MAX, 0x1234_5678_9abc_def0] {
            let mut reference = SplitMix64::seed_from_u64(seed);
            for n in 0..1000 {
                assert_eq!(splitmix64(seed, n), reference.next_u64(), "seed {seed}, draw {n}");
            }
        }
    }

    /// Each pair is the Box–Muller transform of its two draws, computed here with libm's log,
    /// cos and sin, to 1e-14.
    #[test]
    fn pairs_are_the_box_muller_transform_of_their_draws() {
        for (seed, k, pair) in [(0u64, 0u64, 0u64), (7, 3, 2), (99, 123_456, 1), (u64::MAX, 5, 0)] {
            let j = 3 * k + pair;
            let unit = |bits: u64| (bits >> 12) as f64 / (1u64 << 52) as f64;
            let (a, b) = (splitmix64(seed, 2 * j), splitmix64(seed, 2 * j + 1));
            let radius = (-2.0 * libm::log(1.0 - unit(a))).sqrt();
            // The quadrant from the two high bits, the place within it from the next 52.
            let angle = ((b >> 62) as f64 + unit(b << 2) - 0.5) * std::f64::consts::FRAC_PI_2;
            let expected = [radius * libm::cos(angle), radius * libm::sin(angle)];
            let got = normal_pair(seed, k, pair);
            for i in 0..2 {
                assert!((got[i] - expected[i]).abs() < 1e-14, "{seed} {k} {pair}: {got:?} vs {expected:?}");
            }
        }
    }

    /// Over 400 000 seeded draws (seeds 0..1000, 100 periods each): mean 0 and variance 1
    /// within five standard errors; no correlation between a pair's two normals, between
    /// channels, between neighbouring periods, nor between neighbouring seeds; the tails of the
    /// normal law (the fractions beyond 1, 2 and 3 standard deviations) and its
    /// Kolmogorov–Smirnov distance to Φ.
    #[test]
    fn pairs_are_independent_standard_normals() {
        let (mut first, mut second, mut other_channel, mut next_period, mut next_seed) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for seed in 0..1000u64 {
            for k in 0..100u64 {
                let [a, b] = normal_pair(seed, k, INPUT_PAIR);
                first.push(a);
                second.push(b);
                other_channel.push(normal_pair(seed, k, 0)[0]);
                next_period.push(normal_pair(seed, k + 1, INPUT_PAIR)[0]);
                next_seed.push(normal_pair(seed + 1, k, INPUT_PAIR)[0]);
            }
        }
        let n = first.len() as f64;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let correlation = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>() / n;
        for v in [&first, &second, &other_channel] {
            assert!(mean(v).abs() < 5.0 / n.sqrt(), "mean {}", mean(v));
            let variance = v.iter().map(|x| x * x).sum::<f64>() / n;
            // The variance of x² is 2 for a standard normal.
            assert!((variance - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "variance {variance}");
        }
        for other in [&second, &other_channel, &next_period, &next_seed] {
            let r = correlation(&first, other);
            assert!(r.abs() < 5.0 / n.sqrt(), "correlation {r}");
        }
        let mut all: Vec<f64> = first.iter().chain(&second).copied().collect();
        all.sort_by(f64::total_cmp);
        let phi = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
        let m = all.len() as f64;
        let ks = all
            .iter()
            .enumerate()
            .map(|(i, &x)| (phi(x) - i as f64 / m).abs().max((phi(x) - (i + 1) as f64 / m).abs()))
            .fold(0.0, f64::max);
        // The Kolmogorov–Smirnov statistic's 0.1 % critical value is 1.95/√m.
        assert!(ks < 1.95 / m.sqrt(), "KS distance {ks}");
        for (sigmas, tail) in [(1.0, 0.317_310_5), (2.0, 0.045_500_26), (3.0, 0.002_699_80)] {
            let beyond = all.iter().filter(|x| x.abs() > sigmas).count() as f64 / m;
            assert!((beyond - tail).abs() < 5.0 * (tail * (1.0 - tail) / m).sqrt(), "beyond {sigmas}: {beyond}");
        }
    }
}
