//! The robot, described once: the bounds on V, ω, a and ω̇, the optional differential drive
//! with its wheel-speed limit, and the footprint. Time scaling, the trackers, the MPC, the
//! plant and the navigator all take this one object; none keeps a limit of its own.

use crate::error::{magnitude, positive_or_inf, Result};
use crate::model::DiffDrive;

/// Below this speed [m/s] and turn rate [rad/s] a command counts as rest: the run is parked,
/// the simulator stops at the goal, the navigator may turn in place.
pub const AT_REST: f64 = 0.01;

/// A unicycle-like robot's limits and footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// |V| ≤ v_max [m/s] (inf: no bound).
    pub v_max: f64,
    /// |ω| ≤ omega_max [rad/s] (inf: no bound).
    pub omega_max: f64,
    /// |V̇| ≤ a_max [m/s²] (inf: no bound).
    pub a_max: f64,
    /// |ω̇| ≤ omega_dot_max [rad/s²] (inf: no bound).
    pub omega_dot_max: f64,
    /// The differential drive, with its wheel-speed limit, if the robot is one.
    pub drive: Option<DiffDrive>,
    /// Radius of the disc that covers the robot \[m\].
    pub radius: f64,
}

impl Default for Robot {
    /// A small indoor robot: 0.5 m/s, 1 rad/s, 0.5 m/s², 2 rad/s², radius 0.2 m, no drive.
    fn default() -> Self {
        Robot { v_max: 0.5, omega_max: 1.0, a_max: 0.5, omega_dot_max: 2.0, drive: None, radius: 0.2 }
    }
}

impl Robot {
    /// The robot bounded by the wheels of `drive` alone: its saturation scales (V, ω) down
    /// together until both wheels are within their limit, keeping the curvature ω/V.
    pub fn wheels_only(drive: DiffDrive) -> Robot {
        Robot { v_max: f64::INFINITY, omega_max: f64::INFINITY, drive: Some(drive), ..Robot::default() }
    }

    /// Every bound in [1e-100, 1e100] or inf; the radius in [1e-100, 1e100] \[m\]. The errors
    /// name the field.
    pub fn validate(&self) -> Result<()> {
        positive_or_inf("v_max", self.v_max, "m/s")?;
        positive_or_inf("omega_max", self.omega_max, "rad/s")?;
        positive_or_inf("a_max", self.a_max, "m/s^2")?;
        positive_or_inf("omega_dot_max", self.omega_dot_max, "rad/s^2")?;
        magnitude("radius", self.radius, "m")?;
        Ok(())
    }

    /// The same robot with every bound scaled by `fraction` (a plan's headroom), the drive's
    /// wheel-speed limit included.
    pub fn scaled(&self, fraction: f64) -> Robot {
        Robot {
            v_max: fraction * self.v_max,
            omega_max: fraction * self.omega_max,
            a_max: fraction * self.a_max,
            omega_dot_max: fraction * self.omega_dot_max,
            drive: self.drive.map(|drive| drive.scaled(fraction)),
            ..*self
        }
    }

    /// The command as `(c, size, f)`, c·size = command and f the largest factor that keeps f·c
    /// within |V| ≤ v_max, |ω| ≤ omega_max and the wheel-speed limit: c is the command itself
    /// (size 1) where no quotient of a bound by it underflows (their smallest is a normal
    /// number), else the command over its largest component, so that neither huge commands nor
    /// tiny bounds lose the factor to underflow. `None` for a zero command.
    fn normalized(&self, command: [f64; 2]) -> Option<([f64; 2], f64, f64)> {
        let size = command[0].abs().max(command[1].abs());
        if size == 0.0 {
            return None;
        }
        let direct = self.factor(command);
        if direct >= f64::MIN_POSITIVE {
            return Some((command, 1.0, direct));
        }
        let unit = [command[0] / size, command[1] / size];
        Some((unit, size, self.factor(unit)))
    }

    /// The largest f with f·`command` within the bounds on V, ω and the wheel speeds (inf for
    /// no bound), by one quotient per bound (a zero component bounds nothing).
    #[inline(always)]
    fn factor(&self, [v, omega]: [f64; 2]) -> f64 {
        let bound = |limit: f64, c: f64| if c != 0.0 { limit / c.abs() } else { f64::INFINITY };
        let factor = bound(self.v_max, v).min(bound(self.omega_max, omega));
        match self.drive {
            Some(drive) => factor.min(drive.factor([v, omega])),
            None => factor,
        }
    }

    /// The command (V [m/s], ω [rad/s]) scaled down, both by one factor, until it is within the
    /// bounds on V, ω and the wheel speeds. The curvature ω/V, hence the path driven, is kept;
    /// for a driftless law (the Aicardi regulator) the Lyapunov derivative keeps its sign.
    pub fn saturate(&self, command: [f64; 2]) -> [f64; 2] {
        if self.within(command) {
            return command;
        }
        self.saturate_direct(command).unwrap_or_else(|| match self.normalized(command) {
            Some((unit, size, factor)) if factor < size => [unit[0] * factor, unit[1] * factor],
            _ => command,
        })
    }

    /// [`Robot::saturate`] where the bounds' quotients by the command itself do not underflow
    /// (None where they do, where the drive's wheel speeds overflow, and for NaN): a few selects
    /// and one factor, what a loop over robots in lanes vectorizes.
    #[inline(always)]
    pub(crate) fn saturate_direct(&self, command: [f64; 2]) -> Option<[f64; 2]> {
        let factor = self.factor(command);
        let scaled = if factor < 1.0 { [command[0] * factor, command[1] * factor] } else { command };
        (factor >= f64::MIN_POSITIVE).then_some(scaled)
    }

    /// `command` limited for one period of `dt` \[s\] after `previous`: saturated, each
    /// component then moved at most a_max·dt and omega_dot_max·dt from `previous`, and, for a
    /// differential drive, drawn back toward `previous` until the wheels are within their limit.
    /// Every bound holds on the result when `previous` is within the bounds (the rates give way
    /// to the bounds when it is not).
    pub fn limit(&self, command: [f64; 2], previous: [f64; 2], dt: f64) -> [f64; 2] {
        match self.limit_with(command, previous, dt, |c| Some(self.saturate(c))) {
            Some(limited) => limited,
            None => unreachable!("saturate always gives a command"),
        }
    }

    /// [`Robot::limit`] with [`Robot::saturate_direct`] for the saturation: None where that
    /// needs the normalized quotients.
    #[inline(always)]
    pub(crate) fn limit_direct(&self, command: [f64; 2], previous: [f64; 2], dt: f64) -> Option<[f64; 2]> {
        self.limit_with(command, previous, dt, |c| self.saturate_direct(c))
    }

    /// [`Robot::limit`] where `command` and the result are within the bounds (the rates alone,
    /// no quotient), and whether they are: where they are, every saturation of the limit leaves
    /// its command as it is.
    #[inline(always)]
    pub(crate) fn limit_within(&self, command: [f64; 2], previous: [f64; 2], dt: f64) -> ([f64; 2], bool) {
        // With `Some` for the saturation, the limit always gives a command.
        let limited = self.limit_with(command, previous, dt, Some).unwrap_or(command);
        (limited, self.within(command) & self.within(limited))
    }

    #[inline(always)]
    fn limit_with(
        &self,
        command: [f64; 2],
        previous: [f64; 2],
        dt: f64,
        saturate: impl Fn([f64; 2]) -> Option<[f64; 2]>,
    ) -> Option<[f64; 2]> {
        let target = saturate(command)?;
        let step = [self.a_max * dt, self.omega_dot_max * dt];
        // f64::clamp without its check of the bounds' order (they are ordered: step ≥ 0).
        let toward = |i: usize| {
            let (low, high) = (previous[i] - step[i], previous[i] + step[i]);
            if target[i] < low {
                low
            } else if target[i] > high {
                high
            } else {
                target[i]
            }
        };
        let moved = [toward(0), toward(1)];
        // Between two commands within the convex set of bounds, the segment's points are too:
        // the largest fraction of the move from `previous` that the wheels allow.
        let delta = [moved[0] - previous[0], moved[1] - previous[1]];
        let s = self.scale_along(previous, delta);
        // At s = 1 the move itself: previous + (moved − previous) may differ from it by rounding.
        let drawn = if s < 1.0 { [previous[0] + s * delta[0], previous[1] + s * delta[1]] } else { moved };
        saturate(drawn)
    }

    /// The largest s in [0, 1] with the wheels of previous + s·delta within their limit.
    #[inline(always)]
    fn scale_along(&self, previous: [f64; 2], delta: [f64; 2]) -> f64 {
        let Some(drive) = self.drive else { return 1.0 };
        let (w0, dw) = (
            drive.wheel_speeds(previous[0], previous[1]),
            drive.wheel_speeds(previous[0] + delta[0], previous[1] + delta[1]),
        );
        let limit = drive.wheel_speed_max();
        (0..2).fold(1.0f64, |s, i| {
            let d = dw[i] - w0[i];
            if (w0[i] + d).abs() <= limit || d == 0.0 {
                s
            } else {
                s.min(((limit * d.signum() - w0[i]) / d).clamp(0.0, 1.0))
            }
        })
    }

    /// Whether `command` is within the bounds on V, ω and the wheel speeds exactly (false for
    /// NaN): four comparisons, where [`Robot::normalized`] divides.
    #[inline(always)]
    pub(crate) fn within(&self, [v, omega]: [f64; 2]) -> bool {
        let wheels = self.drive.is_none_or(|drive| {
            let [left, right] = drive.wheel_speeds(v, omega);
            left.abs() <= drive.wheel_speed_max() && right.abs() <= drive.wheel_speed_max()
        });
        v.abs() <= self.v_max && omega.abs() <= self.omega_max && wheels
    }

    /// Whether `command` is within the bounds on V, ω and the wheel speeds, to `slack` relative.
    pub fn admits(&self, command: [f64; 2], slack: f64) -> bool {
        self.normalized(command).is_none_or(|(_, size, factor)| factor * (1.0 + slack) >= size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive_robot() -> Robot {
        let drive = DiffDrive::new(0.05, 0.3, 10.0).unwrap();
        Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, drive: Some(drive), radius: 0.2 }
    }

    /// Seeded random commands and previous commands: the limited command is within every bound
    /// and within a rate step of the previous one; a command already within reach is unchanged.
    #[test]
    fn limit_holds_every_bound() {
        use rand::{rngs::StdRng, Rng, SeedableRng};
        let robot = drive_robot();
        let drive = robot.drive.unwrap();
        let mut rng = StdRng::seed_from_u64(3);
        let dt = 0.05;
        for _ in 0..20_000 {
            let previous = robot.saturate([rng.random_range(-2.0..2.0), rng.random_range(-5.0..5.0)]);
            let command = [rng.random_range(-3.0..3.0), rng.random_range(-8.0..8.0)];
            let [v, omega] = robot.limit(command, previous, dt);
            assert!(v.abs() <= robot.v_max * (1.0 + 1e-12) && omega.abs() <= robot.omega_max * (1.0 + 1e-12));
            let [l, r] = drive.wheel_speeds(v, omega);
            assert!(l.abs().max(r.abs()) <= drive.wheel_speed_max() * (1.0 + 1e-12), "wheels {l} {r}");
            assert!((v - previous[0]).abs() <= robot.a_max * dt * (1.0 + 1e-12));
            assert!((omega - previous[1]).abs() <= robot.omega_dot_max * dt * (1.0 + 1e-12));
            let near = [previous[0] + 0.3 * robot.a_max * dt, previous[1] - 0.3 * robot.omega_dot_max * dt];
            if robot.admits(near, 0.0) {
                assert_eq!(robot.limit(near, previous, dt), near);
            }
        }
    }

    /// A command within every bound comes back unchanged, to the bit; one outside comes back
    /// on the boundary, scaled by one factor (with and without the drive, NaN included).
    #[test]
    fn saturate_moves_only_what_is_outside() {
        use rand::{rngs::StdRng, Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(5);
        for robot in [drive_robot(), Robot { drive: None, ..drive_robot() }] {
            for _ in 0..20_000 {
                let command = [rng.random_range(-1.5..1.5), rng.random_range(-3.0..3.0)];
                let saturated = robot.saturate(command);
                let [v, omega] = command;
                let wheels = robot.drive.map_or(0.0, |d| {
                    let [l, r] = d.wheel_speeds(v, omega);
                    l.abs().max(r.abs()) / d.wheel_speed_max()
                });
                let size = (v.abs() / robot.v_max).max(omega.abs() / robot.omega_max).max(wheels);
                if size <= 1.0 {
                    assert_eq!(saturated, command);
                } else {
                    let factor = saturated[0] / v;
                    assert!((factor - 1.0 / size).abs() < 1e-12 && (saturated[1] - factor * omega).abs() < 1e-12);
                }
            }
            assert!(robot.saturate([f64::NAN, 0.1]).iter().any(|c| c.is_nan()), "NaN is not hidden");
        }
    }

    /// At every scale (command components from 1e-150 to 1e150, whose ratio is a normal
    /// number; bounds and drive dimensions from 1e-100 to 1e100; seeded) a saturated command is
    /// the command times one factor, within every bound and on the one it meets, to 1e-12: the
    /// quotients by the command itself, and by it over its largest component where those
    /// underflow (the drive's wheel speeds overflow), agree.
    #[test]
    fn saturate_holds_at_every_scale() {
        use rand::{rngs::StdRng, Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..20_000 {
            let mut size = |decades: f64| 10f64.powf(rng.random_range(-decades..decades));
            let drive = DiffDrive::new(size(100.0), size(100.0), size(100.0)).unwrap();
            let (v_max, omega_max) = (size(100.0), size(100.0));
            let command = [size(150.0), -size(150.0)];
            let robot =
                Robot { v_max, omega_max, drive: Some(drive).filter(|_| rng.random_bool(0.5)), ..Robot::default() };
            let [v, omega] = robot.saturate(command);
            // One factor: the smaller component over the larger one kept (compared as
            // logarithms, which no quotient underflows), where the smaller is a normal number
            // (else it underflowed, as the command scaled would).
            let (large, small, asked) = if v.abs() >= omega.abs() {
                (v, omega, [command[0], command[1]])
            } else {
                (omega, v, [command[1], command[0]])
            };
            let log_ratio = |large: f64, small: f64| small.abs().ln() - large.abs().ln();
            if small.abs() >= 1e-290 {
                assert!(
                    (log_ratio(large, small) - log_ratio(asked[0], asked[1])).abs() <= 1e-12,
                    "{command:?} -> {v}, {omega}"
                );
            } else {
                assert!(
                    log_ratio(asked[0], asked[1]) + large.abs().ln() < (1e-280f64).ln(),
                    "{command:?} -> {v}, {omega}"
                );
            }
            let factor = if v.abs() >= omega.abs() { v / command[0] } else { omega / command[1] };
            // The result's size over each bound, the largest = 1 unless the command was within.
            let wheels = robot.drive.map_or(0.0, |d| {
                let [l, r] = d.wheel_speeds(v, omega);
                l.abs().max(r.abs()) / d.wheel_speed_max()
            });
            let size = (v.abs() / robot.v_max).max(omega.abs() / robot.omega_max).max(wheels);
            assert!(size <= 1.0 + 1e-12, "{robot:?} {command:?} -> size {size}");
            assert!(factor == 1.0 || (size - 1.0).abs() <= 1e-12, "{robot:?} {command:?} -> size {size}");
        }
    }

    /// Saturation keeps the curvature and lands on the bound it meets.
    #[test]
    fn saturate_keeps_the_curvature() {
        let robot = drive_robot();
        let [v, omega] = robot.saturate([3.0, 1.5]);
        assert!((omega / v - 0.5).abs() < 1e-12);
        let [left, right] = robot.drive.unwrap().wheel_speeds(v, omega);
        assert!((left.abs().max(right.abs()) - 10.0).abs() < 1e-12, "the wheel limit binds before v_max: {v}");
        let [v, omega] = robot.saturate([0.1, 9.0]);
        assert!((omega / v - 90.0).abs() < 1e-9 && (omega - 2.0).abs() < 1e-12);
        assert_eq!(robot.saturate([0.2, 0.1]), [0.2, 0.1]);
    }

    /// Bad fields are named.
    #[test]
    fn validation_names_the_field() {
        let bad = Robot { omega_dot_max: -1.0, ..Robot::default() };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "omega_dot_max=-1.0 must be > 0 [rad/s^2] (inf for no bound)"
        );
        let bad = Robot { radius: f64::INFINITY, ..Robot::default() };
        assert_eq!(bad.validate().unwrap_err().to_string(), "radius=inf must be finite [m]");
        Robot { v_max: f64::INFINITY, ..Robot::default() }.validate().unwrap();
    }
}
