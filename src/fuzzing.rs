//! The entry points of the fuzz targets (`fuzz/`, run by `tools/fuzz.sh`) and of the
//! corpus-replay test: each takes arbitrary bytes, feeds them to one parser or geometry
//! entry point and returns whether the input was accepted. None of them may panic,
//! whatever the bytes; a rejected input must come back as an input error naming the
//! file it is about (the scene, or a file it names).

use std::path::Path;

use crate::geometry::{CheckParams, Outline, check};
use crate::scene::json::decode;
use crate::scene::{parse_csv, parse_lift_table, parse_profile, scene_from_text};

/// Input errors only: whatever the bytes, a rejection is an input error (bad content,
/// a file that cannot be read, a bad parameter), which names the file it is about and
/// the place in it — never an output, recording or internal error, never a panic.
fn accepted(r: crate::Result<()>) -> bool {
    match r {
        Ok(()) => true,
        Err(e) => {
            assert!(e.is_bad_input(), "not an input error: {e}");
            let m = e.to_string();
            let names_a_file = match &e {
                crate::Error::Input { file, .. } => m.contains(&*file.to_string_lossy()),
                crate::Error::Read { path, .. } => m.contains(&*path.to_string_lossy()),
                _ => true,
            };
            assert!(names_a_file, "an error that does not name its file: {m}");
            false
        }
    }
}

/// A scene file's text, built (parsed, validated, the mechanism set up) as if it were
/// `scenes/fuzz.json` in `repo` (so that its relative profile paths resolve); the run
/// itself is not started.
pub fn scene(repo: &Path, bytes: &[u8]) -> bool {
    let file = repo.join("scenes/fuzz.json");
    accepted(
        decode(&file, bytes.to_vec()).and_then(|t| scene_from_text(&file, &t, &[]).map(|_| ())),
    )
}

/// A sprag profile's JSON text, parsed and checked with the default check parameters.
pub fn profile(bytes: &[u8]) -> bool {
    let file = Path::new("fuzz.json");
    accepted(decode(file, bytes.to_vec()).and_then(|t| {
        parse_profile(file, &t).map(|p| {
            let _ = check(&p.name, &p.outline, &CheckParams::default());
        })
    }))
}

/// A lift table's text, as CSV (first byte even) or JSON (odd), interpolated at a few
/// angles.
pub fn lift_table(bytes: &[u8]) -> bool {
    let Some((&first, rest)) = bytes.split_first() else {
        return false;
    };
    let file = Path::new(if first % 2 == 0 {
        "fuzz.csv"
    } else {
        "fuzz.json"
    });
    accepted(decode(file, rest.to_vec()).and_then(|t| {
        parse_lift_table(file, &t, "cam_deg").map(|table| {
            for i in 0..8 {
                let (l, dl, ddl) = table.eval(i as f64 * 0.9);
                assert!(
                    l.is_finite() && dl.is_finite() && ddl.is_finite(),
                    "spline not finite"
                );
            }
        })
    }))
}

/// An outline's CSV text (`x_mm,y_mm` rows): the outline built and the self-lock check
/// run with the default parameters.
pub fn outline(bytes: &[u8]) -> bool {
    let file = Path::new("fuzz.csv");
    accepted(decode(file, bytes.to_vec()).and_then(|t| {
        let rows = parse_csv(file, &t)?;
        let points: Vec<_> = rows.iter().map(|r| r.0).collect();
        let outline = Outline::new(&points, true)
            .map_err(|e| crate::Error::input(file, "outline", e.to_string()))?;
        let _ = check("fuzz", &outline, &CheckParams::default());
        Ok(())
    }))
}
