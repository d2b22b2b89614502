//! The command line's operations on a mesh in memory, for other front ends (the Python
//! package, `fair batch`): the options as plain data with the command's defaults and
//! checks ([`FairSettings`], [`EnergySettings`]), the run of `fair IN -o OUT`
//! ([`FairJob`]), and the objects the commands print with `--json` ([`summary_json`],
//! [`info_json`], [`energy_json`]; hole filling's is [`crate::holes::FillReport::to_json`]).
//! A front end that goes through these gets the command's results bit for bit.

pub mod fairing;
pub mod reports;
pub mod settings;

pub use fairing::{
    fair_mesh, summary_json, FairDone, FairJob, FlowDetails, MonitorInfo, PhaseSeconds,
};
pub use reports::{energy, energy_json, info_json, EnergyOutputs, Source};
pub use settings::{describe_radius, EnergySettings, FairSettings};
