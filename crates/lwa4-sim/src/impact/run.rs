//! Running an impact experiment: the postures, then per posture the contact run in rapier,
//! its measurements and the predictions they are compared with.

use std::collections::BTreeMap;
use std::time::Instant;

use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};
use nalgebra::{DMatrix, DVector};

use super::metrics::{ImpactMetrics, Ordering, PostureMetrics, PushMetrics, Ratios, StrikeMetrics, VariantSummary};
use super::spec::{ImpactSpec, ImpactTest};
use crate::error::{Result, SimError};
use crate::rapier_plant::{DEFAULT_LINK_RADIUS, RapierPlant, Wall};

/// What one posture's contact run recorded, at every step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactSeries {
    /// Time after the step, s.
    pub t: Vec<f64>,
    /// Normal wall force on the arm over the step, N (≥ 0).
    pub normal_force: Vec<f64>,
    /// Wall force on the arm, N (x, y, z per step).
    pub force: Vec<[f64; 3]>,
    /// Contact point, m (world).
    pub point: Vec<[f64; 3]>,
    /// Tool sphere's signed distance from the wall at the step's start, m.
    pub separation: Vec<f64>,
    /// Joint positions after the step, rad.
    pub q: Vec<Vec<f64>>,
}

/// One posture's result.
#[derive(Debug, Clone)]
pub struct PostureRun {
    /// Its metrics.
    pub metrics: PostureMetrics,
    /// Its contact run.
    pub series: ContactSeries,
    /// The wall it met.
    pub wall: Wall,
}

/// What [`run_impact`] returns.
#[derive(Debug, Clone)]
pub struct ImpactResult {
    /// The experiment as run.
    pub spec: ImpactSpec,
    /// The robot (the postures' scenarios').
    pub robot: Robot,
    /// The metrics (`metrics.json`).
    pub metrics: ImpactMetrics,
    /// Per posture, in the spec's order.
    pub postures: Vec<PostureRun>,
}

/// Kinematic and dynamic quantities of a posture (module docs of [`crate::impact`]).
struct Posture {
    /// Translational tool Jacobian (3 × n).
    jv: DMatrix<f64>,
    /// `Jᵀ u`, m.
    jtu: DVector<f64>,
    /// `G(q)`, N·m.
    gravity: DVector<f64>,
    /// `M(q)`.
    mass: DMatrix<f64>,
    /// Tool point, m.
    tool: Vec3,
}

/// One position stage at `q` (left in `ws`) for the Jacobian, `G` and `M` alike.
fn posture(robot: &Robot, ws: &mut Workspace, q: &[f64], u: &Vec3) -> Result<Posture> {
    let n = robot.dof();
    let j = lwa4_kin::tool_jacobian(robot, ws, q)?;
    let jv = DMatrix::from_fn(3, n, |r, c| j[(r, c)]);
    let tool = ws.tool;
    let jtu = jv.transpose() * DVector::from_column_slice(u.as_slice());
    let gravity = lwa4_kin::gravity_from_state(robot, ws).clone();
    let mass = lwa4_kin::crba_from_state(robot, ws).clone();
    Ok(Posture { jv, jtu, gravity, mass, tool })
}

/// `uᵀ J M⁻¹ Jᵀ u` and the 3×3 `J M⁻¹ Jᵀ` (the inverse of the operational-space inertia).
fn inverse_inertia(p: &Posture, u: &Vec3) -> Result<(f64, nalgebra::Matrix3<f64>)> {
    let chol =
        p.mass.clone().cholesky().ok_or_else(|| SimError::invalid("posture", "M(q) is not positive definite"))?;
    let minv_jt = chol.solve(&p.jv.transpose());
    let a = &p.jv * minv_jt;
    let a3 = nalgebra::Matrix3::from_fn(|r, c| a[(r, c)]);
    Ok((u.dot(&(a3 * u)), a3))
}

/// The largest push `F ≥ 0` along u with `|G_i + F (Jᵀu)_i| ≤ L_i` at every joint, and the
/// joint that limits it (0-based); and the same without gravity (`min L_i / |(Jᵀu)_i|`).
fn torque_limited_force(p: &Posture, limits: &[f64]) -> Result<(f64, usize, f64)> {
    let (mut best, mut joint, mut kin) = (f64::INFINITY, 0, f64::INFINITY);
    for (i, &l) in limits.iter().enumerate() {
        let (a, g) = (p.jtu[i], p.gravity[i]);
        if g.abs() > l {
            return Err(SimError::invalid("posture", format!("joint {} holds gravity beyond its limit", i + 1)));
        }
        if a.abs() < 1e-12 {
            continue;
        }
        let f = (l - a.signum() * g) / a.abs();
        if f < best {
            (best, joint) = (f, i);
        }
        kin = kin.min(l / a.abs());
    }
    if !best.is_finite() {
        return Err(SimError::invalid("posture", "Jᵀu = 0: the arm cannot push along u"));
    }
    Ok((best, joint, kin))
}

/// Runs the experiment (its variants too): the postures' scenarios on our plant (with
/// `overrides` applied), then each posture's contact run in rapier.
pub fn run_impact(spec: &ImpactSpec, overrides: &crate::Overrides) -> Result<ImpactResult> {
    spec.validate()?;
    let started = Instant::now();
    let mut robot: Option<Robot> = None;
    let mut finals = vec![];
    for (label, mut s) in spec.posture_scenarios()? {
        overrides.apply(&mut s)?;
        let r = crate::run(&s)?;
        let last = r.series.len().checked_sub(1).ok_or_else(|| SimError::invalid("postures", "an empty run"))?;
        let built = s.robot.build()?;
        if let Some(prev) = &robot
            && prev.dof() != built.dof()
        {
            return Err(SimError::invalid("postures", "every posture's scenario must use the same robot"));
        }
        robot.get_or_insert(built);
        finals.push((label, s.name.clone(), r.series.q.row(last).to_vec(), r.series.t[last]));
    }
    let robot = robot.ok_or_else(|| SimError::invalid("postures", "needs at least one posture"))?;
    let base = contact_runs(spec, &robot, &finals)?;
    let mut metrics = summarise(spec, &base);
    for v in &spec.variants {
        let s = spec.with_variant(v);
        let runs = contact_runs(&s, &robot, &finals)?;
        let m = summarise(&s, &runs);
        let measured = m.ordering.measured.clone();
        metrics.variants.push(VariantSummary {
            label: v.label.clone(),
            same_ordering: measured == metrics.ordering.measured,
            measured,
            force_n: m.by_posture.iter().map(|(k, p)| (k.clone(), p.measured_force())).collect(),
            impulse_ns: m
                .by_posture
                .iter()
                .filter_map(|(k, p)| p.strike.as_ref().map(|s| (k.clone(), s.impulse_ns)))
                .collect(),
        });
    }
    metrics.variants_same_ordering = metrics.variants.iter().filter(|v| v.same_ordering).count() as f64;
    metrics.variants_total = metrics.variants.len() as f64;
    metrics.wall_time_s = started.elapsed().as_secs_f64();
    Ok(ImpactResult { spec: spec.clone(), robot, metrics, postures: base })
}

/// The contact run of every posture.
fn contact_runs(
    spec: &ImpactSpec,
    robot: &Robot,
    finals: &[(String, String, Vec<f64>, f64)],
) -> Result<Vec<PostureRun>> {
    finals.iter().map(|(label, scenario, q, t)| contact_run(spec, robot, label, scenario, q, *t)).collect()
}

fn contact_run(
    spec: &ImpactSpec,
    robot: &Robot,
    label: &str,
    scenario: &str,
    q0: &[f64],
    t0: f64,
) -> Result<PostureRun> {
    let n = robot.dof();
    let u = spec.u();
    let uv = DVector::from_column_slice(u.as_slice());
    let mut ws = Workspace::new(robot);
    let p0 = posture(robot, &mut ws, q0, &u)?;
    let index = p0.jtu.norm_squared();
    let (inv_mu, a3) = inverse_inertia(&p0, &u)?;
    let lambda = a3.try_inverse().map(|l| u.dot(&(l * u))).unwrap_or(f64::NAN);
    let load = match spec.test {
        ImpactTest::Push { load, .. } => load,
        ImpactTest::Strike { .. } => 1.0,
    };
    let limits: Vec<f64> = robot.limits().iter().map(|l| l.effort * load).collect();
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(SimError::invalid("robot", "the impact experiments need a finite effort limit on every joint"));
    }
    let (gap, qd0) = match spec.test {
        ImpactTest::Push { .. } => (0.0, DVector::zeros(n)),
        ImpactTest::Strike { speed, gap } => {
            // J⁺ u v = Jᵀ (J Jᵀ)⁻¹ u v (eq. 5.7).
            let jjt = &p0.jv * p0.jv.transpose();
            let y = jjt.lu().solve(&(&uv * speed)).ok_or_else(|| SimError::invalid("posture", "J Jᵀ is singular"))?;
            (gap, p0.jv.transpose() * y)
        }
    };
    let wall = Wall { point: p0.tool + u * (spec.tool_radius + gap), normal: u };
    let mut plant = RapierPlant::new(robot, spec.dt, DEFAULT_LINK_RADIUS)?;
    plant.set_state(q0, qd0.as_slice())?;
    plant.add_wall(robot, &wall, spec.tool_radius, &spec.contact)?;
    let clearance = link_clearance(robot, &mut ws, q0, &wall)?;

    let steps = (spec.duration / spec.dt).round().max(1.0) as usize;
    let (f_cmd, limiting, f_kin) = torque_limited_force(&p0, &limits)?;
    let mut series = ContactSeries::default();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    // The push's steady state: the last fifth of the run.
    let window = steps - steps / 5;
    let (mut sum_f, mut sum_tg, mut sum_jtf, mut count) = (Vec3::zeros(), DVector::zeros(n), DVector::zeros(n), 0usize);
    let mut forces = vec![];
    let mut qd_before = vec![];
    // The strike: the tool's speed along u after each step.
    let mut vn_after = vec![];
    for k in 0..steps {
        plant.state(&mut q, &mut qd);
        let qdv = DVector::from_column_slice(&qd);
        // The torque law of the test (module docs of `spec`): push, eq. 5.30 with gravity
        // compensation and damping; strike, the bias C q̇ + G (coasting).
        let (tau, g) = match spec.test {
            ImpactTest::Push { damping_time, .. } => {
                let p = posture(robot, &mut ws, &q, &u)?;
                (&p.gravity + &p.jtu * f_cmd - &p.mass * &qdv / damping_time, p.gravity)
            }
            ImpactTest::Strike { .. } => (lwa4_kin::bias(robot, &mut ws, &q, &qd)?.clone(), DVector::zeros(n)),
        };
        qd_before.push(qd.clone());
        plant.step(tau.as_slice())?;
        let c = plant.wall_contact().ok_or_else(|| SimError::invalid("wall", "the plant lost its wall"))?;
        if k >= window {
            // Jᵀ f at the contact point, on the last link, at the step's q.
            lwa4_kin::forward_kinematics(robot, &mut ws, &q)?;
            let jc = lwa4_kin::point_jacobian_from_state(&mut ws, n, &c.point);
            let jtf = DVector::from_fn(n, |i, _| (0..3).map(|r| jc[(r, i)] * c.force[r]).sum::<f64>());
            sum_f += c.force;
            sum_tg += &tau - &g;
            sum_jtf += jtf;
            count += 1;
        }
        plant.state(&mut q, &mut qd);
        if matches!(spec.test, ImpactTest::Strike { .. }) {
            let j = lwa4_kin::tool_jacobian(robot, &mut ws, &q)?;
            vn_after.push((0..3).map(|r| (0..n).map(|c| j[(r, c)] * qd[c]).sum::<f64>() * u[r]).sum::<f64>());
        }
        series.t.push((k + 1) as f64 * spec.dt);
        series.normal_force.push(c.normal_force);
        series.force.push([c.force.x, c.force.y, c.force.z]);
        series.point.push([c.point.x, c.point.y, c.point.z]);
        series.separation.push(c.separation);
        series.q.push(q.clone());
        forces.push(c);
    }
    let mut m = PostureMetrics {
        label: label.to_string(),
        scenario: scenario.to_string(),
        posture_time_s: t0,
        q: q0.to_vec(),
        tool_m: [p0.tool.x, p0.tool.y, p0.tool.z],
        index_m2: index,
        force_ratio: 1.0 / index.sqrt(),
        jtu_m: p0.jtu.iter().copied().collect(),
        gravity_nm: p0.gravity.iter().copied().collect(),
        effective_mass_kg: 1.0 / inv_mu,
        operational_mass_uu_kg: lambda,
        link_clearance_m: clearance,
        push: None,
        strike: None,
    };
    match spec.test {
        ImpactTest::Push { .. } => {
            let f = sum_f / count as f64;
            let tg = &sum_tg / count as f64;
            let jtf = &sum_jtf / count as f64;
            let residual = (&jtf + &tg).norm() / tg.norm();
            let normal: Vec<f64> = forces[window..].iter().map(|c| c.normal_force).collect();
            let mean = normal.iter().sum::<f64>() / normal.len() as f64;
            let ripple = (normal.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / normal.len() as f64).sqrt() / mean;
            let last = series.q.last().cloned().unwrap_or_else(|| q0.to_vec());
            lwa4_kin::forward_kinematics(robot, &mut ws, &last)?;
            let drift = (ws.tool - p0.tool).norm();
            let tangential = (f - u * f.dot(&u)).norm();
            m.push = Some(PushMetrics {
                commanded_force_n: f_cmd,
                force_without_gravity_n: f_kin,
                limiting_joint: limiting + 1,
                wall_force_n: mean,
                wall_force_vector_n: [f.x, f.y, f.z],
                tangential_force_n: tangential,
                force_ripple: ripple,
                equilibrium_residual: residual,
                tool_drift_m: drift,
                penetration_m: (-series.separation.last().copied().unwrap_or(0.0)).max(0.0),
            });
        }
        ImpactTest::Strike { speed, .. } => {
            let first = forces.iter().position(|c| c.normal_force > 0.0);
            let mut s = StrikeMetrics { speed_m_s: speed, ..StrikeMetrics::default() };
            if let Some(k0) = first {
                // The state the contact step started from: approach speed and m_u there.
                let qc = if k0 == 0 { q0.to_vec() } else { series.q[k0 - 1].clone() };
                let pc = posture(robot, &mut ws, &qc, &u)?;
                let vn = normal_speed(&pc, &qd_before[k0], &u);
                let (inv_mc, _) = inverse_inertia(&pc, &u)?;
                let e = spec.contact.restitution;
                let predicted = (1.0 + e) * vn / inv_mc;
                // The impact: from the first contact step to the step that brought the tool's
                // speed along u to −e v_n (within 1 % of v_n), or the end of the contact. What
                // follows is a resting contact (the coasting arm pressing on), not the impact.
                let stopped = (k0..forces.len()).find(|&k| vn_after[k] <= (0.01 - e) * vn);
                let apart = forces[k0..].iter().position(|c| c.normal_force <= 0.0).map_or(forces.len(), |d| k0 + d);
                let end = stopped.map_or(apart, |k| (k + 1).min(apart));
                let impulse: f64 = forces[k0..end].iter().map(|c| c.normal_force * spec.dt).sum();
                let peak = forces[k0..end].iter().map(|c| c.normal_force).fold(0.0, f64::max);
                let ve = vn_after[end - 1];
                s = StrikeMetrics {
                    speed_m_s: speed,
                    contact_time_s: series.t[k0] - spec.dt,
                    approach_speed_m_s: vn,
                    peak_force_n: peak,
                    impulse_ns: impulse,
                    impact_s: (end - k0) as f64 * spec.dt,
                    predicted_impulse_ns: predicted,
                    impulse_error: (impulse - predicted).abs() / predicted,
                    effective_mass_at_contact_kg: 1.0 / inv_mc,
                    rebound_speed_m_s: -ve,
                };
            }
            m.strike = Some(s);
        }
    }
    Ok(PostureRun { metrics: m, series, wall })
}

/// The tool's velocity `J_v q̇` along `u`, m/s.
fn normal_speed(p: &Posture, qd: &[f64], u: &Vec3) -> f64 {
    (0..3).map(|r| p.jv.row(r).iter().zip(qd).map(|(a, b)| a * b).sum::<f64>() * u[r]).sum()
}

/// The smallest distance of a link capsule (radius [`DEFAULT_LINK_RADIUS`]) from the wall
/// plane at `q`, m; of the last link's segment to the tool, its proximal end only (the tool
/// end is the tool sphere's).
fn link_clearance(robot: &Robot, ws: &mut Workspace, q: &[f64], wall: &Wall) -> Result<f64> {
    let segments = lwa4_ctrl::obstacle::link_segments(robot).map_err(SimError::Ctrl)?;
    lwa4_kin::forward_kinematics(robot, ws, q)?;
    let n = robot.dof();
    let mut best = f64::INFINITY;
    for s in &segments {
        let (r, p) = (ws.rot[s.link], ws.pos[s.link]);
        let (a, b) = (r * s.a_body + p, r * s.b_body + p);
        let d = |x: &Vec3| wall.normal.dot(&(wall.point - x));
        let (da, db) = (d(&a), d(&b));
        if s.link == n && s.to_frame.is_none() {
            // The tool end is the tool sphere's (the one part meant to touch): the
            // segment's proximal end only.
            best = best.min(da - DEFAULT_LINK_RADIUS);
            continue;
        }
        best = best.min(da.min(db) - DEFAULT_LINK_RADIUS);
    }
    Ok(best)
}

/// The metrics of one run of the experiment: per posture, and the orderings.
fn summarise(spec: &ImpactSpec, runs: &[PostureRun]) -> ImpactMetrics {
    let by: BTreeMap<String, PostureMetrics> =
        runs.iter().map(|r| (r.metrics.label.clone(), r.metrics.clone())).collect();
    let labels: Vec<String> = runs.iter().map(|r| r.metrics.label.clone()).collect();
    let sorted = |key: &dyn Fn(&PostureMetrics) -> f64| -> Vec<String> {
        let mut l = labels.clone();
        l.sort_by(|a, b| key(&by[b]).total_cmp(&key(&by[a])));
        l
    };
    let measured = sorted(&|p| p.measured_force());
    let index = sorted(&|p| -p.index_m2);
    let effective_mass = sorted(&|p| p.effective_mass_kg);
    let torque_limit = sorted(&|p| p.push.as_ref().map_or(f64::NAN, |s| s.commanded_force_n));
    // Pairs (a, b) measured a stronger than b that a predictor also puts first.
    let pairs_agree = |pred: &[String]| -> f64 {
        let pos = |l: &String| pred.iter().position(|x| x == l).unwrap_or(usize::MAX);
        let mut n = 0;
        for i in 0..measured.len() {
            for j in i + 1..measured.len() {
                n += usize::from(pos(&measured[i]) < pos(&measured[j]));
            }
        }
        n as f64
    };
    let ordering = Ordering {
        index_pairs_agree: pairs_agree(&index),
        effective_mass_pairs_agree: pairs_agree(&effective_mass),
        pairs: (labels.len() * labels.len().saturating_sub(1) / 2) as f64,
        index_agrees: (index == measured) as u8 as f64,
        effective_mass_agrees: (effective_mass == measured) as u8 as f64,
        torque_limit_agrees: (torque_limit == measured) as u8 as f64,
        measured,
        index,
        effective_mass,
        torque_limit,
    };
    let (strong, weak) = (&by[&ordering.measured[0]], &by[&ordering.measured[ordering.measured.len() - 1]]);
    let ratio = |f: &dyn Fn(&PostureMetrics) -> f64| f(strong) / f(weak);
    let index = ratio(&|p| p.force_ratio);
    let measured_ratio = ratio(&|p| p.measured_force());
    let ratios = Ratios {
        strongest: strong.label.clone(),
        weakest: weak.label.clone(),
        measured: measured_ratio,
        index,
        index_error: index / measured_ratio - 1.0,
        torque_limit: ratio(&|p| p.push.as_ref().map_or(f64::NAN, |s| s.commanded_force_n)),
        effective_mass: ratio(&|p| p.effective_mass_kg),
        impulse: ratio(&|p| p.strike.as_ref().map_or(f64::NAN, |s| s.impulse_ns)),
    };
    let fold_max = |f: &dyn Fn(&PostureMetrics) -> Option<f64>| {
        let v: Vec<f64> = by.values().filter_map(f).collect();
        if v.is_empty() { f64::NAN } else { v.into_iter().fold(f64::NEG_INFINITY, f64::max) }
    };
    let max_equilibrium_residual = fold_max(&|p| p.push.as_ref().map(|s| s.equilibrium_residual));
    let max_impulse_error = fold_max(&|p| p.strike.as_ref().map(|s| s.impulse_error));
    let min_link_clearance_m = by.values().map(|p| p.link_clearance_m).fold(f64::INFINITY, f64::min);
    ImpactMetrics {
        name: spec.name.clone(),
        test: spec.test.kind().to_string(),
        dt: spec.dt,
        order: labels,
        ordering,
        ratios,
        max_equilibrium_residual,
        max_impulse_error,
        min_link_clearance_m,
        by_posture: by,
        variants: vec![],
        variants_same_ordering: 0.0,
        variants_total: 0.0,
        wall_time_s: 0.0,
    }
}
