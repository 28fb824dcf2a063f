//! Files written whole or not at all: through a temporary file beside the destination, renamed
//! into place. While one is being written the process holds the write lock ([`hold_writes`]), so
//! that a front end that exits at a signal (Ctrl-C) takes the lock first and leaves neither a
//! half-written file nor a writer's temporary file behind.

use crate::error::OutputError;
use std::io::Write;
use std::path::Path;
use std::sync::{Mutex, MutexGuard};

static WRITING: Mutex<()> = Mutex::new(());

/// The process's write lock: held by every write of [`write_atomically`] and of the kernel cache
/// for as long as it has a temporary file open. Whoever holds it knows that no file is half
/// written; a process that exits while holding it (`std::process::exit`) leaves every file whole.
pub fn hold_writes() -> MutexGuard<'static, ()> {
    // A writer that panicked left no file half-written that matters: its temporary file is gone
    // with its unwinding.
    WRITING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Write through a temporary file in the destination's directory, then rename it into place, so
/// that the destination holds either the whole new file or what it held before.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&std::fs::File>) -> Result<(), String>,
) -> Result<(), OutputError> {
    let shown = path.display().to_string();
    let fail = |message: String| OutputError::Write {
        path: shown.clone(),
        message,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".skyglow-").suffix(".partial");
    // A temporary file is private (0600); the output is an ordinary file, readable by others.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let _writing = hold_writes();
    let temp = builder.tempfile_in(&dir).map_err(|e| {
        fail(format!(
            "cannot create a temporary file in {}: {e}",
            dir.display()
        ))
    })?;
    {
        let mut writer = std::io::BufWriter::new(temp.as_file());
        write(&mut writer).map_err(fail)?;
        writer.flush().map_err(|e| fail(e.to_string()))?;
    }
    temp.as_file().sync_all().map_err(|e| fail(e.to_string()))?;
    temp.persist(path).map_err(|e| fail(e.error.to_string()))?;
    Ok(())
}
