//! Running the model: the stand-alone actuator with the table load ([`run`]) or the
//! actuator coupled to the rapier mechanism with the contact load ([`run_contact`]).

pub mod contact;
pub mod mechanism_summary;
pub mod standalone;
pub mod summary;
pub mod table_load;

pub use contact::{Coupled, PhaseSeconds, VALVE_OPEN_M, run_contact};
pub use mechanism_summary::{LoadAuditReport, MechanismReport, ValveEvent, mechanism_report};
pub use standalone::{
    Command, Divergence, Event, OMEGA, RunOutput, RunSetup, Sample, Standalone, THETA, run,
};
pub use summary::{Summary, SwitchReport, summarise, summarise_scene};
pub use table_load::{ForceShape, TableLoad};

/// The load model of a run (`load.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadModel {
    /// `T = F(t)·x(θ)` from the table (the paper's model).
    Table,
    /// The rapier mechanism's contact torque.
    Contact,
}

impl LoadModel {
    /// The scene name.
    pub fn name(self) -> &'static str {
        match self {
            LoadModel::Table => "table",
            LoadModel::Contact => "contact",
        }
    }
}

/// Runs a validated scene with its load model: the stand-alone actuator with the table
/// load, or the actuator coupled to the rapier mechanism. `progress` gets the simulated
/// time after each output row.
pub fn run_scene(
    scene: &crate::scene::Scene,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, crate::mechanism::MechanismError> {
    match (scene.load_model, &scene.mechanism) {
        (LoadModel::Contact, Some(m)) => {
            run_contact(&scene.setup, m, &scene.profile.outline, progress)
        }
        // The scene refuses `contact` without a mechanism section.
        _ => Ok(run(&scene.setup, progress)),
    }
}
