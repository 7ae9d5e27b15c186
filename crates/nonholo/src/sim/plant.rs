//! The plant: what lies between a controller's command and the robot's motion, shared by the
//! closed-loop simulator and the navigator.
//!
//! The actuators act on what was commanded: the command issued `delay` periods earlier is
//! limited by the robot ([`Robot::limit`]: saturation of V, ω and the wheel speeds, rate
//! limits a_max and omega_dot_max from the previous limited command). Input noise is a
//! disturbance on the motion, added to the limited command; the unicycle then moves by its
//! exact step under that input held over the period. The state estimate is the true state plus
//! measurement noise. Noise comes from one seeded generator, measurement first each period.

use std::collections::VecDeque;

use rand::{rngs::StdRng, Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::error::{finite, non_negative_each, positive, Result};
use crate::model::{unicycle_step_exact, ExtendedState};
use crate::robot::Robot;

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
}

/// What the actuators made of one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// The command that reached the actuators this period (after the delay) [m/s, rad/s].
    pub issued: [f64; 2],
    /// The issued command within the robot's bounds and rates.
    pub limited: [f64; 2],
    /// The motion input: the limited command plus the input noise.
    pub applied: [f64; 2],
    /// Whether a limit changed the issued command (by more than rounding, 1e-12 relative).
    pub saturated: bool,
}

/// The robot's actuators, its motion and its state estimate.
pub struct Plant {
    robot: Robot,
    period: f64,
    noise: Noise,
    rng: StdRng,
    queue: VecDeque<[f64; 2]>,
    previous: [f64; 2],
}

impl Plant {
    /// A plant for `robot`, run at `period` \[s\], with `noise`, an actuation delay of `delay`
    /// periods (zero commands before the first) and noise from `seed`; the robot starts at
    /// `speed` [m/s], not turning.
    pub fn new(robot: Robot, period: f64, noise: Noise, delay: usize, seed: u64, speed: f64) -> Result<Self> {
        robot.validate()?;
        positive("period", period, "s")?;
        noise.validate()?;
        finite("speed", speed)?;
        let mut queue = VecDeque::with_capacity(delay + 1);
        queue.extend(std::iter::repeat_n([0.0; 2], delay));
        Ok(Plant { robot, period, noise, rng: StdRng::seed_from_u64(seed), queue, previous: [speed, 0.0] })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    fn normal(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            sigma * self.rng.sample::<f64, _>(StandardNormal)
        } else {
            0.0
        }
    }

    /// The estimate of `state` `[x, y, θ, V]`: the state plus measurement noise.
    pub fn measure(&mut self, state: &ExtendedState) -> ExtendedState {
        let mut estimate = *state;
        for (i, e) in estimate.iter_mut().enumerate() {
            *e += self.normal(self.noise.measurement[i]);
        }
        estimate
    }

    /// The last limited command (the speed and turn rate the actuators hold).
    pub fn previous(&self) -> [f64; 2] {
        self.previous
    }

    /// What the actuators would make of `command` if it reached them now.
    pub fn limited(&self, command: [f64; 2]) -> [f64; 2] {
        self.robot.limit(command, self.previous, self.period)
    }

    /// Issues `command` for this period: delay, limits, then the input noise.
    pub fn actuate(&mut self, command: [f64; 2]) -> Actuation {
        self.queue.push_back(command);
        let issued = self.queue.pop_front().unwrap_or(command);
        let limited = self.limited(issued);
        self.previous = limited;
        let applied = [limited[0] + self.normal(self.noise.input[0]), limited[1] + self.normal(self.noise.input[1])];
        // A change within rounding is not saturation: a controller limiting its command over the
        // time since its previous one (t − t0) may differ from the period by an ulp.
        let changed = (0..2).any(|i| (limited[i] - issued[i]).abs() > 1e-12 * issued[i].abs().max(1.0));
        Actuation { issued, limited, applied, saturated: changed }
    }
}

/// The state after driving `applied` (V, ω) for `h` \[s\] from `state`: the exact unicycle step,
/// with V the speed applied.
pub fn advance(state: &ExtendedState, applied: [f64; 2], h: f64) -> ExtendedState {
    let pose = unicycle_step_exact(&[state[0], state[1], state[2]], applied, h);
    [pose[0], pose[1], pose[2], applied[0]]
}
