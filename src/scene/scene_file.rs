//! Scene files: raw serde structs (`deny_unknown_fields`, every unit in the
//! key name) → `--set` overrides on the JSON value → deserialisation with key paths →
//! validation, section by section, into a [`Scene`] (a [`RunSetup`] and, for the
//! contact load, a [`MechanismSetup`]).
//!
//! Every physical key is required (a scene is complete and says what it assumes);
//! only `description`, `assumptions` and `control.initial_swing_deg` (default: the
//! initial mode's lock angle) are optional. `assumptions` maps key paths
//! of the scene to the reason for the value, and each path must exist.
//!
//! Sections: `geometry` and `engine` ([`super::geometry_section`]), `hydraulics`
//! ([`super::hydraulics_section`]), `load` ([`super::load_section`]), `control`
//! ([`super::control_section`]), `sim` ([`super::sim_section`]), `mechanism`
//! ([`super::mechanism_section`]). The sprag profile's geometric check runs here, with
//! the scene's geometry: the table load's arm and the mechanism's lift levels come from
//! it. With the table load model the mechanism's lock cycles (one engine cycle at each
//! lock, a few thousand rapier steps) are run here too, once per scene.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::Value;

use super::control_section::{self, RawControl};
use super::geometry_section::{self, RawEngine, RawGeometry};
use super::hydraulics_section::{self, RawHydraulics};
use super::load_section::{self, RawLoad, TableCache};
use super::mechanism_section::output_contour_vertices;
use super::mechanism_section::{self, RawMechanism};
use super::overrides::{apply_set, has_path};
use super::profile::{Profile, load_profile};
use super::sim_section::{self, RawSim};
use super::validate::Validator;
use super::work::{WorkEstimate, WorkInputs};
use crate::coupling::{Crank, LoadModel, RunSetup, TableLoad};
use crate::coupling::{InputHash, Provenance};
use crate::error::Result;
use crate::geometry::{CheckParams, CheckResult, check};
use crate::mechanism::MechanismSetup;

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    #[serde(default)]
    assumptions: BTreeMap<String, String>,
    sprag_profile: String,
    /// Overrides of the sprag profile file's keys (`facets.1.distance_mm=10.2`),
    /// applied to its JSON before it is parsed; `--set sprag_profile.KEY=VALUE` adds
    /// one. So a study varies profile parameters as scene keys.
    #[serde(default)]
    sprag_profile_overrides: Vec<String>,
    geometry: RawGeometry,
    engine: RawEngine,
    hydraulics: RawHydraulics,
    load: RawLoad,
    control: RawControl,
    sim: RawSim,
    mechanism: RawMechanism,
}

/// A loaded, validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Every file the scene was read from: the scene itself, the sprag profile, the
    /// lobe table, the intermediate cam and its output contour (outputs must not
    /// overwrite any of them).
    pub inputs: Vec<PathBuf>,
    /// The SHA-256 of each of `inputs` (in their order), taken when the scene was
    /// loaded: the scene file's of the text that was parsed, each other's of the file
    /// read again as soon as the scene was built from it. A file edited during a run
    /// does not change what the run's provenance says it ran.
    pub input_hashes: Vec<InputHash>,
    /// The scene file.
    pub path: PathBuf,
    /// The JSON after overrides (echoed into outputs).
    pub value: Value,
    /// The sprag profile.
    pub profile: Profile,
    /// The profile's geometric check with the scene's geometry (gives the table arm
    /// x(θ) and the one support map of the profile).
    pub check: CheckResult,
    /// What the run needs.
    pub setup: RunSetup,
    /// Assumed values and their reasons.
    pub assumptions: BTreeMap<String, String>,
    /// The load model.
    pub load_model: LoadModel,
    /// The rapier mechanism (the scene's `mechanism` section).
    pub mechanism: MechanismSetup,
    /// The mechanism's lift levels at the high, middle and low locks (m): the analytic
    /// peak lift of the lobe → lever → tappet chain with the pivot at each lock.
    pub lift_levels: [f64; 3],
    /// The table load, from the mechanism's lock cycles (with `load.model = table`).
    pub table: Option<TableLoad>,
    /// The run's work, estimated before any dynamics (within the scene's limits).
    pub work: WorkEstimate,
    /// The `--set` overrides as given.
    pub overrides: Vec<String>,
}

/// The JSON Schema (draft 2020-12) of scene files, generated from the parser's own
/// types: the keys, their types, which are required, no others. Ranges and the checks
/// between sections are the validator's (an error names them), not the schema's.
pub fn scene_schema() -> Value {
    serde_json::to_value(schemars::schema_for!(RawScene)).unwrap_or(Value::Null)
}

/// The keys of a scene that name files (relative to the scene's directory).
pub const FILE_KEYS: [&str; 3] = [
    "sprag_profile",
    "mechanism.lobe_table",
    "mechanism.intermediate_cam",
];

impl Scene {
    /// Where a run of this scene comes from ([`Provenance`]): the version and commit,
    /// the overrides, the SHA-256 of every input file as it was loaded
    /// ([`Scene::input_hashes`]), and the effective scene with its file paths made
    /// absolute.
    pub fn provenance(&self) -> Provenance {
        let base = self.path.parent().unwrap_or(Path::new("."));
        let mut effective = self.value.clone();
        for key in FILE_KEYS {
            let mut node = Some(&mut effective);
            for part in key.split('.') {
                node = node.and_then(|n| n.get_mut(part));
            }
            if let Some(v) = node
                && let Some(rel) = v.as_str()
            {
                let joined = base.join(rel);
                let abs = std::fs::canonicalize(&joined).unwrap_or(joined);
                *v = Value::String(abs.to_string_lossy().into_owned());
            }
        }
        let inputs = self.input_hashes.clone();
        Provenance {
            vvl_version: env!("CARGO_PKG_VERSION"),
            vvl_commit: env!("VVL_GIT_COMMIT"),
            scene_file: self.path.to_string_lossy().into_owned(),
            overrides: self.overrides.clone(),
            inputs,
            effective_scene: effective,
        }
    }
}

/// Loads the scene at `path` with `--set` overrides.
pub fn load_scene(path: &Path, sets: &[String]) -> Result<Scene> {
    let text = super::json::read_input(path)?;
    scene_from_text(path, &text, sets)
}

/// [`load_scene`] taking the table load's lock cycles from `cache` when a scene loaded
/// with it before had the same mechanism, profile, rotor, engine and lock angles (a
/// study's runs that vary only the hydraulics share them; [`TableCache`]). The scene is
/// the same, bit for bit, as [`load_scene`] gives.
pub fn load_scene_cached(path: &Path, sets: &[String], cache: &TableCache) -> Result<Scene> {
    let text = super::json::read_input(path)?;
    scene_from_text_with(path, &text, sets, Some(cache))
}

/// Builds the scene from the text of the scene file at `path` (the files it names are
/// read relative to `path`'s directory) with `--set` overrides.
pub fn scene_from_text(path: &Path, text: &str, sets: &[String]) -> Result<Scene> {
    scene_from_text_with(path, text, sets, None)
}

fn scene_from_text_with(
    path: &Path,
    text: &str,
    sets: &[String],
    cache: Option<&TableCache>,
) -> Result<Scene> {
    let mut value: Value = super::json::parse_value(path, text)?;
    // `sprag_profile.KEY=VALUE` overrides a key of the profile file: it joins
    // `sprag_profile_overrides` (so the effective scene keeps it); the rest are the
    // scene's own.
    for s in sets {
        match s.split_once('=') {
            Some((k, v)) if k.trim().starts_with(PROFILE_PREFIX) => {
                let entry = format!("{}={v}", &k.trim()[PROFILE_PREFIX.len()..]);
                match value.get_mut("sprag_profile_overrides") {
                    Some(Value::Array(a)) => a.push(Value::String(entry)),
                    _ => {
                        if let Some(o) = value.as_object_mut() {
                            o.insert(
                                "sprag_profile_overrides".into(),
                                Value::Array(vec![Value::String(entry)]),
                            );
                        }
                    }
                }
            }
            _ => apply_set(path, &mut value, s)?,
        }
    }
    let raw: RawScene = super::json::from_value(path, value.clone())?;
    let v = Validator::new(path);
    for key in raw.assumptions.keys() {
        if !has_path(&value, key) {
            return Err(v.err(
                &format!("assumptions.{key}"),
                "names a key that is not in the scene",
            ));
        }
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let sprag_file = base.join(&raw.sprag_profile);
    let profile = if raw.sprag_profile_overrides.is_empty() {
        load_profile(&sprag_file)?
    } else {
        overridden_profile(&sprag_file, &raw.sprag_profile_overrides)?
    };
    let mut inputs = vec![path.to_path_buf(), sprag_file];
    let (setup, check) = build(&v, &raw, &profile)?;
    let mv = v.section("mechanism.");
    let hs = setup
        .targets
        .map(|th| check.map.query(check.params.shift - th).h);
    let mechanism = mechanism_section::build(
        &mv,
        &raw.mechanism,
        &mechanism_section::Context {
            crank_speed: setup.crank.speed,
            crank_start: setup.crank.start,
            shift: check.params.shift,
            output_step: setup.output_step,
            min_width: check.params.min_facet_width,
            high_lock_h: hs[0],
            contact: raw.load.model == LoadModel::Contact,
        },
        &mut inputs,
    )?;
    // The inputs' hashes now, while they are what was parsed.
    let input_hashes = inputs
        .iter()
        .enumerate()
        .map(|(k, p)| InputHash {
            path: p.to_string_lossy().into_owned(),
            sha256: if k == 0 {
                sha256_hex(text.as_bytes())
            } else {
                std::fs::read(p).map_or_else(|e| format!("unreadable: {e}"), |b| sha256_hex(&b))
            },
        })
        .collect();
    let h0 = check.map.query(check.params.shift - setup.initial_swing).h;
    let lift_levels = mechanism_section::check_reach(&mv, &mechanism, hs, h0)?;
    // The work, before the lock cycles of a table load or any other dynamics.
    let (lo, hi) = mechanism.output_range;
    let work = WorkEstimate::new(&WorkInputs {
        load: raw.load.model,
        t_end: setup.t_end,
        output_step: setup.output_step,
        mechanical_step: mechanism.rig.dt,
        crank_speed: setup.crank.speed,
        polygon_vertices: mechanism.lobe_vertices as f64
            + output_contour_vertices(
                lo.to_degrees(),
                hi.to_degrees(),
                mechanism.output_fine_step.to_degrees(),
                mechanism.output_coarse_step.to_degrees(),
            ),
    });
    if let Some((key, message)) = work.exceeds(&sim_section::limits(&v, &raw.sim)?) {
        return Err(v.err(key, message));
    }
    let table = match raw.load.model {
        LoadModel::Table => Some(load_section::table_load(
            &load_section::TableInputs {
                file: path,
                mech: &mechanism,
                sprag: &profile.outline,
                map: &check.map,
                rotor: &setup.rotor,
                crank: setup.crank,
                targets: setup.targets,
            },
            &check,
            cache,
        )?),
        LoadModel::Contact => None,
    };
    Ok(Scene {
        path: path.to_path_buf(),
        inputs,
        input_hashes,
        value,
        profile,
        check,
        setup,
        assumptions: raw.assumptions,
        load_model: raw.load.model,
        mechanism,
        lift_levels,
        table,
        work,
        overrides: sets.to_vec(),
    })
}

/// Validates the sections into the run's setup, with the profile's check.
fn build(v: &Validator, raw: &RawScene, profile: &Profile) -> Result<(RunSetup, CheckResult)> {
    if raw.name.trim().is_empty() {
        return Err(v.err("name", "must not be empty"));
    }
    let geometry = geometry_section::geometry(v, &raw.geometry)?;
    let engine = geometry_section::engine(v, &raw.engine)?;
    let hydraulics = hydraulics_section::build(v, &raw.hydraulics, &geometry)?;
    let arm_step = load_section::arm_step(v, &raw.load)?;
    let params = CheckParams {
        shift: geometry.shift,
        swing: geometry.swing,
        middle: geometry.middle,
        dead_band: hydraulics.circuit.port_c.dead_band_half_width(),
        step: arm_step,
        ..CheckParams::default()
    };
    let chk = check(&profile.name, &profile.outline, &params)
        .map_err(|e| v.err("geometry", e.to_string()))?;
    let targets = geometry.targets();
    let sim = sim_section::build(v, &raw.sim, hydraulics.circuit.supply_pressure_pa)?;
    if !chk.report.valid && !sim.allow_invalid_profile {
        let failed: Vec<String> = chk
            .report
            .checks
            .iter()
            .filter(|c| !c.ok)
            .map(|c| match c.value {
                Some(x) => format!("{} = {x:.4} (limit {})", c.name, c.limit),
                None => format!("{} (nothing to measure, limit {})", c.name, c.limit),
            })
            .collect();
        // Degrees as given (radians and back leave a few ulps).
        let deg = |r: f64| (r.to_degrees() * 1e6).round() / 1e6;
        return Err(v.err(
            "sprag_profile",
            format!(
                "the profile `{}` fails the self-lock check with this scene's geometry (shift {}°, swing {}°…{}°, middle {}°, port C dead band ±{:.3}°): {}; `vvl check` shows it with these values; fix the profile or the geometry, or set sim.allow_invalid_profile = true (`vvl run --allow-invalid-profile`) to run it anyway",
                profile.name,
                deg(params.shift),
                deg(params.swing.0),
                deg(params.swing.1),
                deg(params.middle),
                params.dead_band.to_degrees(),
                failed.join("; ")
            ),
        ));
    }
    let control = control_section::build(v, &raw.control, &geometry)?;
    let setup = RunSetup {
        initial_swing: control.initial_swing,
        name: raw.name.clone(),
        circuit: hydraulics.circuit,
        rotor: hydraulics.rotor,
        crank: Crank {
            speed: engine.crank_speed,
            start: engine.crank_start,
        },
        targets,
        initial_mode: control.initial_mode,
        schedule: control.schedule,
        advance_when_held: control.advance_when_held,
        t_end: sim.t_end,
        output_step: sim.output_step,
        integrator: sim.integrator,
        initial_step: sim.initial_step,
        max_pressure_pa: sim.max_pressure_pa,
        response_band: sim.response_band,
        dense_output: sim.dense_output,
    };
    Ok((setup, chk))
}

/// The prefix of a `--set` key that overrides a key of the sprag profile file.
pub const PROFILE_PREFIX: &str = "sprag_profile.";

/// The JSON profile at `file` with `overrides` (`KEY=VALUE`, `--set`'s form) applied
/// to its keys before it is parsed and checked.
fn overridden_profile(file: &Path, overrides: &[String]) -> Result<super::Profile> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        return Err(crate::error::Error::input(
            file,
            "(file)",
            "a CSV outline has no keys to override (sprag_profile_overrides); use a JSON profile",
        ));
    }
    let v = profile_value(file, overrides)?;
    super::profile::parse_profile_json(file, &v.to_string())
}

/// The JSON value of the profile file at `file` with `overrides` (`KEY=VALUE`, `--set`'s
/// form, as in `sprag_profile_overrides`) applied: the profile a scene actually runs,
/// as the file's own keys and units (a study's means are read from it).
pub fn profile_value(file: &Path, overrides: &[String]) -> Result<Value> {
    let text = super::json::read_input(file)?;
    let mut v = super::json::parse_value(file, &text)?;
    for o in overrides {
        apply_set(file, &mut v, o)?;
    }
    Ok(v)
}

/// The JSON value of `scene`'s sprag profile with the scene's `sprag_profile_overrides`
/// applied ([`profile_value`]); `None` for a CSV outline.
pub fn scene_profile_value(scene: &Scene) -> Result<Option<Value>> {
    let Some(file) = scene.inputs.get(1) else {
        return Ok(None);
    };
    if !file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        return Ok(None);
    }
    let overrides: Vec<String> = scene.value["sprag_profile_overrides"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    profile_value(file, &overrides).map(Some)
}

/// SHA-256 of `bytes` as lower-case hex (64 characters).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
