//! The integration loop allocates nothing: a counting global allocator sees zero
//! allocations between `Simulation::new` and the end of the run, for every built-in
//! experiment, both control modes and every integrator, and for each source of the
//! recorded clearances (the controller's objective, the recorder's own scene, both), and
//! for every task-stack experiment.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lwa4_sim::{ControlMode, IntegratorKind, Scenario, Simulation};

struct Counting;

thread_local! {
    // Per thread: the test harness's own threads allocate while a test runs.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the slot may be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Steps `scenario` to its end and returns the allocations made while stepping.
fn allocations_while_stepping(scenario: &Scenario) -> (usize, usize) {
    let mut sim = Simulation::new(scenario).unwrap();
    let before = allocations();
    let mut steps = 0;
    while sim.step().unwrap() {
        steps += 1;
    }
    let after = allocations();
    assert!(sim.is_done());
    (after - before, steps)
}

#[test]
fn the_run_loop_allocates_nothing() {
    // The counter sees this thread's allocations.
    let before = allocations();
    let v = std::hint::black_box(vec![0u8; 16]);
    assert_eq!(allocations(), before + 1);
    drop(v);
    let mut cases = vec![];
    for name in lwa4_sim::BUILTIN {
        let mut s = Scenario::builtin(name).unwrap();
        s.sim.duration = 2.0;
        cases.push((format!("{name}, rk3, continuous"), s));
    }
    // The task stacks (run/control.rs, run/levels.rs): every level's diagnostics, the task
    // frames of the pose levels, the Panda and the linear axis; one under a hold and BS23.
    for name in lwa4_sim::STACK_SCENARIOS {
        let mut s = Scenario::builtin(name).unwrap();
        s.sim.duration = 1.0;
        cases.push((format!("stack {name}, rk3, continuous"), s));
    }
    for (kind, control) in
        [(IntegratorKind::Rk3, ControlMode::Zoh { period: 2e-3 }), (IntegratorKind::Bs23, ControlMode::Continuous)]
    {
        let mut s = Scenario::builtin("priorities").unwrap();
        s.sim.duration = 0.5;
        s.sim.integrator = kind;
        s.sim.control = control;
        s.sim.stage_timers = true;
        cases.push((format!("stack priorities, {kind:?}, {control:?}, timers"), s));
    }
    let mut base = Scenario::builtin("obstacle_two").unwrap().free_motion_baseline();
    base.sim.duration = 1.0;
    cases.push(("free-motion baseline with a clearance monitor".into(), base));
    // Avoiding obstacle_two's spheres, measured against obstacle_one's: the recorder's own
    // scene beside the objective's.
    let mut both = Scenario::builtin("obstacle_two").unwrap();
    both.sim.duration = 1.0;
    both.controller.clearance = Scenario::builtin("obstacle_one").unwrap().obstacle_scene();
    cases.push(("obstacle avoidance measured against other obstacles".into(), both));
    for (kind, control) in [
        (IntegratorKind::Rk4, ControlMode::Continuous),
        (IntegratorKind::Rk3, ControlMode::Zoh { period: 2e-3 }),
        (IntegratorKind::Bs23, ControlMode::Continuous),
        (IntegratorKind::Bs23, ControlMode::Zoh { period: 1e-3 }),
    ] {
        let mut s = Scenario::builtin("obstacle_moving").unwrap();
        s.sim.duration = 1.0;
        s.sim.integrator = kind;
        s.sim.control = control;
        s.sim.stage_timers = true;
        cases.push((format!("obstacle_moving, {kind:?}, {control:?}, timers"), s));
    }
    let mut failures = vec![];
    for (label, s) in &cases {
        let (allocs, steps) = allocations_while_stepping(s);
        assert!(steps > 100, "{label}: only {steps} steps");
        if allocs != 0 {
            failures.push(format!("{label}: {allocs} allocations in {steps} steps"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
