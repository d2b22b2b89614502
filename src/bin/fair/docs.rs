//! `fair completions SHELL` and `fair man`: shell completions (clap_complete) and man pages
//! (clap_mangen) generated from the command-line definition itself, so they never drift.

use clap::{Args, CommandFactory};
use clap_complete::Shell;
use fair::io::write_atomically;
use fair::{Error, Result};
use std::path::PathBuf;

/// Arguments of `fair completions`.
#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_enum)]
    pub shell: Shell,
    /// No notes on stderr (there are none; accepted like everywhere).
    #[arg(short, long)]
    pub quiet: bool,
}

/// Arguments of `fair man`.
#[derive(Args, Debug)]
pub struct ManArgs {
    /// Write fair.1 and one page per subcommand (fair-info.1, …) into this folder instead
    /// of printing fair.1 on stdout.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// No list of written pages on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Print the completion script.
pub fn completions(args: &CompletionsArgs) -> Result<()> {
    let mut cmd = super::Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "fair", &mut script);
    outln!("{}", String::from_utf8_lossy(&script).trim_end());
    Ok(())
}

/// Print fair(1), or write every page into `--out-dir`.
pub fn man(args: &ManArgs) -> Result<()> {
    let cmd = super::Cli::command();
    let Some(dir) = &args.out_dir else {
        outln!(
            "{}",
            String::from_utf8_lossy(&render_page(&cmd)?).trim_end()
        );
        return Ok(());
    };
    if !dir.is_dir() {
        return Err(Error::input(dir, "not a folder"));
    }
    let mut pages = vec![("fair.1".to_string(), render_page(&cmd)?)];
    for sub in cmd.get_subcommands() {
        let name = format!("fair-{}", sub.get_name());
        let page = sub.clone().name(name.clone());
        pages.push((format!("{name}.1"), render_page(&page)?));
    }
    for (file, bytes) in &pages {
        let path = dir.join(file);
        write_atomically(&path, |w| w.write_all(bytes))?;
        if !args.quiet {
            eprintln!("fair: wrote {}", path.display());
        }
    }
    Ok(())
}

fn render_page(cmd: &clap::Command) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd.clone())
        .render(&mut out)
        .map_err(|e| Error::Output(format!("cannot render the man page: {e}")))?;
    Ok(out)
}
