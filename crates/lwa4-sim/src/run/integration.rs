//! The integration state: `y = (q, q̇)`, the time, the step size and the stepper.
//!
//! [`Integration`] owns the closed-loop right-hand side ([`ClosedLoop`]) and advances it.
//! Its part of a step:
//!
//! | stage | reads | writes |
//! |---|---|---|
//! | **control** under a hold ([`Integration::hold_control`]) | `t`, `y`, the hold schedule | `τ` (held for the period), the schedule; forgets the cached first stage |
//! | **first stage** ([`Integration::first_stage`]) | `t`, `y` | `k₁ = f(t, y)`: the plant's kinematics and dynamics at the step's start (cached across an accepted FSAL step) |
//! | **integrate** ([`Integration::integrate`]) | `y`, `k₁`, the next record time | the remaining Runge–Kutta stages, `y`, `t`, `steps`, the adaptive step `h` |
//!
//! Fixed steps (`rk3`, `rk4`) land on `t = k · dt` (the last one is clipped to the end);
//! the adaptive `bs23` step (Hairer et al. §II.4) is clipped to the next record time, the
//! next control update and the end, so every recorded sample and every update falls on
//! a step boundary.

use std::time::Instant;

use super::closed_loop::ClosedLoop;
use super::lap;
use crate::error::{Result, SimError};
use crate::integrator::{BOGACKI_SHAMPINE_3, RK4, RkStepper, Tolerance, next_step_size};
use crate::rapier_plant::RapierPlant;
use crate::scenario::{ControlMode, IntegratorKind, SimSpec};

/// The zero-order hold's schedule: `τ` is updated at `t = k · period`.
#[derive(Debug, Clone, Copy)]
struct ZeroOrderHold {
    /// Control period, s.
    period: f64,
    /// Updates so far.
    updates: usize,
    /// Time of the next update, s.
    next: f64,
}

/// The state being integrated and how. See the [module docs](self).
pub(super) struct Integration {
    /// The right-hand side.
    pub(super) sys: ClosedLoop,
    stepper: RkStepper,
    kind: IntegratorKind,
    /// The state `(q, q̇)`, 2n.
    pub(super) y: Vec<f64>,
    /// Simulation time, s.
    pub(super) t: f64,
    /// Accepted steps.
    pub(super) steps: usize,
    /// The fixed step (and the initial adaptive trial), s.
    dt: f64,
    /// End of the run, s.
    pub(super) duration: f64,
    /// Adaptive: the next trial step, s.
    h: f64,
    tolerance: Tolerance,
    max_step: f64,
    /// None: continuous control.
    hold: Option<ZeroOrderHold>,
    /// The step-count limit ([`SimSpec::MAX_STEPS`]; lower in tests).
    pub(super) max_steps: f64,
    /// Wall time of the Runge–Kutta arithmetic (the steps minus the stages inside them), s.
    pub(super) integrate_time: f64,
    /// `plant.engine = "rapier"`: the plant that is stepped instead of integrating the
    /// closed loop's right-hand side (which then only serves the record stage).
    rapier: Option<Box<RapierPlant>>,
}

impl Integration {
    /// Integrates `sys` from `y0 = (q₀, q̇₀)` at `t = 0` with the settings of `sim`.
    pub(super) fn new(sys: ClosedLoop, sim: &SimSpec, y0: Vec<f64>) -> Integration {
        let tableau = match sim.integrator {
            IntegratorKind::Rk3 | IntegratorKind::Bs23 => BOGACKI_SHAMPINE_3,
            IntegratorKind::Rk4 => RK4,
        };
        let hold = match sim.control {
            ControlMode::Continuous => None,
            ControlMode::Zoh { period } => Some(ZeroOrderHold { period, updates: 0, next: 0.0 }),
        };
        Integration {
            stepper: RkStepper::new(tableau, 2 * sys.n),
            sys,
            kind: sim.integrator,
            y: y0,
            t: 0.0,
            steps: 0,
            dt: sim.dt,
            duration: sim.duration,
            h: sim.dt,
            tolerance: sim.tolerance,
            max_step: sim.max_step.unwrap_or(sim.record_interval),
            hold,
            max_steps: SimSpec::MAX_STEPS,
            integrate_time: 0.0,
            rapier: None,
        }
    }

    /// Steps `plant` (a rapier multibody at `y`'s state) instead of integrating: the
    /// controller is held over each step (over each period of a zero-order hold, else over
    /// every step).
    pub(super) fn with_rapier(mut self, plant: RapierPlant) -> Integration {
        if self.hold.is_none() {
            self.hold = Some(ZeroOrderHold { period: self.dt, updates: 0, next: 0.0 });
        }
        self.rapier = Some(Box::new(plant));
        self
    }

    /// Evaluations of the right-hand side so far.
    pub(super) fn evaluations(&self) -> u64 {
        self.stepper.evaluations()
    }

    /// The **control** stage under a zero-order hold: at the start of each period,
    /// `τ = controller(t, q, q̇)`, held until the next. Does nothing in continuous mode
    /// (the right-hand side then controls in every evaluation).
    pub(super) fn hold_control(&mut self) -> Result<()> {
        let eps = 1e-9 * self.dt;
        if let Some(hold) = self.hold.as_mut()
            && self.t >= hold.next - eps
        {
            let (q, qd) = self.y.split_at(self.sys.n);
            self.sys.control(self.t, q, qd)?;
            self.stepper.invalidate();
            hold.updates += 1;
            hold.next = hold.updates as f64 * hold.period;
        }
        Ok(())
    }

    /// The first Runge–Kutta stage at `(t, y)`, running the kinematics and dynamics
    /// stages there (and control, in continuous mode): afterwards the plant's workspace
    /// holds the step's start state, which the record stage reads.
    pub(super) fn first_stage(&mut self) -> Result<()> {
        self.stepper.prepare(&mut self.sys, self.t, &self.y)
    }

    /// The **integrate** stage: the remaining stages and the update of `y` and `t`.
    /// `next_record` is the time of the next series sample (an adaptive step stops
    /// there). Returns the step's length, or `None` at the end of the run.
    pub(super) fn integrate(&mut self, next_record: f64) -> Result<Option<f64>> {
        let t = self.t;
        let eps = 1e-9 * self.dt;
        let remaining = self.duration - t;
        if remaining <= eps {
            return Ok(None);
        }
        if self.steps as f64 >= self.max_steps {
            return Err(SimError::TooManySteps { t, steps: self.steps });
        }
        let mut clock = self.sys.timers.is_some().then(Instant::now);
        let stage_before = self.sys.timers.map_or(0.0, |tm| tm.kinematics + tm.dynamics + tm.control);
        let h = match self.kind {
            _ if self.rapier.is_some() => {
                let h = self.dt.min(remaining);
                let plant = self.rapier.as_mut().expect("checked");
                if h != self.dt {
                    plant.set_dt(h)?;
                }
                plant.step(&self.sys.tau)?;
                let (q, qd) = self.y.split_at_mut(self.sys.n);
                plant.state(q, qd);
                self.stepper.invalidate();
                self.steps += 1;
                self.t = if h == self.dt { (self.steps as f64 * self.dt).min(self.duration) } else { self.duration };
                if self.duration - self.t <= eps {
                    self.t = self.duration;
                }
                h
            }
            IntegratorKind::Rk3 | IntegratorKind::Rk4 => {
                let h = self.dt.min(remaining);
                self.stepper.step_fixed(&mut self.sys, t, &mut self.y, h)?;
                self.steps += 1;
                self.t = if h == self.dt { (self.steps as f64 * self.dt).min(self.duration) } else { self.duration };
                if self.duration - self.t <= eps {
                    self.t = self.duration;
                }
                h
            }
            IntegratorKind::Bs23 => self.adaptive_step(t, remaining, next_record)?,
        };
        if let Some(tm) = self.sys.timers {
            let total = lap(&mut clock);
            self.integrate_time += total - (tm.kinematics + tm.dynamics + tm.control - stage_before);
        }
        Ok(Some(h))
    }

    /// One accepted `bs23` step from `t` (clipped to the next record time, control update
    /// and the end). Returns its length.
    fn adaptive_step(&mut self, t: f64, remaining: f64, next_record: f64) -> Result<f64> {
        let mut limit = remaining.min(self.max_step);
        if next_record - t > 1e-12 {
            limit = limit.min(next_record - t);
        }
        if let Some(hold) = self.hold
            && hold.next - t > 1e-12
        {
            limit = limit.min(hold.next - t);
        }
        let min_step = 1e-12 * self.duration.max(1.0);
        loop {
            let h = self.h.min(limit);
            if t + h == t {
                return Err(SimError::Stalled { t, h });
            }
            let err = self
                .stepper
                .attempt(&mut self.sys, t, &self.y, h, &self.tolerance)?
                .expect("Bogacki–Shampine has an embedded pair");
            let next = next_step_size(h, err, BOGACKI_SHAMPINE_3.embedded_order);
            if err <= 1.0 {
                self.stepper.accept(&mut self.y);
                self.steps += 1;
                self.t = if h == limit && limit == remaining { self.duration } else { t + h };
                // A step clipped to an event says nothing about the error: keep the
                // larger of the trial and the proposal.
                self.h = if h < self.h { self.h.max(next) } else { next };
                return Ok(h);
            }
            self.h = next;
            if self.h < min_step {
                return Err(SimError::StepTooSmall { t, h: self.h });
            }
        }
    }
}
