//! Fuzz target: [`vvl::fuzzing::scene`] must not panic on any bytes (the scene is read
//! as if it were in the repository's scenes/ directory).
#![no_main]

use std::path::Path;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let _ = vvl::fuzzing::scene(&repo, data);
});
