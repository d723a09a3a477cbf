//! A stiff ODE integrator, separate from the equations it integrates.
//!
//! **Method:** Alexander's two-stage, second-order, L-stable, stiffly accurate SDIRK
//! (γ = 1 − 1/√2):
//!
//! ```text
//! K1 = f(t + γh,  y + hγ K1)
//! K2 = f(t + h,   y + h(1−γ) K1 + hγ K2)
//! y₁ = y + h((1−γ) K1 + γ K2)
//! ```
//!
//! Each stage is a Newton solve with the matrix `M = I − hγJ` (J from
//! [`OdeSystem::jacobian`] at the step start, one LU per step, nalgebra). The local
//! error is estimated against the first-order `ŷ = y + h K1`, filtered through `M⁻¹`
//! so that stiff components do not inflate it (Hairer & Wanner, *Solving ODEs II*,
//! §IV.8): `err = M⁻¹ · hγ(K2 − K1)`, measured in the weighted RMS norm with
//! `atol + rtol·max(|y|, |y₁|)`. Steps adapt with `h ← h·clamp(0.9·err^{−1/2}, 0.2, 5)`.
//!
//! Why hand-written rather than a crate: the coupled model advances the hydraulics over
//! one mechanical step at a time with θ and θ' frozen, thousands of times per simulated
//! second; the solver must restart cheaply on every call, keep its step-size estimate
//! between calls and return its statistics. diffsol (BDF/SDIRK) was evaluated: its
//! problem builder and solver state are made for one long solve, and a BDF history is
//! invalidated by the step-by-step coupling anyway. A one-step method restarts for free.

use nalgebra::{DMatrix, DVector};

/// An ODE `y' = f(t, y)` with its Jacobian.
pub trait OdeSystem {
    /// Dimension of the state.
    fn dim(&self) -> usize;
    /// Right-hand side `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>);
    /// Jacobian `∂f/∂y` into `j` (dim × dim).
    fn jacobian(&self, t: f64, y: &DVector<f64>, j: &mut DMatrix<f64>);
}

/// Tolerances and limits (defaults in each field's doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sdirk2 {
    /// Relative tolerance. Default 1e-6.
    pub rtol: f64,
    /// Absolute tolerance (in the state's units). Default 1e-6.
    pub atol: f64,
    /// Smallest step before giving up (s). Default 1e-14.
    pub h_min: f64,
    /// Newton iterations per stage before the step is retried smaller. Default 8.
    pub max_newton: usize,
}

impl Default for Sdirk2 {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-6,
            h_min: 1e-14,
            max_newton: 8,
        }
    }
}

/// Counters of the work done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error too large or Newton failed).
    pub rejected: u64,
    /// Right-hand side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// LU decompositions.
    pub lu_decompositions: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Newton solves that did not converge.
    pub newton_failures: u64,
}

/// Why an advance stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// The step fell below `h_min`.
    #[error("step size fell below {h_min:e} s at t = {t} s")]
    StepTooSmall {
        /// Time reached (s).
        t: f64,
        /// The limit.
        h_min: f64,
    },
    /// A state became NaN or infinite.
    #[error("state component {index} became non-finite at t = {t} s")]
    NonFinite {
        /// Time (s).
        t: f64,
        /// Component.
        index: usize,
    },
}

impl Work {
    fn new(n: usize) -> Self {
        Self {
            j: DMatrix::zeros(n, n),
            k1: DVector::zeros(n),
            k2: DVector::zeros(n),
            z: DVector::zeros(n),
            f: DVector::zeros(n),
        }
    }
}

const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// Work space of one step, reused between calls.
struct Work {
    j: DMatrix<f64>,
    k1: DVector<f64>,
    k2: DVector<f64>,
    z: DVector<f64>,
    f: DVector<f64>,
}

impl Sdirk2 {
    /// One step of size `h` from `(t, y)`. Returns `(y₁, error norm)` or `None` when a
    /// Newton solve failed.
    pub fn step<S: OdeSystem>(
        &self,
        sys: &S,
        t: f64,
        y: &DVector<f64>,
        h: f64,
        stats: &mut Stats,
    ) -> Option<(DVector<f64>, f64)> {
        let n = sys.dim();
        let mut w = Work::new(n);
        self.step_with(sys, t, y, h, stats, &mut w)
    }

    fn step_with<S: OdeSystem>(
        &self,
        sys: &S,
        t: f64,
        y: &DVector<f64>,
        h: f64,
        stats: &mut Stats,
        w: &mut Work,
    ) -> Option<(DVector<f64>, f64)> {
        let n = sys.dim();
        sys.jacobian(t, y, &mut w.j);
        stats.jacobian_evals += 1;
        let m = DMatrix::<f64>::identity(n, n) - &w.j * (h * GAMMA);
        let lu = m.lu();
        stats.lu_decompositions += 1;
        let scale = |v: &DVector<f64>, i: usize| self.atol + self.rtol * v[i].abs();
        // Stage solves: Z = base + hγ f(ts, Z); K = f(ts, Z).
        let mut solve_stage = |base: &DVector<f64>,
                               ts: f64,
                               k: &mut DVector<f64>,
                               w_z: &mut DVector<f64>,
                               w_f: &mut DVector<f64>|
         -> bool {
            w_z.copy_from(base);
            for _ in 0..self.max_newton {
                sys.rhs(ts, w_z, w_f);
                stats.rhs_evals += 1;
                stats.newton_iterations += 1;
                // G(Z) = Z − base − hγ f(Z);  M ΔZ = −G.
                let g = &*w_z - base - &*w_f * (h * GAMMA);
                let Some(dz) = lu.solve(&(-g)) else {
                    return false;
                };
                *w_z += &dz;
                let norm = (0..n).map(|i| (dz[i] / scale(w_z, i)).powi(2)).sum::<f64>() / n as f64;
                if !norm.is_finite() {
                    return false;
                }
                if norm.sqrt() < 1e-3 {
                    sys.rhs(ts, w_z, k);
                    stats.rhs_evals += 1;
                    return true;
                }
            }
            false
        };
        let base1 = y.clone();
        let (mut z, mut f) = (std::mem::take(&mut w.z), std::mem::take(&mut w.f));
        let (mut k1, mut k2) = (std::mem::take(&mut w.k1), std::mem::take(&mut w.k2));
        let ok1 = solve_stage(&base1, t + GAMMA * h, &mut k1, &mut z, &mut f);
        let ok = ok1 && {
            let base2 = y + &k1 * (h * (1.0 - GAMMA));
            solve_stage(&base2, t + h, &mut k2, &mut z, &mut f)
        };
        let result = if ok {
            let y1 = y + (&k1 * (1.0 - GAMMA) + &k2 * GAMMA) * h;
            let raw = (&k2 - &k1) * (h * GAMMA);
            let err = lu.solve(&raw).unwrap_or(raw);
            let norm = ((0..n)
                .map(|i| (err[i] / (self.atol + self.rtol * y[i].abs().max(y1[i].abs()))).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt();
            Some((y1, norm))
        } else {
            stats.newton_failures += 1;
            None
        };
        (w.z, w.f, w.k1, w.k2) = (z, f, k1, k2);
        result
    }

    /// Advances `y` from `t0` to `t_end` with adaptive steps starting from `*h` (updated
    /// to the next suggested step for the following call).
    pub fn advance<S: OdeSystem>(
        &self,
        sys: &S,
        t0: f64,
        y: &mut DVector<f64>,
        t_end: f64,
        h: &mut f64,
        stats: &mut Stats,
    ) -> Result<(), IntegratorError> {
        let n = sys.dim();
        let mut w = Work::new(n);
        let mut t = t0;
        let span = t_end - t0;
        if span <= 0.0 {
            return Ok(());
        }
        let mut hh = h.clamp(self.h_min, span);
        while t < t_end {
            let last = t + hh >= t_end - 1e-12 * span.max(1e-300);
            let step = if last { t_end - t } else { hh };
            match self.step_with(sys, t, y, step, stats, &mut w) {
                Some((y1, err)) if err <= 1.0 => {
                    if let Some(index) = y1.iter().position(|v| !v.is_finite()) {
                        return Err(IntegratorError::NonFinite { t: t + step, index });
                    }
                    *y = y1;
                    t = if last { t_end } else { t + step };
                    stats.steps += 1;
                    let fac = if err > 0.0 {
                        (0.9 * err.powf(-0.5)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                    if !last || fac < 1.0 {
                        hh = step * fac;
                    }
                }
                Some((_, err)) => {
                    stats.rejected += 1;
                    hh = step * (0.9 * err.powf(-0.5)).clamp(0.2, 0.9);
                }
                None => {
                    stats.rejected += 1;
                    hh = step * 0.25;
                }
            }
            if hh < self.h_min {
                return Err(IntegratorError::StepTooSmall {
                    t,
                    h_min: self.h_min,
                });
            }
        }
        *h = hh;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Prothero–Robinson: y' = λ(y − sin t) + cos t, exact y = sin t.
    struct Pr(f64);
    impl OdeSystem for Pr {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
            dy[0] = self.0 * (y[0] - t.sin()) + t.cos();
        }
        fn jacobian(&self, _t: f64, _y: &DVector<f64>, j: &mut DMatrix<f64>) {
            j[(0, 0)] = self.0;
        }
    }

    /// Linear oscillator with damping: exact solution known.
    struct Osc;
    impl OdeSystem for Osc {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn jacobian(&self, _t: f64, _y: &DVector<f64>, j: &mut DMatrix<f64>) {
            j.copy_from(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]));
        }
    }

    #[test]
    fn second_order_convergence_with_fixed_steps() {
        let s = Sdirk2::default();
        let mut errs = Vec::new();
        for k in 0..5 {
            let n = 20 * (1 << k);
            let h = 1.0 / n as f64;
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut st = Stats::default();
            for i in 0..n {
                y = s.step(&Osc, i as f64 * h, &y, h, &mut st).unwrap().0;
            }
            errs.push(((y[0] - 1f64.cos()).powi(2) + (y[1] + 1f64.sin()).powi(2)).sqrt());
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - 2.0).abs() < 0.1,
                "observed order {order} ({errs:?})"
            );
        }
    }

    #[test]
    fn l_stable_on_a_very_stiff_problem() {
        // λ = −1e9: the steps follow the smooth solution, not 1/|λ|.
        let s = Sdirk2 {
            rtol: 1e-8,
            atol: 1e-10,
            ..Sdirk2::default()
        };
        let mut y = DVector::from_vec(vec![0.0]);
        let mut h = 1e-3;
        let mut st = Stats::default();
        s.advance(&Pr(-1e9), 0.0, &mut y, 2.0, &mut h, &mut st)
            .unwrap();
        assert!((y[0] - 2f64.sin()).abs() < 1e-8, "{}", y[0]);
        assert!(st.steps < 5_000, "{st:?}");
        // A single huge step of the stiff part damps it (R(∞) = 0).
        let y1 = s
            .step(
                &Pr(-1e12),
                0.0,
                &DVector::from_vec(vec![1.0]),
                1e-2,
                &mut st,
            )
            .unwrap()
            .0;
        assert!((y1[0] - 0.01f64.sin()).abs() < 1e-4, "{}", y1[0]);
    }

    #[test]
    fn tolerance_controls_the_error() {
        let mut last = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8] {
            let s = Sdirk2 {
                rtol,
                atol: rtol,
                ..Sdirk2::default()
            };
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut h = 1e-2;
            let mut st = Stats::default();
            s.advance(&Osc, 0.0, &mut y, 5.0, &mut h, &mut st).unwrap();
            let e = ((y[0] - 5f64.cos()).powi(2) + (y[1] + 5f64.sin()).powi(2)).sqrt();
            assert!(e < last / 10.0, "rtol {rtol}: {e} vs {last}");
            last = e;
        }
    }
}
