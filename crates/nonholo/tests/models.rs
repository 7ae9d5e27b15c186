//! Models: exact steps against closed forms and RK4; the differential-drive mapping.

use nonholo::model::{extended_step_exact, extended_step_rk4, unicycle_step_exact, unicycle_step_rk4};
use nonholo::DiffDrive;
use rand::{rngs::StdRng, Rng, SeedableRng};

/// The circle of radius V/ω, written out independently.
#[test]
fn exact_unicycle_step_is_the_circular_arc() {
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..1000 {
        let state = [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), rng.random_range(-4.0..4.0)];
        let (v, omega, h) = (rng.random_range(-2.0..2.0), rng.random_range(-3.0..3.0), rng.random_range(0.001..2.0));
        let next = unicycle_step_exact(&state, [v, omega], h);
        let theta = state[2] + omega * h;
        let expected = [
            state[0] + v / omega * (theta.sin() - state[2].sin()),
            state[1] - v / omega * (theta.cos() - state[2].cos()),
        ];
        assert!((next[0] - expected[0]).abs() < 1e-9 * (1.0 + (v / omega).abs()));
        assert!((next[1] - expected[1]).abs() < 1e-9 * (1.0 + (v / omega).abs()));
        assert_eq!(next[2], theta);
    }
    // ω = 0: a straight line.
    let next = unicycle_step_exact(&[1.0, 2.0, 0.3], [2.0, 0.0], 0.5);
    assert!((next[0] - (1.0 + 0.3f64.cos())).abs() < 1e-15 && (next[1] - (2.0 + 0.3f64.sin())).abs() < 1e-15);
}

/// At the small turns of a control period: the chord in its half-angle form, 2(V/ω) sin(φ/2)
/// along θ0 + φ/2, with the system's sin and cos (the step takes libm's), to the last bits.
#[test]
fn exact_unicycle_step_at_small_turns_is_the_chord_to_rounding() {
    let mut rng = StdRng::seed_from_u64(2);
    for _ in 0..2000 {
        let theta0 = rng.random_range(-4.0..4.0);
        let (v, h) = (rng.random_range(0.1..2.0), 0.02);
        let phi = rng.random_range(-0.999f64..0.999) * 10f64.powi(-rng.random_range(0..9));
        let omega = phi / h;
        let next = unicycle_step_exact(&[0.0, 0.0, theta0], [v, omega], h);
        let half = phi / 2.0;
        let chord = v * h * half.sin() / half;
        let expected = [chord * (theta0 + half).cos(), chord * (theta0 + half).sin()];
        for i in 0..2 {
            assert!((next[i] - expected[i]).abs() <= 2e-15 * v * h, "φ = {phi:e}: {next:?} vs {expected:?}");
        }
    }
}

fn rk4_fine<const N: usize>(
    step: impl Fn(&[f64; N], f64) -> [f64; N],
    state: [f64; N],
    h: f64,
    substeps: usize,
) -> [f64; N] {
    (0..substeps).fold(state, |x, _| step(&x, h / substeps as f64))
}

/// Exact steps agree with fine RK4 on constant inputs, on both sides of the series switch at
/// |ωh| = 1 and near ω = 0.
#[test]
fn exact_steps_agree_with_rk4() {
    let mut rng = StdRng::seed_from_u64(2);
    for case in 0..500 {
        let h = rng.random_range(0.01..1.5);
        let omega = match case % 4 {
            0 => (1.0 + rng.random_range(-1e-6..1e-6)) / h,
            1 => rng.random_range(-1e-7..1e-7),
            _ => rng.random_range(-4.0..4.0),
        };
        let (v, a) = (rng.random_range(-2.0..2.0), rng.random_range(-1.0..1.0));
        let s3 = [0.3, -0.2, rng.random_range(-3.0..3.0)];
        let exact = unicycle_step_exact(&s3, [v, omega], h);
        let rk4 = rk4_fine(|x, dt| unicycle_step_rk4(x, [v, omega], dt), s3, h, 200);
        assert!((0..3).all(|i| (exact[i] - rk4[i]).abs() < 1e-10), "unicycle case {case}: {exact:?} vs {rk4:?}");
        let s4 = [0.3, -0.2, s3[2], v];
        let exact = extended_step_exact(&s4, [a, omega], h);
        let rk4 = rk4_fine(|x, dt| extended_step_rk4(x, [a, omega], dt), s4, h, 200);
        assert!((0..4).all(|i| (exact[i] - rk4[i]).abs() < 1e-10), "extended case {case}: {exact:?} vs {rk4:?}");
    }
}

#[test]
fn wheel_speed_mapping_round_trips_and_saturation_keeps_curvature() {
    let drive = DiffDrive::new(0.033, 0.16, 6.0).unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..1000 {
        let (v, omega) = (rng.random_range(-1.0..1.0), rng.random_range(-5.0..5.0));
        let [left, right] = drive.wheel_speeds(v, omega);
        assert!((right - left - omega * 0.16 / 0.033).abs() < 1e-9, "ω = r(ω_R − ω_L)/b");
        let [v2, omega2] = drive.body_velocity(left, right);
        assert!((v2 - v).abs() < 1e-12 && (omega2 - omega).abs() < 1e-12);
        let [vs, omegas] = nonholo::Robot::wheels_only(drive).saturate([v, omega]);
        let [ls, rs] = drive.wheel_speeds(vs, omegas);
        assert!(ls.abs().max(rs.abs()) <= 6.0 + 1e-9);
        assert!((vs * omega - omegas * v).abs() < 1e-12, "same curvature");
        if left.abs().max(right.abs()) <= 6.0 {
            assert_eq!([vs, omegas], [v, omega]);
        }
    }
    assert_eq!(DiffDrive::new(0.0, 0.16, 6.0).unwrap_err().to_string(), "wheel_radius=0.0 must be > 0 [m]");
    assert_eq!(DiffDrive::new(0.03, -1.0, 6.0).unwrap_err().to_string(), "track_width=-1.0 must be > 0 [m]");
    assert_eq!(
        DiffDrive::new(0.03, 0.16, f64::NAN).unwrap_err().to_string(),
        "wheel_speed_max=NaN must be > 0 [rad/s] (inf for no bound)"
    );
}
