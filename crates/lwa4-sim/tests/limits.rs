//! Hard limits in closed loop (docs/design.md §13): the `_limited` experiments on a derated
//! arm, whose efforts are below what the thesis's motions ask, so the controller's torque
//! rows (B4) bind. The simulator clamps nothing; it measures the applied τ against the
//! (derated) effort limits at every integration step, with tolerance 0.

use lwa4_ctrl::spec::GainValue;
use lwa4_sim::{Scenario, run};

/// Efforts, N·m: joints 2 and 4 just above their gravity load at the start (14.16 and
/// 6.89 N·m), joints 1 and 3 below the peaks of the limited runs (1.1 and 4.3 N·m), the
/// wrist the LWA4D's.
const DERATED: [f64; 7] = [0.5, 16.0, 2.0, 7.6, 20.7, 15.0, 15.0];

fn derated(name: &str) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.controller.limits.as_mut().unwrap().effort = Some(GainValue::Vector(DERATED.to_vec()));
    s
}

/// On the derated arm the thesis's controller with the limits measured only exceeds the
/// efforts, and with them enforced no step exceeds any position, velocity or effort limit,
/// while the torque does reach the derated limit (the torque rows bind).
#[test]
fn derated_limited_runs_keep_every_limit() {
    for base in ["impact_max", "free_motion"] {
        let mut measured = derated(&format!("{base}_limited"));
        measured.controller.limits.as_mut().unwrap().mode = lwa4_ctrl::LimitsMode::Measure;
        let m0 = run(&measured).unwrap().metrics;
        assert!(m0.limit_violations.effort.steps > 0, "{base}: the derated efforts do not bind");
        let m = run(&derated(&format!("{base}_limited"))).unwrap().metrics;
        let lv = &m.limit_violations;
        eprintln!(
            "{base}: measured-only effort violations {} steps; enforced: pos {} vel {} effort {}, max |τ| {:?}, max ‖e‖ {:.2} mm",
            m0.limit_violations.effort.steps,
            lv.position.steps,
            lv.velocity.steps,
            lv.effort.steps,
            m.max_abs_torque.per_joint,
            1e3 * m.max_abs_error_m.norm
        );
        assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{base}: {lv:?}");
        let reached = m.max_abs_torque.per_joint.iter().zip(DERATED).any(|(t, e)| *t >= 0.999 * e);
        assert!(reached, "{base}: no joint reaches its derated effort: {:?}", m.max_abs_torque.per_joint);
    }
}
