//! Running the model: the stand-alone actuator with the table load now; the coupled
//! rapier step later (issue 4).

pub mod standalone;
pub mod summary;
pub mod table_load;

pub use standalone::{
    Command, Divergence, Event, OMEGA, RunOutput, RunSetup, Sample, Standalone, THETA, run,
};
pub use summary::{Summary, SwitchReport, summarise};
pub use table_load::{ForceShape, TableLoad};
