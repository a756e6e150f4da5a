//! Explicit Runge–Kutta integrators read from Butcher tableaux.
//!
//! An explicit Runge–Kutta method with `s` stages advances `y' = f(t, y)` from `(t, y)` by
//! a step `h` as (Hairer, Nørsett and Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed. 1993, §II.1):
//!
//! ```text
//! k_i     = f(t + c_i h, y + h Σ_{j<i} a_ij k_j),   i = 1..s
//! y_{n+1} = y + h Σ_i b_i k_i
//! ```
//!
//! Each method is one [`Tableau`] constant, in the manner of MuJoCo's `mj_RungeKutta`:
//!
//! - [`BOGACKI_SHAMPINE_3`] — the thesis's integrator (thesis §6.1: "a third-order ordinary
//!   differential equation solver (Bogacki-Shampine) and fixed-step sample time of
//!   0.1 kHz"; Simulink's `ode3`). Bogacki and Shampine, "A 3(2) pair of Runge–Kutta
//!   formulas", *Appl. Math. Lett.* 2 (1989) 321–325. Its fourth stage is evaluated at the
//!   new point itself (`a_4j = b_j`, "first same as last", FSAL): a fixed-step run needs
//!   only the three stages with `b_i ≠ 0` per step, because the first stage of the next
//!   step is that fourth stage. Local error `O(h⁴)`, global `O(h³)`.
//! - [`RK4`] — the classic fourth-order method (Hairer et al. §II.1, Table 1.2), four
//!   evaluations per step, global error `O(h⁴)`.
//! - [`BOGACKI_SHAMPINE_3`] with its embedded second-order weights `b̂` as the adaptive
//!   `bs23` method (MATLAB's `ode23`): the difference of the two solutions estimates the
//!   local error, and [`RkStepper::attempt`] plus [`next_step_size`] implement the standard
//!   step-size control of Hairer et al. §II.4. FSAL makes an accepted step cost three
//!   evaluations.
//!
//! [`RkStepper`] owns every stage buffer: after [`RkStepper::new`] no call allocates.

/// Largest number of stages of the tableaux below.
pub const MAX_STAGES: usize = 4;

/// Butcher tableau of an explicit Runge–Kutta method with at most [`MAX_STAGES`] stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    /// Short name (`"rk3"`, `"rk4"`).
    pub name: &'static str,
    /// Number of stages `s`.
    pub stages: usize,
    /// Strictly lower-triangular stage coefficients `a_ij` (rows ≥ `stages` unused).
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Weights `b_i` of the solution of order [`Tableau::order`].
    pub b: [f64; MAX_STAGES],
    /// Nodes `c_i = Σ_j a_ij`.
    pub c: [f64; MAX_STAGES],
    /// Weights `b̂_i` of the embedded lower-order solution (error estimate), if any.
    pub b_embedded: Option<[f64; MAX_STAGES]>,
    /// Order of the solution with weights `b`.
    pub order: u32,
    /// Order of the embedded solution (0 without one).
    pub embedded_order: u32,
    /// First same as last: the last stage is `f(t + h, y_{n+1})`, the next step's first.
    pub fsal: bool,
}

impl Tableau {
    /// Stages a fixed step must evaluate: up to the last non-zero `b_i` (the FSAL stage of
    /// Bogacki–Shampine has `b_4 = 0` and is the next step's first stage).
    pub fn fixed_step_stages(&self) -> usize {
        (0..self.stages).rev().find(|&i| self.b[i] != 0.0).map_or(0, |i| i + 1)
    }
}

/// Bogacki–Shampine 3(2) (thesis §6.1; Bogacki and Shampine 1989):
///
/// ```text
///  0   |
///  1/2 | 1/2
///  3/4 | 0    3/4
///  1   | 2/9  1/3  4/9
/// -----+---------------------
///  b   | 2/9  1/3  4/9  0        (order 3)
///  b̂   | 7/24 1/4  1/3  1/8      (order 2, embedded)
/// ```
pub const BOGACKI_SHAMPINE_3: Tableau = Tableau {
    name: "rk3",
    stages: 4,
    a: [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.75, 0.0, 0.0], [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0]],
    b: [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0],
    c: [0.0, 0.5, 0.75, 1.0],
    b_embedded: Some([7.0 / 24.0, 0.25, 1.0 / 3.0, 0.125]),
    order: 3,
    embedded_order: 2,
    fsal: true,
};

/// The classic fourth-order Runge–Kutta method (Hairer et al. 1993, §II.1):
///
/// ```text
///  0   |
///  1/2 | 1/2
///  1/2 | 0    1/2
///  1   | 0    0    1
/// -----+-------------------
///  b   | 1/6  1/3  1/3  1/6
/// ```
pub const RK4: Tableau = Tableau {
    name: "rk4",
    stages: 4,
    a: [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    c: [0.0, 0.5, 0.5, 1.0],
    b_embedded: None,
    order: 4,
    embedded_order: 0,
    fsal: false,
};

/// A first-order system `y' = f(t, y)` of fixed dimension.
pub trait OdeSystem {
    /// Error an evaluation may return (a failed controller, a non-finite state...).
    type Error;
    /// Dimension of `y`.
    fn dim(&self) -> usize;
    /// Writes `f(t, y)` into `dy` (both of length [`OdeSystem::dim`]).
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error>;
}

/// Error tolerances of the adaptive method: a component `i` of the local error estimate
/// `ε_i` is acceptable when `|ε_i| ≤ atol + rtol · max(|y_i|, |y_new,i|)`.
///
/// As scenario data both fields are optional (default `atol = 1e-8`, `rtol = 1e-6`) and an
/// unknown field is an error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tolerance {
    /// Absolute tolerance.
    pub atol: f64,
    /// Relative tolerance.
    pub rtol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { atol: 1e-8, rtol: 1e-6 }
    }
}

/// Stage buffers and the step of one tableau. Allocates only in [`RkStepper::new`].
#[derive(Debug, Clone)]
pub struct RkStepper {
    tableau: Tableau,
    /// Stage derivatives `k_1..k_s`, each of the system's dimension.
    k: Vec<Vec<f64>>,
    /// Argument of the current stage, `y + h Σ a_ij k_j`.
    y_stage: Vec<f64>,
    /// Candidate solution of an adaptive attempt.
    y_new: Vec<f64>,
    /// True when `k[0]` holds `f(t, y)` at the current step's start.
    k1_valid: bool,
    evaluations: u64,
}

impl RkStepper {
    /// Stage buffers for `tableau` and a system of dimension `dim`.
    pub fn new(tableau: Tableau, dim: usize) -> RkStepper {
        RkStepper {
            tableau,
            k: vec![vec![0.0; dim]; tableau.stages],
            y_stage: vec![0.0; dim],
            y_new: vec![0.0; dim],
            k1_valid: false,
            evaluations: 0,
        }
    }

    /// Number of evaluations of `f` so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Forgets the cached first stage (the system changed between steps, e.g. a held
    /// control torque was updated).
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
    }

    /// Stage 1: `k_1 = f(t, y)`, unless an accepted FSAL step already left it. After this
    /// the system's last evaluation was at `(t, y)` (or, with a cached stage, the
    /// evaluation that produced it was).
    pub fn prepare<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<(), S::Error> {
        if !self.k1_valid {
            sys.eval(t, y, &mut self.k[0])?;
            self.evaluations += 1;
            self.k1_valid = true;
        }
        Ok(())
    }

    /// Stages `first..last` (0-based) at step `h` from `(t, y)`.
    fn stages<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        first: usize,
        last: usize,
    ) -> Result<(), S::Error> {
        let tab = &self.tableau;
        for i in first..last {
            // y_stage = y + h Σ_{j<i} a_ij k_j
            self.y_stage.copy_from_slice(y);
            for j in 0..i {
                let a = tab.a[i][j];
                if a != 0.0 {
                    let ha = h * a;
                    for (ys, kj) in self.y_stage.iter_mut().zip(&self.k[j]) {
                        *ys += ha * kj;
                    }
                }
            }
            sys.eval(t + tab.c[i] * h, &self.y_stage, &mut self.k[i])?;
            self.evaluations += 1;
        }
        Ok(())
    }

    /// One fixed step: `y ← y + h Σ b_i k_i`. Evaluates stage 1 if [`RkStepper::prepare`]
    /// has not, then the stages up to the last non-zero `b_i`. The first stage of the next
    /// step is then evaluated by the next `prepare` (for Bogacki–Shampine that is the FSAL
    /// stage: three evaluations per step).
    pub fn step_fixed<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64) -> Result<(), S::Error> {
        self.prepare(sys, t, y)?;
        let last = self.tableau.fixed_step_stages();
        self.stages(sys, t, y, h, 1, last)?;
        for i in 0..last {
            let hb = h * self.tableau.b[i];
            if hb != 0.0 {
                for (yv, ki) in y.iter_mut().zip(&self.k[i]) {
                    *yv += hb * ki;
                }
            }
        }
        self.k1_valid = false;
        Ok(())
    }

    /// One adaptive attempt of step `h` from `(t, y)` with an embedded pair: computes the
    /// candidate `y_new` (order [`Tableau::order`], local extrapolation) and returns the
    /// error norm `‖ε‖ = √(mean_i (ε_i / sc_i)²)`, `sc_i = atol + rtol max(|y_i|, |y_new,i|)`
    /// (Hairer et al. §II.4, eq. 4.11). The step is acceptable when the norm is ≤ 1; then
    /// call [`RkStepper::accept`]. Returns `None` for a tableau without an embedded pair.
    pub fn attempt<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        tol: &Tolerance,
    ) -> Result<Option<f64>, S::Error> {
        let Some(b_hat) = self.tableau.b_embedded else {
            return Ok(None);
        };
        self.prepare(sys, t, y)?;
        let s = self.tableau.stages;
        let b = self.tableau.b;
        // With FSAL the last stage is f(t + h, y_new): compute y_new first.
        let last_before = if self.tableau.fsal { s - 1 } else { s };
        self.stages(sys, t, y, h, 1, last_before)?;
        self.y_new.copy_from_slice(y);
        for (i, &bi) in b.iter().enumerate().take(last_before) {
            let hb = h * bi;
            if hb != 0.0 {
                for (yv, ki) in self.y_new.iter_mut().zip(&self.k[i]) {
                    *yv += hb * ki;
                }
            }
        }
        if self.tableau.fsal {
            sys.eval(t + h, &self.y_new, &mut self.k[s - 1])?;
            self.evaluations += 1;
        }
        // ε = h Σ (b_i − b̂_i) k_i
        let dim = y.len();
        let mut sum = 0.0;
        for (c, (&yc, &ync)) in y.iter().zip(&self.y_new).enumerate() {
            let mut e = 0.0;
            for i in 0..s {
                e += (b[i] - b_hat[i]) * self.k[i][c];
            }
            e *= h;
            let sc = tol.atol + tol.rtol * yc.abs().max(ync.abs());
            sum += (e / sc) * (e / sc);
        }
        Ok(Some((sum / dim.max(1) as f64).sqrt()))
    }

    /// Accepts the last [`RkStepper::attempt`]: `y ← y_new`; with FSAL the last stage
    /// becomes the next first stage.
    pub fn accept(&mut self, y: &mut [f64]) {
        y.copy_from_slice(&self.y_new);
        if self.tableau.fsal {
            let s = self.tableau.stages;
            self.k.swap(0, s - 1);
            self.k1_valid = true;
        } else {
            self.k1_valid = false;
        }
    }
}

/// Step-size controller of Hairer et al. (1993, §II.4, eq. 4.13): the next step after an
/// attempt with error norm `err` is `h · min(5, max(0.2, 0.9 · err^(−1/(q̂+1))))`, with `q̂` the
/// lower order of the pair. Used for rejected steps too (then it shrinks, at most to 0.2 h).
pub fn next_step_size(h: f64, err: f64, embedded_order: u32) -> f64 {
    let exponent = -1.0 / (embedded_order as f64 + 1.0);
    let factor = if err <= 0.0 || !err.is_finite() {
        if err.is_finite() { 5.0 } else { 0.2 }
    } else {
        (0.9 * err.powf(exponent)).clamp(0.2, 5.0)
    };
    h * factor
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator y'' = −ω² y, y(0) = 1, y'(0) = 0: y = cos ωt.
    struct Oscillator {
        omega: f64,
    }

    impl OdeSystem for Oscillator {
        type Error = ();
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
            dy[0] = y[1];
            dy[1] = -self.omega * self.omega * y[0];
            Ok(())
        }
    }

    /// y' = y cos t, y(0) = 1: y = exp(sin t). Non-autonomous, so the nodes `c_i` matter.
    struct ExpSin;

    impl OdeSystem for ExpSin {
        type Error = ();
        fn dim(&self) -> usize {
            1
        }
        fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
            dy[0] = y[0] * t.cos();
            Ok(())
        }
    }

    fn fixed_error<S: OdeSystem<Error = ()>>(
        tab: Tableau,
        sys: &mut S,
        y0: &[f64],
        t_end: f64,
        steps: usize,
        exact: &[f64],
    ) -> f64 {
        let mut st = RkStepper::new(tab, sys.dim());
        let mut y = y0.to_vec();
        let h = t_end / steps as f64;
        for k in 0..steps {
            st.step_fixed(sys, k as f64 * h, &mut y, h).unwrap();
        }
        y.iter().zip(exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn tableaux_are_consistent() {
        for tab in [BOGACKI_SHAMPINE_3, RK4] {
            // Σ b = 1, c_i = Σ_j a_ij (row-sum condition).
            assert!((tab.b.iter().sum::<f64>() - 1.0).abs() < 1e-15, "{}", tab.name);
            for i in 0..tab.stages {
                let row: f64 = tab.a[i].iter().sum();
                assert!((row - tab.c[i]).abs() < 1e-15, "{} row {i}", tab.name);
            }
        }
        let bh = BOGACKI_SHAMPINE_3.b_embedded.unwrap();
        assert!((bh.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // FSAL: the last row of a equals b.
        assert_eq!(BOGACKI_SHAMPINE_3.a[3][..3], BOGACKI_SHAMPINE_3.b[..3]);
        assert_eq!(BOGACKI_SHAMPINE_3.fixed_step_stages(), 3);
        assert_eq!(RK4.fixed_step_stages(), 4);
    }

    /// Halving the step divides the global error by 2^order: ≈ 8 for RK3, ≈ 16 for RK4.
    /// Checked as the observed order log2(e(h)/e(h/2)) within 0.15 of the theoretical one,
    /// in the asymptotic range (ωh ≤ 0.06).
    #[test]
    fn order_of_convergence() {
        let t_end: f64 = 2.0;
        let w: f64 = 3.0;
        let exact_osc = [(w * t_end).cos(), -w * (w * t_end).sin()];
        let exact_es = [t_end.sin().exp()];
        for tab in [BOGACKI_SHAMPINE_3, RK4] {
            let p = tab.order as f64;
            for steps in [100usize, 200, 400] {
                let e1 = fixed_error(tab, &mut Oscillator { omega: w }, &[1.0, 0.0], t_end, steps, &exact_osc);
                let e2 = fixed_error(tab, &mut Oscillator { omega: w }, &[1.0, 0.0], t_end, 2 * steps, &exact_osc);
                let r = e1 / e2;
                assert!((r.log2() - p).abs() < 0.15, "{} oscillator, {steps} steps: ratio {r}", tab.name);
                let e1 = fixed_error(tab, &mut ExpSin, &[1.0], t_end, steps, &exact_es);
                let e2 = fixed_error(tab, &mut ExpSin, &[1.0], t_end, 2 * steps, &exact_es);
                let r = e1 / e2;
                assert!((r.log2() - p).abs() < 0.15, "{} exp(sin t), {steps} steps: ratio {r}", tab.name);
            }
        }
    }

    /// Fixed-step Bogacki–Shampine evaluates f three times per step.
    #[test]
    fn rk3_costs_three_evaluations_per_step() {
        let mut st = RkStepper::new(BOGACKI_SHAMPINE_3, 1);
        let mut y = [1.0];
        for k in 0..10 {
            st.step_fixed(&mut ExpSin, k as f64 * 0.1, &mut y, 0.1).unwrap();
        }
        assert_eq!(st.evaluations(), 30);
    }

    /// Runs the adaptive pair to `t_end`; `check(t, h, y_start, y_end)` sees every accepted step.
    fn adaptive<S: OdeSystem<Error = ()>>(
        sys: &mut S,
        y: &mut [f64],
        t_end: f64,
        tol: &Tolerance,
        mut check: impl FnMut(f64, f64, &[f64], &[f64]),
    ) -> (usize, usize) {
        let mut st = RkStepper::new(BOGACKI_SHAMPINE_3, sys.dim());
        let (mut t, mut h) = (0.0f64, 1e-3f64);
        let (mut accepted, mut rejected) = (0, 0);
        let mut start = y.to_vec();
        while t < t_end {
            let step = h.min(t_end - t);
            let err = st.attempt(sys, t, y, step, tol).unwrap().unwrap();
            if err <= 1.0 {
                start.copy_from_slice(y);
                st.accept(y);
                check(t, step, &start, y);
                t += step;
                accepted += 1;
            } else {
                rejected += 1;
            }
            h = next_step_size(step, err, 2);
        }
        (accepted, rejected)
    }

    /// The adaptive pair controls the local error: every accepted step's true local error
    /// (against the exact flow from the step's start) is within the tolerance scale. The
    /// global error follows the tolerance down, and a tighter tolerance takes more steps.
    #[test]
    fn adaptive_meets_its_tolerance() {
        let w = 3.0f64;
        let mut globals = vec![];
        for rtol in [1e-4, 1e-6, 1e-8] {
            let tol = Tolerance { atol: rtol, rtol };
            // Oscillator: the exact flow over h is a rotation in (y, y'/ω).
            let mut worst = 0.0f64;
            let mut y = [1.0, 0.0];
            adaptive(&mut Oscillator { omega: w }, &mut y, 10.0, &tol, |_, h, y0, y1| {
                let (s, c) = (w * h).sin_cos();
                let ex = [y0[0] * c + y0[1] / w * s, -y0[0] * w * s + y0[1] * c];
                for i in 0..2 {
                    let sc = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
                    worst = worst.max((y1[i] - ex[i]).abs() / sc);
                }
            });
            assert!(worst <= 1.0, "rtol {rtol}: local error {worst} × tolerance");
            // exp(sin t): the global error is a small multiple of the tolerance.
            let mut y = [1.0];
            let (acc, _) = adaptive(&mut ExpSin, &mut y, 10.0, &tol, |_, _, _, _| {});
            let err = (y[0] - 10f64.sin().exp()).abs();
            // Errors accumulate over the ~60–1100 steps: measured 6–12× the tolerance.
            assert!(err < 20.0 * rtol, "rtol {rtol}: error {err:e} after {acc} steps");
            globals.push(err);
        }
        // 100× tighter tolerance: the global error falls by well over 10×.
        assert!(globals[0] / globals[1] > 10.0 && globals[1] / globals[2] > 10.0, "{globals:?}");
        let mut y = [1.0];
        let (coarse, _) = adaptive(&mut ExpSin, &mut y, 10.0, &Tolerance { atol: 1e-4, rtol: 1e-4 }, |_, _, _, _| {});
        let mut y = [1.0];
        let (fine, _) = adaptive(&mut ExpSin, &mut y, 10.0, &Tolerance { atol: 1e-8, rtol: 1e-8 }, |_, _, _, _| {});
        // Third-order local error: steps grow like tol^(−1/3): 10⁴ tighter → ≈ 21× the steps.
        let ratio = fine as f64 / coarse as f64;
        assert!(ratio > 10.0 && ratio < 40.0, "step ratio {ratio}");
    }

    #[test]
    fn step_size_controller_bounds() {
        assert_eq!(next_step_size(1.0, 0.0, 2), 5.0);
        assert_eq!(next_step_size(1.0, 1e12, 2), 0.2);
        assert_eq!(next_step_size(1.0, f64::NAN, 2), 0.2);
        assert!((next_step_size(1.0, 1.0, 2) - 0.9).abs() < 1e-15);
    }
}
