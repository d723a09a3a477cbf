//! The geometry against closed forms: support functions of squares and regular
//! polygons, a single facet with known offsets, friction angles.

use std::f64::consts::{PI, TAU};

use vvl::geometry::{Outline, SupportMap, Vec2, analyse};

fn polygon_mm(points: &[(f64, f64)]) -> Outline {
    let v: Vec<Vec2> = points
        .iter()
        .map(|&(x, y)| Vec2::new(x * 1e-3, y * 1e-3))
        .collect();
    Outline::new(&v, true).expect("valid outline")
}

fn regular(n: usize, r: f64, phase: f64) -> Outline {
    let v: Vec<Vec2> = (0..n)
        .map(|k| {
            let a = phase + TAU * k as f64 / n as f64;
            Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    Outline::new(&v, true).unwrap()
}

#[test]
fn square_support_is_a_times_abs_cos_plus_abs_sin() {
    let a = 3e-3;
    let sq = polygon_mm(&[(-3.0, -3.0), (3.0, -3.0), (3.0, 3.0), (-3.0, 3.0)]);
    let map = SupportMap::new(&sq);
    for k in 0..=3600 {
        let alpha = -TAU + 2.0 * TAU * k as f64 / 3600.0;
        let q = map.query(alpha);
        let exact = a * (alpha.cos().abs() + alpha.sin().abs());
        assert!(
            (q.h - exact).abs() < 1e-15,
            "α = {alpha}: {} vs {exact}",
            q.h
        );
        // The arm is dh/dα = a(−sign(cos)·sin + sign(sin)·cos) away from flush angles.
        if (alpha / (PI / 2.0)).fract().abs() > 1e-6 {
            let d = a * (-alpha.cos().signum() * alpha.sin() + alpha.sin().signum() * alpha.cos());
            assert!((q.arm - d).abs() < 1e-15, "arm at {alpha}");
        }
    }
}

#[test]
fn regular_polygon_support_and_locks() {
    for n in [3usize, 5, 6, 12, 360] {
        let r = 10e-3;
        let phase = 0.3;
        let poly = regular(n, r, phase);
        let map = SupportMap::new(&poly);
        let sector = TAU / n as f64;
        for k in 0..1000 {
            let alpha = -7.0 + 14.0 * k as f64 / 1000.0;
            // Distance from α to the nearest vertex angle.
            let d = (alpha - phase).rem_euclid(sector);
            let delta = d.min(sector - d);
            assert!(
                (map.query(alpha).h - r * delta.cos()).abs() < 1e-15,
                "n = {n}"
            );
        }
        // Every edge is a lock: h = R cos(π/n), margin = R sin(π/n), and basins are
        // bounded by unstable points at the vertices, one sector apart.
        let shift = 1.0;
        let a = analyse(&map, shift, 0.0, TAU, 0.0, 0.0);
        assert_eq!(a.locks.len(), n, "n = {n}");
        assert_eq!(a.unstable.len(), n, "n = {n}");
        for l in &a.locks {
            assert!((l.h - r * (PI / n as f64).cos()).abs() < 1e-15);
            assert!((l.margin() - r * (PI / n as f64).sin()).abs() < 1e-14);
            assert!((l.width() - 2.0 * r * (PI / n as f64).sin()).abs() < 1e-14);
        }
        for w in a.unstable.windows(2) {
            assert!((w[1] - w[0] - sector).abs() < 1e-12);
        }
        // Unstable points are where the foot passes a vertex: θ = shift − φ_vertex.
        for &u in &a.unstable {
            let phi = shift - u;
            let m = ((phi - phase) / sector).round();
            assert!((phi - phase - m * sector).abs() < 1e-12);
        }
    }
}

/// A facet on top (normal 90°, distance 5 mm) from x_lo = −2 mm to x_hi = +3 mm, with
/// far-away lower corners, so both facet ends stay sharp corners.
fn single_facet() -> Outline {
    // t = (−1, 0) at normal 90°: start (x_lo) at (2, 5), end (x_hi) at (−3, 5).
    polygon_mm(&[(4.0, -4.0), (2.0, 5.0), (-3.0, 5.0), (-4.0, -4.0)])
}

#[test]
fn single_facet_lock_margin_and_basin_from_its_end_points() {
    let map = SupportMap::new(&single_facet());
    let shift = 90f64.to_radians();
    let a = analyse(
        &map,
        shift,
        (-40f64).to_radians(),
        40f64.to_radians(),
        0.0,
        0.0,
    );
    assert_eq!(a.locks.len(), 1);
    let l = &a.locks[0];
    assert!(l.theta.abs() < 1e-15);
    assert!((l.h - 5e-3).abs() < 1e-15);
    assert!((l.x_lo + 2e-3).abs() < 1e-15 && (l.x_hi - 3e-3).abs() < 1e-15);
    assert!((l.margin() - 2e-3).abs() < 1e-15);
    // Basin edges: the foot passes the facet's end corners.
    assert!(
        (l.basin.0 + (3.0f64 / 5.0).atan()).abs() < 1e-12,
        "{:?}",
        l.basin
    );
    assert!(
        (l.basin.1 - (2.0f64 / 5.0).atan()).abs() < 1e-12,
        "{:?}",
        l.basin
    );
    // The flush angle moves with the outline: turned by γ, it locks at −γ.
    for g in [-0.3f64, 0.1, 0.25] {
        let v: Vec<Vec2> = single_facet()
            .vertices()
            .iter()
            .map(|p| {
                let (s, c) = g.sin_cos();
                Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
            })
            .collect();
        let m = SupportMap::new(&Outline::new(&v, true).unwrap());
        let b = analyse(&m, shift, -0.8, 0.8, 0.0, 0.0);
        assert_eq!(b.locks.len(), 1);
        assert!((b.locks[0].theta + g).abs() < 1e-12);
    }
}

#[test]
fn friction_extends_the_hold_range_by_the_friction_angle() {
    let map = SupportMap::new(&single_facet());
    let shift = 90f64.to_radians();
    let mu: f64 = 0.1;
    let a = analyse(
        &map,
        shift,
        (-40f64).to_radians(),
        40f64.to_radians(),
        mu,
        0.0,
    );
    let l = &a.locks[0];
    let (lo, hi) = l.friction_hold.unwrap();
    assert!((hi - ((2.0f64 / 5.0).atan() + mu.atan())).abs() < 1e-12);
    assert!((lo - (-(3.0f64 / 5.0).atan() - mu.atan())).abs() < 1e-12);
    // And |x| = μ·h exactly at the ends of the hold range.
    for th in [lo, hi] {
        let q = map.query(shift - th);
        assert!((q.arm.abs() - mu * q.h).abs() < 1e-15);
    }
}

#[test]
fn a_polygon_flank_shows_one_unstable_point_not_a_micro_lock() {
    // A circle arc approximated by 3600 edges has a foot inside every edge; with the
    // minimum lock width every edge counts as curvature, without it every edge locks.
    let poly = regular(3600, 10e-3, 0.0);
    let map = SupportMap::new(&poly);
    let raw = analyse(&map, 1.0, 0.0, 0.1, 0.0, 0.0);
    assert!(raw.locks.len() > 50);
    let smooth = analyse(&map, 1.0, 0.0, 0.1, 0.0, 0.2e-3);
    assert!(smooth.locks.is_empty());
}
