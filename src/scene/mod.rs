//! Input files → checked domain types: sprag profiles and scenes.
//!
//! Parsing goes raw serde structs (`deny_unknown_fields`) → validated types, and every
//! error names the file, the key path or line, and what is wrong. A scene is validated
//! section by section (one module each) with one `validate` helper.

mod control_section;
mod geometry_section;
mod hydraulics_section;
mod intermediate;
pub mod json;
mod lift_table;
mod load_section;
mod mechanism_section;
mod overrides;
mod profile;
mod scene_file;
mod sim_section;
mod validate;
pub mod work;

pub use intermediate::{IntermediateCam, load_intermediate};
pub use lift_table::{load_lift_table, parse_lift_table};
pub use load_section::{TABLE_CACHE_ENTRIES, TableCache};
pub use mechanism_section::{MAX_POLYGON_VERTICES, output_contour_vertices};
pub use overrides::apply_set;
pub use profile::{
    MAX_VERTICES, Profile, ProfileForm, ProfileGeometry, load_profile, parse_csv, parse_profile,
    parse_profile_json, parse_two_columns, profile_schema,
};
pub use scene_file::{
    Scene, load_scene, load_scene_cached, profile_value, scene_from_text, scene_profile_value,
    scene_schema, sha256_hex,
};
pub use sim_section::MAX_OUTPUT_ROWS;
pub use work::{WorkEstimate, WorkLimits};
