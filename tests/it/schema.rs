//! `vvl schema`: the JSON Schema of scenes and profiles, checked by an independent
//! validator (Python `jsonschema`, pinned in tools/requirements-rrd.txt): every scene and
//! profile of the repository validates, and the structural faults of the bad-input
//! tests (unknown key, wrong type, missing key, an array for an object) are rejected.

use crate::common::{repo, rerun_python, tempdir, vvl};

const VALIDATE: &str = r#"
import json, sys
import jsonschema
schema = json.load(open(sys.argv[1]))
v = jsonschema.Draft202012Validator(schema)
out = {}
for f in sys.argv[2:]:
    errs = sorted(e.message for e in v.iter_errors(json.load(open(f))))
    out[f] = errs
print(json.dumps(out))
"#;

fn validate(schema: &std::path::Path, files: &[std::path::PathBuf]) -> Option<serde_json::Value> {
    let py = rerun_python()?;
    let out = std::process::Command::new(py)
        .arg("-c")
        .arg(VALIDATE)
        .arg(schema)
        .args(files)
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn the_schemas_accept_every_file_of_the_repo_and_reject_structural_faults() {
    let dir = tempdir();
    for kind in ["scene", "profile"] {
        let schema = dir.path().join(format!("{kind}.schema.json"));
        let r = vvl(["schema", kind, "--out", schema.to_str().unwrap()]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let folder = if kind == "scene" {
            "scenes"
        } else {
            "profiles"
        };
        let mut good: Vec<std::path::PathBuf> = std::fs::read_dir(repo().join(folder))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .filter(|p| kind == "scene" || !p.to_string_lossy().contains("intermediate"))
            .collect();
        good.sort();
        assert!(!good.is_empty());
        let base: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&good[0]).unwrap()).unwrap();
        // The structural faults the bad-input tests use, applied to a good file.
        let mut bad = Vec::new();
        let mut fault = |name: &str, f: &dyn Fn(&mut serde_json::Value)| {
            let mut v = base.clone();
            f(&mut v);
            let p = dir.path().join(format!("{kind}-{name}.json"));
            std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
            bad.push(p);
        };
        fault("unknown_key", &|v| {
            v["colour"] = serde_json::json!(3);
        });
        fault("missing_name", &|v| {
            v.as_object_mut().unwrap().remove("name");
        });
        fault("name_not_a_string", &|v| {
            v["name"] = serde_json::json!(7);
        });
        if kind == "scene" {
            fault("sim_as_array", &|v| {
                v["sim"] = serde_json::json!([1, 2, 3]);
            });
            fault("unknown_nested_key", &|v| {
                v["hydraulics"]["supply_pressure_psi"] = serde_json::json!(30);
            });
            fault("unknown_load_model", &|v| {
                v["load"]["model"] = serde_json::json!("magic");
            });
        } else {
            fault("facet_unknown_key", &|v| {
                v["facets"][0]["distance_in"] = serde_json::json!(3);
            });
            fault("facet_as_array", &|v| {
                v["facets"][0] = serde_json::json!([0, 5, -1, 1]);
            });
        }
        let Some(good_result) = validate(&schema, &good) else {
            return; // no Python reader outside CI (under CI a missing one fails)
        };
        for (f, errs) in good_result.as_object().unwrap() {
            assert_eq!(errs, &serde_json::json!([]), "{f} fails the {kind} schema");
        }
        let bad_result = validate(&schema, &bad).unwrap();
        for (f, errs) in bad_result.as_object().unwrap() {
            assert!(
                !errs.as_array().unwrap().is_empty(),
                "{f} passes the {kind} schema"
            );
        }
    }
}
