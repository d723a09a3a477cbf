//! Self-lock analysis of a sprag cam against a flat retainer face, in closed form.
//!
//! Conventions (docs/self-lock.md): the cam is turned by `+θ`, so the shift direction seen in the
//! cam frame is `n(θ) = R(−θ)·s`, i.e. `α(θ) = shift − θ`. As `θ` grows the contact
//! walks clockwise along the outline through alternating *corner pieces* (one corner
//! touches) and *facet events* (an edge is flush, `α = β_i`).
//!
//! * On a corner piece with polar coordinates `(r, φ)`: `h = r·cos(φ − α)`,
//!   `x = r·sin(φ − α)`. `x` crosses zero from − to + where `α = φ` (the foot passes
//!   the corner): an **unstable point**, `θ_u = shift − φ`.
//! * At a facet event `x` jumps from `x_hi` to `x_lo`. With `x_lo < 0 < x_hi` the facet
//!   is a **lock** (the foot is inside it), a stable point; margin `min(−x_lo, x_hi)`.
//! * `dh/dθ = −x`: a lock is a local minimum of `h`, an unstable point a maximum.
//! * The **basin** of a lock runs between the nearest unstable points on either side
//!   (or the end of the searched range).
//! * **Discretised curvature**: where a polygon approximates a smooth flank, the chord
//!   nearest a maximum of the radius has its foot inside it, so a polygon shows a tiny
//!   "lock" between two unstable points where the smooth curve has one unstable point.
//!   A flush facet with the foot inside that is narrower than `min_width` is therefore
//!   not a lock: it and the unstable points on either side collapse into one unstable
//!   point at its flush angle.
//! * **Friction** (coefficient μ, friction angle `λ = atan μ`): static friction alone
//!   holds where `|x| ≤ μ·h`, on a corner piece where `|φ − α| ≤ λ`. The hold range of a
//!   lock extends its basin past each unstable edge while that holds, up to the next
//!   lock at most.
//!
//! Every angle here is exact up to floating point (no sampling grid, no bisection).

use std::f64::consts::TAU;

use super::outline::DUPLICATE_TOL_M;
use super::support::{SupportMap, tangent, unit};

/// One stretch of the contact history over θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// One corner touches for `θ ∈ [theta_from, theta_to]`.
    Corner {
        /// Corner index.
        corner: usize,
        /// Start (rad).
        theta_from: f64,
        /// End (rad).
        theta_to: f64,
        /// Polar angle of the corner, unwrapped into this piece's branch of α.
        phi: f64,
        /// Distance of the corner from the axis (m).
        r: f64,
    },
    /// Edge `edge` lies flush at `theta`.
    Facet {
        /// Edge index (corner `edge` → `edge + 1`).
        edge: usize,
        /// Flush angle (rad).
        theta: f64,
        /// Retainer position (m).
        h: f64,
        /// Tangential coordinate of the edge's start (m).
        x_lo: f64,
        /// Tangential coordinate of the edge's end (m).
        x_hi: f64,
    },
}

/// What bounds one side of a basin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// An unstable point.
    Unstable,
    /// The end of the searched range (no unstable point before it).
    RangeEnd,
}

/// A self-locking facet.
#[derive(Debug, Clone, PartialEq)]
pub struct Lock {
    /// Flush angle (rad).
    pub theta: f64,
    /// Edge index in the support map.
    pub edge: usize,
    /// Retainer position h at the lock (m).
    pub h: f64,
    /// Tangential coordinate of the facet's start (m, < 0).
    pub x_lo: f64,
    /// Tangential coordinate of the facet's end (m, > 0).
    pub x_hi: f64,
    /// Basin (rad).
    pub basin: (f64, f64),
    /// What bounds each side of the basin.
    pub basin_bounds: (Bound, Bound),
    /// Friction-extended hold range (rad), when μ > 0.
    pub friction_hold: Option<(f64, f64)>,
}

impl Lock {
    /// Margin `min(−x_lo, x_hi)` (m).
    pub fn margin(&self) -> f64 {
        (-self.x_lo).min(self.x_hi)
    }
    /// Facet width `x_hi − x_lo` (m).
    pub fn width(&self) -> f64 {
        self.x_hi - self.x_lo
    }
}

/// Locks, unstable points and the contact pieces over a θ range.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Searched range (rad).
    pub range: (f64, f64),
    /// Locks in increasing θ.
    pub locks: Vec<Lock>,
    /// Unstable points in increasing θ (rad).
    pub unstable: Vec<f64>,
    /// The contact history.
    pub pieces: Vec<Piece>,
}

/// Walks the contact over `θ ∈ [theta_a, theta_b]` (O(N + log N)).
pub fn walk(map: &SupportMap, shift: f64, theta_a: f64, theta_b: f64) -> Vec<Piece> {
    let n = map.len();
    let mut pieces = Vec::new();
    let (mut j, mut off) = map.locate(shift - theta_a);
    let mut cur = theta_a;
    // A full turn visits every corner once; the bound guards against a malformed map.
    let max_pieces = 2 * n * (((theta_b - theta_a) / TAU).ceil() as usize + 1) + 4;
    while pieces.len() < max_pieces {
        let (lo, hi) = map.cone(j);
        let theta_to = shift - (lo + off);
        let c = map.corners()[j];
        let alpha_mid = shift - 0.5 * (cur + theta_to.min(theta_b));
        let phi0 = map.corner_angle(j);
        let phi = phi0 + TAU * ((alpha_mid - phi0) / TAU).round();
        debug_assert!(shift - (hi + off) <= cur + 1e-9);
        pieces.push(Piece::Corner {
            corner: j,
            theta_from: cur,
            theta_to: theta_to.min(theta_b),
            phi,
            r: c.norm(),
        });
        if theta_to > theta_b {
            break;
        }
        let e = (j + n - 1) % n;
        let alpha = lo + off;
        let (a, b) = (map.corners()[e], map.corners()[j]);
        let t = tangent(alpha);
        pieces.push(Piece::Facet {
            edge: e,
            theta: theta_to,
            h: a.dot(&unit(alpha)),
            x_lo: a.dot(&t),
            x_hi: b.dot(&t),
        });
        if j == 0 {
            j = n - 1;
            off -= TAU;
        } else {
            j -= 1;
        }
        cur = theta_to;
    }
    pieces
}

fn unstable_in(piece: &Piece, shift: f64) -> Option<f64> {
    match *piece {
        Piece::Corner {
            theta_from,
            theta_to,
            phi,
            ..
        } => {
            let th = shift - phi;
            (th > theta_from && th < theta_to).then_some(th)
        }
        Piece::Facet { .. } => None,
    }
}

/// A flush facet with the foot strictly inside (before the width rule).
fn foot_inside(piece: &Piece) -> bool {
    matches!(*piece, Piece::Facet { x_lo, x_hi, .. } if (-x_lo).min(x_hi) > DUPLICATE_TOL_M)
}

fn facet_width(piece: &Piece) -> f64 {
    match *piece {
        Piece::Facet { x_lo, x_hi, .. } => x_hi - x_lo,
        Piece::Corner { .. } => 0.0,
    }
}

/// Finds every lock, unstable point and basin over `[theta_a, theta_b]`, with the
/// friction-extended hold ranges when `mu > 0`. Flush facets narrower than `min_width`
/// (m) count as discretised curvature, not as locks (see the module docs).
pub fn analyse(
    map: &SupportMap,
    shift: f64,
    theta_a: f64,
    theta_b: f64,
    mu: f64,
    min_width: f64,
) -> Analysis {
    let pieces = walk(map, shift, theta_a, theta_b);
    // Sign changes of x in order: (piece index, θ, is_lock); narrow facets with the
    // foot inside replace the unstable points on either side of them.
    let mut events: Vec<(usize, f64, bool)> = Vec::new();
    let mut drop_next_unstable = false;
    for (i, p) in pieces.iter().enumerate() {
        if let Some(t) = unstable_in(p, shift) {
            if !std::mem::take(&mut drop_next_unstable) {
                events.push((i, t, false));
            }
        } else if let Piece::Facet { theta, .. } = *p {
            if !foot_inside(p) {
                continue;
            }
            if facet_width(p) >= min_width {
                drop_next_unstable = false;
                events.push((i, theta, true));
            } else {
                if events.last().is_some_and(|e| !e.2) {
                    events.pop();
                }
                events.push((i, theta, false));
                drop_next_unstable = true;
            }
        }
    }
    let unstable_at: Vec<(usize, f64)> =
        events.iter().filter(|e| !e.2).map(|e| (e.0, e.1)).collect();
    let lambda = mu.max(0.0).atan();
    let is_lock = |k: usize| events.iter().any(|e| e.2 && e.0 == k);
    let mut locks = Vec::new();
    for &(i, _, lock) in &events {
        if !lock {
            continue;
        }
        let Piece::Facet {
            edge,
            theta,
            h,
            x_lo,
            x_hi,
        } = pieces[i]
        else {
            continue;
        };
        let below = unstable_at.iter().rev().find(|(k, _)| *k < i).copied();
        let above = unstable_at.iter().find(|(k, _)| *k > i).copied();
        let basin = (
            below.map_or(theta_a, |u| u.1),
            above.map_or(theta_b, |u| u.1),
        );
        let basin_bounds = (
            if below.is_some() {
                Bound::Unstable
            } else {
                Bound::RangeEnd
            },
            if above.is_some() {
                Bound::Unstable
            } else {
                Bound::RangeEnd
            },
        );
        let friction_hold = (mu > 0.0).then(|| {
            let lo = below.map_or(theta_a, |(k, t)| {
                extend(&pieces, &is_lock, k, t, shift, lambda, -1, theta_a)
            });
            let hi = above.map_or(theta_b, |(k, t)| {
                extend(&pieces, &is_lock, k, t, shift, lambda, 1, theta_b)
            });
            (lo, hi)
        });
        locks.push(Lock {
            theta,
            edge,
            h,
            x_lo,
            x_hi,
            basin,
            basin_bounds,
            friction_hold,
        });
    }
    Analysis {
        range: (theta_a, theta_b),
        locks,
        unstable: unstable_at.iter().map(|u| u.1).collect(),
        pieces,
    }
}

/// From an unstable point at `theta` in piece `start`, walks in direction `dir` (+1 up,
/// −1 down) while static friction holds (`|φ − α| ≤ λ`), stopping at a lock or `limit`.
#[allow(clippy::too_many_arguments)]
fn extend(
    pieces: &[Piece],
    is_lock: &dyn Fn(usize) -> bool,
    start: usize,
    theta: f64,
    shift: f64,
    lambda: f64,
    dir: i32,
    limit: f64,
) -> f64 {
    let mut k = start as isize;
    let mut pos = theta;
    while k >= 0 && (k as usize) < pieces.len() {
        match pieces[k as usize] {
            Piece::Corner {
                theta_from,
                theta_to,
                phi,
                ..
            } => {
                let s = if dir > 0 {
                    pos.max(theta_from)
                } else {
                    pos.min(theta_to)
                };
                if (phi - (shift - s)).abs() > lambda {
                    return s;
                }
                // |φ − α| = λ on the far side: α = φ ∓ λ.
                let end = if dir > 0 {
                    shift - phi + lambda
                } else {
                    shift - phi - lambda
                };
                if (dir > 0 && end < theta_to) || (dir < 0 && end > theta_from) {
                    return end;
                }
                pos = if dir > 0 { theta_to } else { theta_from };
            }
            Piece::Facet { theta, .. } => {
                if k as usize != start && is_lock(k as usize) {
                    return theta;
                }
                pos = theta;
            }
        }
        k += dir as isize;
    }
    limit
}
