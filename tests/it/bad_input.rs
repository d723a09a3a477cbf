//! Bad input: exit code 2 and one message naming the file, the key path or line, and
//! what is wrong; never a panic.

use crate::common::{tempdir, vvl, write};

/// Writes `text` as `name`, runs `vvl check` on it and checks exit 2 and that stderr
/// names the file and contains every `needle`.
fn rejects(name: &str, text: &str, needles: &[&str]) {
    let dir = tempdir();
    let p = write(dir.path(), name, text);
    let r = vvl(["check".as_ref(), p.as_os_str()]);
    assert_eq!(r.code, 2, "{name}: exit {} stderr {}", r.code, r.stderr);
    assert!(
        r.stderr.contains(name),
        "{name}: file not named in: {}",
        r.stderr
    );
    for n in needles {
        assert!(r.stderr.contains(n), "{name}: `{n}` not in: {}", r.stderr);
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "one message: {}", r.stderr);
}

const SQUARE: &str = r#"[[-5,-5],[5,-5],[5,5],[-5,5]]"#;

#[test]
fn malformed_json() {
    rejects(
        "malformed.json",
        r#"{"name": "x", "outline_mm": [[1, 2],, ]}"#,
        &["line 1 column", "expected value"],
    );
}

#[test]
fn truncated_json() {
    rejects(
        "truncated.json",
        "{\"name\": \"x\", \"outline_mm\": [[1, 2], [3,",
        &["line 1", "truncated"],
    );
}

#[test]
fn unknown_key_top_level_and_nested() {
    rejects(
        "unknown.json",
        &format!(r#"{{"name": "x", "outline_mm": {SQUARE}, "colour": 3}}"#),
        &["unknown field `colour`"],
    );
    rejects(
        "unknown_nested.json",
        r#"{"name": "x", "facets": [{"normal_deg": 0, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1, "distance_in": 3}]}"#,
        &["facets[0]", "unknown field `distance_in`"],
    );
}

#[test]
fn missing_keys() {
    rejects(
        "no_name.json",
        &format!(r#"{{"outline_mm": {SQUARE}}}"#),
        &["missing field `name`"],
    );
    rejects(
        "no_outline.json",
        r#"{"name": "x"}"#,
        &["missing field `outline_mm` or `facets`"],
    );
    rejects(
        "facet_missing.json",
        r#"{"name": "x", "facets": [{"normal_deg": 0, "distance_mm": 5, "x_lo_mm": -1}]}"#,
        &["facets[0]", "missing field `x_hi_mm`"],
    );
}

#[test]
fn non_number_and_non_finite_coordinates() {
    rejects(
        "string.json",
        r#"{"name": "x", "outline_mm": [[-5,-5],[5,"five"],[5,5]]}"#,
        &["outline_mm[1][1]", "invalid type"],
    );
    rejects(
        "huge.json",
        r#"{"name": "x", "outline_mm": [[-5,-5],[5,1e999],[5,5]]}"#,
        &["number out of range"],
    );
    rejects(
        "three.json",
        r#"{"name": "x", "outline_mm": [[-5,-5,1],[5,5],[5,5]]}"#,
        &["outline_mm[0]", "expected a point [x, y], found 3 numbers"],
    );
}

#[test]
fn too_few_distinct_points() {
    rejects(
        "two.json",
        r#"{"name": "x", "outline_mm": [[0,0],[1,0],[1,0.0000000000001],[0,0]]}"#,
        &["only 2 distinct point"],
    );
}

#[test]
fn self_intersecting_outline() {
    rejects(
        "bowtie.json",
        r#"{"name": "x", "outline_mm": [[-5,-5],[5,5],[5,-5],[-5,5]]}"#,
        &["self-intersecting", "crosses edge"],
    );
}

#[test]
fn non_convex_outline_names_the_vertex_and_turn() {
    rejects(
        "dent.json",
        r#"{"name": "x", "outline_mm": [[-5,-5],[5,-5],[5,5],[0,1],[-5,5]]}"#,
        &["outline_mm[3]", "non-convex at point 3", "the wrong way"],
    );
}

#[test]
fn axis_outside_outline() {
    rejects(
        "offset.json",
        r#"{"name": "x", "outline_mm": [[1,1],[5,1],[5,5],[1,5]]}"#,
        &["axis (0, 0) is not inside"],
    );
}

#[test]
fn facet_errors_name_the_facet_key() {
    rejects(
        "span.json",
        r#"{"name": "x", "facets": [
            {"normal_deg": 0, "distance_mm": 5, "x_lo_mm": 1, "x_hi_mm": -1},
            {"normal_deg": 120, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1},
            {"normal_deg": 240, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1}]}"#,
        &["facets[0].x_hi_mm", "must be less than"],
    );
    rejects(
        "past_corner.json",
        r#"{"name": "x", "facets": [
            {"normal_deg": 0, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 9.5},
            {"normal_deg": 120, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1},
            {"normal_deg": 240, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1}]}"#,
        &["facets[0].x_hi_mm", "runs past the corner"],
    );
    rejects(
        "gap.json",
        r#"{"name": "x", "facets": [
            {"normal_deg": 0, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1},
            {"normal_deg": 90, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1},
            {"normal_deg": 180, "distance_mm": 5, "x_lo_mm": -1, "x_hi_mm": 1}]}"#,
        &["facets", "gap of 180"],
    );
}

#[test]
fn csv_errors_name_the_line() {
    rejects(
        "units.csv",
        "x_in,y_in\n1,2\n",
        &["line 1", "not `x_mm,y_mm`", "millimetres"],
    );
    rejects(
        "nan.csv",
        "x_mm,y_mm\n-5,-5\n5,NaN\n5,5\n",
        &["line 3", "not a finite number"],
    );
    rejects(
        "word.csv",
        "-5,-5\n5,five\n5,5\n",
        &["line 2", "`five` is not a number"],
    );
    rejects(
        "fields.csv",
        "-5,-5\n5,5,5\n",
        &["line 2", "expected 2 fields"],
    );
    rejects(
        "dent.csv",
        "# a comment\n-5,-5\n5,-5\n5,5\n0,1\n-5,5\n",
        &["line 5", "non-convex"],
    );
}

#[test]
fn missing_file() {
    let r = vvl(["check", "no/such/profile.json"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("no/such/profile.json") && r.stderr.contains("cannot read"),
        "{}",
        r.stderr
    );
}

#[test]
fn impossible_parameters() {
    let p = "profiles/reference_sprag.json";
    for (args, needle) in [
        (vec!["--swing-deg", "10,5"], "--swing-deg"),
        (vec!["--step-deg", "0"], "--step-deg"),
        (vec!["--middle-deg", "200"], "--middle-deg"),
        (vec!["--friction", "-1"], "--friction"),
        (vec!["--min-margin-mm", "NaN"], "--min-margin-mm"),
    ] {
        let mut a = vec!["check", p];
        a.extend(args.iter().copied());
        let r = vvl(&a);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    }
    // clap's own usage errors exit 2 too.
    let r = vvl(["check", p, "--swing-deg", "abc"]);
    assert_eq!(r.code, 2);
}

#[test]
fn lenient_json_is_refused_in_the_files_vocabulary() {
    // A duplicate key is named at its own path (serde_json would keep the last one).
    rejects(
        "duplicate.json",
        &format!(r#"{{"name": "x", "outline_mm": {SQUARE}, "name": "y"}}"#),
        &["name: appears twice", "keys must be unique"],
    );
    // A struct written as an array of its fields (serde's sequence form) is refused,
    // with no Rust type name in the message.
    rejects(
        "array_struct.json",
        r#"{"name": "x", "facets": [[0, 5, -1, 1]]}"#,
        &[
            "facets[0]: expected an object with the keys `normal_deg`",
            "found an array",
        ],
    );
    // NaN and Infinity are named as such.
    rejects(
        "nan.json",
        r#"{"name": "x", "outline_mm": [[NaN, 1], [2, 3], [4, 5]]}"#,
        &["`NaN` is not a JSON number"],
    );
    rejects(
        "inf.json",
        r#"{"name": "x", "outline_mm": [[-Infinity, 1], [2, 3], [4, 5]]}"#,
        &["`-Infinity` is not a JSON number"],
    );
    // A byte-order mark is named, not "expected value".
    rejects(
        "bom.json",
        &format!("\u{feff}{{\"name\": \"x\", \"outline_mm\": {SQUARE}}}"),
        &["byte-order mark"],
    );
}

#[test]
fn messages_have_no_rust_type_names_and_short_numbers() {
    let scene = crate::common::repo().join("scenes/reference.json");
    for (set, needle) in [
        ("sim=[1, 2]", "sim: expected an object with the keys"),
        ("sim.t_end_s=1e308", "1e308 must be > 0 and at most 1e6"),
        ("sim.t_end_s=\"x\"", "expected a number"),
        (
            "mechanism.polygons.lobe_vertices=-3",
            "expected a whole number",
        ),
    ] {
        let r = vvl([
            "run".as_ref(),
            scene.as_os_str(),
            "--set".as_ref(),
            set.as_ref(),
        ]);
        assert_eq!(r.code, 2, "{set}: {}", r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{set}: `{needle}` not in {}",
            r.stderr
        );
        for rust in ["f64", "usize", "struct Raw", "sequence", "u32"] {
            assert!(!r.stderr.contains(rust), "{set}: `{rust}` in {}", r.stderr);
        }
        assert!(r.stderr.len() < 400, "{set}: long message {}", r.stderr);
    }
}

#[test]
fn sections_that_do_not_fit_each_other_are_refused_before_the_run() {
    let scene = crate::common::repo().join("scenes/reference.json");
    for (set, key, needle) in [
        // The swing beyond what two vanes and two shoes leave of the turn.
        (
            "geometry.swing_deg.1=120",
            "geometry.swing_deg",
            "does not fit the rotor",
        ),
        // Port C partly beyond the rotor's outer radius.
        (
            "hydraulics.port_c.radius_mm=13.9",
            "hydraulics.port_c.radius_mm",
            "must lie on the vane face",
        ),
        // The camshaft moved so that the output contour starts pressed into the tappet.
        (
            "mechanism.camshaft_axis_mm.1=30",
            "mechanism.camshaft_axis_mm",
            "past the valve lash",
        ),
    ] {
        let r = vvl([
            "run".as_ref(),
            scene.as_os_str(),
            "--allow-invalid-profile".as_ref(),
            "--set".as_ref(),
            set.as_ref(),
        ]);
        assert_eq!(r.code, 2, "{set}: {}", r.stderr);
        assert!(
            r.stderr.contains(key) && r.stderr.contains(needle),
            "{set}: {}",
            r.stderr
        );
        assert!(r.stdout.is_empty(), "{set} ran: {}", r.stdout);
    }
}

#[test]
fn the_work_estimate_refuses_what_would_exceed_a_limit_and_its_key_raises_it() {
    let scene = crate::common::repo().join("scenes/reference.json");
    let sets = |extra: &[&str]| -> Vec<String> {
        let mut v = vec![
            "sim.t_end_s=20".to_string(),
            "sim.output_step_s=0.001".into(),
            "mechanism.step_s=1e-6".into(),
        ];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    // 2e7 mechanical steps: more than the default 1e7.
    let e = vvl::scene::load_scene(&scene, &sets(&[]))
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("sim.max_steps") && e.contains("2.000e7 mechanical steps"),
        "{e}"
    );
    assert!(e.contains("MiB of memory"), "{e}");
    let ok = vvl::scene::load_scene(&scene, &sets(&["sim.max_steps=1e8"])).expect("raised");
    assert_eq!(ok.work.mechanical_steps, 2e7);
    // 400 000 rows of the contact load: about 1.6 GiB, more than the default 1 GiB.
    let e = vvl::scene::load_scene(&scene, &["sim.t_end_s=100".to_string()])
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("sim.max_memory_mib") && e.contains("4.000e5 output rows"),
        "{e}"
    );
    let ok = vvl::scene::load_scene(
        &scene,
        &[
            "sim.t_end_s=100".to_string(),
            "sim.max_memory_mib=4096".into(),
        ],
    )
    .expect("raised");
    assert!(ok.work.memory_bytes > 1024.0 * 1048576.0);
    // Through the binary: exit 2 before any work.
    let r = vvl([
        "run".as_ref(),
        scene.as_os_str(),
        "--set".as_ref(),
        "sim.t_end_s=100".as_ref(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stdout.is_empty());
}
