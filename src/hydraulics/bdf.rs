//! The variable-order BDF method of [`super::Dirk`] (`Method::Bdf`): the numerical
//! differentiation formulas of Shampine & Reichelt (*The MATLAB ODE suite*, SIAM J. Sci.
//! Comput. 18, 1997; the `ode15s` and scipy `BDF` algorithm), orders 1–5, in the
//! backward-difference form with quasi-constant steps.
//!
//! **The formula.** With the backward differences `∇ʲy` of the last steps (all on one
//! step `h`), `γ_k = Σ_{j≤k} 1/j`, `α_k = (1 − κ_k)·γ_k` and Klopfenstein's `κ` (−0.1850,
//! −1/9, −0.0823, −0.0415, 0 for orders 1–5: NDF, a larger stability region than BDF at
//! orders 1–4), a step of order `k` solves
//!
//! ```text
//! y₁ = y_pred + d,   y_pred = Σ_{j≤k} ∇ʲy₀,   c = h/α_k,   ψ = Σ_{1≤j≤k} γ_j ∇ʲy₀ / α_k,
//! (I − c J) Δd = c·f(t₁, y₁) − ψ − d        (simplified Newton, J kept between steps)
//! ```
//!
//! and its local error is `(κ_k γ_k + 1/(k+1))·d`, measured in the weighted RMS norm
//! with `atol·scale_i + rtol·|y₁|` (`f64::INFINITY` scales leave quadratures out). A
//! rejected step shrinks `h` by `max(0.2, s·err^{−1/(k+1)})`; after `k + 1` steps on one
//! `h` the order moves to whichever of `k − 1, k, k + 1` allows the longest step (their
//! errors from `∇ᵏy`, `d`, `∇ᵏ⁺²y`), and `h` grows by at most [`MAX_FACTOR`] = 2 — growth below
//! [`MIN_GROWTH`] is not taken, so that the LU of `I − cJ` is kept. Changing `h`
//! re-interpolates the differences (`D ← (R·U)ᵀ·D`). Newton: at most 4 iterations,
//! stopped when `rate/(1 − rate)·‖Δd‖ < max(10ε/rtol, min(0.03, √rtol))`, given up when
//! the rate is ≥ 1 or the remaining iterations cannot reach it; a failure with a kept
//! Jacobian retries with a fresh one, with a fresh one it halves `h`.
//!
//! **Ends of an advance.** The rest of the interval is split into equal steps no longer
//! than the controller's `h` nor `h_max` (as the DIRK methods do; the stand-alone run's
//! bound from its valve events, [`super::Dirk::h_max`]), the last one ends exactly at
//! `t_end`; a step within 1e-9 of the current `h` keeps it (and the LU): the coupled
//! run's calls of one mechanical step each go on on one `h`. The history is kept from
//! call to call — the coupled run freezes θ and θ' over each call, so the formula sees
//! them as an input sampled once per mechanical step, which the error control follows —
//! and is dropped when the system changes discontinuously ([`super::Workspace::invalidate`],
//! a valve command): the next step restarts at order 1.
//!
//! **Dense output.** An accepted step hands the dense observer `y₀`, `y₁` and the
//! derivatives of the interpolating polynomial at both ends, `p'(t₁) = Σ_{j≤k} ∇ʲy₁/(j·h)`
//! (`f(t₁, y₁)` to the formula's accuracy, at no cost; the first step of a call takes
//! `f(t₀, y₀)` itself), for [`super::DenseStep`]'s cubic Hermite interpolant.

use nalgebra::DVector;

use super::dense_lu::DenseLu;
use super::ode::{
    DenseStep, Extrema, IntegratorError, KeptJacobian, OdeSystem, Stats, absolute_tolerances,
    add_scaled, next_step,
};

/// The tolerances and limits of a BDF advance (from [`super::Dirk`]'s).
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (times each component's tolerance scale).
    pub atol: f64,
    /// Smallest step before giving up (s).
    pub h_min: f64,
    /// Longest step (s; [`super::Dirk::h_max`]).
    pub h_max: f64,
}

impl Settings {
    /// The error norm's weights about `y`, the reciprocals of its scales
    /// `atol·scale_i + rtol·|y_i|` (an infinite scale: weight 0), into `weight`, with
    /// `absolute` the `atol·scale_i` ([`History::prepare`]). A norm then multiplies
    /// instead of dividing per component.
    fn error_weights(&self, absolute: &[f64], y: &DVector<f64>, weight: &mut [f64]) {
        for ((w, &a), &v) in weight.iter_mut().zip(absolute).zip(y.as_slice()) {
            *w = 1.0 / (a + self.rtol * v.abs());
        }
    }

    /// Newton's tolerance `max(10ε/rtol, min(0.03, √rtol))` (module docs).
    fn newton_tolerance(&self) -> f64 {
        (10.0 * f64::EPSILON / self.rtol).max(0.03f64.min(self.rtol.sqrt()))
    }
}

/// Highest order.
pub const MAX_ORDER: usize = 5;
/// Newton iterations per step before it is given up.
const NEWTON_MAXITER: usize = 4;
/// Smallest factor of a rejected step.
const MIN_FACTOR: f64 = 0.2;
/// Largest factor a step grows by. scipy's BDF allows 10; 2 is diffsol's default
/// (`maximum_timestep_growth`). An error estimate speaks for the step it was made on,
/// and the table load's forcing (the valve events, sampled every few degrees of crank)
/// has structure a step ten times longer jumps over unseen: with 10, in the middle
/// lock's hold the method went to order 1 and 3–12 ms steps across the valve events,
/// and the swing crept at the wrong speed. Measured on the table scene, 1 s, against
/// scipy Radau at rtol 1e-9 (largest swing error, steps): rtol 1e-4 2.7e-2° → 9.6e-3°
/// (7 623 → 7 989 steps), 1e-5 4.9e-3° → 1.6e-3° (16 972 → 16 661), 1e-6 3.7e-4° →
/// 4.0e-5° (32 181 → 33 182), 1e-7 7.5e-5° → 8.9e-6° (58 772 → 61 533).
pub const MAX_FACTOR: f64 = 2.0;
/// Growth below this factor is not taken: the LU of `I − cJ` is kept.
pub const MIN_GROWTH: f64 = 1.2;
/// Klopfenstein–Shampine's κ of orders 0–5 (the NDF).
const KAPPA: [f64; MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];

/// `γ_k = Σ_{j≤k} 1/j`.
fn gamma(k: usize) -> f64 {
    (1..=k).map(|j| 1.0 / j as f64).sum()
}

/// `α_k = (1 − κ_k)·γ_k`.
fn alpha(k: usize) -> f64 {
    (1.0 - KAPPA[k]) * gamma(k)
}

/// The local error constant `κ_k γ_k + 1/(k+1)`.
fn error_constant(k: usize) -> f64 {
    KAPPA[k] * gamma(k) + 1.0 / (k + 1) as f64
}

/// The BDF history and scratch, kept in the [`Workspace`] between calls.
#[derive(Debug, Clone)]
pub struct History {
    /// `∇ʲy` of the last accepted step, `j = 0..=MAX_ORDER + 2`, on the step `h`.
    d: Vec<DVector<f64>>,
    /// Scratch rows of [`History::rescale`].
    tmp: Vec<DVector<f64>>,
    /// Current order `k`.
    order: usize,
    /// The step the differences are on (s).
    h: f64,
    /// The step the controller allows next (s, ≥ `h` unless a step was rejected).
    h_next: f64,
    /// Steps taken on `h` at this order.
    equal_steps: usize,
    /// Whether the differences hold a history (false: restart at order 1).
    valid: bool,
    /// The `c` of the LU of `I − cJ` in `lu` and the Jacobian generation it was made
    /// from; `None` when there is no valid one.
    lu_key: Option<(f64, u64)>,
    /// The LU of `I − cJ` (valid while `lu_key` is set; its buffers kept for the next
    /// factorisation otherwise).
    lu: Option<DenseLu>,
    y_pred: DVector<f64>,
    psi: DVector<f64>,
    dd: DVector<f64>,
    y1: DVector<f64>,
    f: DVector<f64>,
    g: DVector<f64>,
    /// The error norm's weights ([`Settings::error_weights`]).
    weight: Vec<f64>,
    /// `atol·scale_i` of each component (the constant part of the error scale).
    absolute: Vec<f64>,
    /// The dense output's ends ([`DenseStep`]).
    y0: DVector<f64>,
    f0: DVector<f64>,
    f1: DVector<f64>,
}

impl History {
    /// An empty history for systems of dimension `n`.
    pub fn new(n: usize) -> Self {
        let v = || DVector::zeros(n);
        Self {
            d: (0..MAX_ORDER + 3).map(|_| v()).collect(),
            tmp: (0..MAX_ORDER + 1).map(|_| v()).collect(),
            order: 1,
            h: 0.0,
            h_next: 0.0,
            equal_steps: 0,
            valid: false,
            lu_key: None,
            lu: None,
            y_pred: v(),
            psi: v(),
            dd: v(),
            y1: v(),
            f: v(),
            g: v(),
            weight: vec![0.0; n],
            absolute: vec![0.0; n],
            y0: v(),
            f0: v(),
            f1: v(),
        }
    }

    /// Starts a history at order 1 on the step `h` from `y` and `f(t, y)` (into `self.f`):
    /// `∇⁰y = y`, `∇¹y = h·f(t, y)`.
    fn start<S: OdeSystem>(
        &mut self,
        sys: &S,
        t: f64,
        y: &DVector<f64>,
        h: f64,
        stats: &mut Stats,
    ) {
        sys.rhs(t, y, &mut self.f);
        stats.rhs_evals += 1;
        self.d[0].copy_from(y);
        self.d[1].copy_from(&self.f);
        self.d[1] *= h;
        (self.order, self.h, self.h_next) = (1, h, h);
        self.equal_steps = 0;
        self.lu_key = None;
        self.valid = true;
    }

    /// Takes the absolute part of the error scale, `atol·scale_i`, from the settings and
    /// the system (once per advance: the system's scales do not change within one).
    fn prepare<S: OdeSystem>(&mut self, set: &Settings, sys: &S) {
        absolute_tolerances(sys, set.atol, &mut self.absolute);
    }

    /// Forgets the history: the next step restarts at order 1.
    pub fn reset(&mut self) {
        self.valid = false;
        self.lu_key = None;
    }

    /// Re-interpolates the differences of order `≤ k` from the step `h` to `factor·h`:
    /// `D ← (R(factor)·R(1))ᵀ·D`, `R_ij = Π_{l≤i} M_lj`, `M_0j = 1`,
    /// `M_lj = (l − 1 − factor·j)/l`.
    fn rescale(&mut self, factor: f64) {
        let k = self.order;
        // R as an (k+1)² matrix, row by row.
        let r = |f: f64| {
            let mut m = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
            m[0][..=k].fill(1.0);
            for i in 1..=k {
                let (above, row) = m.split_at_mut(i);
                for (j, (x, &up)) in row[0]
                    .iter_mut()
                    .zip(&above[i - 1])
                    .enumerate()
                    .take(k + 1)
                    .skip(1)
                {
                    *x = up * ((i as f64 - 1.0 - f * j as f64) / i as f64);
                }
            }
            m
        };
        let (rf, u) = (r(factor), r(1.0));
        // New D_j = Σ_i (R·U)_ij·D_i, into the scratch rows, then swapped in.
        let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
        for (i, row) in ru.iter_mut().enumerate().take(k + 1) {
            for (j, x) in row.iter_mut().enumerate().take(k + 1) {
                *x = (0..=k).map(|l| rf[i][l] * u[l][j]).sum();
            }
        }
        for (j, out) in self.tmp.iter_mut().enumerate().take(k + 1) {
            out.fill(0.0);
            for (d, row) in self.d.iter().zip(&ru).take(k + 1) {
                add_scaled(out, row[j], d);
            }
        }
        for (d, t) in self.d.iter_mut().zip(self.tmp.iter_mut()).take(k + 1) {
            std::mem::swap(d, t);
        }
        self.h *= factor;
        self.equal_steps = 0;
    }
}

/// The weighted RMS norm `√(Σ (v_i·w_i)²/n)` of `v` with the weights `weight`.
fn norm(v: &DVector<f64>, weight: &[f64]) -> f64 {
    let n = v.len().max(1);
    let sum: f64 = v
        .as_slice()
        .iter()
        .zip(weight)
        .map(|(x, w)| (x * w).powi(2))
        .sum();
    (sum / n as f64).sqrt()
}

/// [`super::Dirk::advance_dense`]'s work for `Method::Bdf` (module docs): advances `y`
/// over `(t0, t_end)` from the step `*h` (updated to the next one), with the kept
/// Jacobian `jac` and the history `b`; hands every accepted step to `observe`.
#[allow(clippy::too_many_arguments)]
pub fn advance<S: OdeSystem>(
    set: &Settings,
    sys: &S,
    (t0, t_end): (f64, f64),
    y: &mut DVector<f64>,
    h: &mut f64,
    stats: &mut Stats,
    jac: &mut KeptJacobian,
    b: &mut History,
    mut extrema: Option<&mut Extrema>,
    mut observe: Option<&mut dyn FnMut(&DenseStep<'_>) -> bool>,
) -> Result<bool, IntegratorError> {
    let span = t_end - t0;
    if span <= 0.0 {
        return Ok(true);
    }
    let newton_tol = set.newton_tolerance();
    b.prepare(set, sys);
    let mut t = t0;
    if !b.valid {
        b.start(sys, t, y, h.max(set.h_min).min(set.h_max), stats);
        if observe.is_some() {
            b.f0.copy_from(&b.f);
        }
    } else if observe.is_some() {
        sys.rhs(t, y, &mut b.f0);
        stats.rhs_evals += 1;
    }
    while t < t_end {
        // Equal steps no longer than the allowed one, on the differences' step where
        // that is a rounding error away.
        let (step, last) = next_step(t_end - t, b.h_next.max(set.h_min).min(set.h_max), Some(b.h));
        if step != b.h {
            b.rescale(step / b.h);
        }
        if b.h < set.h_min {
            *h = b.h;
            return Err(IntegratorError::StepTooSmall {
                t,
                h_min: set.h_min,
            });
        }
        let t_new = if last { t_end } else { t + b.h };
        let (converged, iterations) = solve(set, sys, t_new, stats, jac, b, newton_tol);
        let k = b.order;
        if !converged {
            stats.rejected += 1;
            stats.newton_failures += 1;
            b.rescale(0.5);
            b.h_next = b.h;
            continue;
        }
        let safety =
            0.9 * (2 * NEWTON_MAXITER + 1) as f64 / (2 * NEWTON_MAXITER + iterations) as f64;
        set.error_weights(&b.absolute, &b.y1, &mut b.weight);
        let error = error_constant(k) * norm(&b.dd, &b.weight);
        // (A non-finite estimate is a rejection too.)
        if !(error <= 1.0) {
            stats.rejected += 1;
            let factor = (safety * error.powf(-1.0 / (k as f64 + 1.0))).max(MIN_FACTOR);
            b.rescale(factor);
            b.h_next = b.h;
            continue;
        }
        if let Some(index) = b.y1.as_slice().iter().position(|v| !v.is_finite()) {
            return Err(IntegratorError::NonFinite { t: t_new, index });
        }
        // Accepted: D_{k+2} = d − D_{k+1}, D_{k+1} = d, D_i += D_{i+1} downwards.
        stats.steps += 1;
        b.equal_steps += 1;
        if observe.is_some() {
            b.y0.copy_from(&b.d[0]);
        }
        let (lo, hi) = b.d.split_at_mut(k + 2);
        hi[0].copy_from(&b.dd);
        add_scaled(&mut hi[0], -1.0, &lo[k + 1]);
        lo[k + 1].copy_from(&b.dd);
        for i in (0..=k).rev() {
            let (a, c) = b.d.split_at_mut(i + 1);
            add_scaled(&mut a[i], 1.0, &c[0]);
        }
        y.copy_from(&b.d[0]);
        if let Some(x) = extrema.as_mut() {
            x.observe(t_new, y.as_slice());
        }
        let t_start = t;
        t = t_new;
        if let Some(obs) = observe.as_mut() {
            b.f1.fill(0.0);
            for j in 1..=k {
                add_scaled(&mut b.f1, 1.0 / (j as f64 * b.h), &b.d[j]);
            }
            let go_on = obs(&DenseStep {
                t0: t_start,
                t1: t,
                y0: &b.y0,
                f0: &b.f0,
                y1: y,
                f1: &b.f1,
            });
            std::mem::swap(&mut b.f0, &mut b.f1);
            if !go_on {
                *h = b.h_next;
                return Ok(false);
            }
        }
        if b.equal_steps < k + 1 {
            continue;
        }
        // The order that allows the longest next step.
        let lower = if k > 1 {
            error_constant(k - 1) * norm(&b.d[k], &b.weight)
        } else {
            f64::INFINITY
        };
        let higher = if k < MAX_ORDER {
            error_constant(k + 1) * norm(&b.d[k + 2], &b.weight)
        } else {
            f64::INFINITY
        };
        // The longest step each order allows (the current one wins a tie).
        let errors = [lower, error, higher];
        let factors: [f64; 3] = std::array::from_fn(|i| {
            if errors[i] == 0.0 {
                f64::INFINITY
            } else {
                errors[i].powf(-1.0 / (k + i) as f64)
            }
        });
        let (mut best, mut fmax) = (1, factors[1]);
        for i in [0, 2] {
            if factors[i] > fmax {
                (best, fmax) = (i, factors[i]);
            }
        }
        let new_order = k + best - 1;
        if new_order != k {
            b.order = new_order;
            b.equal_steps = 0;
        }
        let factor = (safety * fmax).min(MAX_FACTOR);
        if factor < 1.0 {
            b.rescale(factor);
            b.h_next = b.h;
        } else if factor >= MIN_GROWTH {
            // Taken at the next step's start (where the interval may cut it anyway).
            b.h_next = b.h * factor;
            b.equal_steps = 0;
        } else {
            b.h_next = b.h;
        }
    }
    *h = b.h_next;
    Ok(true)
}

/// [`super::Dirk::step`] for BDF: one step of order 1 from a fresh history, whose first
/// difference is `h·f(t, y)` — the θ-method `y₁ = y + h((1 − θ)f(t, y) + θ f(t + h, y₁))`
/// with `θ = 1/α₁ = 1/1.185`; `(y₁, error norm)` or `None` when Newton failed.
pub fn first_step<S: OdeSystem>(
    set: &Settings,
    sys: &S,
    t: f64,
    y: &DVector<f64>,
    h: f64,
    stats: &mut Stats,
) -> Option<(DVector<f64>, f64)> {
    let n = sys.dim();
    let (mut jac, mut b) = (KeptJacobian::new(n), History::new(n));
    b.prepare(set, sys);
    b.start(sys, t, y, h, stats);
    let (converged, _) = solve(
        set,
        sys,
        t + h,
        stats,
        &mut jac,
        &mut b,
        set.newton_tolerance(),
    );
    if !converged {
        stats.newton_failures += 1;
        return None;
    }
    set.error_weights(&b.absolute, &b.y1, &mut b.weight);
    let error = error_constant(1) * norm(&b.dd, &b.weight);
    Some((b.y1, error))
}

/// The Newton iteration of one BDF step to `t_new` (module docs) into `b.y1` and `b.dd`;
/// whether it converged and in how many iterations. A failure with a kept Jacobian
/// retries with a fresh one.
fn solve<S: OdeSystem>(
    set: &Settings,
    sys: &S,
    t_new: f64,
    stats: &mut Stats,
    jac: &mut KeptJacobian,
    b: &mut History,
    newton_tol: f64,
) -> (bool, usize) {
    let n = sys.dim();
    let k = b.order;
    let c = b.h / alpha(k);
    {
        b.y_pred.fill(0.0);
        b.psi.fill(0.0);
        for j in 0..=k {
            add_scaled(&mut b.y_pred, 1.0, &b.d[j]);
        }
        for j in 1..=k {
            add_scaled(&mut b.psi, gamma(j) / alpha(k), &b.d[j]);
        }
        set.error_weights(&b.absolute, &b.y_pred, &mut b.weight);
    }
    let mut fresh = false;
    loop {
        if !jac.valid {
            jac.refresh(sys, t_new, &b.y_pred, stats);
            fresh = true;
        }
        let generation = jac.generation;
        if b.lu_key != Some((c, generation)) {
            match &mut b.lu {
                Some(lu) => lu.reshift(1.0, -c, &jac.j),
                None => b.lu = Some(DenseLu::shifted(1.0, -c, &jac.j)),
            }
            b.lu_key = Some((c, generation));
            stats.lu_decompositions += 1;
        }
        let Some(lu) = &b.lu else {
            return (false, 0);
        };
        b.y1.copy_from(&b.y_pred);
        b.dd.fill(0.0);
        let mut converged = false;
        let mut previous: Option<f64> = None;
        let mut iterations = 0;
        for it in 0..NEWTON_MAXITER {
            iterations = it + 1;
            sys.rhs(t_new, &b.y1, &mut b.f);
            stats.rhs_evals += 1;
            stats.newton_iterations += 1;
            // The residual, and whether f was finite (without an early exit, so that
            // the loop vectorises).
            let mut finite = true;
            for (((g, &f), &psi), &dd) in
                b.g.as_mut_slice()
                    .iter_mut()
                    .zip(b.f.as_slice())
                    .zip(b.psi.as_slice())
                    .zip(b.dd.as_slice())
            {
                finite &= f.is_finite();
                *g = c * f - psi - dd;
            }
            if !finite || !lu.solve_mut(&mut b.g) {
                break;
            }
            // The correction's norm, and the correction applied in the same pass (a
            // Newton that gives up below returns unconverged, and its iterate is then
            // not used: the step is retried from the prediction or rejected).
            let mut sum = 0.0;
            for (((&g, &w), y1), dd) in
                b.g.as_slice()
                    .iter()
                    .zip(&b.weight)
                    .zip(b.y1.as_mut_slice())
                    .zip(b.dd.as_mut_slice())
            {
                sum += (g * w).powi(2);
                *y1 += g;
                *dd += g;
            }
            let dy = (sum / n.max(1) as f64).sqrt();
            let rate = previous.map(|p| dy / p);
            if let Some(r) = rate
                && (r >= 1.0 || r.powi((NEWTON_MAXITER - it) as i32) / (1.0 - r) * dy > newton_tol)
            {
                break;
            }
            if dy == 0.0 || rate.is_some_and(|r| r / (1.0 - r) * dy < newton_tol) {
                converged = true;
                break;
            }
            previous = Some(dy);
        }
        if converged || fresh {
            return (converged, iterations);
        }
        // A kept Jacobian: retry with a fresh one.
        jac.valid = false;
    }
}

#[cfg(test)]
mod tests {
    use super::super::ode::problems::{Osc, Pr};
    use super::*;

    fn bdf(rtol: f64) -> Settings {
        Settings {
            rtol,
            atol: rtol,
            h_min: 1e-14,
            h_max: f64::INFINITY,
        }
    }

    /// What an advance carries from call to call: the kept Jacobian, the history, the
    /// step and the counters.
    struct Carried {
        jac: KeptJacobian,
        hist: History,
        h: f64,
        st: Stats,
    }

    impl Carried {
        /// Nothing yet, for systems of dimension `n`, the first step `h`.
        fn new(n: usize, h: f64) -> Self {
            Self {
                jac: KeptJacobian::new(n),
                hist: History::new(n),
                h,
                st: Stats::default(),
            }
        }

        /// [`advance`] over `span` with what is carried; whether it reached the end.
        fn advance<S: OdeSystem>(
            &mut self,
            s: &Settings,
            sys: &S,
            span: (f64, f64),
            y: &mut DVector<f64>,
            observe: Option<&mut dyn FnMut(&DenseStep<'_>) -> bool>,
        ) -> bool {
            let Self { jac, hist, h, st } = self;
            advance(s, sys, span, y, h, st, jac, hist, None, observe).unwrap()
        }
    }

    fn osc_error(y: &DVector<f64>, t: f64) -> f64 {
        ((y[0] - t.cos()).powi(2) + (y[1] + t.sin()).powi(2)).sqrt()
    }

    #[test]
    fn the_constants_are_the_ndf_ones() {
        // The error constants κ_k γ_k + 1/(k+1) of the NDF (Shampine & Reichelt; scipy's
        // BDF has the same), and γ, α of order 2.
        let want = [-0.1850 + 0.5, -1.0 / 9.0 * 1.5 + 1.0 / 3.0];
        assert!((error_constant(1) - want[0]).abs() < 1e-15);
        assert!((error_constant(2) - want[1]).abs() < 1e-15);
        assert!(
            (error_constant(5) - 1.0 / 6.0).abs() < 1e-15,
            "order 5 is plain BDF"
        );
        assert!((gamma(2) - 1.5).abs() < 1e-15);
        assert!((alpha(2) - (1.0 + 1.0 / 9.0) * 1.5).abs() < 1e-15);
    }

    #[test]
    fn rescaling_the_differences_of_a_polynomial_is_exact() {
        // D_j = ∇ʲp(t₀) on the step h for a polynomial of degree ≤ k: re-interpolated to
        // factor·h they are the differences on that step (the interpolant is p itself).
        let p = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t - 0.25 * t * t * t;
        let differences = |h: f64, k: usize| -> Vec<f64> {
            // ∇ʲp(0) from p(0), p(−h), …, p(−k h).
            let mut v: Vec<f64> = (0..=k).map(|i| p(-(i as f64) * h)).collect();
            let mut out = vec![v[0]];
            for _ in 0..k {
                v = v.windows(2).map(|w| w[0] - w[1]).collect();
                out.push(v[0]);
            }
            out
        };
        for k in [3, 4, 5] {
            for factor in [0.3, 0.5, 2.0, 7.5] {
                let mut hist = History::new(1);
                (hist.order, hist.h) = (k, 0.1);
                for (j, d) in differences(0.1, k).into_iter().enumerate() {
                    hist.d[j][0] = d;
                }
                hist.rescale(factor);
                assert!((hist.h - 0.1 * factor).abs() < 1e-15);
                for (j, want) in differences(0.1 * factor, k).into_iter().enumerate() {
                    assert!(
                        (hist.d[j][0] - want).abs() < 1e-10 * want.abs().max(1.0),
                        "order {k}, factor {factor}: ∇{j} = {} vs {want}",
                        hist.d[j][0]
                    );
                }
            }
        }
    }

    #[test]
    fn the_first_step_is_the_theta_method() {
        // (Its order on fixed steps, 1, is tested with the DIRK methods' through
        // `Dirk::step`: `integrator::tests::design_order_on_fixed_steps`.)
        let s = bdf(1e-8);
        // From a fresh history (∇y₀ = h·f₀) the order-1 formula is the θ-method with
        // θ = 1/α₁: y₁ = y₀ + h((1 − θ) f₀ + θ f₁). On the linear y' = −(y − sin t) + cos t
        // Newton solves it exactly.
        let (y0, h) = (2.0, 0.5);
        let y_start = DVector::from_vec(vec![y0]);
        let (y1, _) = first_step(&s, &Pr(-1.0), 0.0, &y_start, h, &mut Stats::default()).unwrap();
        let theta = 1.0 / alpha(1);
        let f0 = -(y0 - 0.0) + 1.0;
        let want =
            (y0 + h * (1.0 - theta) * f0 + h * theta * (h.sin() + h.cos())) / (1.0 + h * theta);
        assert!((y1[0] - want).abs() < 1e-9, "{} vs {want}", y1[0]);
    }

    #[test]
    fn the_tolerance_controls_the_error_and_the_order_rises() {
        let mut last = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8] {
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut c = Carried::new(2, 1e-3);
            c.advance(&bdf(rtol), &Osc, (0.0, 5.0), &mut y, None);
            let e = osc_error(&y, 5.0);
            assert!(e < last / 10.0, "rtol {rtol}: {e} vs {last}");
            assert!(e < 300.0 * rtol, "rtol {rtol}: {e}");
            // A smooth problem is taken at a high order: far fewer steps than a
            // second-order method would need (h ~ rtol^(1/3)).
            assert!(
                (c.hist.order >= 3) && (c.st.steps as f64) < 20.0 * rtol.powf(-1.0 / 3.0),
                "rtol {rtol}: order {}, {:?}",
                c.hist.order,
                c.st
            );
            last = e;
        }
    }

    #[test]
    fn a_very_stiff_problem_is_followed_at_the_smooth_solutions_pace() {
        let s = Settings {
            atol: 1e-10,
            ..bdf(1e-8)
        };
        let mut y = DVector::from_vec(vec![0.0]);
        let mut c = Carried::new(1, 1e-3);
        c.advance(&s, &Pr(-1e9), (0.0, 2.0), &mut y, None);
        assert!((y[0] - 2f64.sin()).abs() < 1e-8, "{}", y[0]);
        assert!(c.st.steps < 5_000, "{:?}", c.st);
    }

    #[test]
    fn calls_of_one_short_interval_each_keep_the_step_and_the_lu() {
        // The coupled run's pattern: an advance per 1 ms. The history and h go on from
        // call to call, so the factorisations are a small fraction of the calls, and
        // the result is as accurate as one advance over the whole span.
        let s = bdf(1e-6);
        let (mut y, mut c) = (DVector::from_vec(vec![1.0, 0.0]), Carried::new(2, 1e-4));
        let calls = 5_000;
        for i in 0..calls {
            let (t0, t1) = (i as f64 * 1e-3, (i + 1) as f64 * 1e-3);
            c.advance(&s, &Osc, (t0, t1), &mut y, None);
        }
        assert!(osc_error(&y, 5.0) < 1e-4, "{}", osc_error(&y, 5.0));
        // (An order change changes c = h/α_k too: measured 625.)
        assert!(
            c.st.lu_decompositions < calls / 5,
            "{} factorisations in {calls} calls",
            c.st.lu_decompositions
        );
        // After a reset (a valve command) the next call restarts at order 1 and stays
        // accurate.
        c.hist.reset();
        c.advance(&s, &Osc, (5.0, 5.5), &mut y, None);
        assert!(osc_error(&y, 5.5) < 1e-4);
    }

    #[test]
    fn the_dense_output_interpolates_to_the_tolerance() {
        let s = bdf(1e-6);
        let mut y_a = DVector::from_vec(vec![1.0, 0.0]);
        let mut a = Carried::new(2, 1e-3);
        a.advance(&s, &Osc, (0.0, 10.0), &mut y_a, None);
        let mut y = DVector::from_vec(vec![1.0, 0.0]);
        let mut c = Carried::new(2, 1e-3);
        let (mut t_last, mut steps, mut worst_mid, mut worst_end) = (0.0, 0u64, 0f64, 0f64);
        let mut out = DVector::zeros(2);
        let mut observe = |d: &DenseStep<'_>| {
            assert_eq!(d.t0, t_last, "the steps join");
            t_last = d.t1;
            steps += 1;
            for f in [0.25, 0.5, 0.75] {
                let t = d.t0 + f * (d.t1 - d.t0);
                d.at(t, &mut out);
                worst_mid = worst_mid.max(osc_error(&out, t));
            }
            worst_end = worst_end.max(osc_error(d.y1, d.t1));
            true
        };
        let done = c.advance(&s, &Osc, (0.0, 10.0), &mut y, Some(&mut observe));
        assert!(done);
        assert_eq!(y, y_a, "the observer changes no step");
        assert_eq!(steps, a.st.steps);
        assert!(
            worst_mid < 3.0 * worst_end.max(1e-6),
            "interpolant {worst_mid:e} against the steps' ends {worst_end:e}"
        );
    }
}
