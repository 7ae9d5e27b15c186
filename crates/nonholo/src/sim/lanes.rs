//! Runs in lanes: [`WIDTH`] closed-loop runs of one [`LaneLaw`](crate::control::LaneLaw)'s kind
//! on one robot along the batch's reference, a period of all of them at a time, each stage of
//! the period (the law, the robot's limits, the noise, the errors, the exact step) a loop over
//! the lanes that the compiler vectorizes, for the widest vector unit the CPU has.
//!
//! Each stage calls the single run's own functions, in their forms without a rare branch
//! ([`sincos_reduced`], `Robot::saturate_direct`, `Robot::limit_direct`,
//! `Pose::error_direct`); a lane that needs the rare branch (a heading beyond a million
//! radians, a quotient that underflows) is computed again by the general form, so that every
//! lane is its run alone ([`closed_loop`](super::closed_loop)) to the bit. Where every active
//! lane's command is within the robot's bounds (`Robot::within`, `Robot::limit_within`), the
//! saturation's quotients are skipped for the group, since it would leave each command as is.

// A lane is indexed in step across several arrays of components.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::FRAC_PI_4;

use super::noise::{normal_pair, INPUT_PAIR};
use super::plant::{advance, disturbed, measured, saturated};
use super::{check_run, period_time, tracking_errors, ClosedLoop, ClosedLoopOptions, Tally};
use crate::control::{pose_of, pose_of_state, LaneGains};
use crate::elementary::{sinc_series, sincos, sincos_reduced, REDUCED};
use crate::error::{Error, Result};
use crate::geometry::Pose;
use crate::model::{unicycle_step_exact_with, ExtendedState};
use crate::robot::{Robot, AT_REST};
use crate::trajectory::Sample;

/// Runs per group: each value of the group fills two AVX-512 registers (four AVX2 ones), so that
/// the arithmetic of two registers' chains overlaps; with one register a value, each stage waits
/// on its operations' latency (28 ns a robot-step on one core against 16 with two).
pub const WIDTH: usize = 16;

/// A run in a lane, its law's gains `G`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneRun<G> {
    pub law: G,
    pub initial: ExtendedState,
    pub seed: u64,
}

/// Up to [`WIDTH`] runs of `robot` along the reference whose samples at the periods' times are
/// `samples`, metrics only: the results of [`closed_loop`](super::closed_loop) without a
/// record, in the order of `runs`.
pub(crate) fn run_group<G: LaneGains>(
    runs: &[LaneRun<G>],
    robot: &Robot,
    samples: &[Sample],
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<Result<ClosedLoop>> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected;
        if is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("avx512vl")
        {
            // SAFETY: the CPU has the features the function is compiled for.
            return unsafe { group_avx512(runs, robot, samples, goal, options) };
        }
        if is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { group_avx2(runs, robot, samples, goal, options) };
        }
    }
    group(runs, robot, samples, goal, options)
}

/// [`group`] compiled for a CPU's features: `unsafe` to call where the CPU lacks them.
macro_rules! group_for {
    ($name:ident, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $name<G: LaneGains>(
            runs: &[LaneRun<G>],
            robot: &Robot,
            samples: &[Sample],
            goal: Option<Pose>,
            options: &ClosedLoopOptions,
        ) -> Vec<Result<ClosedLoop>> {
            group(runs, robot, samples, goal, options)
        }
    };
}

group_for!(group_avx512, "avx512f,avx512dq,avx512vl,avx2");
group_for!(group_avx2, "avx2");

/// Per lane i, the N numbers of `direct(i)` (`([f64; N], bool)`: a value, and whether it
/// holds) by a loop that vectorizes, and of `general(i)` where it does not hold; as N arrays
/// over the lanes (a loop vectorizes over arrays of numbers, not over arrays of pairs).
macro_rules! per_lane {
    ($n:literal; |$i:ident| $direct:expr, $general:expr) => {{
        let mut done = [false; WIDTH];
        let mut values = [[0.0; WIDTH]; $n];
        for $i in 0..WIDTH {
            let (value, ok): ([f64; $n], bool) = $direct;
            done[$i] = ok;
            for c in 0..$n {
                values[c][$i] = value[c];
            }
        }
        if done.contains(&false) {
            for $i in (0..WIDTH).filter(|&lane| !done[lane]) {
                let value: [f64; $n] = $general;
                for c in 0..$n {
                    values[c][$i] = value[c];
                }
            }
        }
        values
    }};
}

/// Per lane i, the N numbers of `fast(i)` (`([f64; N], bool)`: a value, and whether it holds)
/// where it holds in every lane of `active`, else `otherwise` for the whole group.
macro_rules! in_every_lane {
    ($n:literal, $active:expr; |$i:ident| $fast:expr, $otherwise:expr) => {{
        let mut every = true;
        let mut values = [[0.0; WIDTH]; $n];
        for $i in 0..WIDTH {
            let (value, ok): ([f64; $n], bool) = $fast;
            every &= ok | !$active[$i];
            for c in 0..$n {
                values[c][$i] = value[c];
            }
        }
        if every {
            values
        } else {
            $otherwise
        }
    }};
}

/// A direct form's value and whether it holds (zeros where it does not).
#[inline(always)]
fn direct<const N: usize>(value: Option<[f64; N]>) -> ([f64; N], bool) {
    match value {
        Some(value) => (value, true),
        None => ([0.0; N], false),
    }
}

/// Lane i of component arrays.
#[inline(always)]
fn lane<const N: usize>(values: &[[f64; WIDTH]; N], i: usize) -> [f64; N] {
    std::array::from_fn(|c| values[c][i])
}

/// [`run_group`]'s body, inlined into each CPU's version. The lanes' values are held as arrays
/// of components (`state[c][i]`: component c of lane i).
#[inline(always)]
fn group<G: LaneGains>(
    runs: &[LaneRun<G>],
    robot: &Robot,
    samples: &[Sample],
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<Result<ClosedLoop>> {
    assert!(!runs.is_empty() && runs.len() <= WIDTH, "1 to {WIDTH} runs in a group, not {}", runs.len());
    // The lanes past the runs repeat the first run, and are never active.
    let run = |i: usize| runs[i.min(runs.len() - 1)];
    let mut results: Vec<Option<Result<ClosedLoop>>> = (0..runs.len()).map(|_| None).collect();
    let mut active = [false; WIDTH];
    let mut steps = 0;
    for (i, lane) in runs.iter().enumerate() {
        match check_run(robot, &lane.initial, options) {
            Ok(n) => (steps, active[i]) = (n, true),
            Err(error) => results[i] = Some(Err(error)),
        }
    }
    let laws: [G; WIDTH] = std::array::from_fn(|i| run(i).law);
    let seeds: [u64; WIDTH] = std::array::from_fn(|i| run(i).seed);
    let mut state: [[f64; WIDTH]; 4] = std::array::from_fn(|c| std::array::from_fn(|i| run(i).initial[c]));
    let mut previous: [[f64; WIDTH]; 2] = [state[3], [0.0; WIDTH]];
    // The delay's commands in a ring: slot k mod delay holds the one issued `delay` periods ago.
    let mut queue = vec![[[0.0; WIDTH]; 2]; options.delay];
    let mut tally: Tally<WIDTH> = Tally::new(goal, options);
    // The flatness law's speed ξ: the estimate's V at the first period, then its last command's.
    let mut xi = [0.0; WIDTH];
    let (noise, period) = (options.noise, options.period);
    for (k, sample) in samples.iter().enumerate().take(steps + 1) {
        if !active.contains(&true) {
            break;
        }
        let t = period_time(k, options);
        let estimate = if noise.on_measurement() {
            per_lane!(4; |i| (measured(&lane(&state, i), &noise.measurement, seeds[i], k as u64), true), [0.0; 4])
        } else {
            state
        };
        let [sin, cos] = per_lane!(2;
            |i| (sincos_reduced(estimate[2][i]).into(), estimate[2][i].abs() <= REDUCED),
            sincos(estimate[2][i]).into()
        );
        // The time since the law's last command, the previous period's (none at the first).
        let dt = if k == 0 { 0.0 } else { (t - period_time(k - 1, options)).max(0.0) };
        if k == 0 {
            xi = estimate[3];
        }
        let mut unbounded = [[0.0; WIDTH]; 2];
        for i in 0..WIDTH {
            let state = lane(&estimate, i);
            [unbounded[0][i], unbounded[1][i]] = laws[i].unbounded(robot, sample, &state, (sin[i], cos[i]), xi[i], dt);
        }
        // Saturation divides; within the bounds, it leaves the command as it is.
        let command = in_every_lane!(2, active; |i| (lane(&unbounded, i), robot.within(lane(&unbounded, i))),
            per_lane!(2; |i| direct(robot.saturate_direct(lane(&unbounded, i))), robot.saturate(lane(&unbounded, i)))
        );
        xi = command[0];
        let mut finite = [true; WIDTH];
        for i in 0..WIDTH {
            finite[i] = command[0][i].is_finite() & command[1][i].is_finite();
        }
        if finite.contains(&false) {
            for i in (0..runs.len()).filter(|&i| !finite[i]) {
                if !active[i] {
                    continue;
                }
                let message =
                    format!("the controller returned a non-finite command {:?} at t={t:?} s", lane(&command, i));
                (results[i], active[i]) = (Some(Err(Error::Infeasible(message))), false);
            }
        }
        let issued = match queue.get_mut(k % options.delay.max(1)) {
            Some(slot) => std::mem::replace(slot, command),
            None => command,
        };
        let limited = in_every_lane!(2, active; |i| robot.limit_within(lane(&issued, i), lane(&previous, i), period),
            per_lane!(2;
                |i| direct(robot.limit_direct(lane(&issued, i), lane(&previous, i), period)),
                robot.limit(lane(&issued, i), lane(&previous, i), period)
            )
        );
        previous = limited;
        let mut draws = [[0.0; WIDTH]; 2];
        if noise.on_input() {
            for i in 0..WIDTH {
                [draws[0][i], draws[1][i]] = normal_pair(seeds[i], k as u64, INPUT_PAIR);
            }
        }
        let mut applied = [[0.0; WIDTH]; 2];
        for i in 0..WIDTH {
            [applied[0][i], applied[1][i]] = disturbed(lane(&limited, i), noise.input, lane(&draws, i));
        }
        let reference = pose_of(sample);
        let errors = per_lane!(2;
            |i| pose_of_state(&lane(&state, i)).error_direct(&reference),
            tracking_errors(&lane(&state, i), sample)
        );
        let mut changed = [false; WIDTH];
        for i in 0..WIDTH {
            changed[i] = saturated(lane(&issued, i), lane(&limited, i));
        }
        tally.add(t, &state, &applied, &changed, &[false; WIDTH], Some(&errors));
        let stop_at = goal.zip(options.stop_at_goal);
        if stop_at.is_some() || k == steps {
            for i in 0..runs.len() {
                if !active[i] {
                    continue;
                }
                // As the single run stops: within the tolerance, with the limited command at rest.
                let parked = stop_at.is_some_and(|(goal, [tol_p, tol_h])| {
                    let [p, h] = pose_of_state(&lane(&state, i)).error_to(&goal);
                    p <= tol_p && h <= tol_h && lane(&limited, i).iter().all(|c| c.abs() < AT_REST)
                });
                if parked || k == steps {
                    let metrics = tally.metrics(i);
                    let run = ClosedLoop { steps: Vec::new(), tracked: Vec::new(), metrics, stopped_at_goal: parked };
                    (results[i], active[i]) = (Some(Ok(run)), false);
                }
            }
        }
        // The last period is shortened so that the run ends at `duration`.
        let h = period.min(options.duration - t);
        state = per_lane!(4;
            |i| {
                let (pose, input) = ([state[0][i], state[1][i], state[2][i]], lane(&applied, i));
                let half = 0.5 * input[1] * h;
                let reduced = half.abs() <= FRAC_PI_4 && (pose[2] + half).abs() <= REDUCED;
                let [x, y, theta] = unicycle_step_exact_with(&pose, input, h, sinc_series, sincos_reduced);
                ([x, y, theta, input[0]], reduced)
            },
            advance(&lane(&state, i), lane(&applied, i), h)
        );
    }
    results.into_iter().map(|result| result.expect("every run ends by its last period")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{FlatnessGains, KanayamaGains};
    use crate::flat::{self, FlatOptions};
    use crate::sim::Noise;
    use crate::PathTrajectory;

    /// Every CPU's version of a group (the baseline, AVX2, AVX-512, as this CPU has them) gives
    /// the same bits, for each law.
    #[test]
    fn every_cpus_version_gives_the_same_bits() {
        let plan =
            flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
        let reference = PathTrajectory::from_flat(plan);
        let options = ClosedLoopOptions {
            duration: 10.0,
            noise: Noise { input: [0.02, 0.05], measurement: [0.01; 4] },
            delay: 1,
            record: false,
            ..Default::default()
        };
        let steps = crate::sim::validate(&options).unwrap();
        let samples: Vec<Sample> =
            (0..=steps).map(|k| crate::control::reference_at(&reference, period_time(k, &options))).collect();
        let s0 = samples[0];
        fn runs<G>(s0: Sample, law: impl Fn(f64) -> G) -> Vec<LaneRun<G>> {
            (0..WIDTH - 1)
                .map(|i| LaneRun {
                    law: law(i as f64),
                    initial: [s0.x + 0.05 * i as f64, s0.y, s0.theta + if i == 2 { 4e6 } else { 0.0 }, 0.2],
                    seed: i as u64,
                })
                .collect()
        }
        let robot = Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, ..Robot::default() };
        let kanayama = runs(s0, |f| KanayamaGains { ky: 2.0 + f, ..Default::default() });
        same_bits_everywhere(&kanayama, &robot, &samples, &options);
        let flatness = runs(s0, |f| FlatnessGains { kpx: 1.0 + f, ..Default::default() });
        same_bits_everywhere(&flatness, &robot, &samples, &options);
    }

    fn same_bits_everywhere<G: LaneGains>(
        runs: &[LaneRun<G>],
        robot: &Robot,
        samples: &[Sample],
        options: &ClosedLoopOptions,
    ) {
        let bits = |results: Vec<Result<ClosedLoop>>| -> Vec<String> {
            results.into_iter().map(|r| format!("{:?}", r.map(|run| run.metrics))).collect()
        };
        let baseline = bits(group(runs, robot, samples, None, options));
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") {
                // SAFETY: the CPU has AVX2.
                assert_eq!(bits(unsafe { group_avx2(runs, robot, samples, None, options) }), baseline);
            }
            if has!("avx512f") && has!("avx512dq") && has!("avx512vl") {
                // SAFETY: the CPU has AVX-512.
                assert_eq!(bits(unsafe { group_avx512(runs, robot, samples, None, options) }), baseline);
            }
        }
        assert_eq!(bits(run_group(runs, robot, samples, None, options)), baseline);
    }
}
