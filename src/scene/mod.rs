//! Input files → checked domain types: sprag profiles and scenes (SPEC §8).
//!
//! Parsing goes raw serde structs (`deny_unknown_fields`) → validated types, and every
//! error names the file, the key path or line, and what is wrong.

mod intermediate;
pub mod json;
mod lift_table;
mod mechanism_section;
mod profile;
mod run_scene;

pub use intermediate::{IntermediateCam, load_intermediate};
pub use lift_table::load_lift_table;
pub use profile::{
    MAX_VERTICES, Profile, ProfileForm, load_profile, parse_csv, parse_profile_json,
    parse_two_columns,
};
pub use run_scene::{MAX_OUTPUT_ROWS, Scene, apply_set, load_scene};
