//! The command's stdout, buffered and written when the command ends: `println!` panics
//! when stdout cannot be written (a full disk, a closed pipe where SIGPIPE is ignored);
//! here that is an error with exit code 1. Everything the commands print on stdout is a
//! short summary or one JSON object, printed after the output files are written.

use fair::{Error, Result};
use std::io::Write;
use std::sync::Mutex;

static BUFFER: Mutex<String> = Mutex::new(String::new());

/// Append one line (the `outln!` macro).
pub fn line(text: String) {
    let mut buffer = BUFFER.lock().unwrap_or_else(|e| e.into_inner());
    buffer.push_str(&text);
    buffer.push('\n');
}

/// Write and empty the buffer.
pub fn flush() -> Result<()> {
    let text = std::mem::take(&mut *BUFFER.lock().unwrap_or_else(|e| e.into_inner()));
    if text.is_empty() {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| Error::Output(format!("cannot write to stdout: {e}")))
}
