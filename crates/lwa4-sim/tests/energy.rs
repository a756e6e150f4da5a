//! Named physics tests of the plant and the integrators: a passive arm conserves energy.
//!
//! With τ = 0, no friction and no disturbance, thesis eq. 5.8 is a conservative system:
//! `E = ½ q̇ᵀ M(q) q̇ + P(q)` is constant. Integrating it measures the integrator and the
//! plant together (a sign error in C q̇ or G, or a wrong mass matrix, shows up as drift).

use lwa4_kin::{LWA4_Q0, Robot, Workspace, kinetic_energy, potential_energy};
use lwa4_sim::integrator::{BOGACKI_SHAMPINE_3, OdeSystem, RK4, RkStepper, Tableau};
use lwa4_sim::plant::Plant;
use lwa4_sim::{Result, SimError};

/// The passive arm: ẏ = (q̇, M⁻¹(−C q̇ − G)).
struct Passive {
    plant: Plant,
    zero: Vec<f64>,
}

impl OdeSystem for Passive {
    type Error = SimError;
    fn dim(&self) -> usize {
        2 * self.zero.len()
    }
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        let n = self.zero.len();
        let (q, qd) = y.split_at(n);
        let (dq, dqd) = dy.split_at_mut(n);
        self.plant.acceleration(t, q, qd, &self.zero, dqd)?;
        dq.copy_from_slice(qd);
        Ok(())
    }
}

fn energy(robot: &Robot, ws: &mut Workspace, y: &[f64]) -> f64 {
    let (q, qd) = y.split_at(robot.dof());
    kinetic_energy(robot, ws, q, qd).unwrap() + potential_energy(robot, ws, q).unwrap()
}

/// Largest |E(t) − E(0)| over `seconds` of free fall from q0 (at rest) with step `h`.
fn drift(tab: Tableau, h: f64, seconds: f64) -> (f64, f64) {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let mut sys = Passive { plant: Plant::new(robot.clone(), None, None).unwrap(), zero: vec![0.0; 7] };
    let mut st = RkStepper::new(tab, 14);
    let mut y: Vec<f64> = LWA4_Q0.iter().copied().chain([0.0; 7]).collect();
    let e0 = energy(&robot, &mut ws, &y);
    let steps = (seconds / h).round() as usize;
    let mut worst = 0.0f64;
    let mut max_ke = 0.0f64;
    for k in 0..steps {
        st.step_fixed(&mut sys, k as f64 * h, &mut y, h).unwrap();
        worst = worst.max((energy(&robot, &mut ws, &y) - e0).abs());
        let (q, qd) = y.split_at(7);
        max_ke = max_ke.max(kinetic_energy(&robot, &mut ws, q, qd).unwrap());
    }
    (worst, max_ke)
}

/// RK3 at 1 ms over 10 s: the arm falls from q0 and swings with up to ≈ 45 J of kinetic
/// energy. Bound: the total energy drifts by less than 10⁻⁴ of the peak kinetic energy
/// (≈ 4.5 mJ; measured 1.35 mJ, 3·10⁻⁵).
#[test]
fn passive_arm_conserves_energy() {
    let (worst, max_ke) = drift(BOGACKI_SHAMPINE_3, 1e-3, 10.0);
    eprintln!("RK3 1 ms: drift {worst:e} J, max kinetic energy {max_ke} J");
    assert!(max_ke > 10.0, "the arm must actually swing (max kinetic energy {max_ke} J)");
    assert!(worst < 1e-4 * max_ke, "energy drift {worst:e} J vs peak kinetic energy {max_ke} J");
}

/// The drift shrinks with the integrator's order: halving the step divides RK4's drift by
/// about 16 and RK3's by about 8 (over 2 s, where both are in their asymptotic range).
#[test]
fn energy_drift_falls_with_the_order() {
    for (tab, lo, hi) in [(BOGACKI_SHAMPINE_3, 5.0, 12.0), (RK4, 11.0, 22.0)] {
        let (a, _) = drift(tab, 2e-3, 2.0);
        let (b, _) = drift(tab, 1e-3, 2.0);
        eprintln!("{}: drift {a:e} J at 2 ms, {b:e} J at 1 ms, ratio {}", tab.name, a / b);
        assert!(a / b > lo && a / b < hi, "{}: ratio {}", tab.name, a / b);
    }
}
