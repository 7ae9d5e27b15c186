//! A controller's per-tick call allocates nothing (counted by a global allocator, per thread so
//! that the test harness's own threads do not count), so a robot's control loop can call it
//! directly.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;
use std::sync::Arc;

use nonholo::control::*;
use nonholo::flat::{self, FlatOptions};
use nonholo::sim::{advance, Noise, Plant};
use nonholo::value::{self, Disc, Obstacles, Region, SafetyFilter, StateGrid, Unicycle, ValueController};
use nonholo::{PathTrajectory, Pose, Robot, Trajectory};

struct Counting;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn controllers_allocate_nothing_per_tick() {
    let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
    let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(plan));
    let goal = Pose::new(5.0, 5.0, -PI / 2.0);
    let robot = Robot { v_max: 1.0, omega_max: 2.0, ..Robot::default() };
    let park = || PostureRegulator::new(goal, AicardiGains::default(), robot).unwrap();
    let flatness = || FlatnessTracker::new(reference.clone(), FlatnessGains::default(), robot).unwrap();
    // An avoid value around the reference's start, and a margin at which the filter always acts.
    let grid = StateGrid::new(&[-2.0, -2.0, -PI], &[8.0, 8.0, PI], &[21, 21, 8], &[2]).unwrap();
    let dynamics = Unicycle::of_robot(&robot, None, [0.0, 0.0]).unwrap();
    let obstacle = Obstacles { region: Region::Discs(vec![Disc { x: 3.0, y: 3.0, radius: 0.5 }]), inflation: 0.0 };
    let safe = Arc::new(value::avoid(&grid, dynamics, &obstacle, 0.5, 0.75, &mut |_, _| {}).unwrap());
    let switch = || TrackThenPark::new(Box::new(flatness()), park(), 15.0, 0.5, 0.0, [0.05, 0.05]).unwrap();
    let mut controllers: Vec<(&str, Box<dyn Controller>)> = vec![
        ("flatness", Box::new(flatness())),
        ("pure pursuit", Box::new(PurePursuit::new(reference.clone(), PursuitSettings::default(), robot).unwrap())),
        (
            "regulated pure pursuit",
            Box::new(RegulatedPurePursuit::new(reference.clone(), RegulatedPursuitSettings::default(), robot).unwrap()),
        ),
        ("lqr", Box::new(LqrTracker::new(reference.clone(), LqrWeights::default(), robot).unwrap())),
        ("kanayama", Box::new(KanayamaTracker::new(reference.clone(), KanayamaGains::default(), robot).unwrap())),
        ("posture", Box::new(park())),
        ("track then park", Box::new(switch())),
        ("mpc", Box::new(MpcTracker::new(reference.clone(), MpcSettings::default(), robot).unwrap())),
        ("value", Box::new(ValueController::new(safe.clone(), robot).unwrap())),
        ("safety filter", Box::new(SafetyFilter::new(Box::new(flatness()), safe.clone(), 10.0).unwrap())),
    ];
    for (name, controller) in controllers.iter_mut() {
        controller.command(0.0, &[0.0, 0.0, -PI / 2.0, 0.5]); // first call: buffers take their size
        let before = allocations();
        for k in 0..200 {
            let t = 0.1 * k as f64;
            let s = reference.sample(t.min(15.0));
            let command = controller.command(t, &[s.x + 0.01, s.y - 0.02, s.theta + 0.01, s.v]);
            assert!(command.iter().all(|c| c.is_finite()));
        }
        let allocations = allocations() - before;
        assert_eq!(allocations, 0, "{name} allocated {allocations} times in 200 ticks");
    }
}

/// The plant's period (estimate, delay, limits, noise, exact step) allocates nothing either: a
/// robot's control loop can run it as its actuator model.
#[test]
fn the_plant_allocates_nothing_per_period() {
    let noise = Noise { input: [0.02, 0.05], measurement: [0.01, 0.01, 0.02, 0.02] };
    let mut plant = Plant::new(Robot::default(), 0.02, noise, 3, 7, 0.0).unwrap();
    let mut state = [0.0, 0.0, 0.0, 0.0];
    let before = allocations();
    for k in 0..500 {
        let estimate = plant.measure(&state);
        let actuation = plant.actuate([1.0 - estimate[0], (k as f64 * 0.1).sin()]);
        state = advance(&state, actuation.applied, 0.02);
    }
    assert_eq!(allocations() - before, 0);
    assert!(state.iter().all(|x| x.is_finite()));
}
