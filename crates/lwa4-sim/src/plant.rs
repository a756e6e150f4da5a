//! The plant: the arm's rigid-body dynamics with friction and a disturbance.
//!
//! Thesis eq. 5.8: `M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) + ξ_d = τ`, solved for the joint
//! accelerations
//!
//! ```text
//! q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) − F(q̇) − ξ_d(t))
//! ```
//!
//! by `lwa4-kin`'s articulated-body algorithm (`lwa4_kin::aba_from_state`, the default;
//! non-finite velocities or torques propagate, so that the run loop reports a divergence
//! with its time) or by its
//! mass-matrix route: `C q̇ + G` by recursive Newton–Euler, `M` by the composite rigid body
//! algorithm, then a Cholesky solve (`lwa4_kin::forward_dynamics_crba_from_state`); see
//! [`ForwardDynamics`]. The plant
//! owns its own [`Robot`] and [`Workspace`]: its model may differ from the one the
//! controller computes with (masses scaled, friction the controller does not know, a
//! disturbance), which is how robustness is studied (thesis §5.2: "unknown but bounded").
//!
//! # Friction
//!
//! `F_i(q̇) = b_i q̇_i + f_c,i tanh(q̇_i / v_s)` — viscous plus Coulomb friction, the sign
//! function of Coulomb's law smoothed by `tanh` with a velocity scale `v_s` (rad/s).
//! Deviation: the thesis names `F(q̇)` but never models it (its simulations neglect it,
//! §6.1). The smoothing keeps the right-hand side Lipschitz so explicit Runge–Kutta
//! applies; its stiffness is `f_c / v_s`, so with an effective joint inertia `I` the step
//! must satisfy roughly `h < 2.5 I v_s / f_c` (the stability limit of RK3 on the real axis
//! is ≈ 2.51). [`Friction::validate`] rejects `v_s ≤ 0`.
//!
//! A URDF robot's plant takes the `<dynamics damping friction>` of its joints as `b_i` and
//! `f_c,i` ([`Friction::from_urdf`]) unless the scenario sets `plant.friction` (an empty
//! `{}` for none); the controller does not know them. The same step rule applies (a viscous
//! `b` adds a stiffness `b / I`).
//!
//! # Disturbance
//!
//! `ξ_d(t)` (N·m per joint): constant, a sinusoid `a sin(2π f t + φ)`, or samples linearly
//! interpolated in time (held constant outside the sampled range).

use lwa4_kin::{Robot, Workspace, aba_from_state, forward_dynamics_crba_from_state, forward_kinematics};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// How the plant solves eq. 5.8 for `q̈` (`plant.dynamics` in a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ForwardDynamics {
    /// The articulated-body algorithm, O(n) (`lwa4_kin::aba_from_state`).
    #[default]
    Aba,
    /// `lwa4-kin`'s mass matrix (CRBA), bias (RNEA) and Cholesky solve, O(n³)
    /// (`lwa4_kin::forward_dynamics_crba_from_state`).
    Crba,
}

/// Viscous plus smoothed Coulomb friction, `F_i = b_i q̇_i + f_c,i tanh(q̇_i / v_s)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Viscous coefficients `b_i`, N·m·s/rad (one per joint; empty = none).
    #[serde(default)]
    pub viscous: Vec<f64>,
    /// Coulomb friction torques `f_c,i`, N·m (one per joint; empty = none).
    #[serde(default)]
    pub coulomb: Vec<f64>,
    /// Velocity scale `v_s` of the tanh smoothing, rad/s.
    #[serde(default = "Friction::default_smoothing")]
    pub smoothing: f64,
}

impl Friction {
    fn default_smoothing() -> f64 {
        0.05
    }

    /// The friction a URDF declares (`<dynamics damping friction>` of the chain's joints,
    /// read by the loader into its report): viscous `b_i` = damping, Coulomb `f_c,i` =
    /// friction, default smoothing; `None` when every coefficient is zero.
    pub fn from_urdf(report: &lwa4_kin::UrdfReport) -> Option<Friction> {
        report.has_friction().then(|| Friction {
            viscous: report.joints.iter().map(|j| j.damping).collect(),
            coulomb: report.joints.iter().map(|j| j.friction).collect(),
            smoothing: Friction::default_smoothing(),
        })
    }

    /// Checks lengths (`n` or empty), signs and finiteness.
    pub fn validate(&self, n: usize) -> Result<()> {
        for (what, v) in [("plant.friction.viscous", &self.viscous), ("plant.friction.coulomb", &self.coulomb)] {
            if !v.is_empty() && v.len() != n {
                return Err(SimError::invalid(
                    what,
                    format!("needs {n} values (one per joint) or none, got {}", v.len()),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite() || **x < 0.0) {
                return Err(SimError::invalid(what, format!("coefficients must be finite and ≥ 0, got {x}")));
            }
        }
        if !self.smoothing.is_finite() || self.smoothing <= 0.0 {
            return Err(SimError::invalid(
                "plant.friction.smoothing",
                format!("must be positive and finite, got {}", self.smoothing),
            ));
        }
        Ok(())
    }

    /// Friction torque of joint `i` at speed `qd`.
    #[inline]
    pub fn torque(&self, i: usize, qd: f64) -> f64 {
        let b = self.viscous.get(i).copied().unwrap_or(0.0);
        let fc = self.coulomb.get(i).copied().unwrap_or(0.0);
        b * qd + fc * (qd / self.smoothing).tanh()
    }
}

/// The additive disturbance `ξ_d(t)` of thesis eq. 5.8, N·m per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
///
/// As scenario data a tagged value, `{"type": "sinusoid", "amplitude": [...], ...}`. The tag
/// key was `"kind"` before this release; that spelling is still read, with a deprecation
/// note ([`crate::Scenario::deprecations`]).
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Disturbance {
    /// `ξ_d = torque`.
    Constant {
        /// One value per joint, N·m.
        torque: Vec<f64>,
    },
    /// `ξ_d,i = amplitude_i sin(2π frequency t + phase)`.
    Sinusoid {
        /// One amplitude per joint, N·m.
        amplitude: Vec<f64>,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
    },
    /// Samples `torque[k]` at times `t[k]` (strictly increasing), linearly interpolated and
    /// held constant before the first and after the last sample.
    Samples {
        /// Sample times, s.
        t: Vec<f64>,
        /// One row of n torques per sample, N·m.
        torque: Vec<Vec<f64>>,
    },
}

impl Disturbance {
    /// Checks lengths, ordering and finiteness for an `n`-joint robot.
    pub fn validate(&self, n: usize) -> Result<()> {
        let what = "plant.disturbance";
        let row = |v: &[f64], field: &str| -> Result<()> {
            if v.len() != n {
                return Err(SimError::invalid(
                    what,
                    format!("{field} needs {n} values (one per joint), got {}", v.len()),
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(SimError::invalid(what, format!("{field} must be finite")));
            }
            Ok(())
        };
        match self {
            Disturbance::Constant { torque } => row(torque, "torque"),
            Disturbance::Sinusoid { amplitude, frequency_hz, phase } => {
                row(amplitude, "amplitude")?;
                if !frequency_hz.is_finite() || *frequency_hz < 0.0 || !phase.is_finite() {
                    return Err(SimError::invalid(what, "frequency_hz must be finite and ≥ 0, phase finite"));
                }
                Ok(())
            }
            Disturbance::Samples { t, torque } => {
                if t.is_empty() || t.len() != torque.len() {
                    return Err(SimError::invalid(
                        what,
                        format!(
                            "needs as many torque rows as times (≥ 1), got {} times and {} rows",
                            t.len(),
                            torque.len()
                        ),
                    ));
                }
                if t.iter().any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(SimError::invalid(what, "sample times must be finite and strictly increasing"));
                }
                torque.iter().try_for_each(|r| row(r, "torque row"))
            }
        }
    }

    /// Writes `ξ_d(t)` into `out` (length n). Allocates nothing.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        match self {
            Disturbance::Constant { torque } => out.copy_from_slice(torque),
            Disturbance::Sinusoid { amplitude, frequency_hz, phase } => {
                let s = (2.0 * std::f64::consts::PI * frequency_hz * t + phase).sin();
                for (o, a) in out.iter_mut().zip(amplitude) {
                    *o = a * s;
                }
            }
            Disturbance::Samples { t: ts, torque } => {
                let k = ts.partition_point(|&x| x <= t);
                if k == 0 {
                    out.copy_from_slice(&torque[0]);
                } else if k == ts.len() {
                    out.copy_from_slice(&torque[k - 1]);
                } else {
                    let s = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
                    for ((o, a), b) in out.iter_mut().zip(&torque[k - 1]).zip(&torque[k]) {
                        *o = a + s * (b - a);
                    }
                }
            }
        }
    }
}

/// The simulated arm: its own robot model, workspace, friction and disturbance.
#[derive(Debug, Clone)]
pub struct Plant {
    robot: Robot,
    ws: Workspace,
    friction: Option<Friction>,
    disturbance: Option<Disturbance>,
    method: ForwardDynamics,
    /// `τ − F(q̇) − ξ_d(t)`, n.
    tau_net: DVector<f64>,
    /// `ξ_d(t)` scratch, n.
    xi: Vec<f64>,
}

impl Plant {
    /// A plant for `robot` solving eq. 5.8 by the articulated-body algorithm; friction and
    /// disturbance are checked against its size.
    pub fn new(robot: Robot, friction: Option<Friction>, disturbance: Option<Disturbance>) -> Result<Plant> {
        Plant::with_method(robot, friction, disturbance, ForwardDynamics::Aba)
    }

    /// [`Plant::new`] with a choice of forward-dynamics algorithm.
    pub fn with_method(
        robot: Robot,
        friction: Option<Friction>,
        disturbance: Option<Disturbance>,
        method: ForwardDynamics,
    ) -> Result<Plant> {
        let n = robot.dof();
        if let Some(f) = &friction {
            f.validate(n)?;
        }
        if let Some(d) = &disturbance {
            d.validate(n)?;
        }
        let ws = Workspace::new(&robot);
        Ok(Plant { robot, ws, friction, disturbance, method, tau_net: DVector::zeros(n), xi: vec![0.0; n] })
    }

    /// The plant's robot model.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The plant's workspace: after [`Plant::kinematics`] it holds the position stage at
    /// the last `q` (world frames, joint axes, tool point); after [`Plant::dynamics`] also
    /// the body velocities `ws.vel` and `q̈` in `ws.qdd` (with [`ForwardDynamics::Aba`] the
    /// body accelerations `ws.acc`, with [`ForwardDynamics::Crba`] `M`, its Cholesky factor
    /// and `C q̇ + G`).
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// The robot and the workspace at once (to run `*_from_state` queries).
    pub fn parts_mut(&mut self) -> (&Robot, &mut Workspace) {
        (&self.robot, &mut self.ws)
    }

    /// The named **kinematics** stage: forward kinematics at `q` (checked: a non-finite
    /// `q` is an error).
    pub fn kinematics(&mut self, q: &[f64]) -> Result<()> {
        forward_kinematics(&self.robot, &mut self.ws, q).map_err(SimError::Kin)
    }

    /// The **kinematics** stage taken from another workspace that holds the position stage
    /// of a robot with the same kinematics at the same `q` (the controller's, just
    /// evaluated): copies the world body frames, joint axes, motion subspaces and tool point
    /// instead of recomputing them. Bitwise the same result as [`Plant::kinematics`] when
    /// the two robots differ only in inertias (as a plant built by [`Robot::with_scaled_masses`]
    /// does); the caller guarantees that, and the `q`.
    pub fn kinematics_from(&mut self, other: &Workspace) {
        self.ws.rot.copy_from_slice(&other.rot);
        self.ws.pos.copy_from_slice(&other.pos);
        self.ws.axis.copy_from_slice(&other.axis);
        self.ws.motion.copy_from_slice(&other.motion);
        self.ws.tool = other.tool;
    }

    /// The named **dynamics** stage, after [`Plant::kinematics`] at the same `q`: thesis
    /// eq. 5.8 solved for `q̈` into `qdd`.
    pub fn dynamics(&mut self, t: f64, qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> Result<()> {
        let n = self.robot.dof();
        if qd.len() != n || tau.len() != n || qdd.len() != n {
            return Err(SimError::invalid(
                "plant.dynamics",
                format!("q̇, τ and q̈ need {n} values, got {}, {} and {}", qd.len(), tau.len(), qdd.len()),
            ));
        }
        // τ_net = τ − F(q̇) − ξ_d(t) (just τ for the exact plant of the thesis's runs).
        let exact = self.friction.is_none() && self.disturbance.is_none();
        if !exact {
            match &self.disturbance {
                Some(d) => d.eval(t, &mut self.xi),
                None => self.xi.fill(0.0),
            }
            for i in 0..n {
                let f = self.friction.as_ref().map_or(0.0, |f| f.torque(i, qd[i]));
                self.tau_net[i] = tau[i] - f - self.xi[i];
            }
        }
        let tau_net = if exact { tau } else { self.tau_net.as_slice() };
        // q̈ = M⁻¹ (τ_net − C q̇ − G)
        let qdd_ws = match self.method {
            ForwardDynamics::Aba => aba_from_state(&self.robot, &mut self.ws, qd, tau_net),
            ForwardDynamics::Crba => forward_dynamics_crba_from_state(&self.robot, &mut self.ws, qd, tau_net),
        }
        .map_err(|source| SimError::Dynamics { t, source })?;
        qdd.copy_from_slice(qdd_ws.as_slice());
        Ok(())
    }

    /// [`Plant::kinematics`] then [`Plant::dynamics`].
    pub fn acceleration(&mut self, t: f64, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> Result<()> {
        self.kinematics(q)?;
        self.dynamics(t, qd, tau, qdd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lwa4_kin::LWA4_Q0;

    /// A URDF's `<dynamics>` become viscous and Coulomb coefficients, joint by joint; none
    /// declared (or all zero), no friction.
    #[test]
    fn friction_from_a_urdf_report() {
        let xml = r#"<robot name="r"><link name="a"/>
          <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
          <link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
          <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/><dynamics damping="2" friction="0.5"/></joint>
          <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
        </robot>"#;
        let (_, report) = Robot::from_urdf_str_with_report(xml, &lwa4_kin::UrdfOptions::default()).unwrap();
        let f = Friction::from_urdf(&report).unwrap();
        assert_eq!((f.viscous, f.coulomb, f.smoothing), (vec![2.0, 0.0], vec![0.5, 0.0], 0.05));
        let plain = xml.replace("<dynamics damping=\"2\" friction=\"0.5\"/>", "");
        let (_, report) = Robot::from_urdf_str_with_report(&plain, &lwa4_kin::UrdfOptions::default()).unwrap();
        assert!(Friction::from_urdf(&report).is_none());
    }

    #[test]
    fn disturbance_samples_interpolate_and_hold() {
        let d = Disturbance::Samples { t: vec![0.0, 1.0], torque: vec![vec![0.0, 2.0], vec![1.0, 4.0]] };
        d.validate(2).unwrap();
        let mut out = [0.0; 2];
        d.eval(0.25, &mut out);
        assert_eq!(out, [0.25, 2.5]);
        d.eval(-1.0, &mut out);
        assert_eq!(out, [0.0, 2.0]);
        d.eval(7.0, &mut out);
        assert_eq!(out, [1.0, 4.0]);
        d.eval(1.0, &mut out);
        assert_eq!(out, [1.0, 4.0]);
        let bad = Disturbance::Samples { t: vec![0.0, 0.0], torque: vec![vec![0.0, 0.0], vec![0.0, 0.0]] };
        assert!(bad.validate(2).is_err());
        let bad = Disturbance::Constant { torque: vec![f64::NAN, 0.0] };
        assert!(bad.validate(2).is_err());
        assert!(Disturbance::Constant { torque: vec![1.0] }.validate(2).is_err());
    }

    #[test]
    fn friction_is_viscous_plus_smoothed_coulomb() {
        let f = Friction { viscous: vec![2.0], coulomb: vec![3.0], smoothing: 0.1 };
        f.validate(1).unwrap();
        assert!((f.torque(0, 1.0) - (2.0 + 3.0 * 10f64.tanh())).abs() < 1e-15);
        assert_eq!(f.torque(0, 0.0), 0.0);
        assert!((f.torque(0, -1.0) + f.torque(0, 1.0)).abs() < 1e-15);
        assert!(Friction { smoothing: 0.0, ..f.clone() }.validate(1).is_err());
        assert!(Friction { viscous: vec![-1.0], ..f.clone() }.validate(1).is_err());
        assert!(f.validate(2).is_err());
    }

    /// Eq. 5.8 holds for the computed q̈: M q̈ + C q̇ + G + F + ξ = τ, checked with RNEA
    /// (an independent pass: τ = RNEA(q, q̇, q̈)).
    #[test]
    fn acceleration_satisfies_equation_5_8() {
        let robot = Robot::lwa4();
        let n = robot.dof();
        let friction = Friction { viscous: vec![0.5; n], coulomb: vec![0.8; n], smoothing: 0.05 };
        let xi = Disturbance::Sinusoid { amplitude: vec![0.3; n], frequency_hz: 2.0, phase: 0.4 };
        let mut plant = Plant::new(robot.clone(), Some(friction.clone()), Some(xi.clone())).unwrap();
        let q = LWA4_Q0;
        let qd = [0.3, -0.2, 0.5, 0.1, -0.4, 0.7, 0.2];
        let tau = [1.0, 12.0, -0.5, 5.0, 0.2, -0.3, 0.1];
        let t = 0.37;
        let mut qdd = [0.0; 7];
        plant.acceleration(t, &q, &qd, &tau, &mut qdd).unwrap();
        let mut ws = Workspace::new(&robot);
        let inv = lwa4_kin::rnea(&robot, &mut ws, &q, &qd, &qdd).unwrap().clone();
        let mut xi_t = [0.0; 7];
        xi.eval(t, &mut xi_t);
        for i in 0..n {
            let lhs = inv[i] + friction.torque(i, qd[i]) + xi_t[i];
            assert!((lhs - tau[i]).abs() < 1e-10, "joint {i}: {lhs} vs {}", tau[i]);
        }
    }

    /// The two ways of solving eq. 5.8 give the same q̈ (with friction and a disturbance);
    /// the option's file-format names are `"aba"` (the default) and `"crba"`.
    #[test]
    fn aba_and_crba_plants_agree() {
        let robot = Robot::lwa4().with_scaled_masses(1.3).unwrap();
        let n = robot.dof();
        let friction = Friction { viscous: vec![0.5; n], coulomb: vec![0.8; n], smoothing: 0.05 };
        let xi = Disturbance::Constant { torque: vec![0.3; n] };
        let qd = [0.3, -0.2, 0.5, 0.1, -0.4, 0.7, 0.2];
        let tau = [1.0, 12.0, -0.5, 5.0, 0.2, -0.3, 0.1];
        for (f, d) in [(None, None), (Some(friction), Some(xi))] {
            let mut qdd = [[0.0; 7]; 2];
            for (out, method) in qdd.iter_mut().zip([ForwardDynamics::Aba, ForwardDynamics::Crba]) {
                let mut plant = Plant::with_method(robot.clone(), f.clone(), d.clone(), method).unwrap();
                plant.acceleration(0.2, &LWA4_Q0, &qd, &tau, out).unwrap();
            }
            for i in 0..n {
                assert!((qdd[0][i] - qdd[1][i]).abs() < 1e-10 * (1.0 + qdd[1][i].abs()), "joint {i}: {qdd:?}");
            }
        }
        assert_eq!(ForwardDynamics::default(), ForwardDynamics::Aba);
        assert_eq!(serde_json::to_string(&[ForwardDynamics::Aba, ForwardDynamics::Crba]).unwrap(), r#"["aba","crba"]"#);
    }

    #[test]
    fn non_finite_state_is_an_error() {
        let mut plant = Plant::new(Robot::lwa4(), None, None).unwrap();
        let mut q = LWA4_Q0;
        q[2] = f64::NAN;
        let mut qdd = [0.0; 7];
        assert!(plant.acceleration(0.0, &q, &[0.0; 7], &[0.0; 7], &mut qdd).is_err());
    }

    #[test]
    fn wrong_lengths_are_an_error() {
        let mut plant = Plant::new(Robot::lwa4(), None, None).unwrap();
        plant.kinematics(&LWA4_Q0).unwrap();
        let mut qdd = [0.0; 7];
        assert!(matches!(plant.dynamics(0.0, &[0.0; 6], &[0.0; 7], &mut qdd), Err(SimError::InvalidScenario { .. })));
        assert!(plant.dynamics(0.0, &[0.0; 7], &[0.0; 8], &mut qdd).is_err());
        assert!(plant.dynamics(0.0, &[0.0; 7], &[0.0; 7], &mut [0.0; 3]).is_err());
        plant.dynamics(0.0, &[0.0; 7], &[0.0; 7], &mut qdd).unwrap();
    }
}
