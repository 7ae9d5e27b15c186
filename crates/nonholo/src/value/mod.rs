//! Value functions on grids over the state: Hamilton–Jacobi reachability ([`level_set`]),
//! minimum time by dynamic programming ([`min_time`]), and the feedback they give
//! ([`feedback`]: the optimal control from ∇V, and a safety filter over any controller).
//!
//! A value is a [`ValueFunction`]: its grid, its values at the grid's points, what they mean
//! ([`Meaning`]) and the dynamics they were solved for. Between the points it is interpolated
//! multilinearly, and so is its gradient (central differences at the points).

pub mod feedback;
pub mod grid;
pub mod level_set;
pub mod min_time;
pub mod shapes;
pub mod weno;

pub use feedback::{SafetyFilter, ValueController};
pub use grid::StateGrid;
pub use level_set::{Objective, Tube, TubeSolution, Unicycle};
pub use shapes::{Disc, Obstacles, Region};

use crate::error::{Error, Result};

/// The most axes a value's grid may have.
pub const MAX_AXES: usize = 4;

/// What a value's numbers mean, and so which control is optimal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Meaning {
    /// A reach (or reach-avoid) tube: ≤ 0 where the target can be reached within the horizon
    /// (avoiding the obstacles); the control drives it down.
    Reach,
    /// An avoid tube: > 0 where the obstacles can be avoided over the horizon; the control
    /// drives it up.
    Avoid,
    /// The minimum time to the goal \[s\]: finite where it can be reached; the control drives
    /// it down.
    MinimumTime,
}

impl Meaning {
    /// The name in files: `reach`, `avoid`, `minimum_time`.
    pub fn name(self) -> &'static str {
        match self {
            Meaning::Reach => "reach",
            Meaning::Avoid => "avoid",
            Meaning::MinimumTime => "minimum_time",
        }
    }

    /// The meaning of `name`.
    pub fn of(name: &str) -> Result<Self> {
        [Meaning::Reach, Meaning::Avoid, Meaning::MinimumTime].into_iter().find(|m| m.name() == name).ok_or_else(|| {
            Error::InvalidInput {
                name: "meaning".into(),
                value: format!("{name:?}"),
                allowed: "one of reach, avoid, minimum_time".into(),
            }
        })
    }

    /// Which way the control drives the value: up for an avoid value, down otherwise.
    pub fn objective(self) -> Objective {
        if self == Meaning::Avoid {
            Objective::Avoid
        } else {
            Objective::Reach
        }
    }

    /// Whether the value `v` is in the set: ≤ 0 (reach), > 0 (avoid), finite (minimum time).
    pub fn inside(self, v: f64) -> bool {
        match self {
            Meaning::Reach => v <= 0.0,
            Meaning::Avoid => v > 0.0,
            Meaning::MinimumTime => v.is_finite(),
        }
    }
}

/// How a value was solved.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Report {
    /// Runge–Kutta steps of a tube, or sweeps of the value iteration.
    pub steps: usize,
    /// The time step \[s\]: the CFL step of a tube (its last may be shorter), τ of the value
    /// iteration.
    pub time_step: f64,
    /// The horizon of a tube, or of a minimum time by its level set \[s\]; 0 for value
    /// iteration.
    pub horizon: f64,
    /// The largest change in the value iteration's last sweep \[s\]; 0 for a tube.
    pub residual: f64,
    /// Whether it ran to the end: the whole horizon, or a sweep that changed no time by more
    /// than the tolerance.
    pub converged: bool,
}

/// A value on a grid, with what it means, the dynamics it was solved for and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueFunction {
    grid: StateGrid,
    values: Vec<f64>,
    meaning: Meaning,
    dynamics: Unicycle,
    report: Report,
}

impl ValueFunction {
    /// A value from its parts (a solved or a loaded one); `values` one per grid point, C order,
    /// finite except +∞ in a minimum-time value (not reachable).
    pub fn new(
        grid: StateGrid,
        values: Vec<f64>,
        meaning: Meaning,
        dynamics: Unicycle,
        report: Report,
    ) -> Result<Self> {
        if grid.ndim() > MAX_AXES {
            return Err(Error::InvalidInput {
                name: "grid".into(),
                value: format!("{} axes", grid.ndim()),
                allowed: format!("at most {MAX_AXES}"),
            });
        }
        if values.len() != grid.len() {
            return Err(Error::InvalidInput {
                name: "values".into(),
                value: format!("{} values", values.len()),
                allowed: format!("one per grid point ({})", grid.len()),
            });
        }
        let allowed = |v: f64| v.is_finite() || (meaning == Meaning::MinimumTime && v == f64::INFINITY);
        if let Some(i) = values.iter().position(|&v| !allowed(v)) {
            return Err(Error::invalid(
                format!("values[{i}]"),
                values[i],
                "finite (+inf only in a minimum-time value)",
            ));
        }
        dynamics.validate()?;
        Ok(ValueFunction { grid, values, meaning, dynamics, report })
    }

    /// The grid.
    pub fn grid(&self) -> &StateGrid {
        &self.grid
    }

    /// The values at the grid's points, C order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// What they mean.
    pub fn meaning(&self) -> Meaning {
        self.meaning
    }

    /// The dynamics they were solved for.
    pub fn dynamics(&self) -> &Unicycle {
        &self.dynamics
    }

    /// How they were solved.
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// The corners of the cell around `state` with their multilinear weights (the first
    /// 2^axes of the array); the error names `name` where the state is off the grid.
    fn corners(&self, name: &str, state: &[f64]) -> Result<[(usize, f64); 1 << MAX_AXES]> {
        self.grid.check_inside(name, state)?;
        let n = self.grid.ndim();
        let mut cells = [(0, 0, 0.0); MAX_AXES];
        let located = self.grid.locate(state, &mut cells[..n]);
        debug_assert!(located.is_some(), "a state inside the grid has a cell");
        let mut corners = [(0, 0.0); 1 << MAX_AXES];
        for (corner, out) in corners.iter_mut().enumerate().take(1 << n) {
            *out = (0..n).fold((0, 1.0), |(index, weight), axis| {
                let (below, above, f) = cells[axis];
                let upper = corner >> axis & 1 == 1;
                let i = if upper { above } else { below };
                (index * self.grid.shape()[axis] + i, weight * if upper { f } else { 1.0 - f })
            });
        }
        Ok(corners)
    }

    /// The value at `state` (one number per axis), multilinear between the points.
    pub fn at(&self, state: &[f64]) -> Result<f64> {
        self.named_at("state", state)
    }

    fn named_at(&self, name: &str, state: &[f64]) -> Result<f64> {
        let corners = self.corners(name, state)?;
        Ok(corners.iter().filter(|(_, w)| *w != 0.0).map(|&(i, w)| w * self.values[i]).sum())
    }

    /// The gradient at `state`: central differences at the points (one-sided at the edges of a
    /// non-periodic axis), interpolated multilinearly; `out` gets one number per axis.
    pub fn gradient(&self, state: &[f64], out: &mut [f64]) -> Result<()> {
        self.named_gradient("state", state, out)
    }

    fn named_gradient(&self, name: &str, state: &[f64], out: &mut [f64]) -> Result<()> {
        let corners = self.corners(name, state)?;
        out.iter_mut().for_each(|g| *g = 0.0);
        for (index, weight) in corners.into_iter().filter(|(_, w)| *w != 0.0) {
            for (axis, g) in out.iter_mut().enumerate().take(self.grid.ndim()) {
                *g += weight * self.difference(index, axis);
            }
        }
        Ok(())
    }

    /// Whether `state` is in the value's set ([`Meaning::inside`]).
    pub fn contains(&self, state: &[f64]) -> Result<bool> {
        Ok(self.meaning.inside(self.at(state)?))
    }

    /// The fraction of the grid's points in the set.
    pub fn fraction(&self) -> f64 {
        self.values.iter().filter(|&&v| self.meaning.inside(v)).count() as f64 / self.values.len() as f64
    }

    /// The values at `states`, one state after another (a multiple of the grid's axes); an
    /// error names `states[i]`.
    pub fn at_each(&self, states: &[f64]) -> Result<Vec<f64>> {
        self.each(states, 1, |name, state, out| {
            out[0] = self.named_at(name, state)?;
            Ok(())
        })
    }

    /// The gradients at `states`, one after another as in [`ValueFunction::at_each`].
    pub fn gradient_each(&self, states: &[f64]) -> Result<Vec<f64>> {
        self.each(states, self.grid.ndim(), |name, state, out| self.named_gradient(name, state, out))
    }

    /// `f(name, state, out)` for each of `states`, `width` outputs each, `name` = `states[i]`.
    fn each(
        &self,
        states: &[f64],
        width: usize,
        f: impl Fn(&str, &[f64], &mut [f64]) -> Result<()>,
    ) -> Result<Vec<f64>> {
        let n = self.grid.ndim();
        if states.len() % n != 0 {
            return Err(Error::InvalidInput {
                name: "states".into(),
                value: format!("{} numbers", states.len()),
                allowed: format!("rows of {n} (one per axis of the grid)"),
            });
        }
        let mut out = vec![0.0; states.len() / n * width];
        for (i, (state, out)) in states.chunks(n).zip(out.chunks_mut(width)).enumerate() {
            f(&format!("states[{i}]"), state, out)?;
        }
        Ok(out)
    }

    /// The derivative along `axis` at the point of flat index `index`.
    fn difference(&self, index: usize, axis: usize) -> f64 {
        let (n, stride) = (self.grid.shape()[axis], self.grid.stride(axis));
        let i = index / stride % n;
        let h = self.grid.spacing(axis);
        let at = |j: usize| self.values[index - i * stride + j * stride];
        let (below, above) = if self.grid.periodic()[axis] {
            ((i + n - 1) % n, (i + 1) % n)
        } else {
            (i.saturating_sub(1), (i + 1).min(n - 1))
        };
        // One-sided where a neighbour is not finite (+∞ in a minimum-time value); 0 where
        // neither is.
        let (vb, v, va) = (at(below), at(i), at(above));
        let width = if self.grid.periodic()[axis] { 2.0 } else { (above - below) as f64 };
        let central = (va - vb) / (width * h);
        if central.is_finite() {
            return central;
        }
        [(va - v) / h, (v - vb) / h].into_iter().find(|d| d.is_finite()).unwrap_or(0.0)
    }
}

/// The reach-avoid tube over `horizon` \[s\]: ≤ 0 where the robot can reach `target` within
/// the horizon without entering `obstacles` (none: a reach tube).
pub fn reach_avoid(
    grid: &StateGrid,
    dynamics: Unicycle,
    target: &Region,
    obstacles: &Obstacles,
    horizon: f64,
    cfl: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ValueFunction> {
    let initial = target.on_grid("target", grid)?;
    let inside = obstacles.on_grid(grid)?.map(negated);
    let tube =
        Tube { dynamics, objective: Objective::Reach, initial: &initial, obstacle: inside.as_deref(), horizon, cfl };
    solved_tube(grid, &tube, Meaning::Reach, progress)
}

/// Positive inside, as a reach-avoid tube takes its obstacles.
fn negated(mut distance: Vec<f64>) -> Vec<f64> {
    distance.iter_mut().for_each(|d| *d = -*d);
    distance
}

/// The value of a solved tube.
fn solved_tube(
    grid: &StateGrid,
    tube: &Tube,
    meaning: Meaning,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ValueFunction> {
    let solved = level_set::solve(grid, tube, progress)?;
    let report = Report {
        steps: solved.steps,
        time_step: solved.time_step,
        horizon: tube.horizon,
        residual: 0.0,
        converged: true,
    };
    ValueFunction::new(grid.clone(), solved.values, meaning, tube.dynamics, report)
}

/// The avoid tube over `horizon` \[s\]: > 0 where the robot can stay out of `obstacles` over
/// the horizon, whatever the disturbance does.
pub fn avoid(
    grid: &StateGrid,
    dynamics: Unicycle,
    obstacles: &Obstacles,
    horizon: f64,
    cfl: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ValueFunction> {
    let initial = obstacles.on_grid(grid)?.ok_or_else(|| Error::InvalidInput {
        name: "obstacles".into(),
        value: "[]".into(),
        allowed: "at least one disc, or a map".into(),
    })?;
    let tube = Tube { dynamics, objective: Objective::Avoid, initial: &initial, obstacle: None, horizon, cfl };
    solved_tube(grid, &tube, Meaning::Avoid, progress)
}

/// How a minimum-time value is solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Semi-Lagrangian value iteration ([`min_time`]): dynamic programming on the grid. Its
    /// multilinear interpolation smears the value where it jumps (a goal behind the turning
    /// circle), and so biases the time up there.
    ValueIteration(min_time::Iteration),
    /// The first time at which the reach-avoid tube's zero level set reaches each point
    /// ([`TubeSolution::arrival`]): WENO5 and TVD-RK3 up to `horizon` \[s\], +∞ beyond it.
    LevelSet {
        /// The longest time solved for \[s\].
        horizon: f64,
        /// The Courant number of the step.
        cfl: f64,
    },
}

impl Method {
    /// The method named `name` (`value_iteration` or `level_set`, which needs `horizon`).
    pub fn of(name: &str, iteration: min_time::Iteration, horizon: Option<f64>, cfl: f64) -> Result<Self> {
        match (name, horizon) {
            ("value_iteration", _) => Ok(Method::ValueIteration(iteration)),
            ("level_set", Some(horizon)) => Ok(Method::LevelSet { horizon, cfl }),
            ("level_set", None) => Err(Error::InvalidInput {
                name: "horizon".into(),
                value: "None".into(),
                allowed: "the longest time to solve for [s], needed by method='level_set'".into(),
            }),
            _ => Err(Error::InvalidInput {
                name: "method".into(),
                value: format!("{name:?}"),
                allowed: "one of value_iteration, level_set".into(),
            }),
        }
    }
}

/// The minimum time \[s\] to `goal` around `obstacles` by `method`, whatever the dynamics'
/// input disturbance does (by the level set; value iteration takes none); +∞ where the goal
/// cannot be reached.
pub fn minimum_time(
    grid: &StateGrid,
    dynamics: Unicycle,
    goal: &Region,
    obstacles: &Obstacles,
    method: &Method,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ValueFunction> {
    let goal = goal.on_grid("goal", grid)?;
    let obstacle = obstacles.on_grid(grid)?;
    let (times, report) = match *method {
        Method::ValueIteration(iteration) => {
            if dynamics.disturbance != [0.0, 0.0] {
                return Err(Error::InvalidInput {
                    name: "disturbance".into(),
                    value: format!("{:?}", dynamics.disturbance),
                    allowed: "(0, 0) for method='value_iteration' (a disturbance needs method='level_set')".into(),
                });
            }
            let solved = min_time::solve(grid, &dynamics, &goal, obstacle.as_deref(), &iteration, progress)?;
            let report = Report {
                steps: solved.sweeps,
                time_step: solved.step,
                horizon: 0.0,
                residual: solved.residual,
                converged: solved.residual <= iteration.tolerance,
            };
            (solved.times, report)
        }
        Method::LevelSet { horizon, cfl } => {
            let inside = obstacle.map(negated);
            let tube = Tube {
                dynamics,
                objective: Objective::Reach,
                initial: &goal,
                obstacle: inside.as_deref(),
                horizon,
                cfl,
            };
            let solved = level_set::solve(grid, &tube, progress)?;
            let report =
                Report { steps: solved.steps, time_step: solved.time_step, horizon, residual: 0.0, converged: true };
            (solved.arrival, report)
        }
    };
    ValueFunction::new(grid.clone(), times, Meaning::MinimumTime, dynamics, report)
}
