//! `fair energy MESH` (being built: see issue 3).

use clap::Args;
use fair::{Error, Result};
use std::path::PathBuf;

/// Arguments of `fair energy`.
#[derive(Args, Debug)]
pub struct EnergyArgs {
    /// Input mesh.
    pub mesh: PathBuf,
}

/// Run `fair energy`.
pub fn run(_args: &EnergyArgs) -> Result<()> {
    Err(Error::Compute("fair energy is not implemented yet".into()))
}
