//! Space–time separation: arc length, the uniform law, the lecture's rescaling.

use std::f64::consts::PI;
use std::sync::Arc;

use nonholo::control::{reference_at, reference_position_and_speed_at};
use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::path::{CircularArc, Segment};
use nonholo::timing::{Identity, LectureRescaling, PhaseProfile, TimingLaw, UniformLaw};
use nonholo::{ArcLength, DiffDrive, Error, Path, PathTrajectory, Sample, Trajectory};

fn lecture_plan() -> PathTrajectory {
    PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    )
}

fn rescaled(reference: &PathTrajectory, v_max: f64, omega_max: f64, drive: Option<DiffDrive>) -> PathTrajectory {
    let (path, law) = (reference.path().clone(), reference.law().clone());
    reference.with_law(Arc::new(LectureRescaling::new(path, law, v_max, omega_max, drive, 1000).unwrap()))
}

#[test]
fn arc_length_of_closed_forms() {
    let arc = CircularArc::new([1.0, -2.0], 1.5, 0.3, -2.0).unwrap();
    let table = ArcLength::new(&arc);
    assert!((table.length() - 3.0).abs() < 1e-12);
    for k in 0..=20 {
        let s = 3.0 * k as f64 / 20.0;
        assert!((table.u_at(&arc, s) - s).abs() < 1e-10);
    }
    // A flat straight line from rest to rest: length is the distance, inversion is exact.
    let plan =
        flat::plan(FlatState::new(0.0, 0.0, 0.0, 0.0), FlatState::new(4.0, 0.0, 0.0, 0.0), 6.0, FlatOptions::default())
            .unwrap();
    let table = ArcLength::new(&plan);
    assert!((table.length() - 4.0).abs() < 1e-12);
    for k in 0..=40 {
        let s = 4.0 * k as f64 / 40.0;
        let u = table.u_at(&plan, s);
        assert!((plan.point(u).x - s).abs() < 1e-9, "x(u(s)) = s");
    }
}

/// The phase profile integrates ü exactly: from rest with u̇² linear in u, u = t²/4 on [0, 1].
#[test]
fn phase_profile_constant_acceleration() {
    let law = PhaseProfile::new(vec![0.0, 1.0], &[0.0, 1.0]).unwrap();
    assert!((law.duration() - 2.0).abs() < 1e-15);
    for k in 0..=10 {
        let t = 0.2 * k as f64;
        let [u, rate, accel] = law.at_time(t);
        assert!((u - t * t / 4.0).abs() < 1e-15 && (rate - t / 2.0).abs() < 1e-15 && (accel - 0.5).abs() < 1e-15);
    }
    assert!(matches!(PhaseProfile::new(vec![0.0, 1.0], &[0.0, 0.0]), Err(Error::Infeasible(_))));
    assert_eq!(
        PhaseProfile::new(vec![0.0, 1.0, 1.0], &[1.0, 1.0, 1.0]).unwrap_err().to_string(),
        "u[2]=1.0 must be > u[1]=1.0"
    );
}

/// The identity law on [u0, u1]: u = u0 + t with u̇ = 1, t clamped to [0, u1 − u0], the end
/// exact; a flat plan under it samples its own flat outputs (its velocity as m·q, the outputs'
/// derivatives from their own polynomials).
#[test]
fn identity_law_is_the_parameter_itself() {
    let law = Identity::new((2.5, 7.0));
    assert_eq!(law.duration(), 4.5);
    for k in 0..=45 {
        let t = 0.1 * k as f64;
        assert_eq!(law.at_time(t), [2.5 + t.min(4.5), 1.0, 0.0]);
    }
    assert_eq!(law.at_time(-1.0), [2.5, 1.0, 0.0]);
    assert_eq!(law.at_time(4.5), [7.0, 1.0, 0.0]);
    assert_eq!(law.at_time(1e9), [7.0, 1.0, 0.0]);
    assert_eq!(law.phase_at(3.0), [1.0, 0.0]);
    // The lecture's plan moves at both ends; the other rests at both (ż = m·q with m = t(t_f − t)).
    let rest = FlatState::new(0.0, 0.0, 0.0, 0.0);
    for (start, goal) in [(flat::LECTURE_START, flat::LECTURE_GOAL), (rest, FlatState::new(3.0, 2.0, PI / 2.0, 0.0))] {
        let plan = flat::plan(start, goal, flat::LECTURE_TF, FlatOptions::default()).unwrap();
        let reference = PathTrajectory::from_flat(plan.clone());
        for k in 0..=150 {
            let t = 0.1 * k as f64;
            let (s, outputs) = (reference.sample(t), plan.flat_outputs(t));
            for (value, expected) in [s.x, s.y, s.xd, s.yd, s.xdd, s.ydd].into_iter().zip(outputs) {
                assert!(
                    (value - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                    "t={t}: {value} against {expected}"
                );
            }
        }
    }
}

#[test]
fn uniform_law_has_constant_speed() {
    let reference = lecture_plan();
    let length = ArcLength::new(reference.path().as_ref()).length();
    let law = UniformLaw::new(reference.path().clone(), 20.0).unwrap();
    let uniform = reference.with_law(Arc::new(law));
    for k in 0..=200 {
        let s = uniform.sample(20.0 * k as f64 / 200.0);
        assert!((s.v - length / 20.0).abs() < 1e-9, "V = L/T");
        assert!(s.a.abs() < 1e-7, "no tangential acceleration, a={}", s.a);
    }
    let end = uniform.sample(20.0);
    assert!((end.x - 5.0).abs() < 1e-9 && (end.y - 5.0).abs() < 1e-9);
    let rest =
        flat::plan(FlatState::new(0.0, 0.0, 0.0, 0.0), FlatState::new(2.0, 1.0, 0.0, 1.0), 5.0, FlatOptions::default())
            .unwrap();
    assert!(matches!(UniformLaw::new(Arc::new(rest), 5.0), Err(Error::Infeasible(_))));
}

/// A trajectory's pose, position, and position and speed alone are its sample's, to the bit,
/// under every timing law, at its ends and past them (clamped); past the end the reference's
/// position and speed are its final position at rest, as its sample there is.
#[test]
fn partial_evaluations_are_the_samples() {
    let plan = lecture_plan();
    let uniform = plan.with_law(Arc::new(UniformLaw::new(plan.path().clone(), 20.0).unwrap()));
    let segment = PathTrajectory::new(
        Arc::new(Segment::new(1.0, -1.0, 0.4, 2.0).unwrap()),
        Arc::new(PhaseProfile::new(vec![0.0, 1.0, 2.0], &[0.0, 0.8, 0.0]).unwrap()),
    );
    for (name, reference) in [
        ("identity", plan.clone()),
        ("rescaling", rescaled(&plan, 0.5, 0.4, None)),
        ("uniform", uniform),
        ("segment", segment),
    ] {
        let end = reference.duration();
        for k in -3..=303 {
            let t = end * k as f64 / 300.0;
            let s = reference.sample(t);
            let pose = reference.pose(t);
            assert_eq!([pose.x, pose.y, pose.theta], [s.x, s.y, s.theta], "{name}: pose at {t}");
            assert_eq!(reference.position(t), [s.x, s.y], "{name}: position at {t}");
            assert_eq!(reference.position_and_speed(t), ([s.x, s.y], s.v), "{name}: position and speed at {t}");
            let held = reference_at(&reference, t);
            assert_eq!(reference_position_and_speed_at(&reference, t), ([held.x, held.y], held.v), "{name} at {t}");
        }
    }
}

/// Nearest distance from each point of `a` to the polyline through `b`.
fn path_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let segment = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        let (dx, dy) = (r[0] - q[0], r[1] - q[1]);
        let w = (((p[0] - q[0]) * dx + (p[1] - q[1]) * dy) / (dx * dx + dy * dy).max(1e-300)).clamp(0.0, 1.0);
        (p[0] - q[0] - w * dx).hypot(p[1] - q[1] - w * dy)
    };
    a.iter().map(|&p| b.windows(2).map(|w| segment(p, w[0], w[1])).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max)
}

/// Bounds at every sample, the same path, duration ≥ L/V_max, the duration equal to
/// ∫ max(1, V/V_max, |ω|/ω_max, the wheels' |V ± bω/2|/(r_w·w_max)) dt computed
/// independently, and a = dV/dt.
fn check_rescaling(reference: &PathTrajectory, v_max: f64, omega_max: f64, drive: Option<DiffDrive>) {
    let scaled = rescaled(reference, v_max, omega_max, drive);
    // The ratios of the inputs to their bounds, the wheels' from V and ω; the largest, and
    // which one it is (the active bound, whose switches are kinks of V).
    let ratios = |s: &Sample| {
        let [left, right] =
            drive.map_or([0.0; 2], |d| d.wheel_speeds(s.v, s.omega).map(|w| w.abs() / d.wheel_speed_max()));
        [s.v.abs() / v_max, s.omega.abs() / omega_max, left, right]
    };
    let ratio = |s: &Sample| ratios(s).into_iter().fold(0.0, f64::max);
    let active_bound = |s: &Sample| {
        let r = ratios(s);
        (0..4).filter(|&i| r[i] > 1.0 - 1e-6).max_by(|&i, &j| r[i].total_cmp(&r[j]))
    };
    let dense: Vec<_> = (0..=20000).map(|k| scaled.sample(scaled.duration() * k as f64 / 20000.0)).collect();
    let worst = dense.iter().map(ratio).fold(0.0, f64::max);
    assert!(worst <= 1.0 + 1e-12, "the bound ratio reaches {worst}");
    let active = dense.iter().filter(|s| ratio(s) > 1.0 - 1e-9).count();
    assert!(active > 100, "a bound is active along the rescaled reference");
    for w in dense.windows(3).step_by(97).filter(|w| active_bound(&w[0]) == active_bound(&w[2])) {
        let derivative = (w[2].v - w[0].v) / (w[2].t - w[0].t);
        assert!(
            (derivative - w[1].a).abs() < 1e-3 * (1.0 + w[1].a.abs()),
            "a = dV/dt at t={}: {} vs {derivative}",
            w[1].t,
            w[1].a
        );
    }
    let original: Vec<_> = (0..=4000).map(|k| reference.sample(reference.duration() * k as f64 / 4000.0)).collect();
    let a: Vec<[f64; 2]> = dense.iter().step_by(10).map(|s| [s.x, s.y]).collect();
    let b: Vec<[f64; 2]> = original.iter().map(|s| [s.x, s.y]).collect();
    assert!(path_distance(&a, &b) < 1e-3, "the rescaled path leaves the original");
    let length = ArcLength::new(reference.path().as_ref()).length();
    assert!(
        scaled.duration() >= length / v_max * (1.0 - 1e-12),
        "{} < L/V_max = {}",
        scaled.duration(),
        length / v_max
    );
    // Independent duration: Simpson's rule on the stretch factor of the original timing.
    let n = 20000;
    let h = reference.duration() / n as f64;
    let stretch = |t: f64| 1f64.max(ratio(&reference.sample(t)));
    let simpson: f64 = (0..n)
        .map(|k| {
            let t = k as f64 * h;
            h / 6.0 * (stretch(t) + 4.0 * stretch(t + 0.5 * h) + stretch(t + h))
        })
        .sum();
    assert!((scaled.duration() - simpson).abs() < 1e-3 * simpson, "{} vs {simpson}", scaled.duration());
    let end = scaled.sample(scaled.duration());
    let goal = reference.sample(reference.duration());
    assert!((end.x - goal.x).abs() < 1e-9 && (end.y - goal.y).abs() < 1e-9);
}

#[test]
fn lecture_case_rescaled_within_bounds() {
    let reference = lecture_plan();
    let peak = (0..=1000).map(|k| reference.sample(0.015 * k as f64)).fold(0.0f64, |m, s| m.max(s.v));
    assert!(peak > 0.5, "the lecture's plan exceeds V_max before scaling");
    check_rescaling(&reference, 0.5, 1.0, None);
    // A drive whose wheels bind before V and ω: 0.45 m/s straight, less in the turns.
    let drive = DiffDrive::new(0.05, 0.3, 9.0).unwrap();
    check_rescaling(&reference, 0.5, 1.0, Some(drive));
    let wheel_free = DiffDrive::new(0.05, 0.3, f64::INFINITY).unwrap();
    let (with, without) = (rescaled(&reference, 0.5, 1.0, Some(wheel_free)), rescaled(&reference, 0.5, 1.0, None));
    assert_eq!(with.duration(), without.duration(), "wheels without a limit change nothing");
}

#[test]
fn rest_ends_and_westward_rescaled_within_bounds() {
    let cases = [
        (FlatState::new(0.0, 0.0, 0.0, 0.0), FlatState::new(3.0, 2.0, PI / 2.0, 0.0), 4.0),
        (FlatState::new(5.0, 0.0, -PI, 0.5), FlatState::new(0.0, 0.0, -PI, 0.5), 6.0),
        (FlatState::new(0.0, 0.0, 3.0, 0.0), FlatState::new(-4.0, 1.0, -3.0, 0.8), 5.0),
    ];
    for (start, goal, tf) in cases {
        let reference = PathTrajectory::from_flat(flat::plan(start, goal, tf, FlatOptions::default()).unwrap());
        check_rescaling(&reference, 0.4, 0.7, None);
        check_rescaling(&reference, 0.4, 0.7, Some(DiffDrive::new(0.04, 0.4, 8.0).unwrap()));
    }
}

#[test]
fn bad_inputs_of_timing() {
    let reference = lecture_plan();
    let (path, law) = (reference.path(), reference.law());
    let message = |v_max: f64, omega_max: f64, grid: usize| match LectureRescaling::new(
        path.clone(),
        law.clone(),
        v_max,
        omega_max,
        None,
        grid,
    ) {
        Err(e) => e.to_string(),
        Ok(_) => "accepted".into(),
    };
    assert_eq!(message(-1.0, 1.0, 100), "v_max=-1.0 must be > 0 [m/s]");
    assert_eq!(message(1.0, f64::NAN, 100), "omega_max=NaN must be > 0 [rad/s]");
    assert_eq!(message(1.0, 1.0, 1), "grid=1 must be >= 2 (intervals)");
    assert_eq!(message(1.0, 1.0, 10_000_001), "grid=10000001 must be <= 10000000 (intervals)");
    let err = reference.sample_checked(&[0.0, 15.5]).unwrap_err();
    assert_eq!(err.to_string(), "t[1]=15.5 must be in [0, 15.0] [s]");
    assert_eq!(reference.sample_checked(&[f64::NAN]).unwrap_err().to_string(), "t[0]=NaN must be finite");
    assert_eq!(reference.table(0.0).unwrap_err().to_string(), "dt=0.0 must be > 0 [s]");
    assert_eq!(
        reference.table(1e-300).unwrap_err().to_string(),
        "dt=1e-300 must be >= 1.500e-6 [s] (15.0 s in at most 10000000 steps)"
    );
    let table = reference.table(0.4).unwrap();
    assert_eq!(table.len(), 39);
    assert_eq!(table.last().unwrap().t, 15.0);
    assert!(Segment::new(0.0, 0.0, 0.0, -1.0).is_err());
}

/// A cumulative integral's inverse meets its value to 1e-14 of the total and equals a
/// bisection of the tabulated integral (where f does not vanish), on a smooth integrand, on one that vanishes at both
/// ends (a flat path's speed from rest to rest) and on one with kinks (the lecture rescaling's
/// dt/du, the minimum of its bounds), uniform and adaptive.
#[test]
fn cumulative_inverse_meets_its_value() {
    use nonholo::quadrature::Cumulative;
    let rest = flat::plan(
        FlatState::new(0.0, 0.0, 0.0, 0.0),
        FlatState::new(3.0, 2.0, PI / 2.0, 0.0),
        9.0,
        FlatOptions::default(),
    )
    .unwrap();
    let reference = lecture_plan();
    let stretch =
        LectureRescaling::new(reference.path().clone(), reference.law().clone(), 0.4, 0.3, None, 1000).unwrap();
    let speed = |u: f64| rest.rates(u).ds_du;
    let clock = |u: f64| 1.0 / stretch.phase_at(u)[0];
    let smooth = |u: f64| 2.0 + u.sin();
    // (integrand, domain, adaptive)
    type Table<'a> = (&'a dyn Fn(f64) -> f64, (f64, f64), bool);
    let tables: [Table; 4] = [
        (&smooth, (0.0, 7.0), false),
        (&speed, (0.0, 9.0), false),
        (&clock, (0.0, 15.0), true),
        (&smooth, (-1.0, 2.0), true),
    ];
    for (f, domain, adaptive) in tables {
        let table =
            if adaptive { Cumulative::adaptive(f, domain, 1024, 1e-10) } else { Cumulative::new(f, domain, 300) };
        let total = table.total();
        for k in 0..=997 {
            let value = total * k as f64 / 997.0;
            let u = table.inverse(f, value);
            assert!((table.at(f, u) - value).abs() <= 1e-14 * total.max(1.0), "F(u) at value {value}");
            let (mut lo, mut hi) = domain;
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if table.at(f, mid) < value {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            // Where f nearly vanishes (a rest end) many u meet the value: u is pinned elsewhere.
            if f(u) > 1e-3 * total / (domain.1 - domain.0) {
                assert!((u - lo).abs() <= 1e-9 * (domain.1 - domain.0), "u={u} against bisection {lo}");
            }
        }
    }
}
