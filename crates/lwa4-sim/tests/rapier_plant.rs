//! The rapier plant (`plant.engine = "rapier"`) against ours: rapier3d-f64's multibody
//! shares no dynamics code with `lwa4-kin`, so agreement checks both.
//!
//! - **kinematics**: rapier's forward kinematics from our joint coordinates puts every
//!   body where ours does (joint frames, axes and the `q` convention agree);
//! - **one instant**: rapier's joint accelerations at random `(q, q̇, τ)` (a probe step of
//!   1e-9 s, whose implicit terms then weigh 1e-9 relative) against our ABA;
//! - **the closed loop**: `joint_motion_min` with `N_c` full over 20 s, rapier at
//!   dt = 1, 0.5, 0.25 ms against our plant with RK4 at the same dt and the same hold
//!   (the controller held over each step): the difference shrinks as dt — rapier's
//!   semi-implicit Euler is first order — and the measured order is checked.
//!
//! The numbers (printed with `--nocapture`) are quoted in docs/plants.md.

use lwa4_ctrl::BiasModel;
use lwa4_kin::{LWA4_Q0, Robot, Workspace, forward_dynamics, forward_kinematics};
use lwa4_sim::rapier_plant::{DEFAULT_LINK_RADIUS, RapierPlant};
use lwa4_sim::{ControlMode, IntegratorKind, PlantEngine, Scenario, SimError};

/// A small deterministic generator (xorshift64*), uniform in [lo, hi).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

fn robots() -> Vec<(&'static str, Robot)> {
    let mut tilted = Robot::lwa4().with_scaled_masses(1.7).unwrap();
    tilted.set_gravity(lwa4_kin::math::Vec3::new(1.2, -0.7, -9.7)).unwrap();
    vec![("lwa4", Robot::lwa4()), ("lwa4 x1.7, tilted g", tilted)]
}

#[test]
fn rapier_places_every_body_where_our_kinematics_does() {
    for (name, robot) in robots() {
        let mut plant = RapierPlant::new(&robot, 1e-3, DEFAULT_LINK_RADIUS).unwrap();
        let mut ws = Workspace::new(&robot);
        let mut rng = Rng(7);
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            let q = rng.vec(7, -3.0, 3.0);
            plant.set_state(&q, &[0.0; 7]).unwrap();
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            let (mut qr, mut qdr) = ([0.0; 7], [0.0; 7]);
            plant.state(&mut qr, &mut qdr);
            for c in 0..7 {
                assert!((qr[c] - q[c]).abs() < 1e-14, "{name}: q[{c}] {} vs {}", qr[c], q[c]);
            }
            for k in 1..=7 {
                let (r, p) = plant.body_pose(k).unwrap();
                worst = worst.max((r - ws.rot[k]).abs().max()).max((p - ws.pos[k]).abs().max());
            }
        }
        eprintln!("{name}: body poses, rapier vs ours, max difference {worst:.1e}");
        assert!(worst < 1e-12, "{name}: {worst}");
        assert!(plant.body_pose(8).is_none());
    }
}

/// The largest relative difference of rapier's q̈ (probe step `probe_dt`) from our ABA over
/// 50 random states.
fn qdd_difference(robot: &Robot, probe_dt: f64) -> f64 {
    let mut plant = RapierPlant::new(robot, 1e-3, DEFAULT_LINK_RADIUS).unwrap();
    let mut ws = Workspace::new(robot);
    let mut rng = Rng(13);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let (q, qd, tau) = (rng.vec(7, -3.0, 3.0), rng.vec(7, -2.0, 2.0), rng.vec(7, -20.0, 20.0));
        let mut got = [0.0; 7];
        plant.probe_accelerations(&q, &qd, &tau, probe_dt, &mut got).unwrap();
        let want = forward_dynamics(robot, &mut ws, &q, &qd, &tau).unwrap();
        let scale = want.amax().max(1.0);
        let err = (0..7).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max) / scale;
        worst = worst.max(err);
    }
    assert_eq!(plant.dt(), 1e-3, "the probe restores the step");
    worst
}

/// Rapier's accelerations are M⁻¹(τ − C q̇ − G) up to its implicit terms, which weigh the
/// probe step: the difference falls tenfold with the probe step (so it is that term, not a
/// model difference) to ~1e-9 relative at 1e-9 s.
#[test]
fn rapier_accelerations_match_our_forward_dynamics() {
    for (name, robot) in robots() {
        let (coarse, fine) = (qdd_difference(&robot, 1e-8), qdd_difference(&robot, 1e-9));
        eprintln!(
            "{name}: q̈ at 50 random states, rapier vs ABA, max relative difference {coarse:.1e} (probe step 1e-8 s), {fine:.1e} (1e-9 s)"
        );
        assert!(fine < 1e-8, "{name}: {fine}");
        assert!(fine < coarse / 5.0, "{name}: {coarse} → {fine}: not the probe step's term");
    }
}

/// `joint_motion_min` with `N_c` full, the controller held over each step of `dt`, on
/// `engine` (ours with RK4).
fn jmm(engine: PlantEngine, dt: f64, duration: f64) -> Scenario {
    let mut s = Scenario::builtin("joint_motion_min").unwrap();
    s.controller.model = BiasModel::Full;
    s.sim.set_dt(dt);
    s.sim.duration = duration;
    s.sim.record_interval = 0.01;
    s.sim.integrator = IntegratorKind::Rk4;
    s.sim.control = ControlMode::Zoh { period: dt };
    s.plant.engine = engine;
    s
}

/// max over the samples of |q_rapier − q_ours| (rad) and the run's largest |q − q0|.
fn difference(dt: f64, duration: f64) -> (f64, f64, f64) {
    let a = lwa4_sim::run(&jmm(PlantEngine::Rapier, dt, duration)).unwrap();
    let b = lwa4_sim::run(&jmm(PlantEngine::Lwa4, dt, duration)).unwrap();
    assert_eq!(a.series.len(), b.series.len());
    let (mut dq, mut moved, mut err) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..a.series.len() {
        let (qa, qb) = (a.series.q.row(k), b.series.q.row(k));
        for i in 0..7 {
            dq = dq.max((qa[i] - qb[i]).abs());
            moved = moved.max((qb[i] - LWA4_Q0[i]).abs());
        }
    }
    err = err.max(a.metrics.max_abs_error_m.norm);
    (dq, moved, err)
}

#[test]
fn closed_loop_converges_to_ours_at_first_order() {
    let dts = [1e-3, 5e-4, 2.5e-4];
    let mut d = Vec::new();
    for dt in dts {
        let (dq, moved, err) = difference(dt, 20.0);
        eprintln!(
            "joint_motion_min, N_c full, 20 s, dt {:.2} ms: max |q_rapier − q_ours| = {dq:.2e} rad (the arm moves {moved:.2} rad; rapier run's max tracking error {:.3} mm)",
            dt * 1e3,
            err * 1e3
        );
        assert!(moved > 0.1);
        d.push(dq);
    }
    for w in d.windows(2) {
        let order = (w[0] / w[1]).log2();
        eprintln!("measured order: {order:.2}");
        assert!((0.8..1.3).contains(&order), "order {order} from {d:?}");
    }
    assert!(d[0] < 1e-2, "{d:?}");
}

#[test]
fn rapier_engine_is_named_and_checked_like_every_setting() {
    assert_eq!(lwa4_ctrl::names::variants::<PlantEngine>(), ["lwa4", "rapier"]);
    let e: PlantEngine = lwa4_ctrl::names::parse("plant", "rapier").unwrap();
    assert_eq!(e, PlantEngine::Rapier);
    assert!(lwa4_ctrl::names::parse::<PlantEngine>("plant", "bullet").is_err());
    // Written out only when not the default: the thesis's scenario files are unchanged.
    let s = Scenario::builtin("free_motion").unwrap();
    assert!(!s.to_json().unwrap().contains("engine"));
    let mut r = s.clone();
    r.plant.engine = PlantEngine::Rapier;
    let j = r.to_json().unwrap();
    assert!(j.contains(r#""engine": "rapier""#), "{j}");
    assert_eq!(Scenario::from_json(&j).unwrap(), r);
    // What the rapier plant cannot do is an error, not a silent difference.
    let mut bad = r.clone();
    bad.plant.disturbance = Some(lwa4_sim::plant::Disturbance::Constant { torque: vec![0.0; 7] });
    assert!(matches!(bad.validate(), Err(SimError::InvalidScenario { .. })));
    let mut bad = r.clone();
    bad.sim.integrator = IntegratorKind::Bs23;
    assert!(bad.validate().unwrap_err().to_string().contains("bs23"));
    let mut bad = r.clone();
    bad.plant.link_radius = Some(-1.0);
    assert!(bad.validate().is_err());
    assert!(RapierPlant::new(&Robot::lwa4(), 0.0, 0.04).is_err());
    let mut p = RapierPlant::new(&Robot::lwa4(), 1e-3, 0.04).unwrap();
    assert!(p.set_state(&[0.0; 6], &[0.0; 7]).is_err());
    assert!(p.step(&[f64::NAN; 7]).is_err());
}

#[test]
fn a_rapier_run_records_like_any_run() {
    let mut s = Scenario::builtin("joint_motion_min").unwrap();
    s.sim.duration = 0.5;
    s.plant.engine = PlantEngine::Rapier;
    let r = lwa4_sim::run(&s).unwrap();
    assert_eq!(r.series.len(), 51);
    assert_eq!(r.metrics.steps, 500);
    // Held per step: one controller evaluation per step (plus the final point's record).
    assert!(r.metrics.control_evaluations <= 501, "{}", r.metrics.control_evaluations);
    assert!(r.metrics.max_abs_error_m.norm < 1e-3, "{}", r.metrics.max_abs_error_m.norm);
}
