//! `fair IN -o OUT`: the fairing flow (being built: see issue 4).

use clap::Args;
use fair::{Error, Result};
use std::path::PathBuf;

/// Arguments of the default command, `fair IN -o OUT`.
#[derive(Args, Debug)]
pub struct FairArgs {
    /// Input mesh.
    #[arg(required = true)]
    pub input: Option<PathBuf>,
    /// Output mesh.
    #[arg(short, long, required = true)]
    pub output: Option<PathBuf>,
}

/// Run the fairing flow.
pub fn run(_args: &FairArgs) -> Result<()> {
    Err(Error::Compute("fairing is not implemented yet".into()))
}
