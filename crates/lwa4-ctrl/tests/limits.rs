//! Hard limits: the box on q̈ (bounds.rs, B1–B3) and saturation in the null space (sns.rs,
//! S1–S2), at random states, limits and subtasks.

mod common;

use std::sync::Arc;

use common::Rng;
use lwa4_ctrl::limits::{
    AccelerationBounds, DEFAULT_LIMITS_MARGIN, Sns, SnsReport, TorqueBounds, acceleration_bounds, torque_bounds,
};
use lwa4_ctrl::{
    BiasModel, Controller, ControllerConfig, CtrlError, EnforcedLimits, LimitsMode, LimitsSpec, PinvPolicy,
    ReferenceTrajectory, Singularity, names,
};
use lwa4_kin::math::{Vec3, j_mul};
use lwa4_kin::{JointLimits, LWA4_ACCELERATION_LIMITS, LWA4_Q0, Robot, Workspace};
use nalgebra::DVector;

fn joint(lower: f64, upper: f64, velocity: f64, acceleration: f64) -> JointLimits {
    JointLimits { lower, upper, velocity, acceleration, effort: f64::INFINITY }
}

/// One joint driven by `pick(lo, hi)` from (q, q̇), RK4 at a fine step for `duration`:
/// the largest excess beyond the position and speed limits and of |q̈| beyond A.
fn drive(l: &JointLimits, h: f64, q0: f64, qd0: f64, pick: impl Fn(f64, f64) -> f64) -> (f64, f64, f64) {
    let mut b = AccelerationBounds::new(1);
    let mut acc = |q: f64, qd: f64| {
        acceleration_bounds(std::slice::from_ref(l), h, DEFAULT_LIMITS_MARGIN, &[q], &[qd], &mut b);
        assert!(b.lower[0] <= b.upper[0]);
        pick(b.lower[0], b.upper[0])
    };
    let (mut q, mut qd) = (q0, qd0);
    let (mut pos, mut vel, mut a_ex) = (0.0f64, 0.0f64, 0.0f64);
    let dt = 1e-4;
    for _ in 0..20_000 {
        let a1 = acc(q, qd);
        a_ex = a_ex.max(a1.abs() - l.acceleration);
        let (q2, v2) = (q + 0.5 * dt * qd, qd + 0.5 * dt * a1);
        let a2 = acc(q2, v2);
        let (q3, v3) = (q + 0.5 * dt * v2, qd + 0.5 * dt * a2);
        let a3 = acc(q3, v3);
        let (q4, v4) = (q + dt * v3, qd + dt * a3);
        let a4 = acc(q4, v4);
        q += dt / 6.0 * (qd + 2.0 * v2 + 2.0 * v3 + v4);
        qd += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        pos = pos.max(q - l.upper).max(l.lower - q);
        vel = vel.max(qd.abs() - l.velocity);
    }
    (pos, vel, a_ex)
}

/// (B1)–(B3): a joint pushed as hard as the box allows, towards either limit, from any
/// state inside its limits, stops before its position limit and never exceeds its speed or
/// acceleration limit — with a finite acceleration limit (braking distance) or none. The
/// box aims the default margin inside the limits; the true limits are never crossed (RK4
/// at 0.1 ms: near `d = 0` the braking curve's `√d` costs the integrator ~1e-8 relative,
/// which the margin of 1e-4 absorbs).
#[test]
fn pushing_against_the_box_never_crosses_a_limit() {
    let mut rng = Rng::new(12);
    for case in 0..200 {
        let a = if case % 4 == 0 { f64::INFINITY } else { rng.uniform(0.5, 10.0) };
        let l = joint(-rng.uniform(0.2, 2.0), rng.uniform(0.2, 2.0), rng.uniform(0.1, 2.0), a);
        let h = rng.uniform(0.002, 0.05);
        let q0 = rng.uniform(l.lower, l.upper) * 0.9;
        // Any admissible speed: inside the limit and able to stop (B1).
        let vmax = l.velocity.min(if a.is_finite() { (2.0 * a * (l.upper - q0)).sqrt() } else { f64::INFINITY });
        let vmin =
            (-l.velocity).max(if a.is_finite() { -(2.0 * a * (q0 - l.lower)).sqrt() } else { f64::NEG_INFINITY });
        let qd0 = rng.uniform(vmin, vmax) * 0.99;
        for (side, pick) in [("upper", (|_, u| u) as fn(f64, f64) -> f64), ("lower", |l, _| l)] {
            let (pos, vel, acc) = drive(&l, h, q0, qd0, pick);
            let scale = l.upper - l.lower;
            assert!(pos <= 0.0, "case {case} {side}: {:e} beyond the position limit ({l:?}, h {h})", pos / scale);
            assert!(vel <= 0.0, "case {case} {side}: {:e} beyond the speed limit ({l:?}, h {h})", vel / l.velocity);
            assert!(acc <= 0.0, "case {case} {side}: |q̈| {acc:e} beyond A");
        }
    }
}

/// (B2) at rest far from the limits is `[−A, A]`; at the speed limit, moving on is `≤ 0`;
/// the margin shrinks the targets; infinite limits give an infinite box.
#[test]
fn bounds_at_known_states() {
    let l = joint(-2.0, 2.0, 0.5, 3.0);
    let mut b = AccelerationBounds::new(1);
    acceleration_bounds(&[l], 0.01, 0.0, &[0.0], &[0.0], &mut b);
    assert_eq!((b.lower[0], b.upper[0]), (-3.0, 3.0));
    acceleration_bounds(&[l], 0.01, 0.0, &[0.0], &[0.5], &mut b);
    assert_eq!(b.upper[0], 0.0);
    acceleration_bounds(&[l], 0.01, 0.1, &[0.0], &[0.45], &mut b);
    assert!((b.upper[0] - 0.0).abs() < 1e-12, "margin 0.1: the speed target is 0.45, got {}", b.upper[0]);
    // On the braking curve q̇ = √(2 A d): the bound is exactly −A (brake now).
    let d: f64 = 0.01;
    acceleration_bounds(&[l], 0.01, 0.0, &[2.0 - d], &[(2.0 * 3.0 * d).sqrt()], &mut b);
    assert!((b.upper[0] + 3.0).abs() < 1e-12, "{}", b.upper[0]);
    // Beyond the limit moving on: full braking.
    acceleration_bounds(&[l], 0.01, 0.0, &[2.1], &[0.1], &mut b);
    assert_eq!((b.lower[0], b.upper[0]), (-3.0, -3.0));
    acceleration_bounds(&[JointLimits::UNLIMITED], 0.01, 0.0, &[0.0], &[1.0], &mut b);
    assert_eq!((b.lower[0], b.upper[0]), (f64::NEG_INFINITY, f64::INFINITY));
}

struct Case {
    robot: Robot,
    ws: Workspace,
}

impl Case {
    fn new() -> Case {
        let robot = Robot::lwa4();
        let ws = Workspace::new(&robot);
        Case { robot, ws }
    }

    fn jacobian(&mut self, q: &[f64]) -> lwa4_kin::math::Jacobian {
        lwa4_kin::tool_jacobian(&self.robot, &mut self.ws, q).unwrap().clone()
    }

    fn mass(&mut self, q: &[f64]) -> nalgebra::DMatrix<f64> {
        lwa4_kin::crba(&self.robot, &mut self.ws, q).unwrap().clone()
    }
}

/// The unconstrained command of eq. 5.9, `J⁺a + P b` (exact policy), as the controller
/// forms it.
fn unconstrained(j: &lwa4_kin::math::Jacobian, a: &Vec3, b: &DVector<f64>) -> DVector<f64> {
    let jj = lwa4_kin::math::jjt(j);
    let w = jj.try_inverse().unwrap();
    let mut x = DVector::zeros(7);
    lwa4_kin::math::jt_mul(j, &(w * a), &mut x);
    // P b = b − Jᵀ W J b
    let pb = b - {
        let mut y = DVector::zeros(7);
        lwa4_kin::math::jt_mul(j, &(w * j_mul(j, b.as_slice())), &mut y);
        y
    };
    x + pb
}

fn random_box(rng: &mut Rng, center: &DVector<f64>, width: f64) -> AccelerationBounds {
    let mut b = AccelerationBounds::new(7);
    for i in 0..7 {
        let lo = center[i] - rng.uniform(0.0, width);
        let hi = center[i] + rng.uniform(0.0, width);
        b.lower[i] = lo;
        b.upper[i] = hi;
    }
    b
}

/// SNS at random configurations, boxes and subtasks: the command is always inside the box;
/// inside already, it is returned bitwise; when the task is kept (`s = 1`), `J q̈ = a`;
/// when scaled, `J q̈ = s a`; the final clip only removes rounding.
#[test]
fn sns_properties_at_random_states() {
    let mut case = Case::new();
    let mut rng = Rng::new(7);
    let mut sns = Sns::new(7);
    let (mut kept, mut sub_scaled, mut scaled, mut infeasible, mut inside) = (0, 0, 0, 0, 0);
    for k in 0..4000 {
        let q = rng.config(7);
        let j = case.jacobian(&q);
        // Boxes from generous to tight, around 0 (as the limits' boxes are, at rest).
        let width = [20.0, 5.0, 2.0, 0.5][k % 4];
        let bounds = random_box(&mut rng, &DVector::zeros(7), width);
        // Every other case a task some command inside the box meets, with a large subtask.
        let (a, b) = if k % 2 == 1 {
            let star: Vec<f64> = (0..7).map(|i| rng.uniform(bounds.lower[i], bounds.upper[i])).collect();
            (j_mul(&j, &star), DVector::from_vec(rng.vec(7, -3.0 * width, 3.0 * width)))
        } else {
            (rng.vec3(-5.0, 5.0), DVector::from_vec(rng.vec(7, -3.0, 3.0)))
        };
        let q0 = unconstrained(&j, &a, &b);
        let mut qdd = q0.clone();
        let r = sns.solve(&j, &a, &b, &bounds, &PinvPolicy::Exact, &mut qdd);
        assert!(bounds.contains(qdd.as_slice()), "case {k}: outside the box");
        if bounds.contains(q0.as_slice()) {
            assert_eq!(r, SnsReport::UNCONSTRAINED);
            assert!(qdd.iter().zip(q0.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "case {k}: not bitwise");
            inside += 1;
            continue;
        }
        let jq = j_mul(&j, qdd.as_slice());
        let tol = 1e-9 * (1.0 + a.norm() + qdd.norm());
        if !r.feasible {
            infeasible += 1;
            continue;
        }
        assert!((0.0..=1.0).contains(&r.task_scale) && (0.0..=1.0).contains(&r.subtask_scale));
        assert!(
            (jq - r.task_scale * a).norm() < tol,
            "case {k}: J q̈ − s a = {:e} ({r:?})",
            (jq - r.task_scale * a).norm()
        );
        if r.task_scale == 1.0 {
            if r.subtask_scale < 1.0 {
                sub_scaled += 1;
            } else {
                kept += 1;
            }
        } else {
            scaled += 1;
        }
    }
    eprintln!(
        "inside {inside}, kept {kept}, subtask scaled {sub_scaled}, task scaled {scaled}, infeasible {infeasible}"
    );
    assert!(inside > 100 && kept > 100 && sub_scaled > 0 && scaled > 100, "every branch runs");
}

/// When a command inside the box meets the task (`a = J q̈*` for a `q̈*` drawn inside), SNS
/// keeps the task in full (`s = 1`) in all but the rare cases where its greedy saturation
/// order misses the feasible set; the count of those is bounded and reported.
#[test]
fn sns_keeps_a_feasible_task() {
    let mut case = Case::new();
    let mut rng = Rng::new(8);
    let mut sns = Sns::new(7);
    let (mut total, mut missed) = (0, 0);
    for k in 0..4000 {
        let q = rng.config(7);
        let j = case.jacobian(&q);
        let width = [5.0, 2.0, 1.0, 0.5][k % 4];
        let bounds = random_box(&mut rng, &DVector::zeros(7), width);
        let star: Vec<f64> = (0..7).map(|i| rng.uniform(bounds.lower[i], bounds.upper[i])).collect();
        let a = j_mul(&j, &star);
        let b = DVector::from_vec(rng.vec(7, -10.0, 10.0));
        let mut qdd = unconstrained(&j, &a, &b);
        let r = sns.solve(&j, &a, &b, &bounds, &PinvPolicy::Exact, &mut qdd);
        total += 1;
        if r.task_scale < 1.0 {
            missed += 1;
            continue;
        }
        assert!((j_mul(&j, qdd.as_slice()) - a).norm() < 1e-9 * (1.0 + a.norm()), "case {k}");
    }
    eprintln!("feasible tasks kept in full: {} of {total}", total - missed);
    assert!(missed * 50 <= total, "SNS kept only {} of {total} feasible tasks", total - missed);
}

/// Torque rows `t_lo ≤ M q̈ ≤ t_hi` around `center` (N·m), half-widths up to `width`.
fn random_torque(rng: &mut Rng, center: &DVector<f64>, width: f64) -> TorqueBounds {
    let mut t = TorqueBounds::new(7);
    for i in 0..7 {
        t.lower[i] = center[i] - rng.uniform(0.0, width);
        t.upper[i] = center[i] + rng.uniform(0.0, width);
    }
    t
}

/// How far `x` lies outside `[lo, hi]`, relative to the bounds' size.
fn excess_rel(x: f64, lo: f64, hi: f64) -> f64 {
    (x - hi).max(lo - x).max(0.0) / (1.0 + lo.abs().max(hi.abs()))
}

/// SNS over the joint box and the torque rows (S0, C = [I; M]) at random configurations,
/// boxes, torque bounds and subtasks: the command is inside the box exactly and satisfies
/// every torque row to 1e-9 relative; inside already, it is returned bitwise; kept or
/// scaled, `J q̈ = s a` with the scale reported in `[0, 1]`; torque rows get saturated.
#[test]
fn sns_with_torque_rows_at_random_states() {
    let mut case = Case::new();
    let mut rng = Rng::new(12);
    let mut sns = Sns::new(7);
    let (mut inside, mut kept, mut scaled, mut infeasible, mut torque_sat) = (0, 0, 0, 0, 0);
    for k in 0..4000 {
        let q = rng.config(7);
        let j = case.jacobian(&q);
        let m = case.mass(&q);
        let width = [20.0, 5.0, 2.0, 0.5][k % 4];
        let bounds = random_box(&mut rng, &DVector::zeros(7), width);
        // Torque bounds around M·0 (as at rest with N_c inside the effort), from loose to
        // tighter than the box.
        let t_width = [1e3, 50.0, 5.0, 0.3][(k / 4) % 4];
        let torque = random_torque(&mut rng, &DVector::zeros(7), t_width);
        let (a, b) = if k % 2 == 1 {
            let star: Vec<f64> = (0..7).map(|i| rng.uniform(bounds.lower[i], bounds.upper[i])).collect();
            (j_mul(&j, &star), DVector::from_vec(rng.vec(7, -3.0 * width, 3.0 * width)))
        } else {
            (rng.vec3(-5.0, 5.0), DVector::from_vec(rng.vec(7, -3.0, 3.0)))
        };
        let q0 = unconstrained(&j, &a, &b);
        let mut qdd = q0.clone();
        let r = sns.solve_with_torque(&j, &a, &b, &bounds, &m, &torque, &PinvPolicy::Exact, &mut qdd);
        let mq = &m * &qdd;
        let worst_tau = (0..7).map(|i| excess_rel(mq[i], torque.lower[i], torque.upper[i])).fold(0.0, f64::max);
        assert!(worst_tau <= 1e-9, "case {k}: a torque row is {worst_tau:e} outside ({r:?})");
        let m_q0 = &m * &q0;
        if bounds.contains(q0.as_slice()) && torque.contains(m_q0.as_slice()) {
            assert_eq!(r, SnsReport::UNCONSTRAINED);
            assert!(qdd.iter().zip(q0.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "case {k}: not bitwise");
            inside += 1;
            continue;
        }
        if !r.feasible {
            infeasible += 1;
            continue;
        }
        assert!(bounds.contains(qdd.as_slice()), "case {k}: outside the box");
        assert!((0.0..=1.0).contains(&r.task_scale) && (0.0..=1.0).contains(&r.subtask_scale));
        assert!(r.saturated_torques <= r.saturated);
        // J P may be ill-conditioned up to σ_min/σ_max = 10⁻⁴ (RANK_RCOND) with general rows,
        // which costs up to 8 digits in Ω: 1e-8 relative.
        let tol = 1e-8 * (1.0 + a.norm() + qdd.norm());
        let jq = j_mul(&j, qdd.as_slice());
        assert!((jq - r.task_scale * a).norm() < tol, "case {k}: J q̈ − s a = {:e}", (jq - r.task_scale * a).norm());
        torque_sat += usize::from(r.saturated_torques > 0);
        if r.task_scale == 1.0 {
            kept += 1;
        } else {
            scaled += 1;
        }
    }
    eprintln!(
        "inside {inside}, kept {kept}, task scaled {scaled}, infeasible {infeasible}, torque rows saturated {torque_sat}"
    );
    assert!(inside > 50 && kept > 100 && scaled > 100 && torque_sat > 100, "every branch runs");
}

/// With torque rows, when a command inside the box and the torque rows meets the task
/// (`a = J q̈*`), SNS keeps the task in full (`s = 1`, the task error unchanged: `J q̈ = a`)
/// in all but a bounded, reported share of cases (its greedy saturation order).
#[test]
fn sns_with_torque_rows_keeps_a_feasible_task() {
    let mut case = Case::new();
    let mut rng = Rng::new(13);
    let mut sns = Sns::new(7);
    let (mut total, mut missed, mut torque_sat) = (0, 0, 0);
    for k in 0..4000 {
        let q = rng.config(7);
        let j = case.jacobian(&q);
        let m = case.mass(&q);
        let width = [5.0, 2.0, 1.0, 0.5][k % 4];
        let bounds = random_box(&mut rng, &DVector::zeros(7), width);
        let star = DVector::from_iterator(7, (0..7).map(|i| rng.uniform(bounds.lower[i], bounds.upper[i])));
        // Torque rows that q̈* satisfies, some of them tight around it.
        let torque = random_torque(&mut rng, &(&m * &star), [5.0, 1.0, 0.2][k % 3]);
        let a = j_mul(&j, star.as_slice());
        let b = DVector::from_vec(rng.vec(7, -10.0, 10.0));
        let mut qdd = unconstrained(&j, &a, &b);
        let r = sns.solve_with_torque(&j, &a, &b, &bounds, &m, &torque, &PinvPolicy::Exact, &mut qdd);
        total += 1;
        torque_sat += usize::from(r.saturated_torques > 0);
        if r.task_scale < 1.0 {
            missed += 1;
            continue;
        }
        assert!(r.feasible);
        assert!((j_mul(&j, qdd.as_slice()) - a).norm() < 1e-9 * (1.0 + a.norm()), "case {k}");
    }
    eprintln!("feasible tasks kept in full: {} of {total} (torque rows saturated in {torque_sat})", total - missed);
    assert!(torque_sat > 100, "the torque rows bind");
    assert!(missed * 20 <= total, "SNS kept only {} of {total} feasible tasks", total - missed);
}

/// (B4): `τ = M q̈ + N_c ∈ [−(1−ε)τ̄, (1−ε)τ̄]` is `M q̈ ∈ [lower, upper]`; infinite efforts
/// give infinite rows.
#[test]
fn torque_bounds_are_the_effort_limits_shifted_by_n_c() {
    let mut lim = vec![JointLimits { effort: 10.0, ..JointLimits::UNLIMITED }; 2];
    lim[1].effort = f64::INFINITY;
    let mut t = TorqueBounds::new(2);
    torque_bounds(&lim, 0.1, &[3.0, 1.0], &mut t);
    assert_eq!((t.lower[0], t.upper[0]), (-12.0, 6.0));
    assert_eq!((t.lower[1], t.upper[1]), (f64::NEG_INFINITY, f64::INFINITY));
}

/// The controller on a derated arm (effort limits well below what the path asks): every
/// commanded τ is within the derated effort (1e-9 relative) and its q̈_ref inside the box,
/// torque rows are saturated, and where nothing binds τ is bitwise the unlimited one's.
#[test]
fn controller_keeps_the_torque_of_a_derated_arm() {
    let robot = Robot::lwa4();
    let mut free = controller(None);
    let mut lim = EnforcedLimits::of(&robot);
    // Enough for gravity at the path's start (about 14 N·m on joint 2), little more.
    let derate = [20.0, 25.0, 6.0, 8.0, 2.0, 1.0, 0.5];
    for (l, e) in lim.limits.iter_mut().zip(derate) {
        l.effort = e;
    }
    let mut limited = controller(Some(lim.clone()));
    let mut rng = Rng::new(21);
    let (mut same, mut torque_sat, mut infeasible) = (0, 0, 0);
    for k in 0..2000 {
        // A quarter at the path's start (nothing binds), the rest anywhere near it.
        let near = k % 4 == 0;
        let spread = if near { 1e-4 } else { 0.3 };
        let q: Vec<f64> = LWA4_Q0.iter().map(|q| q + rng.uniform(-spread, spread)).collect();
        let s = [1e-4, 0.01, 0.1, 0.3][k % 4];
        let qd: Vec<f64> = lim.limits.iter().map(|l| rng.uniform(-l.velocity, l.velocity) * s).collect();
        let t = if near { 0.0 } else { rng.uniform(0.0, 20.0) };
        let f = free.step(t, &q, &qd).unwrap().clone();
        let o = limited.step(t, &q, &qd).unwrap();
        for (i, l) in lim.limits.iter().enumerate() {
            assert!(o.tau[i].abs() <= l.effort * (1.0 + 1e-9), "case {k}: |τ_{i}| = {} > {}", o.tau[i].abs(), l.effort);
        }
        if !o.limits.feasible {
            infeasible += 1;
            continue;
        }
        assert!(o.qdd_bounds.contains(o.qdd_ref.as_slice()), "case {k}");
        torque_sat += usize::from(o.limits.saturated_torques > 0);
        if o.limits == SnsReport::UNCONSTRAINED {
            assert!(o.tau.iter().zip(f.tau.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "case {k}");
            same += 1;
        }
    }
    eprintln!("derated: {same} unchanged, torque rows saturated in {torque_sat}, infeasible {infeasible}");
    assert!(same > 10 && torque_sat > 100, "{same} unchanged, {torque_sat} torque-saturated");
}

fn controller(limits: Option<EnforcedLimits>) -> Controller {
    let robot = Robot::lwa4();
    let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let cfg = ControllerConfig { model: BiasModel::Full, ..ControllerConfig::thesis(7) };
    let mut c = Controller::new(&robot, traj, Some(Box::new(Singularity::new(50.0).unwrap())), cfg).unwrap();
    c.set_limits(limits).unwrap();
    c
}

/// The controller with limits enforced: at random states its q̈_ref is inside the box;
/// where the unlimited controller's q̈_ref is inside already, q̈_ref and τ are bitwise the
/// unlimited controller's.
#[test]
fn controller_with_limits_at_random_states() {
    let robot = Robot::lwa4();
    let mut free = controller(None);
    let mut limited = controller(Some(EnforcedLimits::of(&robot)));
    let mut rng = Rng::new(3);
    let lim = robot.limits();
    let (mut same, mut changed) = (0, 0);
    for k in 0..2000 {
        // Half near the start of the path (small errors: mostly inside the box), half anywhere.
        let near = k % 2 == 0;
        let q: Vec<f64> = if near {
            LWA4_Q0.iter().map(|q| q + rng.uniform(-1e-3, 1e-3)).collect()
        } else {
            lim.iter().map(|l| rng.uniform(l.lower, l.upper) * 0.95).collect()
        };
        let s = if near { 0.01 } else { 0.95 };
        let qd: Vec<f64> = lim.iter().map(|l| rng.uniform(-l.velocity, l.velocity) * s).collect();
        let t = if near { 0.0 } else { rng.uniform(0.0, 20.0) };
        let f = free.step(t, &q, &qd).unwrap().clone();
        let o = limited.step(t, &q, &qd).unwrap();
        assert!(o.qdd_bounds.contains(o.qdd_ref.as_slice()), "case {k}");
        if o.qdd_bounds.contains(f.qdd_ref.as_slice()) {
            assert_eq!(o.limits, SnsReport::UNCONSTRAINED);
            assert!(o.tau.iter().zip(f.tau.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "case {k}");
            same += 1;
        } else {
            assert!(o.limits != SnsReport::UNCONSTRAINED);
            changed += 1;
        }
    }
    assert!(same > 10 && changed > 10, "{same} unchanged, {changed} constrained");
}

/// The spec: strict, its names the one vocabulary, overrides applied and checked.
#[test]
fn limits_spec_reads_checks_and_overrides() {
    let robot = Robot::lwa4();
    let s: LimitsSpec =
        serde_json::from_str(r#"{"mode": "enforce", "velocity": 0.2, "acceleration": [1,2,3,4,5,6,7]}"#).unwrap();
    assert!(s.enforced());
    let l = s.joint_limits(&robot).unwrap();
    assert_eq!(l[3].velocity, 0.2);
    assert_eq!(l[6].acceleration, 7.0);
    assert_eq!(l[0].effort, 216.0);
    let d: LimitsSpec = serde_json::from_str("{}").unwrap();
    assert!(!d.enforced());
    assert_eq!(d.joint_limits(&robot).unwrap(), robot.limits());
    assert_eq!(robot.limits()[0].acceleration, LWA4_ACCELERATION_LIMITS[0]);
    assert!(serde_json::from_str::<LimitsSpec>(r#"{"mode": "enforce", "velocty": 1}"#).is_err());
    assert_eq!(names::variants::<LimitsMode>(), ["measure", "enforce"]);
    assert_eq!(names::parse::<LimitsMode>("--limits", "enforce").unwrap(), LimitsMode::Enforce);
    for bad in [
        r#"{"velocity": -1}"#,
        r#"{"acceleration": [1, 2]}"#,
        r#"{"horizon": 0}"#,
        r#"{"margin": 0.7}"#,
        r#"{"lower": 3.5}"#,
    ] {
        let s: LimitsSpec = serde_json::from_str(bad).unwrap();
        let e = s.joint_limits(&robot).unwrap_err();
        assert!(
            matches!(e, CtrlError::InvalidParameter { .. } | CtrlError::DimensionMismatch { .. } | CtrlError::Kin(_)),
            "{bad}: {e}"
        );
    }
    let mut c = controller(None);
    let mut short = EnforcedLimits::of(&robot);
    short.limits.pop();
    assert!(matches!(c.set_limits(Some(short)), Err(CtrlError::DimensionMismatch { .. })));
}
