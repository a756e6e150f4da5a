//! Hard limits in closed loop (docs/design.md §13): the `_limited` experiments on a derated
//! arm, whose efforts are below what the thesis's motions ask, so the controller's torque
//! rows (B4) bind. The simulator clamps nothing; it measures the applied τ against the
//! (derated) effort limits at every integration step, with tolerance 0.

use lwa4_ctrl::spec::GainValue;
use lwa4_sim::{Scenario, run};

/// The scenario `name` (a `_limited` one) with joint 1's effort derated to `fraction` of
/// the peak `|τ₁|` of the run at the LWA4D's efforts. Joint 1's axis is vertical, so it
/// carries no gravity: the derated arm can still hold itself and stop in time (derating a
/// joint below the gravity load the path puts on it makes the run infeasible — the arm
/// cannot hold itself, and no controller keeps its limits).
fn derated(name: &str, fraction: f64) -> (Scenario, f64) {
    let mut s = Scenario::builtin(name).unwrap();
    let peak = run(&s).unwrap().metrics.max_abs_torque.per_joint[0];
    let mut effort = s.robot.build().unwrap().limits().iter().map(|l| l.effort).collect::<Vec<_>>();
    effort[0] = fraction * peak;
    s.controller.limits.as_mut().unwrap().effort = Some(GainValue::Vector(effort));
    (s, fraction * peak)
}

/// At the LWA4D's efforts the limited run asks joint 1 for twice the derated effort; on the
/// derated arm no step exceeds any position, velocity or effort limit (tolerance 0), while
/// joint 1's torque does reach its derated limit (its torque row binds).
///
/// Only impact_max: free_motion_limited on the same derating (joint 1 at 0.055 N·m) keeps
/// position and effort but exceeds speed limits from t = 18.5 s (906 steps, joint 3 by
/// 1.3 rad/s) — the braking box (B1–B3) assumes the acceleration `A` is available, which a
/// torque limit far below `M A` does not give; SNS then reports the step infeasible and
/// keeps the torque first (docs/design.md §13).
#[test]
fn derated_limited_run_keeps_every_limit() {
    let base = "impact_max";
    let (enforced, e1) = derated(&format!("{base}_limited"), 0.5);
    let m = run(&enforced).unwrap().metrics;
    let lv = &m.limit_violations;
    eprintln!(
        "{base}: joint 1 effort {e1:.4} N·m (half the full-effort run's peak); enforced: pos {} vel {} effort {}, max |τ₁| {:.4}, max ‖e‖ {:.2} mm",
        lv.position.steps,
        lv.velocity.steps,
        lv.effort.steps,
        m.max_abs_torque.per_joint[0],
        1e3 * m.max_abs_error_m.norm
    );
    assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{base}: {lv:?}");
    assert!(m.max_abs_torque.per_joint[0] >= 0.999 * e1, "{base}: joint 1 never reaches its derated effort");
}
