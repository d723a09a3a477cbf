//! Support function of a convex outline against a flat face, in O(log N).
//!
//! For a unit direction `n(α) = (cos α, sin α)` the support function is
//! `h(α) = max_p p·n(α)`. In a CCW convex polygon the outward normal angle `β_i` of
//! edge `i` (corner `i` → `i+1`) increases monotonically around the outline, and corner
//! `i` is the support point for every `α` in its normal cone `[β_{i−1}, β_i]`; a binary
//! search over `β` finds it. With the tangent `t(α) = n(α)` turned +90°,
//!
//! * `dh/dα = c·t` for the support point `c` (the arm `x` of the issue), so a corner
//!   with polar coordinates `(r, φ)` has `h = r·cos(φ − α)` and `x = r·sin(φ − α)`;
//! * edge `i` is flush when `α = β_i`; its end points have tangential coordinates
//!   `x_lo = c_i·t < x_hi = c_{i+1}·t`, and the foot of the perpendicular `h·n` lies on
//!   it when `x_lo < 0 < x_hi`.

use std::f64::consts::TAU;

use super::Vec2;
use super::outline::{FLUSH_TOL_M, Outline};

/// What touches the face at one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// A single corner (index into [`SupportMap::corners`]).
    Vertex(usize),
    /// A whole edge lies flush (edge `i` runs from corner `i` to corner `i+1`).
    Facet(usize),
}

/// The result of a support query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// Support value `h` (m): the face's distance from the axis.
    pub h: f64,
    /// Contact kind.
    pub contact: Contact,
    /// Load-torque arm `x` (m). For a flush facet it is the arm of the resultant nearest
    /// the axis: 0 when the foot lies on the facet, else the nearer end's coordinate.
    pub arm: f64,
    /// For a flush facet, the tangential coordinates `(x_lo, x_hi)` of its ends (m).
    pub facet_span: Option<(f64, f64)>,
}

impl Support {
    /// Lock margin (m): for a flush facet `min(−x_lo, x_hi)` (negative when the foot is
    /// outside it), for a corner `−|x|` (the foot is `|x|` away from the contact set).
    pub fn margin(&self) -> f64 {
        match self.facet_span {
            Some((lo, hi)) => (-lo).min(hi),
            None => -self.arm.abs(),
        }
    }

    /// The paper's self-lock criterion: a flush facet with the foot strictly inside,
    /// at least `min_width` (m) wide (narrower flush facets are the discretised
    /// curvature of a flank, see [`crate::geometry::analyse`]).
    pub fn locked(&self, min_width: f64) -> bool {
        self.facet_span.is_some_and(|(lo, hi)| hi - lo >= min_width) && self.margin() > 0.0
    }
}

/// Precomputed normal-angle table of a convex outline.
#[derive(Debug, Clone)]
pub struct SupportMap {
    corners: Vec<Vec2>,
    /// Outward normal angle of edge i, unwrapped so that it increases; β_0 ∈ (−π, π].
    beta: Vec<f64>,
    /// Length of edge i (m).
    len: Vec<f64>,
    /// Polar angle of corner i.
    phi: Vec<f64>,
}

/// Unit vector at angle `a`.
pub fn unit(a: f64) -> Vec2 {
    Vec2::new(a.cos(), a.sin())
}

/// `n(α)` turned +90°.
pub fn tangent(a: f64) -> Vec2 {
    Vec2::new(-a.sin(), a.cos())
}

impl SupportMap {
    /// Builds the table from an outline's corners.
    pub fn new(outline: &Outline) -> Self {
        let corners = outline.corners().to_vec();
        let n = corners.len();
        let mut beta = Vec::with_capacity(n);
        let mut len = Vec::with_capacity(n);
        for i in 0..n {
            let e = corners[(i + 1) % n] - corners[i];
            let mut b = e.y.atan2(e.x) - std::f64::consts::FRAC_PI_2;
            if let Some(&prev) = beta.last() {
                while b <= prev {
                    b += TAU;
                }
            } else if b <= -std::f64::consts::PI {
                b += TAU;
            }
            beta.push(b);
            len.push(e.norm());
        }
        let phi = corners.iter().map(|c| c.y.atan2(c.x)).collect();
        Self {
            corners,
            beta,
            len,
            phi,
        }
    }

    /// Corners (CCW, m).
    pub fn corners(&self) -> &[Vec2] {
        &self.corners
    }

    /// Number of corners.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// Always false: an outline has at least three corners.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// Outward normal angle of edge `i` (unwrapped, rad).
    pub fn edge_normal(&self, i: usize) -> f64 {
        self.beta[i]
    }

    /// Polar angle of corner `i` (rad, in (−π, π]).
    pub fn corner_angle(&self, i: usize) -> f64 {
        self.phi[i]
    }

    /// Lower and upper bound of corner `j`'s normal cone, in the branch where
    /// `β_0 ≤ upper ≤ β_0 + 2π`.
    pub fn cone(&self, j: usize) -> (f64, f64) {
        let n = self.len();
        if j == 0 {
            (self.beta[n - 1] - TAU, self.beta[0])
        } else {
            (self.beta[j - 1], self.beta[j])
        }
    }

    /// Corner whose normal cone holds `alpha`, and the multiple of 2π that maps the cone
    /// of [`Self::cone`] onto the branch of `alpha`. O(log N).
    pub fn locate(&self, alpha: f64) -> (usize, f64) {
        let b0 = self.beta[0];
        let k = ((alpha - b0) / TAU).floor();
        let mut aw = alpha - k * TAU;
        let mut offset = k * TAU;
        if aw >= b0 + TAU {
            aw -= TAU;
            offset += TAU;
        }
        let i = self.beta.partition_point(|&b| b <= aw);
        if i >= self.len() {
            (0, offset + TAU)
        } else {
            (i, offset)
        }
    }

    /// Support query for the face normal at angle `alpha` (cam frame).
    pub fn query(&self, alpha: f64) -> Support {
        let n = self.len();
        let (j, offset) = self.locate(alpha);
        let (lo, hi) = self.cone(j);
        let dir = unit(alpha);
        let t = tangent(alpha);
        let flush = |e: usize, b: f64| self.len[e] * (alpha - b).sin().abs() <= FLUSH_TOL_M;
        let prev = (j + n - 1) % n;
        let facet = if flush(prev, lo + offset) {
            Some(prev)
        } else if flush(j, hi + offset) {
            Some(j)
        } else {
            None
        };
        match facet {
            Some(e) => {
                let a = self.corners[e];
                let b = self.corners[(e + 1) % n];
                let (x_lo, x_hi) = (a.dot(&t), b.dot(&t));
                let arm = if x_lo > 0.0 {
                    x_lo
                } else if x_hi < 0.0 {
                    x_hi
                } else {
                    0.0
                };
                Support {
                    h: a.dot(&dir).max(b.dot(&dir)),
                    contact: Contact::Facet(e),
                    arm,
                    facet_span: Some((x_lo, x_hi)),
                }
            }
            None => {
                let c = self.corners[j];
                Support {
                    h: c.dot(&dir),
                    contact: Contact::Vertex(j),
                    arm: c.dot(&t),
                    facet_span: None,
                }
            }
        }
    }

    /// The edge lying flush on a face with normal angle `alpha` (cam frame) to within
    /// `tol` (m: the difference in height of its two ends along the normal), and its
    /// tangential span `(x_lo, x_hi)` from the foot of the perpendicular; None at a
    /// vertex. [`Self::query`] is this with the exact tolerance of the check.
    pub fn flush_edge(&self, alpha: f64, tol: f64) -> Option<(usize, f64, f64)> {
        let n = self.len();
        let (j, offset) = self.locate(alpha);
        let (lo, hi) = self.cone(j);
        let t = tangent(alpha);
        let prev = (j + n - 1) % n;
        let flush = |e: usize, b: f64| self.len[e] * (alpha - b).sin().abs() <= tol;
        // Both edges at the corner may pass (a short flank segment next to a facet):
        // the longer one is the contact.
        let e = match (flush(prev, lo + offset), flush(j, hi + offset)) {
            (true, true) if self.len[j] > self.len[prev] => j,
            (true, _) => prev,
            (false, true) => j,
            (false, false) => return None,
        };
        let a = self.corners[e];
        let b = self.corners[(e + 1) % n];
        Some((e, a.dot(&t), b.dot(&t)))
    }

    /// Brute-force support value (O(N)), for tests.
    pub fn brute_h(&self, alpha: f64) -> f64 {
        let d = unit(alpha);
        self.corners
            .iter()
            .map(|c| c.dot(&d))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}
