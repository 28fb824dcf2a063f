//! What the CLI's end-to-end tests share: running the binary and reading what it said.

// Each test binary uses some of these.
#![allow(dead_code)]

use std::process::{Command, Output};

/// The `skyglow` binary, with its kernel cache in a temporary directory of this test binary's
/// (a test never writes into the user's cache).
pub fn command() -> Command {
    static CACHE: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    let cache = CACHE.get_or_init(|| tempfile::tempdir().expect("a temporary directory"));
    let mut command = Command::new(env!("CARGO_BIN_EXE_skyglow"));
    command.env("SKYGLOW_CACHE_DIR", cache.path());
    command
}

/// Run the `skyglow` binary with `args`.
pub fn skyglow(args: &[&str]) -> Output {
    command()
        .args(args)
        .output()
        .expect("the skyglow binary runs")
}

/// Its standard error as text.
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// Bytes it wrote as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The channels of the EXR at `path`, by name (its first layer).
pub fn exr_channels(path: &std::path::Path) -> std::collections::BTreeMap<String, Vec<f32>> {
    let image = exr::prelude::read_all_flat_layers_from_file(path).expect("a readable EXR");
    image.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect()
}
