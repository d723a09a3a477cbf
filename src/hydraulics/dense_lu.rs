//! The LU factorisation of the integrator's small dense Newton matrices.
//!
//! `M = I − c·J` (c = hγ for a stage, dt for the coupling's sensitivity) is factorised
//! as `P·M = L·U` by Gaussian elimination with partial pivoting (the largest magnitude
//! in each column below the diagonal is swapped up), `L` unit lower triangular and `U`
//! upper triangular, factorised column by column in one contiguous array (J's own
//! layout, so forming `M` is one scaled copy); `M x = b` is then solved by the row
//! swaps, forward substitution `L y = P b` and back substitution `U x = y`. The same
//! algorithm as nalgebra's `LU`, written for the circuit's 14–18 states: the elimination
//! and both substitutions go by columns — once a pivot or an `x_j` is known, the
//! updates it makes to the later entries are independent of each other and run over a
//! contiguous column, with no dependent sum per row (whose chain of additions, and the
//! division at its end, bounded the earlier row-by-row solve), and the back
//! substitution multiplies by the pivots' reciprocals.
//!
//! **Whole columns.** After the elimination `L`'s columns are kept with zeros on and
//! above the diagonal and `U`'s with zeros on and below it, so that a substitution
//! subtracts `column·x_j` over the same rows at every `j` (`x_i − 0·x_j = x_i`: the
//! result is the triangular solve's to the bit, up to the sign of a zero). Every pass
//! then has the same length, and for the circuit's sizes (`n, m` = 14, 10 in the
//! coupled run; 16, 12 stand-alone; 18, 14 and 16, 12 with the conduits' inertance) a
//! compile-time one: the passes unroll into straight vector code on a copy of `x` on
//! the stack. A solve took 180 → 77 ns at 14 states and 185 → 157 ns at 16 (a
//! micro-benchmark against the version with passes of varying length, alternated), and
//! the coupled run's hydraulics 30 % fewer instructions (docs/performance-log.md). The
//! elimination does the same at those sizes: each later column updated whole with the
//! multipliers' column, zero on and above the diagonal (13 % fewer instructions per
//! factorisation). Tested against nalgebra's on random matrices, for the fixed and the
//! run-time sizes.
//!
//! **Trailing identity block.** The circuit's last states are quadratures (volumes
//! integrated for the bookkeeping) that nothing depends on: their Jacobian columns are
//! zero, so the last `n − m` columns of `M` are `c₀` times identity columns. Partial
//! pivoting never moves such a row up unless one of its entries in the first `m`
//! columns is the largest of its column; while it does not, elimination leaves those
//! columns as they are, and the factorisation and both substitutions only need the first
//! `m` columns and, for the trailing rows, their first `m` entries (with the circuit's 16
//! states and 4 quadratures: 62 % of the elimination's multiply–adds, 75 % of a solve's
//! and 12 divisions instead of 16). [`DenseLu::shifted`] finds `m` from `J`'s zero columns,
//! takes this shortcut and falls back to the full elimination when a trailing row would
//! be a pivot. The result is the full algorithm's to the bit: the skipped operations are
//! additions of `±0` (tested).

use nalgebra::{DMatrix, DVector};

/// `P·M = L·U` of a square matrix (module docs).
#[derive(Debug, Clone)]
pub struct DenseLu {
    n: usize,
    /// Columns `m..n` of the factorised matrix are multiples of identity columns, and
    /// no row `≥ m` was a pivot: the work is confined to the first `m` columns.
    m: usize,
    /// `L` column-major (as nalgebra's `J`; entry `(r, c)` at `c·n + r`), its unit
    /// diagonal and everything above it zero in the first `m` columns, so that the
    /// forward substitution subtracts each of those columns whole. (The factorised
    /// array itself, `U`'s part moved to `upper`; its columns `m..` are the untouched
    /// identity columns, never read.)
    lower: Vec<f64>,
    /// In one allocation: `U`'s first `m` columns, their first `m` entries each (`m × m`,
    /// column-major, zero on and below the diagonal; `U`'s columns `m..` are zero above
    /// the diagonal, module docs), then `U`'s `n` diagonal entries (the pivots), then
    /// the reciprocals of the first `m` pivots (the back substitution multiplies by
    /// them: a division's latency on its dependent chain is three multiplications').
    /// [`DenseLu::upper`], [`DenseLu::pivots`], [`DenseLu::inverse_pivots`].
    u: Vec<f64>,
    /// Row swapped with row `k` at elimination step `k`.
    swaps: Vec<usize>,
    /// Whether every pivot is nonzero and finite.
    invertible: bool,
}

impl DenseLu {
    /// Factorises `c₀·I + c₁·J` (`I` the identity of `j`'s size): the Newton matrix
    /// without forming it first.
    pub fn shifted(c0: f64, c1: f64, j: &DMatrix<f64>) -> Self {
        let mut lu = Self {
            n: 0,
            m: 0,
            lower: Vec::new(),
            u: Vec::new(),
            swaps: Vec::new(),
            invertible: false,
        };
        lu.reshift(c0, c1, j);
        lu
    }

    /// [`DenseLu::shifted`] in this factorisation's buffers (the integrators refactorise
    /// at every change of step: no allocation then). The same result to the bit.
    pub fn reshift(&mut self, c0: f64, c1: f64, j: &DMatrix<f64>) {
        let n = j.nrows();
        // nalgebra stores J column by column, as the factorisation does.
        let columns = j.as_slice();
        // The trailing columns of J that are zero: there M is c₀ times the identity.
        let m = columns
            .chunks_exact(n)
            .rposition(|column| column.iter().any(|&v| v != 0.0))
            .map_or(0, |c| c + 1);
        if m < n && self.factor(n, m, c0, c1, columns) {
            return;
        }
        if !self.factor(n, n, c0, c1, columns) {
            unreachable!("with m = n no row is a trailing one, so none is refused");
        }
    }

    /// Factorises the column-major `n × n` matrix `c₀·I + c₁·J` (`J`'s columns
    /// `columns`) into `self`, whose columns `m..n` are multiples of identity columns
    /// (module docs; `m = n`: any matrix, the full elimination); false when a row `≥ m`
    /// would be a pivot (then the full elimination is needed).
    ///
    /// Right-looking elimination by columns: step `k` scales column `k` below the
    /// diagonal into `L`'s multipliers `l_r = a_rk / a_kk`, then subtracts `l_r·a_kc`
    /// from every entry below row `k` of each later column `c < m` — contiguous runs,
    /// and each entry receives the same operations in the same order as in a row-by-row
    /// elimination.
    fn factor(&mut self, n: usize, m: usize, c0: f64, c1: f64, columns: &[f64]) -> bool {
        let a = &mut self.lower;
        a.clear();
        a.extend(columns.iter().map(|&v| c1 * v));
        for k in 0..n {
            a[k * n + k] += c0;
        }
        let swaps = &mut self.swaps;
        swaps.clear();
        swaps.extend(0..n);
        // The circuit's sizes with column updates of fixed length (as the solves'); any
        // other size the same arithmetic with loops of run-time length.
        let eliminated = match (n, m) {
            (14, 10) => eliminate_fixed::<14, 10>(a, swaps),
            (16, 12) => eliminate_fixed::<16, 12>(a, swaps),
            (18, 14) => eliminate_fixed::<18, 14>(a, swaps),
            _ => eliminate(n, m, a, swaps, &mut vec![0.0; n]),
        };
        let Some(mut invertible) = eliminated else {
            return false;
        };
        for k in m..n {
            let pivot = a[k * n + k];
            if pivot == 0.0 || !pivot.is_finite() {
                invertible = false;
            }
        }
        let u = &mut self.u;
        u.clear();
        u.resize(m * m + n + m, 0.0);
        let (upper, rest) = u.split_at_mut(m * m);
        let (pivots, inverse) = rest.split_at_mut(n);
        for (k, p) in pivots.iter_mut().enumerate() {
            *p = a[k * n + k];
        }
        for (inv, p) in inverse.iter_mut().zip(&*pivots) {
            *inv = 1.0 / p;
        }
        for (j, column) in a.chunks_exact_mut(n).enumerate().take(m) {
            upper[j * m..j * m + j].copy_from_slice(&column[..j]);
            column[..=j].fill(0.0);
        }
        (self.n, self.m, self.invertible) = (n, m, invertible);
        true
    }

    /// `U`'s first `m` columns (`m × m`, column-major), zero on and below the diagonal.
    fn upper(&self) -> &[f64] {
        &self.u[..self.m * self.m]
    }

    /// `U`'s diagonal.
    fn pivots(&self) -> &[f64] {
        let mm = self.m * self.m;
        &self.u[mm..mm + self.n]
    }

    /// The reciprocals of the first `m` pivots.
    fn inverse_pivots(&self) -> &[f64] {
        &self.u[self.m * self.m + self.n..]
    }

    /// Solves `M x = b` in place; false (and `b` left undefined) when `M` is singular
    /// (a zero or non-finite pivot).
    ///
    /// Both substitutions go by columns: once `x_j` is known, `L_ij·x_j` (forward) or
    /// `U_ij·x_j` (backward) is subtracted from every later entry at once — independent
    /// updates over a contiguous column instead of one dependent sum per row — and the
    /// back substitution multiplies by the pivots' reciprocals.
    pub fn solve_mut(&self, b: &mut DVector<f64>) -> bool {
        if !self.invertible || b.len() != self.n {
            return false;
        }
        let (n, m) = (self.n, self.m);
        let x = b.as_mut_slice();
        for (k, &p) in self.swaps.iter().enumerate().take(m) {
            x.swap(k, p);
        }
        // The circuit's sizes with loops of fixed length (unrolled, no aliasing checks
        // against the vector's heap buffer); any other size (the tests', the full
        // elimination's) the same code with run-time lengths and scratch on the heap.
        match (n, m) {
            (14, 10) => self.substitute_fixed::<14, 10>(x),
            (16, 12) => self.substitute_fixed::<16, 12>(x),
            (18, 14) => self.substitute_fixed::<18, 14>(x),
            _ => self.substitute(n, m, x, &mut vec![0.0; n], &mut vec![0.0; m]),
        }
        true
    }

    /// The substitutions of [`DenseLu::solve_mut`] after the row swaps (`x` of length
    /// `n`), through the scratch `v` (`n` long) and `head` (`m` long): forward with the
    /// unit L (its columns m.. are ±0 below the diagonal), each column whole, its zeros
    /// on and above the diagonal leaving those entries as they are; backward with U (the
    /// trailing rows diagonal, U's trailing columns ±0 above it), multiplying by the
    /// pivots' reciprocals, each `x_j` written to `x` as it is found (U's column j is
    /// zero from row j on, so `head`'s entry j is not touched again). Inlined: called
    /// with the circuit's sizes as constants ([`DenseLu::substitute_fixed`]) every pass
    /// has a fixed length and unrolls on the stack.
    #[inline(always)]
    fn substitute(&self, n: usize, m: usize, x: &mut [f64], v: &mut [f64], head: &mut [f64]) {
        v.copy_from_slice(x);
        for (j, column) in self.lower.chunks_exact(n).enumerate().take(m) {
            let xj = v[j];
            for (vi, &l) in v.iter_mut().zip(column) {
                *vi -= l * xj;
            }
        }
        for (vi, &p) in v.iter_mut().zip(self.pivots()).skip(m) {
            *vi /= p;
        }
        x[m..].copy_from_slice(&v[m..]);
        head.copy_from_slice(&v[..m]);
        for (j, column) in self.upper().chunks_exact(m.max(1)).enumerate().rev() {
            let xj = head[j] * self.inverse_pivots()[j];
            x[j] = xj;
            for (hi, &u) in head.iter_mut().zip(column) {
                *hi -= u * xj;
            }
        }
    }

    /// [`DenseLu::substitute`] for `n = N`, `m = M` known at compile time, its scratch
    /// on the stack.
    fn substitute_fixed<const N: usize, const M: usize>(&self, x: &mut [f64]) {
        self.substitute(N, M, x, &mut [0.0; N], &mut [0.0; M]);
    }

    /// Solves `Mᵀ x = b` in place (the adjoint: `gᵀM⁻¹v = xᵀv` for every `v` with one
    /// solve for `g`); false when `M` is singular. `Mᵀ = Uᵀ·Lᵀ·P`: forward substitution
    /// with `Uᵀ`, back substitution with the unit `Lᵀ` (each a dot product with a
    /// stored column), then the row swaps undone in reverse order. The trailing block
    /// (module docs) needs no work: its rows of `Uᵀ` are the pivots alone and its
    /// columns of `L` are zero below the diagonal.
    pub fn solve_transpose_mut(&self, b: &mut DVector<f64>) -> bool {
        if !self.invertible || b.len() != self.n {
            return false;
        }
        let (n, m) = (self.n, self.m);
        let x = b.as_mut_slice();
        for i in 0..n {
            let s: f64 = if i < m {
                let column = &self.upper()[i * m..i * m + i];
                column.iter().zip(&x[..i]).map(|(u, y)| u * y).sum()
            } else {
                0.0
            };
            x[i] = (x[i] - s) / self.pivots()[i];
        }
        for (i, column) in self.lower.chunks_exact(n).enumerate().take(m).rev() {
            let s: f64 = column[i + 1..]
                .iter()
                .zip(&x[i + 1..])
                .map(|(l, y)| l * y)
                .sum();
            x[i] -= s;
        }
        for (k, &p) in self.swaps.iter().enumerate().take(self.m).rev() {
            x.swap(k, p);
        }
        true
    }
}

/// The row of the largest magnitude in column `column` from row `k` down (the first one
/// of equal magnitudes), with the partial pivoting's swap applied to the first `m`
/// columns of the column-major `n`-row array `a`; `None` when it is a trailing row
/// (`≥ m`). Returns the pivot. (Inlined, so that the fixed sizes' searches and swaps
/// have fixed bounds too.)
#[inline(always)]
fn pivot_row(n: usize, m: usize, k: usize, a: &mut [f64], swaps: &mut [usize]) -> Option<f64> {
    let column = &a[k * n..(k + 1) * n];
    let mut p = k;
    let mut best = column[k].abs();
    for (r, &v) in column.iter().enumerate().skip(k + 1) {
        if v.abs() > best {
            (p, best) = (r, v.abs());
        }
    }
    if p >= m {
        return None;
    }
    swaps[k] = p;
    if p != k {
        for c in 0..m {
            a.swap(c * n + k, c * n + p);
        }
    }
    Some(a[k * n + k])
}

/// The elimination of [`DenseLu::factor`] in place on the column-major `n × n` array
/// `a`, its row swaps into `swaps`: whether every pivot of the first `m` columns is
/// nonzero and finite, or `None` when a trailing row would be a pivot. Step `k` scales
/// column `k` below the diagonal into `L`'s multipliers `l_r = a_rk / a_kk`, copies
/// them into `multipliers` (`n` long) with zeros on and above the diagonal, and
/// subtracts `l_r·a_kc` from each later column `c < m` whole (the zeros leave the
/// entries on and above the diagonal as they are: `x − 0·u = x`), so that every update
/// has the same length. Inlined: called with the circuit's sizes as constants
/// ([`eliminate_fixed`]) the updates have fixed lengths and unroll.
#[inline(always)]
fn eliminate(
    n: usize,
    m: usize,
    a: &mut [f64],
    swaps: &mut [usize],
    multipliers: &mut [f64],
) -> Option<bool> {
    let mut invertible = true;
    for k in 0..m {
        let pivot = pivot_row(n, m, k, a, swaps)?;
        if pivot == 0.0 || !pivot.is_finite() {
            invertible = false;
            continue;
        }
        let inv = 1.0 / pivot;
        let (head, tail) = a.split_at_mut((k + 1) * n);
        for (r, (l, x)) in multipliers.iter_mut().zip(&mut head[k * n..]).enumerate() {
            if r > k {
                *x *= inv;
                *l = *x;
            } else {
                *l = 0.0;
            }
        }
        for later in tail.chunks_exact_mut(n).take(m - k - 1) {
            let u = later[k];
            if u != 0.0 {
                for (x, &l) in later.iter_mut().zip(&*multipliers) {
                    *x -= l * u;
                }
            }
        }
    }
    Some(invertible)
}

/// [`eliminate`] for `n = N`, `m = M` known at compile time, its multipliers on the
/// stack.
fn eliminate_fixed<const N: usize, const M: usize>(
    a: &mut [f64],
    swaps: &mut [usize],
) -> Option<bool> {
    eliminate(N, M, a, swaps, &mut [0.0; N])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random matrix with entries spanning the circuit's scales.
    fn matrix(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(n, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            u * 10f64.powi(((s >> 3) % 7) as i32 - 3)
        })
    }

    #[test]
    fn solves_like_nalgebras_lu() {
        for (n, seed) in [(1, 1), (3, 2), (14, 3), (16, 4), (16, 5)] {
            let j = matrix(n, seed);
            let c = 2.5e-5;
            let m = DMatrix::identity(n, n) - &j * c;
            let b = DVector::from_fn(n, |i, _| (i as f64 + 1.0).sin());
            let want = m.clone().lu().solve(&b).unwrap();
            let mut got = b.clone();
            assert!(DenseLu::shifted(1.0, -c, &j).solve_mut(&mut got));
            let scale = want.amax();
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-12 * scale,
                    "n {n}: x[{i}] = {} vs {}",
                    got[i],
                    want[i]
                );
            }
            // And the residual is at rounding level.
            let r = &m * &got - &b;
            assert!(
                r.amax() <= 1e-12 * b.amax().max(1.0),
                "residual {}",
                r.amax()
            );
        }
    }

    /// `matrix` with its last `q` columns zero (quadratures) and its last `q` rows scaled
    /// by `row_scale` (how strongly the quadratures depend on the other states).
    fn with_quadratures(n: usize, q: usize, seed: u64, row_scale: f64) -> DMatrix<f64> {
        let mut j = matrix(n, seed);
        for c in n - q..n {
            j.column_mut(c).fill(0.0);
        }
        for r in n - q..n {
            j.row_mut(r).scale_mut(row_scale);
        }
        j
    }

    /// The full elimination of `c₀I + c₁J`, without the trailing-block shortcut.
    fn full(c0: f64, c1: f64, j: &DMatrix<f64>) -> DenseLu {
        let n = j.nrows();
        let mut lu = DenseLu::shifted(c0, c1, j);
        assert!(
            lu.factor(n, n, c0, c1, j.as_slice()),
            "the full elimination refuses no pivot"
        );
        lu
    }

    #[test]
    fn refactorising_in_place_gives_a_fresh_factorisations_result() {
        // One LU refactorised over matrices of other sizes and shapes (the shortcut, the
        // full elimination, the fallback from one to the other) is each time what a new
        // one is, to the bit, and solves alike.
        let b = |n: usize| DVector::from_fn(n, |i, _| 1.0 + i as f64 * 0.37);
        let mut lu = DenseLu::shifted(1.0, -1e-3, &with_quadratures(16, 4, 3, 1e-3));
        // Trailing rows far larger than the leading block: the shortcut falls back.
        let fallback = with_quadratures(8, 3, 12, 1e9);
        for (j, c) in [
            (with_quadratures(14, 4, 4, 1e-3), -2.5e-5),
            (matrix(6, 5), 0.3),
            (fallback.clone(), -1.0),
            (with_quadratures(18, 4, 6, 1e-3), -1e-4),
            (with_quadratures(16, 4, 7, 1e-3), -1e-3),
        ] {
            lu.reshift(1.0, c, &j);
            let fresh = DenseLu::shifted(1.0, c, &j);
            assert_eq!(
                (lu.n, lu.m, lu.invertible),
                (fresh.n, fresh.m, fresh.invertible)
            );
            assert_eq!(lu.swaps, fresh.swaps);
            assert_eq!(lu.lower.len(), fresh.lower.len());
            assert!(
                lu.lower
                    .iter()
                    .zip(&fresh.lower)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert!(
                lu.u.iter()
                    .zip(&fresh.u)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert_eq!(lu.u.len(), fresh.u.len());
            let (mut x, mut y) = (b(j.nrows()), b(j.nrows()));
            assert!(lu.solve_mut(&mut x) && fresh.solve_mut(&mut y));
            assert_eq!(x, y);
        }
        lu.reshift(1.0, -1.0, &fallback);
        assert_eq!(lu.m, 8, "the fallback was taken");
    }

    #[test]
    fn the_trailing_identity_block_gives_the_full_eliminations_result() {
        for (n, q, seed) in [(16, 4, 7), (14, 4, 8), (18, 4, 9), (5, 1, 10), (3, 3, 11)] {
            let j = with_quadratures(n, q, seed, 1e-3);
            let c = -2.5e-5;
            let lu = DenseLu::shifted(1.0, c, &j);
            assert_eq!(lu.m, n - q, "n {n}: the shortcut is taken");
            let reference = full(1.0, c, &j);
            assert_eq!(reference.m, n);
            for k in 0..3 {
                let b = DVector::from_fn(n, |i, _| ((i + 3 * k) as f64 * 0.7 + 0.1).sin() * 1e3);
                let (mut got, mut want) = (b.clone(), b.clone());
                assert!(lu.solve_mut(&mut got) && reference.solve_mut(&mut want));
                for i in 0..n {
                    // Equal as numbers (the skipped work only adds ±0).
                    assert!(
                        got[i] == want[i],
                        "n {n}: x[{i}] = {:e} vs {:e}",
                        got[i],
                        want[i]
                    );
                }
                // And it solves the system (the fixed-size passes at 14, 16 and 18).
                let m = DMatrix::identity(n, n) + &j * c;
                let r = &m * &got - &b;
                assert!(r.amax() <= 1e-9 * b.amax(), "n {n}: residual {}", r.amax());
            }
        }
    }

    #[test]
    fn a_trailing_row_that_would_pivot_takes_the_full_elimination() {
        let (n, q) = (8, 3);
        // Trailing rows far larger than the leading block: one of them is a pivot.
        let j = with_quadratures(n, q, 12, 1e9);
        let lu = DenseLu::shifted(1.0, -1.0, &j);
        assert_eq!(lu.m, n, "fell back to the full elimination");
        let reference = full(1.0, -1.0, &j);
        let b = DVector::from_fn(n, |i, _| i as f64 - 2.5);
        let (mut got, mut want) = (b.clone(), b.clone());
        assert!(lu.solve_mut(&mut got) && reference.solve_mut(&mut want));
        assert_eq!(got, want);
        let m = DMatrix::identity(n, n) - &j;
        assert!((&m * &got - &b).amax() <= 1e-6 * b.amax());
    }

    #[test]
    fn pivots_where_the_diagonal_is_zero() {
        // [[0, 1], [1, 0]] needs a row swap.
        let j = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]);
        let mut b = DVector::from_vec(vec![3.0, 5.0]);
        assert!(DenseLu::shifted(0.0, 1.0, &j).solve_mut(&mut b));
        assert_eq!((b[0], b[1]), (5.0, 3.0));
    }

    #[test]
    fn a_singular_matrix_is_refused() {
        let j = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let mut b = DVector::from_vec(vec![1.0, 1.0]);
        assert!(!DenseLu::shifted(0.0, 1.0, &j).solve_mut(&mut b));
    }

    #[test]
    fn the_transposed_solve_solves_the_transposed_system() {
        // With and without the trailing block (its entries are the full elimination's).
        for (n, q, seed) in [(16, 4, 12), (14, 0, 13), (5, 1, 14), (1, 0, 15)] {
            let j = if q > 0 {
                with_quadratures(n, q, seed, 1e-3)
            } else {
                matrix(n, seed)
            };
            let c = 2.5e-5;
            let m = DMatrix::identity(n, n) - &j * c;
            let b = DVector::from_fn(n, |i, _| (0.3 * i as f64 + 0.2).cos());
            let lu = DenseLu::shifted(1.0, -c, &j);
            assert_eq!(lu.m, n - q);
            let mut x = b.clone();
            assert!(lu.solve_transpose_mut(&mut x));
            let r = m.transpose() * &x - &b;
            assert!(r.amax() <= 1e-12 * b.amax(), "n {n}: residual {}", r.amax());
            // The adjoint identity gᵀ(M⁻¹v) = (M⁻ᵀg)ᵀv.
            let v = DVector::from_fn(n, |i, _| (1.1 * i as f64).sin());
            let mut mv = v.clone();
            assert!(lu.solve_mut(&mut mv));
            let (left, right) = (b.dot(&mv), x.dot(&v));
            assert!(
                (left - right).abs() <= 1e-12 * left.abs().max(1.0),
                "n {n}: {left} vs {right}"
            );
        }
    }
}
