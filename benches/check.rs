//! Benchmark of `check`: a 3 600-vertex outline at 0.01° over 105° (10 501 angles).
//!
//! `cargo bench --bench check` prints the median wall time of the whole check
//! (closed-form analysis + sampled curve) and of the sampling alone, on one core.

use std::time::Instant;

use vvl::geometry::{CheckParams, Outline, SupportMap, Vec2, check, expand};
use vvl::scene::{ProfileForm, load_profile};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/reference_sprag.json");
    let profile = load_profile(&path).expect("reference profile");
    let ProfileForm::Facets(facets) = profile.form else {
        panic!("facet form expected")
    };
    // 5 facets × 2 ends + 5 flanks × (segments − 1) interior points ≈ 3 600 vertices.
    let pts: Vec<Vec2> = expand(&facets, 719).expect("expand");
    let outline = Outline::new(&pts, true).expect("outline");
    let params = CheckParams::default();
    let runs = 51;
    let mut full = Vec::new();
    let mut report = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = check("bench", &outline, &params).expect("check");
        full.push(t.elapsed().as_secs_f64());
        report = Some(r);
    }
    let r = report.expect("ran");
    let map = SupportMap::new(&outline);
    let mut sampling = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let mut acc = 0.0;
        for s in vvl::geometry::sample_angles(&params) {
            acc += map.query(params.shift - s).h;
        }
        std::hint::black_box(acc);
        sampling.push(t.elapsed().as_secs_f64());
    }
    println!(
        "check: {} vertices, {} samples, {} locks, valid = {}",
        outline.vertices().len(),
        r.samples.len(),
        r.report.locks.len(),
        r.report.valid
    );
    println!(
        "  full check (analysis + samples): median {:.3} ms over {runs} runs (goal ≤ 10 ms)",
        median(full) * 1e3
    );
    println!(
        "  support queries alone:           median {:.3} ms ({:.0} ns/query)",
        median(sampling.clone()) * 1e3,
        median(sampling) * 1e9 / r.samples.len() as f64
    );
}
