//! A stiff ODE integrator, separate from the equations it integrates.
//!
//! **Methods** ([`Method`]), both L-stable and stiffly accurate diagonally implicit
//! Runge–Kutta methods (DIRK) with an embedded error estimate:
//!
//! * `Esdirk3` (default) — Kennedy & Carpenter's ESDIRK3(2)4L[2]SA (Appl. Numer. Math. 44,
//!   2003): 4 stages, the first explicit, γ = 0.4358665, third order, stage order 2,
//!   embedded second order;
//! * `Sdirk2` — Alexander's two-stage second-order SDIRK, γ = 1 − 1/√2, embedded first
//!   order (`ŷ = y + h K1`);
//! * `Bdf` — not a DIRK method: the variable-order (1–5) BDF of Shampine & Reichelt
//!   (NDF form, `ode15s`, scipy's `BDF`), in the module `hydraulics::bdf`, which shares
//!   this module's interface, workspace (Jacobian, statistics) and dense-output observer
//!   (`hydraulics::ode`).
//!
//! ```text
//! Z_i = y + h Σ_{j<i} a_ij K_j + hγ f(t + c_i h, Z_i),   K_i = (Z_i − base_i)/(hγ)
//! y₁ = y + h Σ b_i K_i,   err = M⁻¹ · h Σ (b_i − b̂_i) K_i,   M = I − hγJ
//! ```
//!
//! Each implicit stage is a Newton solve with `M` (J from [`OdeSystem::jacobian`],
//! [`super::DenseLu`]) from the predictor `Z_i⁰ = base_i + hγ K_{i−1}`; for the first
//! stage `K_{i−1}` is the last accepted step's last `K`, which is `f` at the state the
//! step starts from (both methods are stiffly accurate) as the inputs stood then — in
//! the coupled run the rotor's θ, θ' have moved since, so it is a guess, not `f(y)`:
//! Newton converges from it all the same, in 10 % fewer iterations than from `Z = y`
//! (the every-switch contact run: 214 392 → 191 835). Newton is stopped when the
//! estimated remaining error `η·‖ΔZ‖`, `η = θ/(1 − θ)` from the contraction `θ` of
//! successive corrections, is below the method's tolerance (a diverging iteration,
//! `θ ≥ 1`, fails the step). J and the LU are kept between steps (a [`Workspace`])
//! while Newton converges in at most 3 iterations per stage; the LU is redone when h
//! changes (by more than 1e-9: a step a rounding error off the LU's is taken on it), J
//! when Newton slows down or fails. SDIRK2's error is filtered through `M⁻¹` so that
//! stiff components do not inflate it (Hairer & Wanner, *Solving ODEs II*, §IV.8: its
//! embedded method's `R̂(∞) = −2.41`); ESDIRK3's embedded method is nearly L-stable
//! (`R̂(∞) = −0.075`) and its error is the larger of the raw and the filtered estimate
//! (`ErrorEstimate`: the filtered one alone was too small). The error is measured in
//! the weighted RMS norm with
//! `atol·scale_i + rtol·max(|y|, |y₁|)`; steps adapt with
//! `h ← h·clamp(0.9·err^{−1/(q̂+1)}, 0.2, 5)`, q̂ the embedded order (growth below 30 %
//! is not taken, so that the LU can be reused), and never above [`Dirk::h_max`] (the
//! stand-alone run's bound, half its shortest valve event: a step at rest otherwise grew
//! over a whole event unseen).
//!
//! **Dense output** ([`Dirk::advance_dense`], [`DenseStep`]): between the ends of an
//! accepted step the state is the cubic Hermite interpolant of `y₀, f(t₀, y₀), y₁,
//! f(t₁, y₁)`. Both methods are stiffly accurate (`y₁` is the last stage, `c = 1`), so
//! `f(t₁, y₁)` is the last stage's `K` and the next step's `f(t₀)`: the output costs
//! one right-hand side per call. Its error `h⁴·max|y⁽⁴⁾|/384` is of higher order than
//! the steps' own local error; a test holds it within a few times the tolerance.
//!
//! Why hand-written rather than a crate: the coupled model advances the hydraulics over
//! one mechanical step at a time with θ and θ' frozen, thousands of times per simulated
//! second; the solver must restart cheaply on every call, keep its step-size estimate
//! and Jacobian between calls and return its statistics. diffsol (BDF/SDIRK) was
//! evaluated: its problem builder and solver state are made for one long solve. A
//! one-step method restarts for free; vvl's BDF keeps its history from call to call
//! (θ, θ' are then an input sampled once per call) and restarts only at a valve command.

use nalgebra::{DMatrix, DVector};

use super::bdf::{self, History};
use super::dense_lu::DenseLu;
use super::ode::{
    DenseStep, Extrema, IntegratorError, KeptJacobian, OdeSystem, Stats, absolute_tolerances,
    add_scaled, next_step,
};

/// The DIRK method.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Kennedy & Carpenter ESDIRK3(2)4L\[2\]SA.
    Esdirk3,
    /// Alexander's SDIRK2.
    Sdirk2,
    /// Variable-order (1–5) BDF in the NDF form of Shampine & Reichelt (`ode15s`, scipy's
    /// `BDF`; the module `hydraulics::bdf`, docs/model.md).
    Bdf,
}

impl Method {
    /// Human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Esdirk3 => "ESDIRK3(2)4L[2]SA (Kennedy & Carpenter), L-stable",
            Method::Sdirk2 => "SDIRK2 (Alexander), L-stable",
            Method::Bdf => "BDF/NDF orders 1-5 (Shampine & Reichelt), variable order",
        }
    }

    /// The Butcher tableau of a DIRK method; `None` for BDF (a multistep method).
    fn tableau(self) -> Option<&'static Tableau> {
        match self {
            Method::Esdirk3 => Some(&ESDIRK3),
            Method::Sdirk2 => Some(&SDIRK2),
            Method::Bdf => None,
        }
    }
}

/// A DIRK Butcher tableau with an embedded method.
struct Tableau {
    /// Lower triangle, diagonal γ (row i has i + 1 entries).
    a: &'static [&'static [f64]],
    b: &'static [f64],
    b_hat: &'static [f64],
    c: &'static [f64],
    gamma: f64,
    /// The first stage is explicit (`a_00 = 0`).
    explicit_first: bool,
    /// Order of the embedded method q̂.
    embedded_order: i32,
    /// How the error estimate is taken from `raw = h Σ (b_i − b̂_i) K_i` (module docs).
    error_estimate: ErrorEstimate,
    /// Newton's convergence tolerance (see [`SDIRK2_NEWTON_TOLERANCE`]).
    newton_tolerance: f64,
}

/// How a DIRK method's error estimate is taken from its embedded method's `raw`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ErrorEstimate {
    /// `M⁻¹·raw`, `M = I − hγJ` (Hairer & Wanner, *Solving ODEs II*, §IV.8): for an
    /// embedded method whose stability function is unbounded at infinity, whose raw
    /// estimate of a stiff component is `O(|R̂(∞)|·y)` whatever the step. SDIRK2's
    /// `ŷ = y + hK₁` has `R̂(∞) = 1 − 1/γ = −2.41`.
    Filtered,
    /// The larger of `‖raw‖` and `‖M⁻¹·raw‖`, for an embedded method that is bounded at
    /// infinity: ESDIRK3's, made nearly L-stable by Kennedy & Carpenter (`R̂(∞) =
    /// −0.075`; both held by a test). Filtered alone, the estimate came out too small
    /// where the rotor is coupled to the stiff pressures; raw alone, it let a step at
    /// rtol 1e-3 run over the check valve's closing. Table scene, 1 s, largest swing
    /// error against scipy Radau at rtol 1e-9, rtol 1e-3 … 1e-7: filtered 6.0e-2°,
    /// 3.1e-2°, 2.0e-2°, 1.5e-3°, 3.1e-4°; raw 20° (the switch 0.1 s early), 3.7e-3°,
    /// 1.5e-3°, 1.2e-4°, 1.5e-4°; the larger 6.4e-2°, 1.7e-2°, 2.2e-3°, 1.2e-4°, 1.3e-5°
    /// (steps +46 %, +19 %, +7 %, +5 %, +2 % on the filtered).
    Larger,
}

const G2: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
static SDIRK2: Tableau = Tableau {
    a: &[&[G2], &[1.0 - G2, G2]],
    b: &[1.0 - G2, G2],
    b_hat: &[1.0, 0.0],
    c: &[G2, 1.0],
    gamma: G2,
    explicit_first: false,
    embedded_order: 1,
    error_estimate: ErrorEstimate::Filtered,
    newton_tolerance: SDIRK2_NEWTON_TOLERANCE,
};

const G3: f64 = 1767732205903.0 / 4055673282236.0;
static ESDIRK3: Tableau = Tableau {
    a: &[
        &[0.0],
        &[G3, G3],
        &[
            2746238789719.0 / 10658868560708.0,
            -640167445237.0 / 6845629431997.0,
            G3,
        ],
        &[
            1471266399579.0 / 7840856788654.0,
            -4482444167858.0 / 7529755066697.0,
            11266239266428.0 / 11593286722821.0,
            G3,
        ],
    ],
    b: &[
        1471266399579.0 / 7840856788654.0,
        -4482444167858.0 / 7529755066697.0,
        11266239266428.0 / 11593286722821.0,
        G3,
    ],
    b_hat: &[
        2756255671327.0 / 12835298489170.0,
        -10771552573575.0 / 22201958757719.0,
        9247589265047.0 / 10645013368117.0,
        2193209047091.0 / 5459859503100.0,
    ],
    c: &[0.0, 2.0 * G3, 3.0 / 5.0, 1.0],
    gamma: G3,
    explicit_first: true,
    embedded_order: 2,
    error_estimate: ErrorEstimate::Larger,
    newton_tolerance: ESDIRK3_NEWTON_TOLERANCE,
};

/// Tolerances and limits (defaults in each field's doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dirk {
    /// Method. Default ESDIRK3.
    pub method: Method,
    /// Relative tolerance. Default 1e-6.
    pub rtol: f64,
    /// Absolute tolerance (in the state's units). Default 1e-6.
    pub atol: f64,
    /// Smallest step before giving up (s). Default 1e-14.
    pub h_min: f64,
    /// Longest step (s). Default unbounded. Error control only sees the forcing where
    /// a step's stages sample it: a forcing pulse shorter than the step, on a state at
    /// rest, can be stepped over unseen (the stand-alone run bounds the step by its
    /// table load's valve events, `TableLoad::longest_step`).
    pub h_max: f64,
    /// Newton iterations per stage before the step is retried smaller. Default 8.
    pub max_newton: usize,
}

impl Default for Dirk {
    fn default() -> Self {
        Self {
            method: Method::Esdirk3,
            rtol: 1e-6,
            atol: 1e-6,
            h_min: 1e-14,
            h_max: f64::INFINITY,
            max_newton: 8,
        }
    }
}

impl Workspace {
    /// A workspace for systems of dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            jac: KeptJacobian::new(n),
            lu_step: None,
            lu: None,
            j_fresh: false,
            ks: (0..4).map(|_| DVector::zeros(n)).collect(),
            z: DVector::zeros(n),
            f: DVector::zeros(n),
            base: DVector::zeros(n),
            g: DVector::zeros(n),
            y1: DVector::zeros(n),
            raw: DVector::zeros(n),
            err: DVector::zeros(n),
            tol: vec![0.0; n],
            y0: DVector::zeros(n),
            f0: DVector::zeros(n),
            eta: 1.0,
            last_k: None,
            bdf: History::new(n),
            extrema: None,
        }
    }

    /// Watches the state components `indices` from now on: their largest and smallest
    /// value at the end of every accepted step, and in `y` itself (the state at `t` the
    /// next advance starts from), are in [`Self::extrema`], each maximum timed from the
    /// component's last value at or below `floor` ([`Extrema`]).
    pub fn watch(&mut self, indices: Vec<usize>, floor: f64, t: f64, y: &DVector<f64>) {
        let mut x = Extrema::new(indices, floor);
        x.observe(t, y.as_slice());
        self.extrema = Some(x);
    }

    /// The extremes of the watched components so far ([`Self::watch`]).
    pub fn extrema(&self) -> Option<&Extrema> {
        self.extrema.as_ref()
    }

    /// The Jacobian of the last step if it is still valid (it may be a few steps old:
    /// it is kept while Newton converges), and its generation (incremented at each new
    /// evaluation: a cache of anything derived from it is valid while it is unchanged).
    pub fn jacobian(&self) -> Option<(&DMatrix<f64>, u64)> {
        self.jac.valid.then_some((&self.jac.j, self.jac.generation))
    }

    /// Forgets the Jacobian (call after the system changed discontinuously, e.g. a new
    /// valve command): the next step evaluates a new one, and BDF restarts at order 1.
    pub fn invalidate(&mut self) {
        self.jac.valid = false;
        self.lu_step = None;
        self.bdf.reset();
    }
}

/// Newton iterations per stage beyond which the Jacobian is refreshed for the next step.
const SLOW_NEWTON: u64 = 3;

/// Newton converges when its estimated remaining error `η·‖ΔZ‖` (weighted RMS) is below
/// the method's tolerance (a fraction of the error tolerance, Hairer & Wanner's κ·tol
/// with κ in 0.01–0.1), see [`Tableau::newton_tolerance`]. SDIRK2: 1e-2 — measured on the
/// reference schedule with the table load, 9 % fewer right-hand sides than 1e-3 and the
/// swing within 0.0008° of the run at rtol 1e-5 (1e-3: 0.0016°); 3e-2 saved 19 % but
/// moved the swing by 0.93° at one moment (the convergence test allows 0.53°). ESDIRK3 keeps 1e-3: its explicit
/// first stage evaluates `f` at the last stage's Newton iterate, where a loose iterate's
/// residual comes back multiplied by the circuit's stiffness (at 3e-2 the table scene at
/// rtol 1e-3 rejected 182 000 steps in one simulated second, at 1e-3: 1 330).
const SDIRK2_NEWTON_TOLERANCE: f64 = 1e-2;
/// ESDIRK3's (see [`SDIRK2_NEWTON_TOLERANCE`]).
const ESDIRK3_NEWTON_TOLERANCE: f64 = 1e-3;

/// Smallest `η` carried to the next stage's first iteration, so that one lucky
/// contraction does not let every later first iteration pass untested.
const ETA_MIN: f64 = 0.05;

/// Safety factor of the step-size controller `h ← h·SAFETY·err^{−1/(q̂+1)}`.
const SAFETY: f64 = 0.9;
/// Smallest factor the controller shrinks a step by after an accepted or rejected step.
const MIN_FACTOR: f64 = 0.2;
/// Largest factor it grows a step by (also taken when the error estimate is zero).
const MAX_FACTOR: f64 = 5.0;
/// Largest factor after a rejected step (a rejected step always shrinks).
const MAX_FACTOR_REJECTED: f64 = 0.9;
/// Growth below this factor is not taken, so that the LU of `I − hγJ` can be reused.
const MIN_GROWTH: f64 = 1.3;
/// Step factor after a Newton failure with a fresh Jacobian.
const NEWTON_FAILURE_FACTOR: f64 = 0.25;

/// Work space reused between steps and calls: the Jacobian and the LU of
/// `I − hγJ` are kept while the Newton iterations converge (a stale Jacobian only slows
/// Newton; it does not change the solution). A Newton failure with a stale Jacobian
/// retries the same step with a fresh one.
#[derive(Clone)]
pub struct Workspace {
    jac: KeptJacobian,
    /// The step `h` of the LU of `I − hγJ` in `lu`; `None` when there is no valid one.
    lu_step: Option<f64>,
    /// That LU (its buffers kept for the next factorisation while `lu_step` is `None`).
    lu: Option<DenseLu>,
    j_fresh: bool,
    ks: Vec<DVector<f64>>,
    z: DVector<f64>,
    f: DVector<f64>,
    /// Scratch vectors of a step (stage base, Newton residual, new state, raw and
    /// filtered error, absolute tolerances): a step allocates nothing.
    base: DVector<f64>,
    g: DVector<f64>,
    y1: DVector<f64>,
    raw: DVector<f64>,
    err: DVector<f64>,
    tol: Vec<f64>,
    /// The dense output's state and derivative at the step's start ([`DenseStep`]).
    y0: DVector<f64>,
    f0: DVector<f64>,
    /// Newton's last estimated `η = θ/(1 − θ)` (contraction θ), for the first
    /// iteration's convergence test of the next stage.
    eta: f64,
    /// f at the state the next step starts from (the last accepted step's last stage),
    /// the first stage's predictor `Z = y + hγ f(y)`; None before a first step.
    last_k: Option<DVector<f64>>,
    /// BDF's history ([`super::bdf`]).
    bdf: History,
    /// The watched components' extremes over the accepted steps ([`Self::watch`]).
    extrema: Option<Extrema>,
}

impl Dirk {
    /// The tolerances and limits BDF takes from these settings.
    fn bdf_settings(&self) -> bdf::Settings {
        bdf::Settings {
            rtol: self.rtol,
            atol: self.atol,
            h_min: self.h_min,
            h_max: self.h_max,
        }
    }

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
        if self.method == Method::Bdf {
            return bdf::first_step(&self.bdf_settings(), sys, t, y, h, stats);
        }
        let n = sys.dim();
        let mut w = Workspace::new(n);
        let err = self.step_with(sys, t, y, h, stats, &mut w)?;
        Some((w.y1, err))
    }

    /// One step of size `h` into `w.y1`; returns the error norm, or `None` when a Newton
    /// solve failed. Allocates nothing but a new LU when `h` or the Jacobian changed.
    fn step_with<S: OdeSystem>(
        &self,
        sys: &S,
        t: f64,
        y: &DVector<f64>,
        h: f64,
        stats: &mut Stats,
        w: &mut Workspace,
    ) -> Option<f64> {
        let tab = self.method.tableau()?;
        let n = sys.dim();
        let hg = h * tab.gamma;
        if !w.jac.valid {
            w.jac.refresh(sys, t, y, stats);
            w.j_fresh = true;
            w.lu_step = None;
        }
        if w.lu_step != Some(h) {
            match &mut w.lu {
                Some(lu) => lu.reshift(1.0, -hg, &w.jac.j),
                None => w.lu = Some(DenseLu::shifted(1.0, -hg, &w.jac.j)),
            }
            w.lu_step = Some(h);
            stats.lu_decompositions += 1;
        }
        let lu = w.lu.take()?;
        absolute_tolerances(sys, self.atol, &mut w.tol);
        let stages = tab.b.len();
        while w.ks.len() < stages {
            w.ks.push(DVector::zeros(n));
        }
        let Workspace {
            ks,
            z,
            f,
            base,
            g,
            y1,
            raw,
            err,
            tol,
            eta: eta_last,
            last_k,
            ..
        } = w;
        let mut ok = true;
        for i in 0..stages {
            let ts = t + tab.c[i] * h;
            if i == 0 && tab.explicit_first {
                sys.rhs(ts, y, &mut ks[0]);
                stats.rhs_evals += 1;
                continue;
            }
            // base_i = y + h Σ_{j<i} a_ij K_j; predictor Z = base + hγ K_{i−1}, with the
            // last accepted step's last K for the first stage.
            base.copy_from(y);
            for (j, k) in ks.iter().enumerate().take(i) {
                add_scaled(base, h * tab.a[i][j], k);
            }
            z.copy_from(base);
            if i > 0 {
                add_scaled(z, hg, &ks[i - 1]);
            } else if let Some(f0) = last_k.as_ref() {
                add_scaled(z, hg, f0);
            }
            let mut converged = false;
            let mut previous: Option<f64> = None;
            for _ in 0..self.max_newton {
                sys.rhs(ts, z, f);
                stats.rhs_evals += 1;
                stats.newton_iterations += 1;
                // G(Z) = Z − base − hγ f(Z);  M ΔZ = −G. (Slices, not the vectors'
                // own iterators or indices: nalgebra's element iterator is strided and
                // its index checked, and neither vectorises.)
                let (base_s, f_s) = (base.as_slice(), f.as_slice());
                for (((g, &b), &z), &f) in g
                    .as_mut_slice()
                    .iter_mut()
                    .zip(base_s)
                    .zip(z.as_slice())
                    .zip(f_s)
                {
                    *g = (b - z) + f * hg;
                }
                if !lu.solve_mut(g) {
                    break;
                }
                // Z += ΔZ, and ΔZ's norm with the scales about the new Z.
                let mut sum = 0.0;
                for ((z, &g), &tol) in z.as_mut_slice().iter_mut().zip(g.as_slice()).zip(&*tol) {
                    *z += g;
                    sum += (g / (tol + self.rtol * z.abs())).powi(2);
                }
                let norm = sum / n as f64;
                if !norm.is_finite() {
                    break;
                }
                // Hairer & Wanner's test: with the contraction θ = ‖ΔZ_k‖/‖ΔZ_{k−1}‖,
                // the error left after this iteration is about η·‖ΔZ_k‖, η = θ/(1 − θ);
                // before a second iteration η is the last stage's (kept in `w.eta`).
                let d = norm.sqrt();
                let eta = match previous {
                    Some(p) if p > 0.0 => {
                        let theta = d / p;
                        if theta >= 1.0 {
                            break; // diverging: a smaller step or a fresh Jacobian
                        }
                        theta / (1.0 - theta)
                    }
                    _ => *eta_last,
                };
                if eta * d < tab.newton_tolerance {
                    converged = true;
                    if previous.is_some() {
                        *eta_last = eta.max(ETA_MIN);
                    }
                    break;
                }
                previous = Some(d);
            }
            if !converged {
                ok = false;
                break;
            }
            // K_i = (Z_i − base_i)/(hγ): f at the converged stage without another call.
            for ((k, &z), &b) in ks[i]
                .as_mut_slice()
                .iter_mut()
                .zip(z.as_slice())
                .zip(base.as_slice())
            {
                *k = (z - b) / hg;
            }
        }
        let result = if ok {
            y1.copy_from(y);
            raw.fill(0.0);
            for (i, k) in ks.iter().enumerate().take(stages) {
                add_scaled(y1, h * tab.b[i], k);
                add_scaled(raw, h * (tab.b[i] - tab.b_hat[i]), k);
            }
            err.copy_from(raw);
            if !lu.solve_mut(err) {
                err.copy_from(raw);
            }
            let norm_of = |e: &DVector<f64>| {
                let sum: f64 = e
                    .as_slice()
                    .iter()
                    .zip(&*tol)
                    .zip(y.as_slice().iter().zip(y1.as_slice()))
                    .map(|((e, tol), (y, y1))| {
                        (e / (tol + self.rtol * y.abs().max(y1.abs()))).powi(2)
                    })
                    .sum();
                (sum / n as f64).sqrt()
            };
            let norm = match tab.error_estimate {
                ErrorEstimate::Filtered => norm_of(err),
                ErrorEstimate::Larger => norm_of(err).max(norm_of(raw)),
            };
            Some(norm)
        } else {
            stats.newton_failures += 1;
            None
        };
        w.lu = Some(lu);
        w.j_fresh = false;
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
        let mut w = Workspace::new(sys.dim());
        self.advance_with(sys, t0, y, t_end, h, stats, &mut w)
    }

    /// [`Dirk::advance`] keeping the Jacobian in `w` between calls.
    #[allow(clippy::too_many_arguments)]
    pub fn advance_with<S: OdeSystem>(
        &self,
        sys: &S,
        t0: f64,
        y: &mut DVector<f64>,
        t_end: f64,
        h: &mut f64,
        stats: &mut Stats,
        w: &mut Workspace,
    ) -> Result<(), IntegratorError> {
        self.advance_observed(sys, t0, y, t_end, h, stats, w, None)
            .map(|_| ())
    }

    /// [`Dirk::advance_with`] that hands every accepted step to `observe` as a
    /// [`DenseStep`] (its cubic Hermite interpolant, module docs), so that a caller can
    /// take its output between the integrator's own steps instead of stopping at each
    /// output time. `observe` returns false to stop the advance after that step (then
    /// `y` is the state at the step's end, `Ok(false)` is returned). One extra
    /// right-hand side, `f(t₀, y)`, per call.
    #[allow(clippy::too_many_arguments)]
    pub fn advance_dense<S: OdeSystem>(
        &self,
        sys: &S,
        t0: f64,
        y: &mut DVector<f64>,
        t_end: f64,
        h: &mut f64,
        stats: &mut Stats,
        w: &mut Workspace,
        observe: &mut dyn FnMut(&DenseStep<'_>) -> bool,
    ) -> Result<bool, IntegratorError> {
        self.advance_observed(sys, t0, y, t_end, h, stats, w, Some(observe))
    }

    #[allow(clippy::too_many_arguments)]
    fn advance_observed<S: OdeSystem>(
        &self,
        sys: &S,
        t0: f64,
        y: &mut DVector<f64>,
        t_end: f64,
        h: &mut f64,
        stats: &mut Stats,
        w: &mut Workspace,
        mut observe: Option<&mut dyn FnMut(&DenseStep<'_>) -> bool>,
    ) -> Result<bool, IntegratorError> {
        let Some(tab) = self.method.tableau() else {
            let Workspace {
                jac,
                bdf: history,
                extrema,
                ..
            } = w;
            return bdf::advance(
                &self.bdf_settings(),
                sys,
                (t0, t_end),
                y,
                h,
                stats,
                jac,
                history,
                extrema.as_mut(),
                observe,
            );
        };
        let mut t = t0;
        let expo = -1.0 / f64::from(tab.embedded_order + 1);
        let span = t_end - t0;
        if span <= 0.0 {
            return Ok(true);
        }
        if observe.is_some() {
            // f at the first step's start; later steps start where the last one ended,
            // whose last stage derivative is f there (stiffly accurate).
            sys.rhs(t0, y, &mut w.f0);
            stats.rhs_evals += 1;
        }
        let mut hh = h.max(self.h_min).min(span);
        while t < t_end {
            // Equal steps no longer than hh (nor h_max), on the LU's step where that is
            // a rounding error away.
            hh = hh.min(self.h_max);
            let (step, last) = next_step(t_end - t, hh, w.lu_step);
            let stale = !w.j_fresh && w.jac.valid;
            let iterations = stats.newton_iterations;
            let result = self.step_with(sys, t, y, step, stats, w);
            if stats.newton_iterations - iterations > 2 * SLOW_NEWTON {
                // Newton slowed down: refresh the Jacobian for the next step.
                w.invalidate();
            }
            match result {
                Some(err) if err <= 1.0 => {
                    if let Some(index) = w.y1.iter().position(|v| !v.is_finite()) {
                        return Err(IntegratorError::NonFinite { t: t + step, index });
                    }
                    let t_start = t;
                    if observe.is_some() {
                        w.y0.copy_from(y);
                    }
                    y.copy_from(&w.y1);
                    let k_last = &w.ks[tab.b.len() - 1];
                    match w.last_k.as_mut() {
                        Some(f) => f.copy_from(k_last),
                        None => w.last_k = Some(k_last.clone()),
                    }
                    t = if last { t_end } else { t + step };
                    if let Some(x) = w.extrema.as_mut() {
                        x.observe(t, y.as_slice());
                    }
                    stats.steps += 1;
                    let fac = if err > 0.0 {
                        (SAFETY * err.powf(expo)).clamp(MIN_FACTOR, MAX_FACTOR)
                    } else {
                        MAX_FACTOR
                    };
                    // Keep h (and so the LU of I − hγJ) unless the change is worth a
                    // new factorisation.
                    let fac = if (1.0..MIN_GROWTH).contains(&fac) {
                        1.0
                    } else {
                        fac
                    };
                    if !last || fac < 1.0 {
                        hh = step * fac;
                    }
                    if let Some(obs) = observe.as_mut() {
                        let f1 = &w.ks[tab.b.len() - 1];
                        let go_on = obs(&DenseStep {
                            t0: t_start,
                            t1: t,
                            y0: &w.y0,
                            f0: &w.f0,
                            y1: y,
                            f1,
                        });
                        w.f0.copy_from(f1);
                        if !go_on {
                            *h = hh;
                            return Ok(false);
                        }
                    }
                }
                Some(err) => {
                    stats.rejected += 1;
                    hh = step * (SAFETY * err.powf(expo)).clamp(MIN_FACTOR, MAX_FACTOR_REJECTED);
                }
                None if stale => {
                    // Retry the same step with a fresh Jacobian.
                    w.invalidate();
                }
                None => {
                    stats.rejected += 1;
                    w.invalidate();
                    hh = step * NEWTON_FAILURE_FACTOR;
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
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::super::ode::problems::{Osc, Pr};
    use super::*;

    fn method(m: Method) -> Dirk {
        Dirk {
            method: m,
            ..Dirk::default()
        }
    }

    fn observed_orders(errs: &[f64]) -> Vec<f64> {
        errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
    }

    #[test]
    fn both_methods_are_stiffly_accurate() {
        // The dense output takes f(t₁, y₁) from the last stage: y₁ must be that stage.
        for m in [Method::Sdirk2, Method::Esdirk3] {
            let tab = m.tableau().expect("a DIRK method");
            assert_eq!(tab.c.last(), Some(&1.0), "{m:?}");
            assert_eq!(tab.a.last().copied(), Some(tab.b), "{m:?}");
        }
    }

    /// `R(z) = 1 + z·bᵀ(I − zA)⁻¹·1` of the tableau's `A` with the weights `b`, by forward
    /// substitution (A is lower triangular).
    fn stability(tab: &Tableau, b: &[f64], z: f64) -> f64 {
        let mut x: Vec<f64> = Vec::new();
        for (i, row) in tab.a.iter().enumerate() {
            let sum: f64 = (0..i).map(|j| row[j] * x[j]).sum();
            x.push((1.0 + z * sum) / (1.0 - z * row[i]));
        }
        1.0 + z * b.iter().zip(&x).map(|(b, x)| b * x).sum::<f64>()
    }

    #[test]
    fn the_error_is_filtered_alone_where_the_embedded_method_is_unbounded_at_infinity() {
        // Both main methods are L-stable: R(∞) = 0.
        // SDIRK2's embedded ŷ = y + hK₁: R̂(∞) = 1 − 1/γ = −2.414, an unbounded estimate
        // of stiff components unless filtered; ESDIRK3's embedded method: −0.075.
        let z = -1e8;
        for (m, r_hat_inf) in [(Method::Sdirk2, 1.0 - 1.0 / G2), (Method::Esdirk3, -0.075)] {
            let tab = m.tableau().expect("a DIRK method");
            let r = stability(tab, tab.b, z);
            let r_hat = stability(tab, tab.b_hat, z);
            assert!(r.abs() < 1e-6, "{m:?}: R(∞) = {r}");
            assert!((r_hat - r_hat_inf).abs() < 1e-3, "{m:?}: R̂(∞) = {r_hat}");
            let filtered_only = tab.error_estimate == ErrorEstimate::Filtered;
            assert_eq!(filtered_only, r_hat.abs() >= 1.0, "{m:?}: R̂(∞) = {r_hat}");
            // And at z = −1 both are the decay e⁻¹ to their orders.
            let e = (-1.0f64).exp();
            assert!((stability(tab, tab.b, -1.0) - e).abs() < 0.02, "{m:?}");
        }
    }

    /// The harmonic oscillator from (1, 0) to t = 10 in one dense advance of `s`: whether
    /// it reached the end, the end state, the counters.
    fn dense_oscillator(
        s: &Dirk,
        observe: &mut dyn FnMut(&DenseStep<'_>) -> bool,
    ) -> (bool, DVector<f64>, Stats) {
        let mut y = DVector::from_vec(vec![1.0, 0.0]);
        let (mut h, mut st, mut w) = (1e-3, Stats::default(), Workspace::new(2));
        let done = s
            .advance_dense(&Osc, 0.0, &mut y, 10.0, &mut h, &mut st, &mut w, observe)
            .unwrap();
        (done, y, st)
    }

    #[test]
    fn the_watch_takes_the_extremes_of_every_step_and_changes_no_step() {
        // The oscillator (cos t, −sin t) over 10 s swings through ±1 in both components;
        // the extremes at the steps' ends are within the steps' spacing and the error
        // of ±1 — some step end lies within h/2 of each extreme, where 1 − cos(h/2) ≤
        // h²/8 for the longest step h (from the dense advance, which takes the same
        // steps) — and the watched run ends bit for bit where the unwatched one does.
        for m in [Method::Sdirk2, Method::Esdirk3, Method::Bdf] {
            let s = Dirk {
                rtol: 1e-6,
                atol: 1e-6,
                ..method(m)
            };
            let run = |watch: bool| {
                let mut y = DVector::from_vec(vec![1.0, 0.0]);
                let (mut h, mut st, mut w) = (1e-3, Stats::default(), Workspace::new(2));
                if watch {
                    w.watch(vec![0, 1], f64::NEG_INFINITY, 0.0, &y);
                }
                s.advance_with(&Osc, 0.0, &mut y, 10.0, &mut h, &mut st, &mut w)
                    .unwrap();
                (y, st, w.extrema().cloned())
            };
            let (y_plain, st_plain, none) = run(false);
            let (y, st, x) = run(true);
            assert!(none.is_none());
            assert_eq!(y, y_plain, "{m:?}: the same end state");
            assert_eq!(st.steps, st_plain.steps, "{m:?}: the same steps");
            let x = x.expect("watched");
            // The initial state is in: y₀ starts at its maximum, 1.
            assert_eq!(x.max[0], 1.0, "{m:?}");
            let mut longest: f64 = 0.0;
            let (_, _, st_dense) = dense_oscillator(&s, &mut |step| {
                longest = longest.max(step.t1 - step.t0);
                true
            });
            assert_eq!(st_dense.steps, st.steps, "{m:?}: the dense advance's steps");
            let bound = longest * longest / 8.0 + 1e-4;
            assert!(bound < 2e-3, "{m:?}: a longest step of {longest} s");
            for (k, (hi, lo)) in x.max.iter().zip(&x.min).enumerate() {
                assert!(
                    (hi - 1.0).abs() < bound,
                    "{m:?}: max of y{k} = {hi}, bound {bound}"
                );
                assert!(
                    (lo + 1.0).abs() < bound,
                    "{m:?}: min of y{k} = {lo}, bound {bound}"
                );
            }
        }
    }

    #[test]
    fn the_dense_advance_takes_the_same_steps_and_interpolates_to_the_tolerance() {
        // The dense advance ends bit for bit where advance_with does (the observer
        // changes no step), its steps join end to end, and the interpolant between them
        // is within a few times the tolerance of the exact (cos t, −sin t), as the
        // steps' ends are.
        for m in [Method::Sdirk2, Method::Esdirk3] {
            let s = Dirk {
                rtol: 1e-5,
                atol: 1e-5,
                ..method(m)
            };
            let mut y_a = DVector::from_vec(vec![1.0, 0.0]);
            let (mut h_a, mut st_a) = (1e-3, Stats::default());
            s.advance(&Osc, 0.0, &mut y_a, 10.0, &mut h_a, &mut st_a)
                .unwrap();
            let (mut t_last, mut steps) = (0.0, 0u64);
            let (mut worst_mid, mut worst_end): (f64, f64) = (0.0, 0.0);
            let mut out = DVector::zeros(2);
            let (done, y, st) = dense_oscillator(&s, &mut |d: &DenseStep<'_>| {
                assert_eq!(d.t0, t_last, "{m:?}: the steps join");
                t_last = d.t1;
                steps += 1;
                for f in [0.25, 0.5, 0.75] {
                    let t = d.t0 + f * (d.t1 - d.t0);
                    d.at(t, &mut out);
                    worst_mid =
                        worst_mid.max((out[0] - t.cos()).abs().max((out[1] + t.sin()).abs()));
                }
                d.at(d.t1, &mut out);
                assert_eq!(&out, d.y1, "{m:?}: exact at the step's end");
                worst_end = worst_end.max((out[0] - d.t1.cos()).abs());
                true
            });
            assert!(done);
            assert_eq!(y, y_a, "{m:?}: the same end state");
            assert_eq!(steps, st_a.steps, "{m:?}");
            assert_eq!(st.rhs_evals, st_a.rhs_evals + 1, "{m:?}: one f(t₀) more");
            assert!(
                worst_mid < 3.0 * worst_end.max(1e-5),
                "{m:?}: interpolant {worst_mid:e} against the steps' ends {worst_end:e}"
            );
        }
    }

    #[test]
    fn the_dense_advance_stops_when_asked() {
        let mut seen = 0;
        let (done, _, st) = dense_oscillator(&method(Method::Sdirk2), &mut |_| {
            seen += 1;
            seen < 3
        });
        assert!(!done);
        assert_eq!((seen, st.steps), (3, 3));
    }

    #[test]
    fn design_order_on_fixed_steps() {
        // BDF's `step` is its first step from a fresh history: order 1 (`bdf::first_step`).
        for (m, p) in [
            (Method::Sdirk2, 2.0),
            (Method::Esdirk3, 3.0),
            (Method::Bdf, 1.0),
        ] {
            let s = method(m);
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
            for order in observed_orders(&errs) {
                assert!(
                    (order - p).abs() < 0.15,
                    "{m:?}: observed order {order} ({errs:?})"
                );
            }
        }
    }

    #[test]
    fn order_on_a_stiff_problem() {
        // Prothero–Robinson with λ = −1e6 on fixed steps 1e-2 … 1.25e-3 (|hλ| ≫ 1).
        // A stiffly accurate method of stage order q has the global error
        // O(h^{q+1}/(h|λ|)) = O(h^q/|λ|) here (Hairer & Wanner II, §IV.15, order
        // reduction): order q in h (SDIRK2: q = 1, ESDIRK3: q = 2), divided by |λ|,
        // far below the non-stiff error.
        for (m, q) in [(Method::Sdirk2, 1.0), (Method::Esdirk3, 2.0)] {
            let s = method(m);
            let mut errs = Vec::new();
            let mut hs = Vec::new();
            for k in 0..4 {
                let n = 100 * (1 << k);
                let h = 1.0 / n as f64;
                let mut y = DVector::from_vec(vec![0.0]);
                let mut st = Stats::default();
                for i in 0..n {
                    y = s.step(&Pr(-1e6), i as f64 * h, &y, h, &mut st).unwrap().0;
                }
                errs.push((y[0] - 1f64.sin()).abs());
                hs.push(h);
            }
            for order in observed_orders(&errs) {
                assert!(
                    (order - q).abs() < 0.2,
                    "{m:?}: observed order {order} ({errs:?})"
                );
            }
            for (e, h) in errs.iter().zip(&hs) {
                assert!(*e <= h.powf(q) / 1e6, "{m:?}: {e} at h = {h}");
            }
        }
    }

    #[test]
    fn l_stable_on_a_very_stiff_problem() {
        for m in [Method::Sdirk2, Method::Esdirk3] {
            l_stable(m);
        }
    }

    fn l_stable(m: Method) {
        // λ = −1e9: the steps follow the smooth solution, not 1/|λ|.
        let s = Dirk {
            method: m,
            rtol: 1e-8,
            atol: 1e-10,
            ..Dirk::default()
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
        for m in [Method::Sdirk2, Method::Esdirk3] {
            tolerance(m);
        }
    }

    fn tolerance(m: Method) {
        let mut last = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8] {
            let s = Dirk {
                method: m,
                rtol,
                atol: rtol,
                ..Dirk::default()
            };
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut h = 1e-2;
            let mut st = Stats::default();
            s.advance(&Osc, 0.0, &mut y, 5.0, &mut h, &mut st).unwrap();
            let e = ((y[0] - 5f64.cos()).powi(2) + (y[1] + 5f64.sin()).powi(2)).sqrt();
            assert!(e < last / 10.0, "{m:?} rtol {rtol}: {e} vs {last}");
            last = e;
        }
    }
}
