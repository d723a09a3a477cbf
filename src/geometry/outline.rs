//! Validated convex outlines (SI, metres).
//!
//! An [`Outline`] is a closed, simple, convex polygon given in its body frame. Input
//! points may come in either order; they are normalised to counter-clockwise (CCW),
//! consecutive duplicates (closer than [`DUPLICATE_TOL_M`]) are dropped, and the
//! result is checked:
//!
//! * at least 3 distinct points and a non-zero signed area
//!   `A = ½ Σ (x_i·y_{i+1} − x_{i+1}·y_i)` (negative area ⇒ clockwise input);
//! * simple: no two non-adjacent edges intersect (an all-left-turning polygon whose
//!   exterior angles sum to `2πk` with `k ≥ 2` winds more than once and is reported as
//!   self-intersecting);
//! * convex: every turn `e_{i−1} × e_i ≥ 0` in CCW order (collinear runs allowed);
//! * when an axis is required, the origin lies strictly inside: the distance
//!   `d_i = n_i · v_i` of every edge line from the origin is positive.
//!
//! For the contact analysis, runs of vertices that lie within [`FLUSH_TOL_M`] of one
//! straight line are merged into one edge ("corners"), because a flat face pressed on
//! them touches them all at once.

use std::f64::consts::PI;

use super::Vec2;

/// Points closer than this are duplicates (1e-9 mm, the tolerance).
pub const DUPLICATE_TOL_M: f64 = 1e-12;

/// A facet is flush with a flat face when all its points are within this distance of
/// the face (a flush facet is flush to 1e-9 m).
pub const FLUSH_TOL_M: f64 = 1e-9;

/// What is wrong with an outline. Vertex indices refer to the points as given (before
/// duplicates were dropped and before the order was normalised).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutlineError {
    /// Fewer than three distinct points.
    #[error("only {distinct} distinct point(s); an outline needs at least 3")]
    TooFewPoints {
        /// Number of distinct points found.
        distinct: usize,
    },
    /// All points on one line.
    #[error("the points are collinear (area {area_mm2:.3e} mm²); the outline has no interior")]
    Degenerate {
        /// Signed area in mm².
        area_mm2: f64,
    },
    /// A non-finite coordinate.
    #[error("point {index} has a non-finite coordinate")]
    NonFinite {
        /// Index of the point as given.
        index: usize,
    },
    /// Two non-adjacent edges cross.
    #[error(
        "self-intersecting: edge {edge_a} (points {edge_a}→{edge_a_next}) crosses edge {edge_b} (points {edge_b}→{edge_b_next}) near ({x_mm:.6}, {y_mm:.6}) mm"
    )]
    SelfIntersecting {
        /// First edge index (as given).
        edge_a: usize,
        /// Its end point index.
        edge_a_next: usize,
        /// Second edge index (as given).
        edge_b: usize,
        /// Its end point index.
        edge_b_next: usize,
        /// Crossing point x in mm.
        x_mm: f64,
        /// Crossing point y in mm.
        y_mm: f64,
    },
    /// The outline winds around more than once without crossing any edge pair found.
    #[error("self-intersecting: the outline winds {turns} times around its interior")]
    MultipleWinding {
        /// Number of windings.
        turns: i64,
    },
    /// A reflex vertex.
    #[error(
        "non-convex at point {index} ({x_mm:.6}, {y_mm:.6}) mm: the outline turns {turn_deg:.6}° the wrong way there"
    )]
    NonConvex {
        /// Point index as given.
        index: usize,
        /// x in mm.
        x_mm: f64,
        /// y in mm.
        y_mm: f64,
        /// Size of the wrong-way turn in degrees.
        turn_deg: f64,
    },
    /// The actuator axis (origin) is not strictly inside.
    #[error(
        "the axis (0, 0) is not inside the outline: edge from point {index} lies at {distance_mm:.6} mm from it on the wrong side"
    )]
    AxisOutside {
        /// Point index (as given) of the start of the offending edge.
        index: usize,
        /// Signed distance of the edge line from the origin (≤ 0), mm.
        distance_mm: f64,
    },
}

/// A validated convex outline in its body frame, counter-clockwise, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// Distinct vertices, CCW, as given (after duplicate removal and reordering).
    vertices: Vec<Vec2>,
    /// Index in the input of each kept vertex.
    source_index: Vec<usize>,
    /// True when the input was clockwise and has been reversed.
    reversed: bool,
    /// Number of consecutive duplicates dropped.
    duplicates_dropped: usize,
    /// Corner vertices: `vertices` with points inside straight runs removed.
    corners: Vec<Vec2>,
}

impl Outline {
    /// Validates `points` (metres, either order) into a convex outline. With
    /// `require_axis_inside`, the origin must lie strictly inside.
    pub fn new(points: &[Vec2], require_axis_inside: bool) -> Result<Self, OutlineError> {
        if let Some(index) = points
            .iter()
            .position(|p| !p.x.is_finite() || !p.y.is_finite())
        {
            return Err(OutlineError::NonFinite { index });
        }
        // Drop consecutive duplicates (including last == first).
        let mut kept: Vec<(usize, Vec2)> = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if kept
                .last()
                .is_some_and(|(_, q)| (p - q).norm() <= DUPLICATE_TOL_M)
            {
                continue;
            }
            kept.push((i, *p));
        }
        while kept.len() > 1 && (kept[0].1 - kept[kept.len() - 1].1).norm() <= DUPLICATE_TOL_M {
            kept.pop();
        }
        let duplicates_dropped = points.len() - kept.len();
        if kept.len() < 3 {
            return Err(OutlineError::TooFewPoints {
                distinct: kept.len(),
            });
        }
        let area = signed_area(kept.iter().map(|k| k.1));
        let scale = kept.iter().map(|k| k.1.norm()).fold(0.0, f64::max);
        if area.abs() <= 1e-12 * scale * scale {
            // Zero area: either all on one line, or lobes of opposite winding (a bow tie).
            let (index, pts): (Vec<usize>, Vec<Vec2>) = kept.iter().copied().unzip();
            if let Some(e) = crossing_error(&pts, &index) {
                return Err(e);
            }
            return Err(OutlineError::Degenerate {
                area_mm2: area * 1e6,
            });
        }
        let reversed = area < 0.0;
        if reversed {
            kept.reverse();
        }
        let (source_index, vertices): (Vec<usize>, Vec<Vec2>) = kept.into_iter().unzip();
        let n = vertices.len();

        // Turns (exterior angles) in CCW order.
        let mut total_turn = 0.0;
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..n {
            let e0 = vertices[i] - vertices[(i + n - 1) % n];
            let e1 = vertices[(i + 1) % n] - vertices[i];
            let turn = cross(e0, e1).atan2(e0.dot(&e1));
            total_turn += turn;
            // A wrong-way turn counts only if the vertex is off the line of its
            // neighbours by more than the flush tolerance (numerically straight runs
            // are fine).
            let chord = vertices[(i + 1) % n] - vertices[(i + n - 1) % n];
            let off = if chord.norm() > 0.0 {
                cross(chord, vertices[i] - vertices[(i + n - 1) % n]) / chord.norm()
            } else {
                0.0
            };
            if turn < 0.0 && off.abs() > DUPLICATE_TOL_M && worst.is_none_or(|(_, t)| turn < t) {
                worst = Some((i, turn));
            }
        }
        if let Some(e) = crossing_error(&vertices, &source_index) {
            return Err(e);
        }
        if let Some((i, turn)) = worst {
            return Err(OutlineError::NonConvex {
                index: source_index[i],
                x_mm: vertices[i].x * 1e3,
                y_mm: vertices[i].y * 1e3,
                turn_deg: -turn.to_degrees(),
            });
        }
        let windings = (total_turn / (2.0 * PI)).round() as i64;
        if windings != 1 {
            return Err(OutlineError::MultipleWinding { turns: windings });
        }
        if require_axis_inside {
            for i in 0..n {
                let e = vertices[(i + 1) % n] - vertices[i];
                let normal = Vec2::new(e.y, -e.x) / e.norm();
                let d = normal.dot(&vertices[i]);
                if d <= 0.0 {
                    return Err(OutlineError::AxisOutside {
                        index: source_index[i],
                        distance_mm: d * 1e3,
                    });
                }
            }
        }
        let corners = merge_straight_runs(&vertices);
        Ok(Self {
            vertices,
            source_index,
            reversed,
            duplicates_dropped,
            corners,
        })
    }

    /// Distinct vertices in CCW order (metres).
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Vertices with points inside straight runs (within [`FLUSH_TOL_M`]) removed.
    pub fn corners(&self) -> &[Vec2] {
        &self.corners
    }

    /// Whether the input order was clockwise and was reversed.
    pub fn was_reversed(&self) -> bool {
        self.reversed
    }

    /// How many consecutive duplicate points were dropped.
    pub fn duplicates_dropped(&self) -> usize {
        self.duplicates_dropped
    }

    /// Input index of each kept vertex.
    pub fn source_indices(&self) -> &[usize] {
        &self.source_index
    }

    /// Area in m².
    pub fn area(&self) -> f64 {
        signed_area(self.vertices.iter().copied())
    }
}

/// z-component of the 2-D cross product.
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The convex hull of `points`, counter-clockwise from the lowest-leftmost point
/// (Andrew's monotone chain: sort by x then y, build the lower and upper chains,
/// dropping every point where a chain would not turn left — collinear points too).
/// What a flat face in contact with the points touches: it bridges every hollow.
pub fn convex_hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut p: Vec<Vec2> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2 {
                let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
                if cross(b - a, q - b) > 0.0 {
                    break;
                }
                hull.pop();
            }
            hull.push(q);
        }
        // The chain's last point is the next chain's first.
        hull.pop();
    }
    hull
}

fn signed_area(points: impl Iterator<Item = Vec2> + Clone) -> f64 {
    let first = points.clone().next();
    let mut prev: Option<Vec2> = None;
    let mut sum = 0.0;
    for p in points {
        if let Some(q) = prev {
            sum += cross(q, p);
        }
        prev = Some(p);
    }
    if let (Some(a), Some(b)) = (prev, first) {
        sum += cross(a, b);
    }
    0.5 * sum
}

/// Greedy merge of vertices lying within [`FLUSH_TOL_M`] of the line through the ends
/// of their run. Starts at the sharpest turn (always a true corner), so no run wraps
/// across the start.
fn merge_straight_runs(v: &[Vec2]) -> Vec<Vec2> {
    let n = v.len();
    let turn_at = |i: usize| {
        let e0 = v[i] - v[(i + n - 1) % n];
        let e1 = v[(i + 1) % n] - v[i];
        cross(e0, e1).atan2(e0.dot(&e1))
    };
    let start = (0..n)
        .max_by(|&a, &b| turn_at(a).total_cmp(&turn_at(b)))
        .unwrap_or(0);
    let at = |j: usize| v[(start + j) % n];
    // Are all points strictly between offsets a and e on the line at(a)→at(e)?
    let straight = |a: usize, e: usize| {
        let (p, q) = (at(a), at(e));
        let len = (q - p).norm();
        len > 0.0 && (a + 1..e).all(|j| (cross(q - p, at(j) - p) / len).abs() <= FLUSH_TOL_M)
    };
    let mut out = vec![at(0)];
    let mut a = 0;
    while a < n {
        let mut end = a + 1;
        while end < n && straight(a, end + 1) {
            end += 1;
        }
        if end < n {
            out.push(at(end));
        }
        a = end;
    }
    out
}

/// The self-intersection error for the first crossing pair of edges of `v`, if any;
/// `source_index` maps each point back to its index in the input.
fn crossing_error(v: &[Vec2], source_index: &[usize]) -> Option<OutlineError> {
    let (a, b) = find_crossing(v)?;
    let n = v.len();
    let p = segment_intersection(v[a], v[(a + 1) % n], v[b], v[(b + 1) % n]);
    Some(OutlineError::SelfIntersecting {
        edge_a: source_index[a],
        edge_a_next: source_index[(a + 1) % n],
        edge_b: source_index[b],
        edge_b_next: source_index[(b + 1) % n],
        x_mm: p.x * 1e3,
        y_mm: p.y * 1e3,
    })
}

/// Finds a pair of non-adjacent edges that intersect (O(N²), only on suspicious input).
fn find_crossing(v: &[Vec2]) -> Option<(usize, usize)> {
    let n = v.len();
    // Cheap pre-test: a strictly convex polygon never crosses itself.
    let mut all_left = true;
    let mut total = 0.0;
    for i in 0..n {
        let e0 = v[i] - v[(i + n - 1) % n];
        let e1 = v[(i + 1) % n] - v[i];
        let t = cross(e0, e1).atan2(e0.dot(&e1));
        total += t;
        if t < -1e-15 {
            all_left = false;
        }
    }
    if all_left && (total - 2.0 * PI).abs() < 1e-6 {
        return None;
    }
    for a in 0..n {
        for b in (a + 2)..n {
            if a == 0 && b == n - 1 {
                continue;
            }
            if segments_cross(v[a], v[(a + 1) % n], v[b], v[(b + 1) % n]) {
                return Some((a, b));
            }
        }
    }
    None
}

fn segments_cross(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    let d1 = cross(p2 - p1, q1 - p1);
    let d2 = cross(p2 - p1, q2 - p1);
    let d3 = cross(q2 - q1, p1 - q1);
    let d4 = cross(q2 - q1, p2 - q1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Touching (collinear overlap or a vertex on another edge) also breaks simplicity.
    let on = |a: Vec2, b: Vec2, p: Vec2, d: f64| {
        d.abs() <= DUPLICATE_TOL_M * (b - a).norm()
            && p.x >= a.x.min(b.x) - DUPLICATE_TOL_M
            && p.x <= a.x.max(b.x) + DUPLICATE_TOL_M
            && p.y >= a.y.min(b.y) - DUPLICATE_TOL_M
            && p.y <= a.y.max(b.y) + DUPLICATE_TOL_M
    };
    on(p1, p2, q1, d1) || on(p1, p2, q2, d2) || on(q1, q2, p1, d3) || on(q1, q2, p2, d4)
}

fn segment_intersection(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> Vec2 {
    let r = p2 - p1;
    let s = q2 - q1;
    let den = cross(r, s);
    if den.abs() < 1e-300 {
        return q1;
    }
    let t = cross(q1 - p1, s) / den;
    p1 + r * t.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_convex_hull_drops_hollows_and_collinear_points_and_turns_left() {
        let pts = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 0.0), // collinear on the bottom edge
            Vec2::new(2.0, 2.0),
            Vec2::new(1.0, 1.5), // a hollow in the top edge
            Vec2::new(0.0, 2.0),
            Vec2::new(1.0, 1.0), // inside
        ];
        let h = convex_hull(&pts);
        assert_eq!(
            h,
            vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(2.0, 0.0),
                Vec2::new(2.0, 2.0),
                Vec2::new(0.0, 2.0)
            ]
        );
        for k in 0..h.len() {
            let (a, b, c) = (h[k], h[(k + 1) % h.len()], h[(k + 2) % h.len()]);
            assert!(cross(b - a, c - b) > 0.0);
        }
    }

    use super::*;

    fn mm(points: &[(f64, f64)]) -> Vec<Vec2> {
        points
            .iter()
            .map(|&(x, y)| Vec2::new(x * 1e-3, y * 1e-3))
            .collect()
    }

    #[test]
    fn square_is_accepted_in_either_order() {
        let ccw = mm(&[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]);
        let o = Outline::new(&ccw, true).unwrap();
        assert!(!o.was_reversed());
        let mut cw = ccw.clone();
        cw.reverse();
        let o2 = Outline::new(&cw, true).unwrap();
        assert!(o2.was_reversed());
        assert!((o.area() - 4e-6).abs() < 1e-18);
        assert!((o2.area() - 4e-6).abs() < 1e-18);
    }

    #[test]
    fn duplicates_and_closing_point_are_dropped() {
        let pts = mm(&[
            (-1.0, -1.0),
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (-1.0, -1.0),
        ]);
        let o = Outline::new(&pts, true).unwrap();
        assert_eq!(o.vertices().len(), 4);
        assert_eq!(o.duplicates_dropped(), 2);
    }

    #[test]
    fn straight_runs_merge_into_corners() {
        let pts = mm(&[
            (-1.0, -1.0),
            (0.0, -1.0),
            (1.0, -1.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (-1.0, 0.0),
        ]);
        let o = Outline::new(&pts, true).unwrap();
        assert_eq!(o.vertices().len(), 7);
        assert_eq!(o.corners().len(), 4);
    }

    #[test]
    fn bow_tie_is_self_intersecting() {
        let pts = mm(&[(-1.0, -1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)]);
        assert!(matches!(
            Outline::new(&pts, false),
            Err(OutlineError::SelfIntersecting { .. })
        ));
    }

    #[test]
    fn pentagram_is_self_intersecting() {
        let pts: Vec<Vec2> = (0..5)
            .map(|k| {
                let a = (k as f64) * 4.0 * PI / 5.0;
                Vec2::new(a.cos(), a.sin()) * 1e-2
            })
            .collect();
        assert!(matches!(
            Outline::new(&pts, false),
            Err(OutlineError::SelfIntersecting { .. })
        ));
    }

    #[test]
    fn reflex_vertex_is_named() {
        let pts = mm(&[
            (-2.0, -2.0),
            (2.0, -2.0),
            (2.0, 2.0),
            (0.0, 0.5),
            (-2.0, 2.0),
        ]);
        match Outline::new(&pts, true) {
            Err(OutlineError::NonConvex {
                index, turn_deg, ..
            }) => {
                assert_eq!(index, 3);
                assert!(turn_deg > 0.0);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn axis_outside_is_rejected() {
        let pts = mm(&[(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0)]);
        assert!(matches!(
            Outline::new(&pts, true),
            Err(OutlineError::AxisOutside { .. })
        ));
        assert!(Outline::new(&pts, false).is_ok());
    }

    #[test]
    fn too_few_and_collinear() {
        assert!(matches!(
            Outline::new(&mm(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0)]), false),
            Err(OutlineError::TooFewPoints { distinct: 2 })
        ));
        assert!(matches!(
            Outline::new(&mm(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]), false),
            Err(OutlineError::Degenerate { .. })
        ));
    }
}
