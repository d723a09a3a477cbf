//! `vvl check PROFILE`.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use vvl::geometry::{
    CheckParams, CheckReport, DEFAULT_ANGLE_TOL_DEG, DEFAULT_MIN_FACET_WIDTH_M,
    DEFAULT_MIN_MARGIN_M, check,
};
use vvl::hydraulics::PortCGeometry;
use vvl::record::{
    connect_stream, finish_recording, flush_stream, golden, is_stdout, open_recording,
    record_check, write_atomic,
};
use vvl::scene::{ProfileForm, load_profile};

use super::{EXIT_FAILED, EXIT_OK, Pair};

/// Arguments of `vvl check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Sprag cam profile: JSON (`outline_mm` or `facets`) or CSV (`x_mm,y_mm`).
    profile: PathBuf,
    /// Take the geometry (shift direction, swing, middle angle, port C dead band) from
    /// this scene; a flag below overrides one value of it.
    #[arg(long, value_name = "SCENE")]
    scene: Option<PathBuf>,
    /// World direction of the shift axis (deg) [default: from --scene, else the
    /// profile's `geometry`, else 90].
    #[arg(long, allow_negative_numbers = true)]
    shift_deg: Option<f64>,
    /// End stops LO,HI (deg) [default: from --scene, else the profile's `geometry`, else
    /// 0,105].
    #[arg(long, allow_hyphen_values = true)]
    swing_deg: Option<Pair>,
    /// Middle lock angle (deg) [default: from --scene, else the profile's `geometry`,
    /// else the reference actuator's port C angle, 52.5].
    #[arg(long, allow_negative_numbers = true)]
    middle_deg: Option<f64>,
    /// Required lock margin (mm).
    #[arg(long, default_value_t = DEFAULT_MIN_MARGIN_M * 1e3, allow_negative_numbers = true)]
    min_margin_mm: f64,
    /// Half-width of the port-C dead band (deg) [default: from --scene, else the
    /// profile's `geometry`, else the default actuator's, 2.728].
    #[arg(long, allow_negative_numbers = true)]
    dead_band_deg: Option<f64>,
    /// Static friction coefficient μ at the retainer face (0: no friction).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    friction: f64,
    /// Sampling step of the curve (deg); locks and basin edges are solved exactly.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    step_deg: f64,
    /// Tolerance on the lock angles (deg).
    #[arg(long, default_value_t = DEFAULT_ANGLE_TOL_DEG, allow_negative_numbers = true)]
    angle_tol_deg: f64,
    /// Narrowest flush facet that counts as a lock (mm); narrower ones are taken as the
    /// discretised curvature of a flank.
    #[arg(long, default_value_t = DEFAULT_MIN_FACET_WIDTH_M * 1e3, allow_negative_numbers = true)]
    min_facet_mm: f64,
    /// Print the JSON report on stdout (instead of the summary).
    #[arg(long)]
    json: bool,
    /// Write the JSON report to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) of the swing to FILE.
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    rrd: Option<PathBuf>,
    /// Stream the recording to a running viewer (`rerun`): `--connect` or `--connect=HOST[:PORT]`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = "127.0.0.1")]
    connect: Option<String>,
    /// Add the sampled curve to the report.
    #[arg(long)]
    samples: bool,
    /// Compare the report with a golden one; every difference is listed, exit 1 on any.
    #[arg(long, value_name = "GOLDEN.json")]
    expect: Option<PathBuf>,
    /// With --expect: write the report as the new golden instead of comparing.
    #[arg(long, requires = "expect")]
    bless: bool,
}

/// The check's parameters from the profile's own `geometry`, else the defaults (90°,
/// 0°…105°, the default actuator's port C), with the default tolerances.
pub(super) fn default_params(profile: &vvl::scene::Profile) -> CheckParams {
    let port = PortCGeometry::reference();
    let mut p = CheckParams {
        shift: 90f64.to_radians(),
        swing: (0.0, 105f64.to_radians()),
        middle: port.center,
        dead_band: port.dead_band_half_width(),
        ..CheckParams::default()
    };
    if let Some(g) = &profile.geometry {
        p.shift = g.shift;
        p.swing = g.swing;
        p.middle = g.middle;
        if let Some(d) = g.dead_band {
            p.dead_band = d;
        }
    }
    p
}

/// Takes the scene's geometry (shift, swing, middle, port C's dead band) into `p`; only
/// its geometry is taken, so its own profile need not pass.
pub(super) fn scene_geometry(p: &mut CheckParams, path: &std::path::Path) -> vvl::Result<()> {
    let scene = vvl::scene::load_scene(path, &["sim.allow_invalid_profile=true".to_string()])?;
    let q = &scene.check.params;
    p.shift = q.shift;
    p.swing = q.swing;
    p.middle = q.middle;
    p.dead_band = q.dead_band;
    Ok(())
}

/// Where the check's geometry comes from, in order: a flag, `--scene`, the profile's
/// `geometry`, the defaults (90°, 0°…105°, the default actuator's port C).
fn geometry(a: &CheckArgs, profile: &vvl::scene::Profile) -> anyhow::Result<CheckParams> {
    let mut p = default_params(profile);
    if let Some(path) = &a.scene {
        scene_geometry(&mut p, path)?;
    }
    if let Some(x) = a.shift_deg {
        p.shift = x.to_radians();
    }
    if let Some(w) = a.swing_deg {
        p.swing = (w.0.to_radians(), w.1.to_radians());
    }
    if let Some(x) = a.middle_deg {
        p.middle = x.to_radians();
    }
    if let Some(x) = a.dead_band_deg {
        p.dead_band = x.to_radians();
    }
    Ok(CheckParams {
        min_margin: a.min_margin_mm * 1e-3,
        friction: a.friction,
        step: a.step_deg.to_radians(),
        angle_tol: a.angle_tol_deg.to_radians(),
        min_facet_width: a.min_facet_mm * 1e-3,
        ..p
    })
}

pub fn run(a: CheckArgs) -> anyhow::Result<u8> {
    let profile = load_profile(&a.profile)?;
    let params = geometry(&a, &profile)?;
    params.validate().map_err(vvl::Error::from)?;
    // Every output checked before the check: the profile, a scene and a golden compared
    // against are inputs (a golden being blessed is an output).
    let mut inputs = vec![a.profile.clone()];
    inputs.extend(a.scene.clone());
    let blessed = if a.bless { a.expect.clone() } else { None };
    if !a.bless {
        inputs.extend(a.expect.clone());
    }
    let dests = super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out), ("--rrd", &a.rrd), ("--expect", &blessed)]),
        &inputs,
        a.json,
    )?;
    let summary_to_stderr = dests.iter().any(is_stdout);
    let result = check(&profile.name, &profile.outline, &params).map_err(vvl::Error::from)?;
    let mut report = result.report.clone();
    if a.samples {
        report.samples = Some(result.samples.clone());
    }
    let json = vvl::record::json_text(&report).context("serialising the report")?;

    // All outputs from this run, even with another run writing the same ones.
    let _writing = super::write_phase();
    let _lock = vvl::record::lock_outputs(&dests)?;
    if let Some(out) = &a.out {
        write_atomic(out, json.as_bytes())?;
    }
    if let Some(path) = &a.rrd {
        let (rec, staged) = open_recording("vvl_check", &format!("check-{}", profile.name), path)?;
        record_check(&rec, &result, profile.outline.vertices()).map_err(|e| {
            vvl::Error::Record {
                path: path.clone(),
                message: e.to_string(),
            }
        })?;
        finish_recording(rec, staged)?;
    }
    if let Some(addr) = &a.connect {
        let rec = connect_stream("vvl_check", format!("check-{}", profile.name), addr)?;
        record_check(&rec, &result, profile.outline.vertices()).map_err(|e| {
            vvl::Error::Record {
                path: addr.into(),
                message: e.to_string(),
            }
        })?;
        flush_stream(rec, addr)?;
    }
    if a.json {
        out!("{json}");
    } else {
        let mut o: Box<dyn std::io::Write> = if summary_to_stderr {
            Box::new(std::io::stderr().lock())
        } else {
            Box::new(std::io::stdout().lock())
        };
        print_summary(
            &mut *o,
            &report,
            matches!(profile.form, ProfileForm::Facets(_)),
        );
    }

    let mut code = if report.valid { EXIT_OK } else { EXIT_FAILED };
    if let Some(golden_path) = &a.expect {
        if a.bless {
            write_atomic(golden_path, json.as_bytes())?;
            eprintln!("blessed {}", golden_path.display());
        } else {
            let text = vvl::scene::json::read_input(golden_path)?;
            let expected: serde_json::Value = vvl::scene::json::parse(golden_path, &text)?;
            let actual: serde_json::Value =
                serde_json::from_str(&json).context("re-reading the report")?;
            let diffs = golden::compare(&expected, &actual);
            if diffs.is_empty() {
                eprintln!("golden {}: no differences", golden_path.display());
            } else {
                eprintln!(
                    "golden {}: {} difference(s)",
                    golden_path.display(),
                    diffs.len()
                );
                for d in &diffs {
                    eprintln!("  {d}");
                }
                code = EXIT_FAILED;
            }
        }
    }
    Ok(code)
}

fn print_summary(o: &mut dyn std::io::Write, r: &CheckReport, from_facets: bool) {
    let _ = writeln!(
        o,
        "profile {} ({} vertices{}, {})",
        r.profile,
        r.vertices,
        if from_facets { " from facets" } else { "" },
        r.orientation
    );
    let _ = writeln!(
        o,
        "shift {}°, swing {}°…{}°, middle {}°, dead band ±{:.3}°, μ = {}",
        r.shift_deg, r.swing_deg[0], r.swing_deg[1], r.middle_deg, r.dead_band_deg, r.friction
    );
    let _ = writeln!(o, "locks:");
    for l in &r.locks {
        let _ = writeln!(
            o,
            "  θ = {:9.4}°  retainer {:8.4} mm  margin {:7.4} mm  width {:7.4} mm  basin {:8.3}°…{:8.3}°{}{}",
            super::nz(l.theta_deg, 4),
            super::nz(l.retainer_mm, 4),
            super::nz(l.margin_mm, 4),
            super::nz(l.facet_width_mm, 4),
            super::nz(l.basin_deg[0], 3),
            super::nz(l.basin_deg[1], 3),
            l.friction_hold_deg.map_or(String::new(), |h| format!(
                "  friction hold {:.3}°…{:.3}°",
                super::nz(h[0], 3),
                super::nz(h[1], 3)
            )),
            l.target
                .map_or("  (unexpected)".to_string(), |t| format!("  ({t})"))
        );
    }
    if r.locks.is_empty() {
        let _ = writeln!(o, "  none");
    }
    let unstable: Vec<String> = r.unstable_deg.iter().map(|u| format!("{u:.4}°")).collect();
    let _ = writeln!(
        o,
        "unstable points: {}",
        if unstable.is_empty() {
            "none".into()
        } else {
            unstable.join(", ")
        }
    );
    let _ = writeln!(o, "checks:");
    for c in &r.checks {
        let _ = writeln!(
            o,
            "  {:4}  {:28} {:>12}  (limit {})",
            if c.ok { "ok" } else { "FAIL" },
            c.name,
            c.value.map_or("—".to_string(), |v| format!("{v:.6}")),
            c.limit
        );
    }
    let _ = writeln!(o, "valid: {}", if r.valid { "yes" } else { "NO" });
}
