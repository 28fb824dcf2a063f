//! Output the way Unix tools write it: a reader that goes away (`skyglow plan towns-1000 | head`)
//! ends the command quietly with status 0, and a closed stderr loses the messages rather than
//! panicking (`println!` and `eprintln!` panic on a closed pipe).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write as _;

/// Write `text` to stdout. A closed stdout is an [`std::io::ErrorKind::BrokenPipe`] error, which
/// `main` ends on quietly ([`is_broken_pipe`]).
pub fn stdout(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()
}

/// Whether `e` is (or was caused by) a write to a closed pipe.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// One line on stderr; nothing, not a panic, when stderr is closed.
pub fn stderr_line(text: &str) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// `eprintln!` that does not panic when stderr is closed.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::out::stderr_line(&format!($($arg)*))
    };
}
pub(crate) use say;

/// A bar on stderr for `len` steps of `what` (hidden where stderr is not a terminal): a render's
/// rows, the planner's city probes.
pub fn progress_bar(what: &str, len: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{elapsed}} ({{eta}} left)"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}
