//! Time-parameterized references: a path composed with a timing law.

use std::sync::Arc;

use crate::error::{finite, Error, Result};
use crate::flat::FlatTrajectory;
use crate::geometry::Pose;
use crate::path::{Path, PathPoint};
use crate::timing::{Identity, TimingLaw};

/// A reference sample: pose, inputs and flat-output derivatives at time t.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\], continuous.
    pub theta: f64,
    /// Forward speed V [m/s].
    pub v: f64,
    /// Turn rate ω [rad/s].
    pub omega: f64,
    /// Tangential acceleration a = V̇ [m/s²].
    pub a: f64,
    /// Turn acceleration ω̇ [rad/s²].
    pub omega_dot: f64,
    /// Curvature κ = dθ/ds of the path [1/m] (0 where the path is at rest and does not turn).
    pub kappa: f64,
    /// Its derivative dκ/ds [1/m²].
    pub dkappa_ds: f64,
    /// ẋ [m/s].
    pub xd: f64,
    /// ẏ [m/s].
    pub yd: f64,
    /// ẍ [m/s²].
    pub xdd: f64,
    /// ÿ [m/s²].
    pub ydd: f64,
}

impl Sample {
    /// Number of fields, in the order t, x, y, θ, V, ω, a, ω̇, κ, dκ/ds, ẋ, ẏ, ẍ, ÿ.
    pub const FIELDS: usize = 14;

    /// The sample at path point `p` reached at time t with rate u̇ and ü: by the chain rule,
    /// ż = z′u̇ and z̈ = z″u̇² + z′ü, as V, ω and a are.
    pub fn from_path(t: f64, p: &PathPoint, rate: f64, accel: f64) -> Sample {
        let v = p.ds_du * rate;
        let omega = p.dtheta_du * rate;
        let a = p.d2s_du2 * rate * rate + p.ds_du * accel;
        let [kappa, dkappa_ds] = p.rates().curvature();
        let (dz, d2z) = (p.dz_du, p.d2z_du2);
        Sample {
            t,
            x: p.x,
            y: p.y,
            theta: p.theta,
            v,
            omega,
            a,
            omega_dot: p.d2theta_du2 * rate * rate + p.dtheta_du * accel,
            kappa,
            dkappa_ds,
            xd: dz[0] * rate,
            yd: dz[1] * rate,
            xdd: d2z[0] * rate * rate + dz[0] * accel,
            ydd: d2z[1] * rate * rate + dz[1] * accel,
        }
    }

    /// The fields as an array, in the order of [`Sample::FIELDS`].
    pub fn to_array(&self) -> [f64; Sample::FIELDS] {
        [
            self.t,
            self.x,
            self.y,
            self.theta,
            self.v,
            self.omega,
            self.a,
            self.omega_dot,
            self.kappa,
            self.dkappa_ds,
            self.xd,
            self.yd,
            self.xdd,
            self.ydd,
        ]
    }
}

/// A time-parameterized reference on [0, duration].
pub trait Trajectory: Send + Sync {
    /// Duration \[s\].
    fn duration(&self) -> f64;
    /// The sample at t \[s\], t clamped to [0, duration].
    fn sample(&self, t: f64) -> Sample;
    /// The pose of [`Trajectory::sample`] at t \[s\]; a trajectory may compute it faster.
    fn pose(&self, t: f64) -> Pose {
        let s = self.sample(t);
        Pose::new(s.x, s.y, s.theta)
    }
    /// The position `[x, y]` \[m\] of [`Trajectory::sample`] at t \[s\]; a trajectory may
    /// compute it faster.
    fn position(&self, t: f64) -> [f64; 2] {
        let p = self.pose(t);
        [p.x, p.y]
    }
    /// The position `[x, y]` \[m\] and the forward speed V [m/s] of [`Trajectory::sample`] at
    /// t \[s\], without the heading; a trajectory may compute them faster.
    fn position_and_speed(&self, t: f64) -> ([f64; 2], f64) {
        let s = self.sample(t);
        ([s.x, s.y], s.v)
    }

    /// The samples at `times`, each of which must be finite and in [0, duration] (to 1e-9 of
    /// the duration, or of 1 s, for rounding).
    fn sample_checked(&self, times: &[f64]) -> Result<Vec<Sample>> {
        let duration = self.duration();
        times
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let name = format!("t[{i}]");
                finite(&name, t)?;
                // A time computed to the end (t = n·dt) may pass it by rounding: let it, a little.
                let slack = 1e-9 * duration.max(1.0);
                if !(-slack..=duration + slack).contains(&t) {
                    return Err(Error::invalid(name, t, format!("in [0, {duration:?}] [s]")));
                }
                Ok(self.sample(t.clamp(0.0, duration)))
            })
            .collect()
    }

    /// Samples at 0, dt, 2dt, … and at the final time.
    fn table(&self, dt: f64) -> Result<Vec<Sample>> {
        let duration = self.duration();
        let steps = crate::error::steps("dt", dt, duration)?;
        Ok((0..=steps).map(|k| self.sample((k as f64 * dt).min(duration))).collect())
    }
}

/// A path composed with a timing law: x(t) = x(u(t)).
#[derive(Clone)]
pub struct PathTrajectory {
    path: Arc<dyn Path>,
    law: Arc<dyn TimingLaw>,
    /// The law's duration, read once.
    duration: f64,
}

impl PathTrajectory {
    /// The composition of `path` and `law`.
    pub fn new(path: Arc<dyn Path>, law: Arc<dyn TimingLaw>) -> Self {
        let duration = law.duration();
        PathTrajectory { path, law, duration }
    }

    /// A flat trajectory under its own time (u = t).
    pub fn from_flat(flat: FlatTrajectory) -> Self {
        let law = Identity::new(flat.domain());
        PathTrajectory::new(Arc::new(flat), Arc::new(law))
    }

    /// The geometric path.
    pub fn path(&self) -> &Arc<dyn Path> {
        &self.path
    }

    /// The timing law.
    pub fn law(&self) -> &Arc<dyn TimingLaw> {
        &self.law
    }

    /// The same path under another timing law.
    pub fn with_law(&self, law: Arc<dyn TimingLaw>) -> Self {
        PathTrajectory::new(self.path.clone(), law)
    }
}

impl Trajectory for PathTrajectory {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn sample(&self, t: f64) -> Sample {
        let [u, rate, accel] = self.law.at_time(t);
        Sample::from_path(t.clamp(0.0, self.duration), &self.path.point(u), rate, accel)
    }

    fn pose(&self, t: f64) -> Pose {
        let [x, y, theta] = self.path.pose(self.law.at_time(t)[0]);
        Pose::new(x, y, theta)
    }

    fn position(&self, t: f64) -> [f64; 2] {
        self.path.position(self.law.at_time(t)[0])
    }

    fn position_and_speed(&self, t: f64) -> ([f64; 2], f64) {
        let [u, rate, _] = self.law.at_time(t);
        let (position, ds_du) = self.path.position_and_rate(u);
        (position, ds_du * rate)
    }
}
