//! Periodic cubic spline (C²) through equally or unequally spaced samples of a periodic
//! function, with its first and second derivatives.
//!
//! On each interval `[x_i, x_{i+1}]` of length `h_i` the spline is
//! `s(x) = a_i + b_i u + c_i u² + d_i u³`, `u = x − x_i`; the second derivatives `M_i`
//! at the knots solve the cyclic tridiagonal system
//! `h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6[(y_{i+1} − y_i)/h_i − (y_i − y_{i−1})/h_{i−1}]`
//! (indices modulo n): a cyclic tridiagonal, diagonally dominant system, solved in O(n)
//! by the Thomas algorithm with the Sherman–Morrison correction for the two corner
//! entries (a dense solve took 60 ms for a 720-row lobe table, most of a scene's start).

/// A periodic cubic spline of period `period`.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
    period: f64,
}

impl PeriodicSpline {
    /// Builds the spline through `(x_i, y_i)`, `x` strictly increasing within one period
    /// `[x_0, x_0 + period)`. Returns None if the points are not usable (fewer than 3,
    /// not increasing, not within one period, or a singular system).
    pub fn new(x: &[f64], y: &[f64], period: f64) -> Option<Self> {
        let n = x.len();
        if n < 3 || y.len() != n || !(period > 0.0) {
            return None;
        }
        if x.windows(2).any(|w| !(w[1] > w[0])) || x[n - 1] - x[0] >= period {
            return None;
        }
        let h: Vec<f64> = (0..n)
            .map(|i| {
                if i + 1 < n {
                    x[i + 1] - x[i]
                } else {
                    x[0] + period - x[n - 1]
                }
            })
            .collect();
        // Row i: lower[i]·M_{i−1} + diag[i]·M_i + upper[i]·M_{i+1} = r[i] (cyclic).
        let mut lower = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut upper = vec![0.0; n];
        let mut r = vec![0.0; n];
        for i in 0..n {
            let ip = (i + 1) % n;
            let im = (i + n - 1) % n;
            lower[i] = h[im];
            diag[i] = 2.0 * (h[im] + h[i]);
            upper[i] = h[i];
            r[i] = 6.0 * ((y[ip] - y[i]) / h[i] - (y[i] - y[im]) / h[im]);
        }
        let m = solve_cyclic(&lower, &diag, &upper, &r)?;
        if m.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(Self {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
            period,
        })
    }

    /// Value, first and second derivative at `x` (any real; wrapped into the period).
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let n = self.x.len();
        let xw = self.x[0] + (x - self.x[0]).rem_euclid(self.period);
        // Interval by binary search.
        let i = match self.x.binary_search_by(|v| v.total_cmp(&xw)) {
            Ok(i) => i,
            Err(0) => 0,
            Err(k) => k - 1,
        };
        let ip = (i + 1) % n;
        let h = if i + 1 < n {
            self.x[i + 1] - self.x[i]
        } else {
            self.x[0] + self.period - self.x[i]
        };
        let (yi, yp, mi, mp) = (self.y[i], self.y[ip], self.m[i], self.m[ip]);
        let u = xw - self.x[i];
        let b = (yp - yi) / h - h * (2.0 * mi + mp) / 6.0;
        let c = mi / 2.0;
        let d = (mp - mi) / (6.0 * h);
        (
            yi + u * (b + u * (c + u * d)),
            b + u * (2.0 * c + 3.0 * u * d),
            2.0 * c + 6.0 * u * d,
        )
    }
}

/// Solves the tridiagonal system with rows `lower[i]·x_{i−1} + diag[i]·x_i +
/// upper[i]·x_{i+1} = r[i]` (`lower[0]`, `upper[n−1]` unused). None on a zero pivot.
fn solve_tridiagonal(lower: &[f64], diag: &[f64], upper: &[f64], r: &[f64]) -> Option<Vec<f64>> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut x = vec![0.0; n];
    let mut beta = diag[0];
    if beta == 0.0 {
        return None;
    }
    x[0] = r[0] / beta;
    for i in 1..n {
        c[i] = upper[i - 1] / beta;
        beta = diag[i] - lower[i] * c[i];
        if beta == 0.0 {
            return None;
        }
        x[i] = (r[i] - lower[i] * x[i - 1]) / beta;
    }
    for i in (0..n - 1).rev() {
        x[i] -= c[i + 1] * x[i + 1];
    }
    Some(x)
}

/// Solves the cyclic tridiagonal system (corner entries `lower[0]` at column n−1 and
/// `upper[n−1]` at column 0) by Sherman–Morrison on the tridiagonal part.
fn solve_cyclic(lower: &[f64], diag: &[f64], upper: &[f64], r: &[f64]) -> Option<Vec<f64>> {
    let n = diag.len();
    let (alpha, beta) = (upper[n - 1], lower[0]);
    let gamma = -diag[0];
    let mut bb = diag.to_vec();
    bb[0] = diag[0] - gamma;
    bb[n - 1] = diag[n - 1] - alpha * beta / gamma;
    let x = solve_tridiagonal(lower, &bb, upper, r)?;
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = alpha;
    let z = solve_tridiagonal(lower, &bb, upper, &u)?;
    let fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    Some(x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn cyclic_solver_matches_a_dense_solve() {
        use nalgebra::{DMatrix, DVector};
        for n in [3usize, 4, 17, 300] {
            let h: Vec<f64> = (0..n)
                .map(|i| 0.5 + ((i * 7919) % 13) as f64 / 13.0)
                .collect();
            let lower: Vec<f64> = (0..n).map(|i| h[(i + n - 1) % n]).collect();
            let diag: Vec<f64> = (0..n).map(|i| 2.0 * (h[(i + n - 1) % n] + h[i])).collect();
            let upper = h.clone();
            let r: Vec<f64> = (0..n).map(|i| ((i * 31) % 11) as f64 - 5.0).collect();
            let mut a = DMatrix::zeros(n, n);
            for i in 0..n {
                a[(i, (i + n - 1) % n)] += lower[i];
                a[(i, i)] += diag[i];
                a[(i, (i + 1) % n)] += upper[i];
            }
            let dense = a.lu().solve(&DVector::from_vec(r.clone())).unwrap();
            let fast = solve_cyclic(&lower, &diag, &upper, &r).unwrap();
            for (d, f) in dense.iter().zip(&fast) {
                assert!((d - f).abs() < 1e-12 * (1.0 + d.abs()), "n {n}: {d} vs {f}");
            }
        }
    }

    #[test]
    fn reproduces_a_periodic_function_and_its_derivatives() {
        let n = 72;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * TAU / n as f64).collect();
        let y: Vec<f64> = x.iter().map(|&v| (2.0 * v).sin()).collect();
        let s = PeriodicSpline::new(&x, &y, TAU).unwrap();
        for k in 0..500 {
            let v = -3.0 + k as f64 * 0.0371;
            let (f, d1, d2) = s.eval(v);
            assert!((f - (2.0 * v).sin()).abs() < 2e-5, "{v}");
            assert!((d1 - 2.0 * (2.0 * v).cos()).abs() < 2e-3, "{v}");
            assert!((d2 + 4.0 * (2.0 * v).sin()).abs() < 5e-2, "{v}");
        }
        // Interpolates exactly at the knots.
        for (xi, yi) in x.iter().zip(&y) {
            assert!((s.eval(*xi).0 - yi).abs() < 1e-14);
        }
    }

    #[test]
    fn rejects_bad_knots() {
        assert!(PeriodicSpline::new(&[0.0, 1.0], &[0.0, 1.0], 3.0).is_none());
        assert!(PeriodicSpline::new(&[0.0, 2.0, 1.0], &[0.0, 1.0, 0.0], 3.0).is_none());
        assert!(PeriodicSpline::new(&[0.0, 1.0, 3.5], &[0.0, 1.0, 0.0], 3.0).is_none());
    }
}
