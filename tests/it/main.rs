//! The integration tests of vvl, one binary; each module names the behaviour it pins.

mod bad_input;
mod bounds;
mod cli;
mod closed_forms;
mod common;
mod docs;
mod fuzz_corpus;
mod golden;
mod hydraulics;
mod invariances;
mod map;
mod mechanism;
mod outputs;
mod paper;
mod recording;
mod run_cli;
mod schema;
mod screenshot;
mod sweep;
mod tolerance;
mod validate;
