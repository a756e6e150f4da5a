//! The task-stack experiments (docs/design.md §12), each with its claim as assertions.
//!
//! Every run is the full 20 s (RK3 at 1 ms, controller at every stage, the thesis's
//! gravity-only `N_c` but for `priorities`' exact model); they run once, in parallel, with
//! their baselines:
//!
//! - `pose` and `pose_free` (the same stack, free self-motion underneath);
//! - `priorities`, `priorities_weighted` (its levels summed) and `priorities_level1` (its
//!   level 1 alone, the same objective);
//! - `panda_pose` and `panda_pose_free`;
//! - `linear_axis`;
//! - `NAME_limited` of each, on the arm's real limits (docs/design.md §13).
//!
//! The bounds are the measured figures (2026-12-21, `print_the_figures` with
//! `--nocapture`) with a margin, not the thesis's: a change that makes an experiment
//! worse fails here. What `crates/lwa4-sim/tests/stack_scenarios.rs` checks on short runs
//! (the series and metrics layout, a 2-s pose run) and `crates/lwa4-ctrl/tests/stack.rs`
//! at random states (priorities to 1e-10, the closed-loop error dynamics with the exact
//! model) is not repeated.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use lwa4::sim::{Metrics, RunResult, Scenario};

/// The runs by name.
fn runs() -> &'static BTreeMap<String, RunResult> {
    static RUNS: OnceLock<BTreeMap<String, RunResult>> = OnceLock::new();
    RUNS.get_or_init(|| {
        // The report's list (lwa4_report::stacks): the experiments and their baselines.
        let list = lwa4_report::stacks::stack_scenarios().unwrap();
        std::thread::scope(|s| {
            let handles: Vec<_> = list
                .iter()
                .map(|sc| s.spawn(move || (sc.name.clone(), lwa4::sim::run(sc).expect("every experiment runs"))))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

fn run(name: &str) -> &'static RunResult {
    runs().get(name).unwrap_or_else(|| panic!("run {name}"))
}

fn m(name: &str) -> &'static Metrics {
    &run(name).metrics
}

/// `‖e_part‖` of part `p` of level `k` at every sample.
fn part_norms(name: &str, k: usize, p: usize) -> Vec<f64> {
    let l = &run(name).series.levels[k];
    let part = &l.parts[p];
    (0..l.e.len())
        .map(|i| l.e.row(i)[part.start..part.start + part.len].iter().map(|v| v * v).sum::<f64>().sqrt())
        .collect()
}

fn max(v: &[f64]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
}

#[test]
fn every_stack_experiment_runs_to_the_end_with_finite_values() {
    for (name, r) in runs() {
        assert!((r.metrics.sim_time_s - 20.0).abs() < 1e-9, "{name} stopped at {}", r.metrics.sim_time_s);
        assert_eq!(r.series.len(), 2001, "{name}");
        assert!(r.series.tau.data.iter().all(|x| x.is_finite()), "{name}");
        for l in &r.series.levels {
            let values = l.e.data.iter().chain(&l.sigma_min).chain(&l.residual);
            assert!(values.into_iter().all(|x| x.is_finite()), "{name} {}", l.label);
        }
    }
}

/// `pose`: the 6-D tool pose on 7 joints (one degree of self-motion), singularity
/// avoidance underneath. Measured: position max 1.27 mm (RMS 0.49 mm), orientation max
/// 3.1 mrad (RMS 0.9 mrad, 0.2 mrad at the end) — the gravity-only `N_c`'s errors, the
/// level met at every step (residual ≤ 2e-12) at full rank. Free self-motion instead lets
/// the one null-space direction drift: the manipulability falls to 0.0096 (0.0276 with the
/// objective), σ_min of the pose Jacobian to 3.3e-3, and the unmodelled Coriolis torques
/// then carry the tool off the path (0.44 m, 0.95 rad): the objective is what keeps a 6-D
/// task on this arm trackable under the thesis's model. (The run leaves the LWA4's joint
/// position limits in 396 of its 20 000 steps — measured, not enforced, under a stack — and
/// that is reported, not asserted.)
#[test]
fn pose_holds_the_tool_orientation_and_the_objective_keeps_it_trackable() {
    let l = &m("pose").levels[0];
    assert_eq!((l.rank_min, l.rank_max), (6, 6));
    assert!(l.residual_max < 1e-9, "residual {}", l.residual_max);
    assert!(l.parts[0].max_error < 2e-3, "position {}", l.parts[0].max_error);
    assert!(l.parts[1].max_error < 5e-3, "orientation {}", l.parts[1].max_error);
    assert!(l.parts[1].final_error < 1e-3, "orientation at the end {}", l.parts[1].final_error);
    // The orientation reference is the start orientation, held: the recorded reference
    // triad never turns.
    let f = &run("pose").series.task_frames[0];
    let r0 = f.reference.row(0).to_vec();
    assert!((0..f.reference.len()).all(|i| (3..7).all(|k| f.reference.row(i)[k] == r0[k])));
    // The objective against free self-motion.
    let (s, free) = (m("pose"), m("pose_free"));
    assert!(
        s.manipulability_min > 2.0 * free.manipulability_min,
        "{} vs {}",
        s.manipulability_min,
        free.manipulability_min
    );
    assert!(l.sigma_min_min > 2.0 * free.levels[0].sigma_min_min);
    let fl = &free.levels[0];
    assert!(fl.parts[0].max_error > 50.0 * l.parts[0].max_error, "free position {}", fl.parts[0].max_error);
}

/// `priorities` (the exact model, so that level 1's error shows the priorities alone):
/// level 1 (the tool point) is untouched by level 2 (the elbow height, damped) — its
/// commanded acceleration is met at every step (residual 1.3e-12) and its error is the
/// one-task run's (`priorities_level1`): both stay at the integrator's 1.4e-10 m / 0.9e-10 m,
/// pointwise within 1e-9.
///
/// Level 2 degrades only while it conflicts: the elbow follows its reference (within
/// 0.1 mm) until the rise, 3.5 s in, outgrows the highest elbow the tool point leaves (it
/// sinks to about 2 cm above the start while the tool goes along +y); then the level
/// yields (34.5 mm at most, residual up to 6.6 m/s²) and, once the reference is lowered
/// into reach again, comes back (0.12 µm at the end).
///
/// The same levels summed with weights (`priorities_weighted`) are a compromise: level 1
/// leaves the path by 13 mm, and level 2 gets closer to its unreachable reference (14.3 mm)
/// in exchange.
#[test]
fn priorities_leave_level_1_as_the_one_task_run() {
    let (p, one) = (m("priorities"), m("priorities_level1"));
    let (l1, l2) = (&p.levels[0], &p.levels[1]);
    assert!(l1.residual_max < 1e-9, "level 1 residual {}", l1.residual_max);
    let (e1, e1_one) = (l1.parts[0].max_error, one.levels[0].parts[0].max_error);
    assert!(e1 < 1e-9 && e1_one < 1e-9, "level 1 {e1} vs one-task {e1_one}");
    let (a, b) = (part_norms("priorities", 0, 0), part_norms("priorities_level1", 0, 0));
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "level 1 pointwise {worst} from the one-task run");
    // Level 2: met while feasible, yields in the conflict, comes back.
    let e2 = part_norms("priorities", 1, 0);
    let t = &run("priorities").series.t;
    let window = |lo: f64, hi: f64| {
        max(&e2.iter().zip(t).filter(|(_, t)| **t >= lo && **t < hi).map(|(e, _)| *e).collect::<Vec<_>>())
    };
    assert!(window(0.0, 3.5) < 1e-4, "level 2 before the conflict {}", window(0.0, 3.5));
    assert!(window(4.0, 8.0) > 0.02, "level 2 in the conflict {}", window(4.0, 8.0));
    assert!(max(&e2) < lwa4::sim::scenario::ELBOW_RISE, "level 2 error {}", max(&e2));
    assert!(l2.residual_max > 1.0, "level 2 residual {}", l2.residual_max);
    assert!(l2.parts[0].final_error < 1e-4, "level 2 at the end {}", l2.parts[0].final_error);
    // Weighted: the conflict moves level 1.
    let w = m("priorities_weighted");
    let (w1, w2) = (w.levels[0].parts[0].max_error, w.levels[1].parts[0].max_error);
    assert!(w1 > 5e-3, "weighted level 1 {w1} (strict {e1})");
    assert!(w.levels[0].residual_max > 1e-3, "weighted level 1 residual {}", w.levels[0].residual_max);
    assert!(w2 < max(&e2), "weighted level 2 {w2} vs strict {}", max(&e2));
}

/// `panda_pose`: the Panda's 6-D flange pose with joint-limit avoidance underneath:
/// measured position max 0.62 mm, orientation 2.1 mrad, no limit violated, and the
/// joint-limit measure `−Σ((q_i − q̄_i)/Δ_i)²` −0.1889 on average against −0.2004 with free
/// self-motion.
#[test]
fn panda_pose_tracks_and_keeps_further_from_its_joint_limits() {
    let p = m("panda_pose");
    let l = &p.levels[0];
    assert_eq!((l.rank_min, l.rank_max), (6, 6));
    assert!(l.residual_max < 1e-9, "residual {}", l.residual_max);
    assert!(l.parts[0].max_error < 1e-3, "position {}", l.parts[0].max_error);
    assert!(l.parts[1].max_error < 3e-3, "orientation {}", l.parts[1].max_error);
    assert_eq!(p.limit_violations.position.steps, 0, "{:?}", p.limit_violations.position);
    let with = joint_limit_mean("panda_pose");
    let free = joint_limit_mean("panda_pose_free");
    assert!(with > free + 0.005, "joint-limit measure {with} vs free {free}");
    // The run's objective is that measure (k = 1): the two computations agree.
    assert!((p.objective_mean.unwrap() - with).abs() < 1e-3, "{:?} vs {with}", p.objective_mean);
}

/// The mean over a run's samples of the joint-limit measure `−Σ((q_i − q̄_i)/Δ_i)²`
/// (`Δ_i` the range: the objective's `f` at k = 1), from the recorded `q`.
fn joint_limit_mean(name: &str) -> f64 {
    let robot = Scenario::builtin("panda_pose").unwrap().robot.build().unwrap();
    let s = &run(name).series;
    let f = |q: &[f64]| -> f64 {
        -q.iter()
            .zip(robot.joints())
            .map(|(q, j)| {
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                ((q - 0.5 * (hi + lo)) / (hi - lo)).powi(2)
            })
            .sum::<f64>()
    };
    (0..s.len()).map(|i| f(s.q.row(i))).sum::<f64>() / s.len() as f64
}

/// `linear_axis`: 8 joints, two levels: the tool point on the path (max 0.71 mm) and the
/// carriage driven 0.2 m along the rail and back (max 22 µm) are both met at every step.
#[test]
fn the_linear_axis_meets_both_levels() {
    let p = m("linear_axis");
    assert_eq!(p.levels.len(), 2);
    assert!(p.levels[0].parts[0].max_error < 1e-3, "tool {}", p.levels[0].parts[0].max_error);
    assert!(p.levels[1].parts[0].max_error < 1e-4, "carriage {}", p.levels[1].parts[0].max_error);
    assert!(p.levels[0].residual_max < 1e-9 && p.levels[1].residual_max < 1e-9);
    let q = &run("linear_axis").series.q;
    let rail: Vec<f64> = (0..q.len()).map(|i| q.row(i)[0]).collect();
    assert!((max(&rail) - 0.2).abs() < 1e-3, "rail travel {}", max(&rail));
}

/// The strict stacks on their arm's real limits (`NAME_limited`, docs/design.md §13: the
/// thesis's `_limited` rule, the full model `N_c = C q̇ + G`, position, velocity,
/// acceleration and effort limits enforced by saturation in the null space for the stack):
/// no step of the plant exceeds any position, velocity or effort limit (tolerance 0: any
/// excess counts, as for the thesis's limited runs), every level reports its scale `s_k`,
/// and where level 1 is never scaled its error is at most the unlimited run's (the full
/// model tracks it exactly) and its residual zero. Measured: `priorities_limited` and
/// `panda_pose_limited` never scale; `linear_axis_limited` keeps level 1 (s_1 = 1) while
/// level 2 gives way (s_2 down to 0, < 1 for 0.80 s) and the subtask (0.56 s);
/// `pose_limited` (6-D on 7 joints, one degree of self-motion) must slow level 1 itself:
/// s_1 down to 0, mean 0.712, < 1 for 5.93 s of the 20 (s_N < 1 for 2.89 s), 40 steps
/// with no feasible command — still no limit exceeded.
#[test]
fn every_limited_stack_run_keeps_the_limits_and_level_1_where_it_can() {
    let names = Scenario::limited_variants(&lwa4::sim::STACK_SCENARIOS).unwrap();
    assert_eq!(names, ["pose_limited", "priorities_limited", "panda_pose_limited", "linear_axis_limited"]);
    for name in &names {
        let (lim, free) = (m(name), m(name.strip_suffix(lwa4::sim::LIMITED_SUFFIX).unwrap()));
        let lv = &lim.limit_violations;
        assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{name}: {lv:?}");
        let e = lim.enforced_limits.as_ref().unwrap_or_else(|| panic!("{name}: no enforced_limits"));
        assert_eq!(lim.levels.len(), free.levels.len(), "{name}");
        for l in &lim.levels {
            let s = l.scale.as_ref().unwrap_or_else(|| panic!("{name} {}: no scale", l.label));
            assert!((0.0..=1.0).contains(&s.min) && s.min <= s.mean && s.mean <= 1.0, "{name} {}: {s:?}", l.label);
            assert!((0.0..=lim.sim_time_s + 1e-9).contains(&s.scaled_time_s), "{name} {}: {s:?}", l.label);
        }
        assert!(free.levels.iter().all(|l| l.scale.is_none()), "{name}: the unlimited run has no scales");
        let s1 = lim.levels[0].scale.as_ref().unwrap();
        assert_eq!((s1.min, s1.scaled_time_s), (e.task_scale_min, e.task_scaled_time_s), "{name}: s_1 is s");
        if s1.min == 1.0 {
            let l1 = &lim.levels[0];
            assert!(l1.residual_max < 1e-9, "{name}: level 1 residual {}", l1.residual_max);
            for (p, q) in l1.parts.iter().zip(&free.levels[0].parts) {
                assert!(p.max_error <= q.max_error + 1e-6, "{name} {}: {} vs {}", p.label, p.max_error, q.max_error);
            }
        }
    }
}

/// Prints the figures the claims read (with `--nocapture`), for the report.
#[test]
fn print_the_figures() {
    for (name, r) in runs() {
        let mm = &r.metrics;
        eprintln!(
            "{name}: manipulability min {:.5} mean {:.5}, objective_mean {:?}, position violations {}",
            mm.manipulability_min, mm.manipulability_mean, mm.objective_mean, mm.limit_violations.position.steps
        );
        if let Some(e) = &mm.enforced_limits {
            let lv = &mm.limit_violations;
            eprintln!(
                "  limits: violations {} / {} / {}, s min {:.4} mean {:.4} < 1 for {:.3} s, s_N min {:.4} mean {:.4} < 1 for {:.3} s, infeasible {}",
                lv.position.steps,
                lv.velocity.steps,
                lv.effort.steps,
                e.task_scale_min,
                e.task_scale_mean,
                e.task_scaled_time_s,
                e.subtask_scale_min,
                e.subtask_scale_mean,
                e.subtask_scaled_time_s,
                e.infeasible_steps
            );
        }
        for l in &mm.levels {
            let parts: Vec<String> = l
                .parts
                .iter()
                .map(|p| {
                    format!(
                        "{} max {:.3e} rms {:.3e} final {:.3e} {}",
                        p.label, p.max_error, p.rms_error, p.final_error, p.unit
                    )
                })
                .collect();
            eprintln!(
                "  {}: {} | rank {}..{} σmin {:.3e} @ {:.2} | residual max {:.3e} mean {:.3e}",
                l.label,
                parts.join("; "),
                l.rank_min,
                l.rank_max,
                l.sigma_min_min,
                l.sigma_min_min_time_s,
                l.residual_max,
                l.residual_mean
            );
            if let Some(s) = &l.scale {
                eprintln!("     s_k min {:.4} mean {:.4} < 1 for {:.3} s", s.min, s.mean, s.scaled_time_s);
            }
        }
    }
}
