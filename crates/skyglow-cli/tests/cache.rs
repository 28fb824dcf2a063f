//! The kernel cache shared by many processes: renders started at once on one cold cache
//! directory give the single process's image bit for bit and leave only whole files, which the
//! next process reads; the size bound prunes; a directory that cannot be written costs one
//! warning, never an error; Ctrl-C leaves no partial file and no corrupt record.

mod common;

use common::{exr_channels, stderr};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Renders at once on one cache directory.
const PROCESSES: usize = 4;

/// A scene whose render builds kernels (120 towns join a field) but takes a few seconds.
fn towns_scene(dir: &Path) -> PathBuf {
    let path = dir.join("towns.toml");
    std::fs::write(&path, skyglow_core::Scene::random_towns(120, 4).to_toml()).expect("written");
    path
}

/// The single process's image of [`towns_scene`] with no disk cache, rendered once for every
/// test of this file.
fn alone() -> &'static Vec<(String, Vec<u32>)> {
    static ALONE: std::sync::OnceLock<Vec<(String, Vec<u32>)>> = std::sync::OnceLock::new();
    ALONE.get_or_init(|| {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let out = dir.path().join("alone.exr");
        let o = render(&towns_scene(dir.path()), &out, Path::new("off"))
            .output()
            .expect("runs");
        succeeded(&o);
        bits(&out)
    })
}

/// `skyglow render SCENE` at 48x48 on the CPU into `output`, its kernel cache in `cache`.
fn render(scene: &Path, output: &Path, cache: &Path) -> Command {
    render_of_size(scene, output, cache, "48x48")
}

fn render_of_size(scene: &Path, output: &Path, cache: &Path, size: &str) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_skyglow"));
    command
        .env("SKYGLOW_CACHE_DIR", cache)
        .arg("render")
        .arg(scene)
        .args(["--size", size, "--backend", "cpu", "-o"])
        .arg(output);
    command
}

fn succeeded(o: &Output) {
    assert!(o.status.success(), "the render failed: {}", stderr(o));
}

/// `PROCESSES` renders started together on `cache`; their images.
fn renders_at_once(scene: &Path, dir: &Path, cache: &Path, round: &str) -> Vec<PathBuf> {
    let outputs: Vec<PathBuf> = (0..PROCESSES)
        .map(|i| dir.join(format!("{round}-{i}.exr")))
        .collect();
    let children: Vec<_> = outputs
        .iter()
        .map(|out| render(scene, out, cache).output_in_background())
        .collect();
    for child in children {
        succeeded(&child.wait_with_output().expect("the render ends"));
    }
    outputs
}

trait Background {
    fn output_in_background(&mut self) -> std::process::Child;
}

impl Background for Command {
    fn output_in_background(&mut self) -> std::process::Child {
        self.stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the skyglow binary starts")
    }
}

/// The channels' values as bits, to compare bit for bit.
fn bits(path: &Path) -> Vec<(String, Vec<u32>)> {
    exr_channels(path)
        .into_iter()
        .map(|(name, values)| (name, values.iter().map(|v| v.to_bits()).collect()))
        .collect()
}

fn files_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn renders_at_once_on_one_cold_cache_equal_the_single_process_image_bit_for_bit() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let scene = towns_scene(dir.path());
    let expected = alone();
    let shared = dir.path().join("shared");
    for image in renders_at_once(&scene, dir.path(), &shared, "cold") {
        assert!(
            bits(&image) == *expected,
            "{} differs from the single process's image",
            image.display()
        );
    }
    let files = files_in(&shared.join("kernels"));
    assert!(
        files.iter().any(|f| f.ends_with(".rings")),
        "the rings are on disk: {files:?}"
    );
    assert!(
        files
            .iter()
            .all(|f| f.ends_with(".rings") || f.ends_with(".field")),
        "only whole records remain, no writer's temporary file: {files:?}"
    );
    // A warm process reads what the concurrent ones wrote: every kernel from the disk.
    let o = render(&scene, &dir.path().join("last.exr"), &shared)
        .output()
        .expect("runs");
    succeeded(&o);
    assert!(bits(&dir.path().join("last.exr")) == *expected);
}

#[test]
fn the_size_bound_removes_the_least_recently_used_files() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let scene = towns_scene(dir.path());
    let cache = dir.path().join("cache");
    let o = render(&scene, &dir.path().join("a.exr"), &cache)
        .env("SKYGLOW_CACHE_MAX_MB", "0")
        .output()
        .expect("runs");
    succeeded(&o);
    // A bound of 0 keeps only the file each write has just written.
    let files = files_in(&cache.join("kernels"));
    assert_eq!(files.len(), 1, "one file left: {files:?}");

    assert!(bits(&dir.path().join("a.exr")) == *alone());

    let o = Command::new(env!("CARGO_BIN_EXE_skyglow"))
        .arg("cache")
        .env("SKYGLOW_CACHE_DIR", &cache)
        .env("SKYGLOW_CACHE_MAX_MB", "a lot")
        .output()
        .expect("runs");
    succeeded(&o);
    assert!(
        stderr(&o).contains("SKYGLOW_CACHE_MAX_MB=a lot is not a size in MB"),
        "{}",
        stderr(&o)
    );
    assert!(common::text(&o.stdout).contains("of at most 1024 MB"));
}

#[test]
fn a_cache_that_cannot_be_written_costs_one_warning_and_the_same_image() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let scene = towns_scene(dir.path());
    // A cache directory under a file cannot be created, even by root (a read-only directory
    // can be written by root, as CI runs).
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").expect("written");
    let out = dir.path().join("unwritable.exr");
    let o = render(&scene, &out, &file.join("cache"))
        .output()
        .expect("runs");
    succeeded(&o);
    let warnings = stderr(&o).matches("cannot be written").count();
    assert_eq!(warnings, 1, "one warning: {}", stderr(&o));
    assert!(stderr(&o).contains("kept in memory"), "{}", stderr(&o));
    assert!(bits(&out) == *alone());
}

/// Ctrl-C in the middle of a render (once its first kernels are on disk): status 130, no output
/// file, no writer's temporary file, and a cache whose every record the next render can use to
/// give the image bit for bit.
#[cfg(unix)]
#[test]
fn ctrl_c_leaves_no_partial_file_and_no_corrupt_cache_entry() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let scene = towns_scene(dir.path());
    let cache = dir.path().join("cache");
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).expect("a folder");
    let stopped = out_dir.join("stopped.exr");
    let mut child = render_of_size(&scene, &stopped, &cache, "400x400").output_in_background();
    let kernels = cache.join("kernels");
    while !files_in(&kernels).iter().any(|f| f.ends_with(".rings")) {
        if child.try_wait().expect("a status").is_some() {
            panic!("the render ended before it wrote a kernel");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let interrupt = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(interrupt.success());
    let o = child.wait_with_output().expect("the render ends");
    if o.status.success() {
        // It finished between the kernel and the signal: nothing to show, but nothing wrong.
        eprintln!("the render finished before Ctrl-C reached it");
    } else {
        assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
        assert!(stderr(&o).contains("stopped"), "{}", stderr(&o));
        assert!(files_in(&out_dir).is_empty(), "{:?}", files_in(&out_dir));
    }
    assert!(
        files_in(&kernels)
            .iter()
            .all(|f| !f.starts_with(".partial")),
        "{:?}",
        files_in(&kernels)
    );
    let again = dir.path().join("again.exr");
    succeeded(&render(&scene, &again, &cache).output().expect("runs"));
    assert!(bits(&again) == *alone());
}
