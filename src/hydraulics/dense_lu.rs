//! The LU factorisation of the integrator's small dense Newton matrices.
//!
//! `M = I − c·J` (c = hγ for a stage, dt for the coupling's sensitivity) is factorised
//! as `P·M = L·U` by Gaussian elimination with partial pivoting (the largest magnitude
//! in each column below the diagonal is swapped up), `L` unit lower triangular and `U`
//! upper triangular, both kept row by row in one contiguous array; `M x = b` is then
//! solved by the row swaps, forward substitution `L y = P b` and back substitution
//! `U x = y`. The same algorithm as nalgebra's `LU`, written for the circuit's 14–16
//! states: each solve is two passes of contiguous dot products with no views or
//! bounds-checked column walks (nalgebra's generic dynamic solve was a tenth of a
//! coupled run). Tested against nalgebra's on random matrices.

use nalgebra::{DMatrix, DVector};

/// `P·M = L·U` of a square matrix (module docs).
#[derive(Debug, Clone)]
pub struct DenseLu {
    n: usize,
    /// Row-major: `U` on and above the diagonal, `L` (unit diagonal implied) below.
    lu: Vec<f64>,
    /// Row swapped with row `k` at elimination step `k`.
    swaps: Vec<usize>,
    /// Whether every pivot is nonzero and finite.
    invertible: bool,
}

impl DenseLu {
    /// Factorises `c₀·I + c₁·J` (`I` the identity of `j`'s size): the Newton matrix
    /// without forming it first.
    pub fn shifted(c0: f64, c1: f64, j: &DMatrix<f64>) -> Self {
        let n = j.nrows();
        let mut lu = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                lu[r * n + c] = c1 * j[(r, c)] + if r == c { c0 } else { 0.0 };
            }
        }
        Self::factor(n, lu)
    }

    /// Factorises the row-major `n × n` matrix `a`.
    fn factor(n: usize, mut a: Vec<f64>) -> Self {
        let mut swaps = vec![0; n];
        let mut invertible = true;
        for k in 0..n {
            let mut p = k;
            let mut best = a[k * n + k].abs();
            for r in k + 1..n {
                let v = a[r * n + k].abs();
                if v > best {
                    (p, best) = (r, v);
                }
            }
            swaps[k] = p;
            if p != k {
                for c in 0..n {
                    a.swap(k * n + c, p * n + c);
                }
            }
            let pivot = a[k * n + k];
            if pivot == 0.0 || !pivot.is_finite() {
                invertible = false;
                continue;
            }
            let inv = 1.0 / pivot;
            for r in k + 1..n {
                let f = a[r * n + k] * inv;
                a[r * n + k] = f;
                if f != 0.0 {
                    let (top, bottom) = a.split_at_mut(r * n);
                    let row_k = &top[k * n + k + 1..k * n + n];
                    let row_r = &mut bottom[k + 1..n];
                    for (x, &u) in row_r.iter_mut().zip(row_k) {
                        *x -= f * u;
                    }
                }
            }
        }
        Self {
            n,
            lu: a,
            swaps,
            invertible,
        }
    }

    /// Solves `M x = b` in place; false (and `b` left undefined) when `M` is singular
    /// (a zero or non-finite pivot).
    pub fn solve_mut(&self, b: &mut DVector<f64>) -> bool {
        if !self.invertible || b.len() != self.n {
            return false;
        }
        let n = self.n;
        let x = b.as_mut_slice();
        for (k, &p) in self.swaps.iter().enumerate() {
            x.swap(k, p);
        }
        for i in 1..n {
            let row = &self.lu[i * n..i * n + i];
            let s: f64 = row.iter().zip(&x[..i]).map(|(l, y)| l * y).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let row = &self.lu[i * n + i + 1..i * n + n];
            let s: f64 = row.iter().zip(&x[i + 1..]).map(|(u, y)| u * y).sum();
            x[i] = (x[i] - s) / self.lu[i * n + i];
        }
        true
    }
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
}
