//! Timing laws u(t) along a path: the path separated from time (Siciliano et al. 2010, §11.2).
//!
//! Along a law, V = (ds/du)·u̇ and ω = (dθ/du)·u̇. A law is a phase-plane profile u̇(u) on
//! knots, the uniform law s = tL/T, or the identity u = t of a path parameterized by time.

use std::sync::Arc;

pub mod constraint;
pub mod lateral;
pub mod optimal;

pub use constraint::{Constraint, Row};
pub use lateral::LateralAccelerationBound;
pub use optimal::{time_optimal, time_optimal_under, Hold, OptimalOptions, TimeOptimal};

use crate::error::{count_in, magnitude, positive, Error, Result, MAX_STEPS};
use crate::model::DiffDrive;
use crate::path::{ArcLength, Path};
use crate::quadrature::{knot_interval, uniform_knots, Cumulative, KnotIndex};

/// A monotone timing law t ↦ u(t) on [0, duration].
pub trait TimingLaw: Send + Sync {
    /// Duration T \[s\].
    fn duration(&self) -> f64;
    /// `[u, u̇, ü]` at time t \[s\], t clamped to [0, T].
    fn at_time(&self, t: f64) -> [f64; 3];
    /// `[u̇, ü]` as functions of the path parameter u (the phase-plane profile).
    fn phase_at(&self, u: f64) -> [f64; 2];
}

/// The law u = u0 + t on [u0, u1] (u̇ = 1): a path whose parameter is its time already (a
/// flat plan, a figure eight).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Identity {
    domain: (f64, f64),
}

impl Identity {
    /// The law over the path parameter's `domain`.
    pub fn new(domain: (f64, f64)) -> Self {
        Identity { domain }
    }
}

impl TimingLaw for Identity {
    fn duration(&self) -> f64 {
        self.domain.1 - self.domain.0
    }

    fn at_time(&self, t: f64) -> [f64; 3] {
        // The end exactly, not u0 + T rounded.
        let u = if t >= self.duration() { self.domain.1 } else { self.domain.0 + t.max(0.0) };
        [u, 1.0, 0.0]
    }

    fn phase_at(&self, _u: f64) -> [f64; 2] {
        [1.0, 0.0]
    }
}

/// A phase-plane profile: u̇ given at knots u_k, with u̇² linear in u between knots (constant
/// ü on each interval), so that t_{k+1} − t_k = 2(u_{k+1} − u_k)/(u̇_k + u̇_{k+1}) exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseProfile {
    u: Vec<f64>,
    rate2: Vec<f64>,
    t: Vec<f64>,
    /// u̇ at the knots and ü on each interval, computed once rather than at each sample.
    rate: Vec<f64>,
    accel: Vec<f64>,
    /// Where each time falls among the knot times.
    index: KnotIndex,
}

impl PhaseProfile {
    /// A profile from increasing knots `u` and rates u̇ ≥ 0 there, never zero at two
    /// consecutive knots.
    pub fn new(u: Vec<f64>, rate: &[f64]) -> Result<Self> {
        if u.len() < 2 || u.len() != rate.len() {
            return Err(Error::InvalidInput {
                name: "rate".into(),
                value: format!("{} values for {} knots", rate.len(), u.len()),
                allowed: "one value per knot, at least 2 knots".into(),
            });
        }
        if let Some(k) = rate.iter().position(|r| !r.is_finite() || *r < 0.0) {
            return Err(Error::invalid(format!("rate[{k}]"), rate[k], "finite and >= 0"));
        }
        PhaseProfile::from_squared_rates(u, rate.iter().map(|r| r * r).collect())
    }

    /// A profile from knots and u̇² ≥ 0 there, as a time-scaling algorithm computes it.
    pub(crate) fn from_squared_rates(u: Vec<f64>, rate2: Vec<f64>) -> Result<Self> {
        let mut t = Vec::with_capacity(u.len());
        t.push(0.0);
        let mut previous = rate2[0].max(0.0).sqrt();
        for k in 0..u.len() - 1 {
            let du = u[k + 1] - u[k];
            if du.is_nan() || du <= 0.0 {
                return Err(Error::invalid(format!("u[{}]", k + 1), u[k + 1], format!("> u[{k}]={:?}", u[k])));
            }
            let next = rate2[k + 1].max(0.0).sqrt();
            if previous + next <= 0.0 {
                return Err(Error::Infeasible(format!(
                    "the timing law stops between u={:?} and u={:?}",
                    u[k],
                    u[k + 1]
                )));
            }
            t.push(t[k] + 2.0 * du / (previous + next));
            previous = next;
        }
        Ok(PhaseProfile::with_times(u, rate2, t))
    }

    fn with_times(u: Vec<f64>, rate2: Vec<f64>, t: Vec<f64>) -> Self {
        let rate = rate2.iter().map(|r2| r2.sqrt()).collect();
        let accel = (0..u.len() - 1).map(|k| (rate2[k + 1] - rate2[k]) / (2.0 * (u[k + 1] - u[k]))).collect();
        let index = KnotIndex::new(&t);
        PhaseProfile { u, rate2, t, rate, accel, index }
    }

    /// Knots u_k.
    pub fn knots(&self) -> &[f64] {
        &self.u
    }

    /// Times t_k at the knots \[s\].
    pub fn knot_times(&self) -> &[f64] {
        &self.t
    }
}

impl TimingLaw for PhaseProfile {
    fn duration(&self) -> f64 {
        *self.t.last().unwrap_or(&0.0)
    }

    fn at_time(&self, t: f64) -> [f64; 3] {
        // Every knot's vector sliced once, so that indexing k and k + 1 ≤ n needs no check.
        let n = self.t.len() - 1;
        let (times, u, rate, accel) = (&self.t[..=n], &self.u[..=n], &self.rate[..=n], &self.accel[..n]);
        let t = t.clamp(0.0, times[n]);
        let k = self.index.interval(times, t);
        if t >= times[n] {
            // The end exactly, not by the last interval's (maybe very short) quadratic.
            return [u[n], rate[n], accel[n - 1]];
        }
        let tau = t - times[k];
        let u_t = (u[k] + rate[k] * tau + 0.5 * accel[k] * tau * tau).min(u[k + 1]);
        [u_t, (rate[k] + accel[k] * tau).max(0.0), accel[k]]
    }

    fn phase_at(&self, u: f64) -> [f64; 2] {
        let k = knot_interval(&self.u, u);
        let du = self.u[k + 1] - self.u[k];
        let w = ((u - self.u[k]) / du).clamp(0.0, 1.0);
        let rate2 = (1.0 - w) * self.rate2[k] + w * self.rate2[k + 1];
        [rate2.sqrt(), self.accel[k]]
    }
}

/// The uniform law s(t) = t·L/T along a path: constant speed L/T.
pub struct UniformLaw {
    path: Arc<dyn Path>,
    arc: ArcLength,
    duration: f64,
}

impl UniformLaw {
    /// The uniform law over `duration` \[s\]. Refused on a path whose parameterization comes to
    /// rest (ds/du = 0), where a constant speed needs an unbounded ω.
    pub fn new(path: Arc<dyn Path>, duration: f64) -> Result<Self> {
        positive("duration", duration, "s")?;
        if let Some(u) =
            uniform_knots(path.domain(), 256).find(|&u| path.rates(u).ds_du.is_nan() || path.rates(u).ds_du <= 0.0)
        {
            return Err(Error::Infeasible(format!(
                "uniform timing s = t*L/T is undefined on this path: it comes to rest at u={u:?}, where its curvature is unbounded; use the bound-enforcing rescaling"
            )));
        }
        let arc = ArcLength::new(path.as_ref());
        let shortest = arc.length() / crate::error::LARGEST;
        if duration < shortest {
            return Err(Error::invalid("duration", duration, format!(">= {shortest:.3e} [s] (at most 1e100 m/s)")));
        }
        Ok(UniformLaw { path, arc, duration })
    }

    fn speed(&self) -> f64 {
        self.arc.length() / self.duration
    }
}

impl TimingLaw for UniformLaw {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at_time(&self, t: f64) -> [f64; 3] {
        let t = t.clamp(0.0, self.duration);
        let u = self.arc.u_at(self.path.as_ref(), t * self.speed());
        let [rate, accel] = self.phase_at(u);
        [u, rate, accel]
    }

    fn phase_at(&self, u: f64) -> [f64; 2] {
        let p = self.path.rates(u);
        let rate = self.speed() / p.ds_du;
        // (ds/du)·u̇ is constant, so d²s/du²·u̇² + ds/du·ü = 0.
        [rate, -p.d2s_du2 * rate * rate / p.ds_du]
    }
}

/// The relative accuracy of the lecture rescaling's clock.
pub const CLOCK_TOLERANCE: f64 = 1e-10;

/// The lecture's bound-enforcing rescaling of a nominal law (Siciliano et al. 2010, §11.5.3):
/// Ṽ = min(V, V_max, ω_max·V/|ω|) at every point of the path, i.e. the nominal u̇ divided by
/// r(u) = max(1, V/V_max, |ω|/ω_max) (and, for a differential drive, its wheels' ratios to their
/// limit). The path is unchanged, and the bounds hold exactly at
/// every sample, since u̇ is evaluated where it is sampled; only the clock t(u) = ∫ du/u̇ is
/// tabulated, adaptively from `grid` intervals to a relative [`CLOCK_TOLERANCE`] (its
/// integrand has kinks where the active bound switches), so that the positions and the
/// sampled V agree at any grid.
///
/// At a rest end of the path (V = 0) the stretch r stays finite, so the duration is finite.
pub struct LectureRescaling {
    path: Arc<dyn Path>,
    nominal: Arc<dyn TimingLaw>,
    v_max: f64,
    omega_max: f64,
    drive: Option<DiffDrive>,
    clock: Cumulative,
}

impl LectureRescaling {
    /// Rescales `nominal` on `path` to |V| ≤ `v_max` [m/s] and |ω| ≤ `omega_max` [rad/s], and
    /// with a `drive` each wheel within its limit too: r(u) also takes the largest ratio of a
    /// wheel's speed (V ± bω/2)/r_w to its limit, beyond the lecture's two.
    pub fn new(
        path: Arc<dyn Path>,
        nominal: Arc<dyn TimingLaw>,
        v_max: f64,
        omega_max: f64,
        drive: Option<DiffDrive>,
        grid: usize,
    ) -> Result<Self> {
        magnitude("v_max", v_max, "m/s")?;
        magnitude("omega_max", omega_max, "rad/s")?;
        count_in("grid", grid, 2..=MAX_STEPS, "(intervals)")?;
        let (u0, u1) = path.domain();
        if let Some(u) =
            uniform_knots((u0, u1), grid).find(|&u| nominal.phase_at(u)[0].is_nan() || nominal.phase_at(u)[0] <= 0.0)
        {
            return Err(Error::Infeasible(format!(
                "the nominal timing law stops at u={u:?}; rescaling needs a moving nominal"
            )));
        }
        let clock = Cumulative::new(&|_| 0.0, (u0, u1), 1);
        let mut law = LectureRescaling { path, nominal, v_max, omega_max, drive, clock };
        law.clock = Cumulative::adaptive(&|u| 1.0 / law.phase_at(u)[0], (u0, u1), grid, CLOCK_TOLERANCE);
        Ok(law)
    }
}

impl TimingLaw for LectureRescaling {
    fn duration(&self) -> f64 {
        self.clock.total()
    }

    fn at_time(&self, t: f64) -> [f64; 3] {
        let u = self.clock.inverse(&|u| 1.0 / self.phase_at(u)[0], t);
        let [rate, accel] = self.phase_at(u);
        [u, rate, accel]
    }

    fn phase_at(&self, u: f64) -> [f64; 2] {
        let p = self.path.rates(u);
        let [rate, accel] = self.nominal.phase_at(u);
        let rate_du = accel / rate; // d(u̇)/du of the nominal
                                    // The stretch r and dr/du on its active branch.
        let v_ratio = (p.ds_du * rate / self.v_max, (p.d2s_du2 * rate + p.ds_du * rate_du) / self.v_max);
        let sign = p.dtheta_du.signum();
        let omega_ratio = (
            p.dtheta_du.abs() * rate / self.omega_max,
            sign * (p.d2theta_du2 * rate + p.dtheta_du * rate_du) / self.omega_max,
        );
        // Each wheel's speed per u̇, the drive's (linear) map of (σ, θ′), and its derivative
        // the map of (σ′, θ″), times u̇ over the limit.
        let wheels = self.drive.map(|drive| {
            let (speed, speed_du) =
                (drive.wheel_speeds(p.ds_du, p.dtheta_du), drive.wheel_speeds(p.d2s_du2, p.d2theta_du2));
            let limit = drive.wheel_speed_max();
            [0, 1].map(|i| {
                (speed[i].abs() * rate / limit, speed[i].signum() * (speed_du[i] * rate + speed[i] * rate_du) / limit)
            })
        });
        let (r, r_du) = [v_ratio, omega_ratio]
            .into_iter()
            .chain(wheels.into_iter().flatten())
            .fold((1.0, 0.0), |best, c| if c.0 > best.0 { c } else { best });
        let scaled = rate / r;
        let scaled_du = (rate_du * r - rate * r_du) / (r * r);
        [scaled, scaled * scaled_du]
    }
}
