//! Ctrl-C (and SIGTERM): the command stops at once, with status 130, and leaves no partial file:
//! it waits for a file being written to be whole (the core's write lock) before it exits, and a
//! file not yet begun is never begun. The kernel cache's records are written under the same lock,
//! so none is cut short either.

/// The exit status of a command stopped by Ctrl-C (128 + SIGINT), as shells report it.
const STOPPED: i32 = 130;

/// Stop the process cleanly at Ctrl-C or SIGTERM. A handler that cannot be installed (another
/// one is) leaves the default: the signal ends the process, files still whole or absent.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        // Held until the process ends: no write begins after this, and one under way has ended.
        let writes = skyglow_core::files::hold_writes();
        crate::out::say!("stopped: a file already written is whole, and none is left half-written");
        std::mem::forget(writes);
        std::process::exit(STOPPED);
    });
}
