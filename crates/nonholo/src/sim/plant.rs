//! The plant: what lies between a controller's command and the robot's motion, shared by the
//! closed-loop simulator and the navigator.
//!
//! The actuators act on what was commanded: the command issued `delay` periods earlier is
//! limited by the robot ([`Robot::limit`]: saturation of V, ω and the wheel speeds, rate
//! limits a_max and omega_dot_max from the previous limited command). Input noise is a
//! disturbance on the motion, added to the limited command; the unicycle then moves by its
//! exact step under that input held over the period. The state estimate is the true state plus
//! measurement noise. The noise of period k is [`normal_pair`]'s for the run's seed and k.

use std::collections::VecDeque;

use super::noise::{normal_pair, Noise, INPUT_PAIR};
use crate::error::{finite, positive, Result};
use crate::model::{unicycle_step_exact, ExtendedState};
use crate::robot::Robot;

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
    seed: u64,
    /// The period being run, from 0: the index of its noise.
    k: u64,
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
        Ok(Plant { robot, period, noise, seed, k: 0, queue, previous: [speed, 0.0] })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The estimate of `state` `[x, y, θ, V]` this period: the state plus measurement noise.
    pub fn measure(&self, state: &ExtendedState) -> ExtendedState {
        measured(state, &self.noise.measurement, self.seed, self.k)
    }

    /// The last limited command (the speed and turn rate the actuators hold).
    pub fn previous(&self) -> [f64; 2] {
        self.previous
    }

    /// What the actuators would make of `command` if it reached them now.
    pub fn limited(&self, command: [f64; 2]) -> [f64; 2] {
        self.robot.limit(command, self.previous, self.period)
    }

    /// Issues `command` for this period (delay, limits, then the input noise) and ends it.
    pub fn actuate(&mut self, command: [f64; 2]) -> Actuation {
        self.queue.push_back(command);
        let issued = self.queue.pop_front().unwrap_or(command);
        let limited = self.limited(issued);
        self.previous = limited;
        let draws = if self.noise.on_input() { normal_pair(self.seed, self.k, INPUT_PAIR) } else { [0.0; 2] };
        let applied = disturbed(limited, self.noise.input, draws);
        self.k += 1;
        Actuation { issued, limited, applied, saturated: saturated(issued, limited) }
    }
}

/// `state` plus the measurement noise of standard deviations `sigma` of period `k` of the run
/// seeded `seed` (its pairs 0 and 1; a pair whose deviations are both 0 is not drawn).
#[inline(always)]
pub(crate) fn measured(state: &ExtendedState, sigma: &[f64; 4], seed: u64, k: u64) -> ExtendedState {
    let mut estimate = *state;
    for pair in 0..2 {
        let [a, b] = [sigma[2 * pair], sigma[2 * pair + 1]];
        if a > 0.0 || b > 0.0 {
            let [da, db] = normal_pair(seed, k, pair as u64);
            estimate[2 * pair] += a * da;
            estimate[2 * pair + 1] += b * db;
        }
    }
    estimate
}

/// The motion input: the `limited` command plus `sigma` times the standard normals `draws`.
#[inline(always)]
pub(crate) fn disturbed(limited: [f64; 2], sigma: [f64; 2], draws: [f64; 2]) -> [f64; 2] {
    [limited[0] + sigma[0] * draws[0], limited[1] + sigma[1] * draws[1]]
}

/// Whether a limit changed the `issued` command into `limited`. A change within rounding is
/// not saturation: a controller limiting its command over the time since its previous one
/// (t − t0) may differ from the period by an ulp.
#[inline(always)]
pub(crate) fn saturated(issued: [f64; 2], limited: [f64; 2]) -> bool {
    let changed = |i: usize| (limited[i] - issued[i]).abs() > 1e-12 * issued[i].abs().max(1.0);
    changed(0) | changed(1)
}

/// The state after driving `applied` (V, ω) for `h` \[s\] from `state`: the exact unicycle step,
/// with V the speed applied.
#[inline]
pub fn advance(state: &ExtendedState, applied: [f64; 2], h: f64) -> ExtendedState {
    let pose = unicycle_step_exact(&[state[0], state[1], state[2]], applied, h);
    [pose[0], pose[1], pose[2], applied[0]]
}
