//! What the integrators share ([`super::Dirk`]'s DIRK methods and [`super::bdf`]'s BDF):
//! the ODE interface ([`OdeSystem`]) with a forward-difference Jacobian
//! ([`difference_jacobian`]), the Jacobian kept between steps ([`KeptJacobian`]), the
//! work counters ([`Stats`]), why an advance stops ([`IntegratorError`]), and an accepted
//! step for the dense output ([`DenseStep`], a cubic Hermite interpolant
//! `y(s) = (2s³ − 3s² + 1)·y₀ + (s³ − 2s² + s)·h·f₀ + (3s² − 2s³)·y₁ + (s³ − s²)·h·f₁`).

use nalgebra::{DMatrix, DVector};

/// An ODE `y' = f(t, y)` with its Jacobian.
pub trait OdeSystem {
    /// Dimension of the state.
    fn dim(&self) -> usize;
    /// Right-hand side `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>);
    /// Jacobian `∂f/∂y` into `j` (dim × dim).
    fn jacobian(&self, t: f64, y: &DVector<f64>, j: &mut DMatrix<f64>);
    /// Typical magnitude of component `i`: its absolute tolerance is `atol·scale`.
    /// `f64::INFINITY` leaves a component out of the error norm (quadratures that do not
    /// feed back). Default 1.
    fn tolerance_scale(&self, _i: usize) -> f64 {
        1.0
    }
}

/// The absolute part of the error scale, `atol·scale_i` of each component (an infinite
/// scale stays infinite: a quadrature out of the norm), into `out`.
pub fn absolute_tolerances<S: OdeSystem + ?Sized>(sys: &S, atol: f64, out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..sys.dim()).map(|i| atol * sys.tolerance_scale(i)));
}

/// A forward-difference Jacobian of `sys.rhs` into `j`, with the increment
/// `δ_k = √ε·max(|y_k|, s_k)` scaled by the component's typical magnitude `s_k` (its
/// tolerance scale). Components with an infinite scale are quadratures that nothing
/// depends on: their columns are zero. Costs one right-hand side per other component;
/// `f0` is `rhs(t, y)`, already evaluated.
pub fn difference_jacobian<S: OdeSystem + ?Sized>(
    sys: &S,
    t: f64,
    y: &DVector<f64>,
    f0: &DVector<f64>,
    j: &mut DMatrix<f64>,
) {
    let n = sys.dim();
    let mut yp = y.clone();
    let mut fp = DVector::zeros(n);
    let sqrt_eps = f64::EPSILON.sqrt();
    for k in 0..n {
        let s = sys.tolerance_scale(k);
        if s.is_infinite() {
            // A quadrature: nothing depends on it.
            for i in 0..n {
                j[(i, k)] = 0.0;
            }
            continue;
        }
        let typical = if s.is_finite() { s } else { 1.0 };
        let delta = sqrt_eps * y[k].abs().max(typical);
        yp[k] = y[k] + delta;
        let d = yp[k] - y[k];
        sys.rhs(t, &yp, &mut fp);
        for i in 0..n {
            j[(i, k)] = (fp[i] - f0[i]) / d;
        }
        yp[k] = y[k];
    }
}

/// Relative slack when the rest of an interval is split into equal steps, so that a
/// rest a rounding error above a whole number of steps does not add a tiny one.
const SPLIT_SLACK: f64 = 1e-9;
/// A step within this relative distance of the kept one is taken on the kept one.
const SAME_STEP: f64 = 1e-9;

/// The next step over the `rest` of an interval, which is split into equal steps no
/// longer than `longest` (so that the steps of one call and of the next share one Newton
/// matrix, where a short last step would need two new factorisations per call), taken
/// on `kept` when it is within [`SAME_STEP`] of it: the equal pieces of a rest, and the
/// rests `(t + dt) − t` of the coupled run's calls, are equal in exact arithmetic but not
/// to the bit, and each would cost a new factorisation (measured: 25 446 LU for 57 822
/// SDIRK2 steps of the every-switch contact run, 9 956 with this). Returns the step and
/// whether it is the last (which then ends the interval exactly, whatever its length).
pub(super) fn next_step(rest: f64, longest: f64, kept: Option<f64>) -> (f64, bool) {
    let pieces = (rest / longest * (1.0 - SPLIT_SLACK)).ceil().max(1.0);
    let last = pieces <= 1.0;
    let step = if last { rest } else { rest / pieces };
    match kept {
        Some(k) if (step - k).abs() <= SAME_STEP * k => (k, last),
        _ => (step, last),
    }
}

/// The Jacobian kept between steps and calls (a stale Jacobian only slows Newton; it
/// does not change the solution), with its generation: incremented at each new
/// evaluation, so that a cache of anything derived from it is valid while it is
/// unchanged.
#[derive(Debug, Clone)]
pub struct KeptJacobian {
    pub(super) j: DMatrix<f64>,
    pub(super) valid: bool,
    pub(super) generation: u64,
}

impl KeptJacobian {
    /// No Jacobian yet, for systems of dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            j: DMatrix::zeros(n, n),
            valid: false,
            generation: 0,
        }
    }

    /// Evaluates a new Jacobian at `(t, y)`.
    pub(super) fn refresh<S: OdeSystem>(
        &mut self,
        sys: &S,
        t: f64,
        y: &DVector<f64>,
        stats: &mut Stats,
    ) {
        sys.jacobian(t, y, &mut self.j);
        self.generation += 1;
        stats.jacobian_evals += 1;
        self.valid = true;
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

/// The largest and smallest value of chosen state components at the end of every
/// accepted step ([`super::Workspace::watch`]): the integrator's own resolution, so a
/// pulse shorter than an output step is caught where the output rows would only sample
/// it (the chamber pressures' peaks, [`crate::coupling::RunOutput::chamber_extrema`]).
/// The end of a step, not the interpolant between ends: a peak between two step ends
/// is within the step's error tolerance of the larger end where the steps resolve it.
/// With a floor, each maximum also keeps how long before it the component was last at
/// or below the floor (the chambers: their cavitation band, so that a peak made by a
/// cavity's collapse is told apart).
#[derive(Debug, Clone, PartialEq)]
pub struct Extrema {
    indices: Vec<usize>,
    floor: f64,
    /// Largest value of each watched component (in the order given), −∞ before any.
    pub max: Vec<f64>,
    /// Smallest value of each watched component, +∞ before any.
    pub min: Vec<f64>,
    /// When each component reached its largest value (s).
    pub t_max: Vec<f64>,
    /// How long before its largest value each component was last at or below the floor
    /// (s); +∞ when it had not been.
    pub max_after_floor: Vec<f64>,
    /// When each component was last at or below the floor (s), −∞ before.
    t_floor: Vec<f64>,
}

impl Extrema {
    /// Watches the components `indices`, each maximum timed from the component's last
    /// value at or below `floor` (−∞: no floor).
    pub fn new(indices: Vec<usize>, floor: f64) -> Self {
        let n = indices.len();
        Self {
            indices,
            floor,
            max: vec![f64::NEG_INFINITY; n],
            min: vec![f64::INFINITY; n],
            t_max: vec![f64::NAN; n],
            max_after_floor: vec![f64::INFINITY; n],
            t_floor: vec![f64::NEG_INFINITY; n],
        }
    }

    /// Takes the state `y` at time `t` into the extremes.
    pub fn observe(&mut self, t: f64, y: &[f64]) {
        for (k, &i) in self.indices.iter().enumerate() {
            let v = y[i];
            if v <= self.floor {
                self.t_floor[k] = t;
            }
            if v > self.max[k] {
                self.max[k] = v;
                self.t_max[k] = t;
                self.max_after_floor[k] = t - self.t_floor[k];
            }
            self.min[k] = self.min[k].min(v);
        }
    }
}

/// One accepted step of [`super::Dirk::advance_dense`]: its ends and the state and its
/// derivative there. The DIRK methods are stiffly accurate (`y₁` is the last stage, whose
/// `K` is `f(t₁, y₁)` to Newton's tolerance) and BDF's derivative is its interpolating
/// polynomial's (`f(t₁, y₁)` to the formula's accuracy), so the derivatives cost nothing.
#[derive(Debug, Clone, Copy)]
pub struct DenseStep<'a> {
    /// Start of the step (s).
    pub t0: f64,
    /// End of the step (s).
    pub t1: f64,
    /// State at `t0`.
    pub y0: &'a DVector<f64>,
    /// `f(t0, y0)`.
    pub f0: &'a DVector<f64>,
    /// State at `t1`.
    pub y1: &'a DVector<f64>,
    /// `f(t1, y1)`.
    pub f1: &'a DVector<f64>,
}

impl DenseStep<'_> {
    /// The state at `t` (within the step) into `out`: the cubic Hermite interpolant
    /// `y(s) = (2s³ − 3s² + 1)·y₀ + (s³ − 2s² + s)·h·f₀ + (3s² − 2s³)·y₁ + (s³ − s²)·h·f₁`,
    /// `s = (t − t₀)/h`, third order (its error `h⁴·y⁽⁴⁾/384` at most, below the
    /// methods' local error `O(h³)`); exactly `y₁` at `t₁`.
    pub fn at(&self, t: f64, out: &mut DVector<f64>) {
        let h = self.t1 - self.t0;
        if t >= self.t1 || h <= 0.0 {
            out.copy_from(self.y1);
            return;
        }
        let s = ((t - self.t0) / h).max(0.0);
        let (s2, s3) = (s * s, s * s * s);
        let (a0, b0) = (2.0 * s3 - 3.0 * s2 + 1.0, (s3 - 2.0 * s2 + s) * h);
        let (a1, b1) = (3.0 * s2 - 2.0 * s3, (s3 - s2) * h);
        for k in 0..out.len() {
            out[k] = a0 * self.y0[k] + b0 * self.f0[k] + a1 * self.y1[k] + b1 * self.f1[k];
        }
    }
}

/// `out += a·x` over the vectors' slices (nalgebra's `axpy` and `+=` go through its
/// generic element loops, which cost more than these short vectors' arithmetic; the
/// result is theirs to the bit: `a·x + out`, with `1·x = x` and `−1·x = −x` exact).
pub(super) fn add_scaled(out: &mut DVector<f64>, a: f64, x: &DVector<f64>) {
    for (o, &v) in out.as_mut_slice().iter_mut().zip(x.as_slice()) {
        *o += a * v;
    }
}

/// The integrators' test problems with known solutions.
#[cfg(test)]
pub(super) mod problems {
    use nalgebra::{DMatrix, DVector};

    use super::OdeSystem;

    /// Prothero–Robinson: y' = λ(y − sin t) + cos t, exact y = sin t.
    pub struct Pr(pub f64);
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

    /// The undamped linear oscillator: (cos t, −sin t) from (1, 0).
    pub struct Osc;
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
}

#[cfg(test)]
mod tests {
    use super::Extrema;

    #[test]
    fn a_maximum_is_timed_from_the_last_value_at_or_below_the_floor() {
        // Component 0 dips to the floor at t = 1 and 2 and peaks at 2.5 (0.5 s after its
        // last dip); component 1 never reaches the floor.
        let mut x = Extrema::new(vec![0, 1], 0.0);
        for (t, y0, y1) in [
            (0.0, 1.0, 5.0),
            (1.0, 0.0, 6.0),
            (2.0, -0.5, 4.0),
            (2.5, 3.0, 7.0),
            (3.0, 2.0, 1.0),
        ] {
            x.observe(t, &[y0, y1]);
        }
        assert_eq!((x.max, x.min), (vec![3.0, 7.0], vec![-0.5, 1.0]));
        assert_eq!(x.t_max, vec![2.5, 2.5]);
        assert_eq!(x.max_after_floor, vec![0.5, f64::INFINITY]);
    }
}
