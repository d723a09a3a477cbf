//! Input files → checked domain types: profiles now, scenes later (SPEC §8).
//!
//! Parsing goes raw serde structs (`deny_unknown_fields`) → validated types, and every
//! error names the file, the key path or line, and what is wrong.

pub mod json;
mod profile;

pub use profile::{
    MAX_VERTICES, Profile, ProfileForm, load_profile, parse_csv, parse_profile_json,
};
