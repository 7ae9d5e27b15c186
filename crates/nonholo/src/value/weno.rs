//! Fifth-order weighted essentially non-oscillatory (WENO5) one-sided derivatives, after Jiang
//! and Peng, "Weighted ENO schemes for Hamilton–Jacobi equations", SIAM J. Sci. Comput. 21(6),
//! 2000, in the form of Osher and Fedkiw's "Level Set Methods and Dynamic Implicit Surfaces"
//! (§3.4), with a fixed ε = 1e-6 in the weights as hj_reachability has it.

/// The number type of the derivatives: single precision, as hj_reachability's, which doubles
/// the lanes of the vector unit; a tube's values differ from a double-precision integration by
/// about 1e-6 of their range.
pub type Real = f32;

/// The ε of the weights.
pub const EPSILON: Real = 1e-6;

/// The WENO5 combination of five divided differences `v` (v₁ … v₅ = D⁻φ at i−2 … i+2 for the
/// left derivative at i, or D⁺φ at i+2 … i−2 for the right one).
#[inline(always)]
fn combine(v1: Real, v2: Real, v3: Real, v4: Real, v5: Real) -> Real {
    let phi1 = v1 / 3.0 - 7.0 / 6.0 * v2 + 11.0 / 6.0 * v3;
    let phi2 = -v2 / 6.0 + 5.0 / 6.0 * v3 + v4 / 3.0;
    let phi3 = v3 / 3.0 + 5.0 / 6.0 * v4 - v5 / 6.0;
    let s1 = 13.0 / 12.0 * (v1 - 2.0 * v2 + v3).powi(2) + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3).powi(2);
    let s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4).powi(2) + 0.25 * (v2 - v4).powi(2);
    let s3 = 13.0 / 12.0 * (v3 - 2.0 * v4 + v5).powi(2) + 0.25 * (3.0 * v3 - 4.0 * v4 + v5).powi(2);
    // αₖ = cₖ / (sₖ + ε)²; the weights αₖ / Σα with a single division: multiplied through by
    // the product of the three (sₖ + ε)².
    let (q1, q2, q3) = ((s1 + EPSILON).powi(2), (s2 + EPSILON).powi(2), (s3 + EPSILON).powi(2));
    let (a1, a2, a3) = (0.1 * q2 * q3, 0.6 * q1 * q3, 0.3 * q1 * q2);
    (a1 * phi1 + a2 * phi2 + a3 * phi3) / (a1 + a2 + a3)
}

/// The left and right WENO5 derivatives at the middle of seven values `u` (`u[3]` is the point),
/// `inverse` the inverse of their spacing.
#[inline(always)]
pub fn derivatives(u: [Real; 7], inverse: Real) -> (Real, Real) {
    let d = [
        (u[1] - u[0]) * inverse,
        (u[2] - u[1]) * inverse,
        (u[3] - u[2]) * inverse,
        (u[4] - u[3]) * inverse,
        (u[5] - u[4]) * inverse,
        (u[6] - u[5]) * inverse,
    ];
    (combine(d[0], d[1], d[2], d[3], d[4]), combine(d[5], d[4], d[3], d[2], d[1]))
}

/// Points computed together: eight single-precision lanes fill an AVX2 register.
pub const LANES: usize = 8;

/// [`derivatives`] at `LANES` points side by side: `u\[m\][l]` is value m of point l's stencil.
#[inline(always)]
pub fn derivatives_lanes(u: &[[Real; LANES]; 7], inverse: Real) -> ([Real; LANES], [Real; LANES]) {
    let (mut left, mut right) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        (left[l], right[l]) = derivatives(std::array::from_fn(|m| u[m][l]), inverse);
    }
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_cubic_are_exact_and_of_a_smooth_function_at_least_fourth_order() {
        // Each substencil is exact for cubics, and so is any convex combination of them.
        let cubic = |x: Real| 0.3 * x.powi(3) - x * x + 2.0 * x - 1.0;
        let h: Real = 0.1;
        let u = std::array::from_fn(|k| cubic((k as Real - 3.0) * h));
        let (left, right) = derivatives(u, 1.0 / h);
        assert!((left - 2.0).abs() < 1e-4 && (right - 2.0).abs() < 1e-4, "{left} {right}");
        // In single precision the error reaches rounding below h ≈ 0.05.
        let error = |h: Real| {
            let u = std::array::from_fn(|k| (1.0 + (k as Real - 3.0) * h).sin());
            (derivatives(u, 1.0 / h).0 - Real::cos(1.0)).abs()
        };
        let order = (error(0.4) / error(0.2)).log2();
        // Fifth order in the limit; at these spacings the weights are not yet at their ideal.
        assert!(order > 4.0, "order {order}");
    }
}
