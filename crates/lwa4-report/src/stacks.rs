//! The task-stack experiments of the report (docs/design.md §12): `pose`, `priorities`
//! (strict, and `priorities_weighted` for contrast), `panda_pose`, `linear_axis`, the
//! baselines their claims compare with and their runs on the real arm's limits
//! (`NAME_limited`, docs/design.md §13), and the
//! report's section on them — every level's error per part, the rank and smallest singular
//! value of its projected Jacobian, and how far the achieved `J_k q̈` was from the
//! commanded `a_k`. The claims themselves are asserted in `tests/stack_experiments.rs`,
//! which runs these very scenarios ([`stack_scenarios`]).

use std::fmt::Write as _;

use lwa4_sim::{STACK_SCENARIOS, Scenario};

use crate::{Reproduction, Result};

/// The stack experiments ([`STACK_SCENARIOS`], `priorities_weighted` among them), then their baselines: `pose_free` and `panda_pose_free`
/// (the same stack, free self-motion underneath) and `priorities_level1` (its level 1
/// alone, the same objective), then every strict stack on the real arm's limits,
/// `NAME_limited` ([`Scenario::limited_variants`]: the rule of the thesis's `_limited` runs).
pub fn stack_scenarios() -> Result<Vec<Scenario>> {
    let mut list = STACK_SCENARIOS.iter().map(|n| Scenario::builtin(n)).collect::<Result<Vec<_>, _>>()?;
    let limited = Scenario::limited_variants(&STACK_SCENARIOS)?;
    for name in ["pose", "panda_pose"] {
        list.push(Scenario::builtin(name)?.free_motion_baseline());
    }
    let mut one = Scenario::builtin("priorities")?;
    one.name = "priorities_level1".into();
    one.description = "priorities with its level 1 alone (the tool point), the same objective".into();
    if let Some(levels) = one.controller.tasks.as_mut() {
        levels.truncate(1);
    }
    list.push(one);
    for name in limited {
        list.push(Scenario::builtin(&name)?);
    }
    Ok(list)
}

/// What each experiment shows, and which rows to read side by side.
const READ: [(&str, &str); 4] = [
    (
        "pose",
        "Against `pose_free` (the same task, free self-motion underneath): the objective keeps the one \
         degree of self-motion away from the singular configurations (σ_min, and the manipulability in the \
         summary table), and with it the tracking under the gravity-only model",
    ),
    (
        "priorities",
        "Against `priorities_level1` (level 1 alone) and `priorities_weighted` (the same levels summed), all \
         three with the exact model, so that level 1's error shows the priorities alone: level 1's error is \
         the one-task run's (the integrator's, 1e-10 m) and its residual zero whatever level 2 asks. Level 2 follows \
         its reference while the rise is feasible (the first 3.5 s), yields while it is not (the reference \
         above the highest elbow the tool point leaves, 4–8 s: the error and residual columns), and comes \
         back. Summed with weights, the same conflict is a compromise: level 1 leaves the path by an order \
         of magnitude more, in exchange for a smaller level-2 error",
    ),
    (
        "panda_pose",
        "Against `panda_pose_free` (free self-motion underneath): the joint-limit objective's effect is in \
         the mean of its measure (`tests/stack_experiments.rs`); both runs stay inside the position limits",
    ),
    ("linear_axis", "Both levels are met at every step (the residual column): 8 joints, two levels, one objective"),
];

/// The report's task-stack section: one table per experiment and its baselines.
pub(crate) fn section(r: &Reproduction) -> Result<String> {
    let mut md = String::new();
    let _ = writeln!(md, "## Task stacks: 6-D pose, strict priorities, a second arm, a linear axis\n");
    let _ = writeln!(
        md,
        "Strict priorities at acceleration level by recursive null-space projection (docs/design.md §12), the \
         thesis's gradient subtask (eqs. 5.13–5.14) in the null space of the whole stack; RK3 at 1 ms, 20 s, \
         N_c = G(q) (`priorities`: the full model). Per level and part: the error norm's maximum, RMS and final value (orientation as \
         2 sin(θ/2), mrad), the rank range and smallest σ_min of the level's projected Jacobian, and the largest \
         ‖J_k q̈ − a_k‖ (zero: the level was met). `NAME_limited` is the same stack on the real arm's \
         position, velocity, acceleration and effort limits, enforced by saturation in the null space for the \
         stack (docs/design.md §13, Flacco et al. 2015 §VI) with the full model N_c = C q̇ + G, as the thesis's \
         `_limited` runs: lower levels and the subtask give way first, level 1 is scaled (J_1 q̈ = s_1 a_1, \
         the tool slowed along its path) only when nothing else is left; its *s_k* column is the level's scale \
         (minimum / time average / time below 1), and a level met exactly has the residual `(1 − s_k) ‖a_k‖`. Limit steps \
         are counted against the same limits at every integration step, with no tolerance. \
         `tests/stack_experiments.rs` asserts the claims.\n"
    );
    let scenarios = stack_scenarios()?;
    for (name, read) in READ {
        let _ = writeln!(md, "### `{name}`\n");
        let description = scenarios.iter().find(|s| s.name == name).map_or("", |s| s.description.as_str());
        let _ = writeln!(md, "{description}. {read}.\n");
        let _ = writeln!(
            md,
            "| run | level | part | max | RMS | final | rank | min σ_min | max ‖J q̈ − a‖ | s_k min / mean / < 1 (s) | limit steps (pos / vel / effort) |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
        let names = [
            name.to_string(),
            format!("{name}_weighted"),
            format!("{name}_free"),
            format!("{name}_level1"),
            format!("{name}{}", lwa4_sim::LIMITED_SUFFIX),
        ];
        for run in names {
            if let Some((_, e)) = r.failed.iter().find(|(n, _)| *n == run) {
                let _ = writeln!(md, "| `{run}` | failed: {} | | | | | | | | | |", e.replace('|', "\\|"));
                continue;
            }
            let Some(x) = r.get(&run) else { continue };
            let m = &x.result.metrics;
            let lv = &m.limit_violations;
            for l in &m.levels {
                for p in &l.parts {
                    let (f, u) = if p.unit == "m" { (1e3, "mm") } else { (1e3, "mrad") };
                    let scale = l.scale.as_ref().map_or_else(
                        || "—".to_string(),
                        |s| format!("{:.3} / {:.4} / {:.2}", s.min, s.mean, s.scaled_time_s),
                    );
                    let _ = writeln!(
                        md,
                        "| `{run}` | {} | {} | {:.3} {u} | {:.3} {u} | {:.3} {u} | {}–{} | {:.2e} | {:.1e} | {scale} | {} / {} / {} |",
                        l.label,
                        p.label,
                        f * p.max_error,
                        f * p.rms_error,
                        f * p.final_error,
                        l.rank_min,
                        l.rank_max,
                        l.sigma_min_min,
                        l.residual_max,
                        lv.position.steps,
                        lv.velocity.steps,
                        lv.effort.steps
                    );
                }
            }
        }
        let _ = writeln!(md);
    }
    Ok(md)
}
