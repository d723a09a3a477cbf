//! The fuzz corpus (`fuzz/corpus/<target>/`: the seeds, and every input a fuzzing run
//! found a fault with, once fixed) replays clean through the fuzz targets' entry points
//! (`vvl::fuzzing`): no panic, errors name their file, and the seeds that are valid files
//! of the repository are accepted.

use std::path::Path;

use crate::common::repo;

fn replay(target: &str, f: impl Fn(&[u8]) -> bool) -> (usize, usize) {
    let dir = repo().join("fuzz/corpus").join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus", dir.display());
    let mut accepted = 0;
    for file in &files {
        let bytes = std::fs::read(file).unwrap();
        let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&bytes)))
            .unwrap_or_else(|_| panic!("{target}: {} panics", file.display()));
        accepted += ok as usize;
    }
    (files.len(), accepted)
}

#[test]
fn fuzz_corpus_replays_clean() {
    let root = repo();
    let root: &Path = &root;
    let (n, ok) = replay("scene", |b| vvl::fuzzing::scene(root, b));
    assert!(ok >= 1 && n >= 1, "scene: {ok} of {n} accepted");
    let (n, ok) = replay("profile", vvl::fuzzing::profile);
    assert!(ok >= 5, "profile: {ok} of {n} accepted");
    let (n, ok) = replay("lift_table", vvl::fuzzing::lift_table);
    assert!(ok >= 1, "lift_table: {ok} of {n} accepted");
    let (n, ok) = replay("outline", vvl::fuzzing::outline);
    assert!(ok >= 1, "outline: {ok} of {n} accepted");
}
