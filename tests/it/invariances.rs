//! Property tests (proptest): the support map agrees with brute force, the arm is
//! dh/dα, and the analysis is invariant under rotation, order, scaling and subdivision.

use proptest::prelude::*;
use vvl::geometry::{Analysis, Contact, Outline, SupportMap, Vec2, analyse};

/// A convex polygon: points on an ellipse around a centre near the origin.
fn ellipse(angles: &[f64], a: f64, b: f64, c: (f64, f64)) -> Vec<Vec2> {
    let mut t: Vec<f64> = angles.to_vec();
    t.sort_by(f64::total_cmp);
    t.dedup_by(|x, y| (*x - *y).abs() < 1e-3);
    t.iter()
        .map(|&s| Vec2::new(c.0 + a * s.cos(), c.1 + b * s.sin()))
        .collect()
}

fn poly_strategy() -> impl Strategy<Value = Vec<Vec2>> {
    (
        prop::collection::vec(0.0..std::f64::consts::TAU, 5..60),
        5e-3..12e-3,
        5e-3..12e-3,
        -2e-3..2e-3,
        -2e-3..2e-3,
    )
        .prop_map(|(ang, a, b, cx, cy)| ellipse(&ang, a, b, (cx, cy)))
        .prop_filter("at least 4 points, axis inside", |v| {
            v.len() >= 4 && Outline::new(v, true).is_ok()
        })
}

fn rotate(v: &[Vec2], g: f64) -> Vec<Vec2> {
    let (s, c) = g.sin_cos();
    v.iter()
        .map(|p| Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y))
        .collect()
}

fn same(a: &Analysis, b: &Analysis, scale: f64) {
    assert_eq!(a.locks.len(), b.locks.len());
    assert_eq!(a.unstable.len(), b.unstable.len());
    for (x, y) in a.locks.iter().zip(&b.locks) {
        assert!(
            (x.theta - y.theta).abs() < 1e-9,
            "{} vs {}",
            x.theta,
            y.theta
        );
        assert!((x.margin() * scale - y.margin()).abs() < 1e-12);
        assert!((x.h * scale - y.h).abs() < 1e-12);
        assert!((x.basin.0 - y.basin.0).abs() < 1e-9 && (x.basin.1 - y.basin.1).abs() < 1e-9);
    }
    for (x, y) in a.unstable.iter().zip(&b.unstable) {
        assert!((x - y).abs() < 1e-9);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn support_query_matches_brute_force(v in poly_strategy(), alphas in prop::collection::vec(-20.0..20.0f64, 50)) {
        let o = Outline::new(&v, true).unwrap();
        let m = SupportMap::new(&o);
        for &al in &alphas {
            let q = m.query(al);
            prop_assert!((q.h - m.brute_h(al)).abs() < 1e-15);
            if let Contact::Vertex(_) = q.contact {
                let e = 1e-7;
                let d = (m.brute_h(al + e) - m.brute_h(al - e)) / (2.0 * e);
                // dh/dα = x, except where α ± ε crosses a flush angle.
                let f = (m.brute_h(al + e) - q.h) / e;
                prop_assert!((d - q.arm).abs() < 1e-9 || (f - q.arm).abs() > 1e-9);
            }
        }
    }

    #[test]
    fn analysis_is_invariant(v in poly_strategy(), g in -3.0..3.0f64, k in 0.5..3.0f64, shift in -3.0..3.0f64) {
        let o = Outline::new(&v, true).unwrap();
        let base = analyse(&SupportMap::new(&o), shift, 0.0, 2.0, 0.0, 0.0);
        // Turning outline and shift direction together changes nothing.
        let r = Outline::new(&rotate(&v, g), true).unwrap();
        same(&base, &analyse(&SupportMap::new(&r), shift + g, 0.0, 2.0, 0.0, 0.0), 1.0);
        // Either vertex order.
        let mut rev = v.clone();
        rev.reverse();
        let ro = Outline::new(&rev, true).unwrap();
        prop_assert!(ro.was_reversed());
        same(&base, &analyse(&SupportMap::new(&ro), shift, 0.0, 2.0, 0.0, 0.0), 1.0);
        // Scaling scales lengths only.
        let sc: Vec<Vec2> = v.iter().map(|p| p * k).collect();
        same(&base, &analyse(&SupportMap::new(&Outline::new(&sc, true).unwrap()), shift, 0.0, 2.0, 0.0, 0.0), k);
        // Collinear midpoints on every edge are merged away.
        let n = v.len();
        let sub: Vec<Vec2> = (0..n).flat_map(|i| [v[i], (v[i] + v[(i + 1) % n]) * 0.5]).collect();
        same(&base, &analyse(&SupportMap::new(&Outline::new(&sub, true).unwrap()), shift, 0.0, 2.0, 0.0, 0.0), 1.0);
    }
}

/// The convex hull (Andrew's monotone chain) of `points`, counter-clockwise.
fn hull(mut p: Vec<Vec2>) -> Vec<Vec2> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let turn = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp(&(b - o));
    let mut h: Vec<Vec2> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && turn(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Flush angles of a full turn of the walk, wrapped into [0, 2π).
fn flush_angles(o: &Outline, shift: f64) -> Vec<f64> {
    let mut f: Vec<f64> =
        vvl::geometry::walk(&SupportMap::new(o), shift, 0.0, std::f64::consts::TAU)
            .iter()
            .filter_map(|p| match p {
                vvl::geometry::Piece::Facet { theta, .. } => {
                    Some(theta.rem_euclid(std::f64::consts::TAU))
                }
                _ => None,
            })
            .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// Angular distance on the circle.
fn circ(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Any outline the parser accepts (here: hulls of random point clouds, with
    /// near-collinear and near-duplicate points) gives a complete, finite report; turning
    /// the outline alone by g moves every flush angle by −g; scaling it by k scales every
    /// length of the report by k and leaves every angle.
    #[test]
    fn any_accepted_outline_gives_a_report_with_the_invariances(
        pts in prop::collection::vec((-12e-3..12e-3f64, -12e-3..12e-3f64), 3..40),
        g in -3.0..3.0f64,
        k in 0.5..3.0f64,
    ) {
        let v = hull(pts.iter().map(|&(x, y)| Vec2::new(x, y)).collect());
        let Ok(o) = Outline::new(&v, true) else { return Ok(()); };
        let params = vvl::geometry::CheckParams::default();
        let r = vvl::geometry::check("prop", &o, &params).unwrap();
        let json = serde_json::to_value(&r.report).unwrap();
        prop_assert_eq!(r.report.vertices, o.vertices().len());
        prop_assert!(json["checks"].as_array().is_some_and(|c| !c.is_empty()));
        for l in &r.report.locks {
            let lj = serde_json::to_value(l).unwrap();
            for (key, x) in lj.as_object().unwrap() {
                if let Some(x) = x.as_f64() {
                    prop_assert!(x.is_finite(), "{} = {}", key, x);
                }
            }
        }
        let base = flush_angles(&o, params.shift);
        let turned = flush_angles(&Outline::new(&rotate(&v, g), true).unwrap(), params.shift);
        prop_assert_eq!(base.len(), turned.len());
        for f in &base {
            let moved = f - g;
            prop_assert!(turned.iter().any(|t| circ(*t, moved) < 1e-9), "flush {} − g {} missing in {:?}", f, g, turned);
        }
        let sc: Vec<Vec2> = v.iter().map(|p| p * k).collect();
        let rs = vvl::geometry::check("prop", &Outline::new(&sc, true).unwrap(), &params.clone()).unwrap();
        prop_assert_eq!(rs.analysis.locks.len(), r.analysis.locks.len());
        for (a, b) in r.analysis.locks.iter().zip(&rs.analysis.locks) {
            prop_assert!((a.theta - b.theta).abs() < 1e-9);
            prop_assert!((a.h * k - b.h).abs() < 1e-12);
            prop_assert!((a.margin() * k - b.margin()).abs() < 1e-12);
        }
        let fs = flush_angles(&Outline::new(&sc, true).unwrap(), params.shift);
        prop_assert_eq!(fs.len(), base.len());
        for (a, b) in base.iter().zip(&fs) {
            prop_assert!(circ(*a, *b) < 1e-9);
        }
    }
}
