use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::{RwLock, RwLockWriteGuard};

/// Atomic writes in progress hold this for reading; [`block_atomic_writes`] takes it for
/// writing.
static WRITES: RwLock<()> = RwLock::new(());

/// Wait until every [`write_atomically`] in progress in this process has finished (renamed
/// or removed its temporary file) and keep new ones from starting while the guard lives.
/// For a signal handler that is about to end the process: exiting while holding the guard
/// can neither leave a temporary file behind nor cut an output short.
pub fn block_atomic_writes() -> RwLockWriteGuard<'static, ()> {
    WRITES
        .write()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Write a file through `fill` into a temporary file in the target's folder, then rename it
/// over `path`. If `fill` or any write fails, the temporary file is removed and `path` is
/// left as it was: never a partial output.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let _writing = WRITES
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let fail =
        |e: &dyn std::fmt::Display| Error::Output(format!("{}: cannot write: {e}", path.display()));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| fail(&e))?;
    {
        let mut writer = BufWriter::with_capacity(1 << 20, tmp.as_file());
        fill(&mut writer).map_err(|e| fail(&e))?;
        writer.flush().map_err(|e| fail(&e))?;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path).map_err(|e| fail(&e.error))?;
    Ok(())
}
