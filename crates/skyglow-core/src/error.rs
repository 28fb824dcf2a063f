//! The library's errors: one enum, every variant documented.

use std::fmt;

/// One problem found in a scene, located as precisely as the input allows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The file (or other source) it was found in.
    pub file: String,
    /// 1-based line, when the problem belongs to one place in the file.
    pub line: Option<usize>,
    /// The key, as a dotted path (`atmosphere.k`, `city[2].population`).
    pub key: String,
    /// What is wrong, in words a person can act on.
    pub message: String,
}

impl Problem {
    /// A problem at `line` (if known) of `file`, about `key`.
    pub fn new(file: &str, line: Option<usize>, key: &str, message: &str) -> Self {
        Problem {
            file: file.to_string(),
            line,
            key: key.to_string(),
            message: message.to_string(),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: ", self.file, line)?,
            None => write!(f, "{}: ", self.file)?,
        }
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}

/// Why a scene could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The scene has one or more problems, all listed.
    #[error("{}", format_problems(problems))]
    Invalid {
        /// The file.
        file: String,
        /// Every problem found.
        problems: Vec<Problem>,
    },
}

impl SceneError {
    /// Every problem (one for an I/O error).
    pub fn problems(&self) -> Vec<Problem> {
        match self {
            SceneError::Io { file, message } => vec![Problem::new(file, None, "", message)],
            SceneError::Invalid { problems, .. } => problems.clone(),
        }
    }
}

fn format_problems(problems: &[Problem]) -> String {
    let lines: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
    format!(
        "invalid scene ({} problem{}):\n  {}",
        problems.len(),
        if problems.len() == 1 { "" } else { "s" },
        lines.join("\n  ")
    )
}

/// Why an output file could not be written. Nothing is left behind at the destination.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating, writing or renaming the file failed.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The destination.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The image is empty or its size does not match its data.
    #[error("cannot write {path}: {message}")]
    BadImage {
        /// The destination.
        path: String,
        /// What is wrong with the image.
        message: String,
    },
    /// Reading a file back failed (it is missing, or not of its format).
    #[error("cannot read {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}
