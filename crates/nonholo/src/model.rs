//! Kinematic models: the unicycle (x, y, θ; V, ω), the dynamically extended unicycle
//! (x, y, θ, V; a, ω), and the differential drive (wheel speeds ↔ V, ω).

use crate::elementary::{sinc, sincos};
use crate::error::{magnitude, positive_or_inf, Result};

/// Unicycle state `[x, y, θ]` [m, m, rad].
pub type UnicycleState = [f64; 3];
/// Extended unicycle state `[x, y, θ, V]` [m, m, rad, m/s].
pub type ExtendedState = [f64; 4];

/// ẋ of the unicycle for input `[V, ω]`.
pub fn unicycle_rate(state: &UnicycleState, input: [f64; 2]) -> UnicycleState {
    let [v, omega] = input;
    let (sin, cos) = libm::sincos(state[2]);
    [v * cos, v * sin, omega]
}

/// ẋ of the extended unicycle for input `[a, ω]`.
pub fn extended_rate(state: &ExtendedState, input: [f64; 2]) -> ExtendedState {
    let [a, omega] = input;
    let (sin, cos) = libm::sincos(state[2]);
    [state[3] * cos, state[3] * sin, omega, a]
}

/// One classical Runge–Kutta step of ẋ = f(t, x) from (t, x) over h.
pub fn rk4_step<const N: usize>(f: impl Fn(f64, &[f64; N]) -> [f64; N], t: f64, x: &[f64; N], h: f64) -> [f64; N] {
    let shifted = |k: &[f64; N], c: f64| std::array::from_fn(|i| x[i] + c * k[i]);
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &shifted(&k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &shifted(&k2, 0.5 * h));
    let k4 = f(t + h, &shifted(&k3, h));
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// 1/(k + 1) for k = 0, 1, …: the series below multiply by these instead of dividing.
const RECIPROCALS: [f64; 22] = {
    let mut r = [0.0; 22];
    let mut k = 0;
    while k < 22 {
        r[k] = 1.0 / (k as f64 + 1.0);
        k += 1;
    }
    r
};

/// ∫₀¹ e^{iφu} du and ∫₀¹ u e^{iφu} du as (re, im) pairs.
///
/// Below |φ| = 1 the power series is summed (the closed forms cancel there) until its terms
/// fall below 1e-17, a tenth of the sums' last bit (they are at least 0.4): a few terms at the
/// turns of a control period. Above, the closed forms are exact to rounding.
fn phase_integrals(phi: f64) -> ([f64; 2], [f64; 2]) {
    if phi.abs() < 1.0 {
        // Σ (iφ)^k / (k+1)!  and  Σ (iφ)^k / (k! (k+2)).
        let (mut e1, mut e2) = ([0.0, 0.0], [0.0, 0.0]);
        let mut power = [1.0, 0.0]; // (iφ)^k / k!
        for k in 0..20 {
            let (first, second) = (RECIPROCALS[k], RECIPROCALS[k + 1]);
            e1 = [e1[0] + power[0] * first, e1[1] + power[1] * first];
            e2 = [e2[0] + power[0] * second, e2[1] + power[1] * second];
            let step = phi * first;
            power = [-power[1] * step, power[0] * step];
            if power[0].abs() + power[1].abs() < 1e-17 {
                break;
            }
        }
        (e1, e2)
    } else {
        let (s, c) = libm::sincos(phi);
        let e1 = [s / phi, (1.0 - c) / phi];
        let e2 = [s / phi + (c - 1.0) / (phi * phi), -c / phi + s / (phi * phi)];
        (e1, e2)
    }
}

/// Displacement over h of a heading θ0 + ωτ and speed v0 + aτ: ∫₀ʰ (v0 + aτ) e^{i(θ0+ωτ)} dτ.
fn exact_displacement(theta0: f64, v0: f64, a: f64, omega: f64, h: f64) -> [f64; 2] {
    let (e1, e2) = phase_integrals(omega * h);
    let local = [h * (v0 * e1[0] + a * h * e2[0]), h * (v0 * e1[1] + a * h * e2[1])];
    let (s, c) = libm::sincos(theta0);
    [c * local[0] - s * local[1], s * local[0] + c * local[1]]
}

/// Exact unicycle step over h \[s\] for constant input `[V, ω]`: the chord of the arc,
/// V·h·sinc(ωh/2) along the heading at mid-step θ + ωh/2 (no cancellation at small turns).
pub fn unicycle_step_exact(state: &UnicycleState, input: [f64; 2], h: f64) -> UnicycleState {
    unicycle_step_exact_with(state, input, h, |x| sinc(x, || sincos(x).0), sincos)
}

/// [`unicycle_step_exact`] with `sinc` for sinc(ωh/2) and `sincos` for the sine and cosine of
/// θ + ωh/2.
#[inline(always)]
pub(crate) fn unicycle_step_exact_with(
    state: &UnicycleState,
    [v, omega]: [f64; 2],
    h: f64,
    sinc: impl Fn(f64) -> f64,
    sincos: impl Fn(f64) -> (f64, f64),
) -> UnicycleState {
    let half = 0.5 * omega * h;
    let chord = v * h * sinc(half);
    let (sin, cos) = sincos(state[2] + half);
    [state[0] + chord * cos, state[1] + chord * sin, state[2] + omega * h]
}

/// RK4 unicycle step over h \[s\] for constant input `[V, ω]`.
pub fn unicycle_step_rk4(state: &UnicycleState, input: [f64; 2], h: f64) -> UnicycleState {
    rk4_step(|_, x| unicycle_rate(x, input), 0.0, state, h)
}

/// Exact extended-unicycle step over h \[s\] for constant input `[a, ω]`.
pub fn extended_step_exact(state: &ExtendedState, input: [f64; 2], h: f64) -> ExtendedState {
    let [a, omega] = input;
    let d = exact_displacement(state[2], state[3], a, omega, h);
    [state[0] + d[0], state[1] + d[1], state[2] + omega * h, state[3] + a * h]
}

/// RK4 extended-unicycle step over h \[s\] for constant input `[a, ω]`.
pub fn extended_step_rk4(state: &ExtendedState, input: [f64; 2], h: f64) -> ExtendedState {
    rk4_step(|_, x| extended_rate(x, input), 0.0, state, h)
}

/// A differential-drive robot: two wheels of radius r on an axle of length b (track width).
///
/// V = r(ω_R + ω_L)/2, ω = r(ω_R − ω_L)/b (Siciliano et al. 2010, §11.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffDrive {
    wheel_radius: f64,
    track_width: f64,
    wheel_speed_max: f64,
}

impl DiffDrive {
    /// Wheel radius \[m\], track width \[m\], wheel-speed limit [rad/s] (inf for none).
    pub fn new(wheel_radius: f64, track_width: f64, wheel_speed_max: f64) -> Result<Self> {
        Ok(DiffDrive {
            wheel_radius: magnitude("wheel_radius", wheel_radius, "m")?,
            track_width: magnitude("track_width", track_width, "m")?,
            wheel_speed_max: positive_or_inf("wheel_speed_max", wheel_speed_max, "rad/s")?,
        })
    }

    /// The same drive with its wheel-speed limit scaled by `fraction` (a plan's headroom).
    pub fn scaled(&self, fraction: f64) -> DiffDrive {
        DiffDrive { wheel_speed_max: fraction * self.wheel_speed_max, ..*self }
    }

    /// Wheel radius \[m\].
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Track width \[m\].
    pub fn track_width(&self) -> f64 {
        self.track_width
    }

    /// Wheel-speed limit [rad/s].
    pub fn wheel_speed_max(&self) -> f64 {
        self.wheel_speed_max
    }

    /// (ω_L, ω_R) [rad/s] for body velocity (V [m/s], ω [rad/s]).
    #[inline(always)]
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> [f64; 2] {
        let half = 0.5 * self.track_width * omega;
        [(v - half) / self.wheel_radius, (v + half) / self.wheel_radius]
    }

    /// (V [m/s], ω [rad/s]) for wheel speeds (ω_L, ω_R) [rad/s].
    pub fn body_velocity(&self, wheel_left: f64, wheel_right: f64) -> [f64; 2] {
        let r = self.wheel_radius;
        [0.5 * r * (wheel_right + wheel_left), r * (wheel_right - wheel_left) / self.track_width]
    }

    /// The largest f with both wheels of f·`command` within the limit (0 where the wheel
    /// speeds overflow: a command of largest component 1 keeps them finite).
    #[inline(always)]
    pub fn factor(&self, command: [f64; 2]) -> f64 {
        let [left, right] = self.wheel_speeds(command[0], command[1]);
        self.wheel_speed_max / left.abs().max(right.abs())
    }
}
