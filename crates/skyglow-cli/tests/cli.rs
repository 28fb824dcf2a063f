//! The `skyglow` binary end to end: eval's JSON contract, render's files, and bad input.

mod common;

use common::{exr_channels, skyglow, stderr};
use serde_json::Value;
use std::path::Path;
use std::process::Output;

#[test]
fn eval_json_has_the_documented_fields() {
    let o = skyglow(&[
        "eval",
        "--zenith",
        "60",
        "--azimuth",
        "45",
        "--method",
        "reference",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in [
        "luminance_cd_m2",
        "nanolamberts",
        "mag_arcsec2",
        "method",
        "evaluations",
        "per_city",
        "plan",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    let l = v["luminance_cd_m2"].as_f64().expect("number");
    let nl = v["nanolamberts"].as_f64().expect("number");
    assert!(l > 0.0 && (nl / l - std::f64::consts::PI * 1e5).abs() < 1e-6 * nl / l);
    assert_eq!(v["method"], "reference");
    assert!(v["evaluations"].as_u64().expect("count") > 0);
    let per_city = v["per_city"].as_array().expect("array");
    assert_eq!(per_city.len(), 3);
    let sum: f64 = per_city
        .iter()
        .map(|c| c["luminance_cd_m2"].as_f64().expect("number"))
        .sum();
    assert!((sum - l).abs() < 1e-12 * l);
    assert_eq!(per_city[0]["name"], "A");
}

#[test]
fn eval_rejects_a_direction_below_the_horizon() {
    let o = skyglow(&["eval", "--zenith", "95", "--azimuth", "0"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--zenith"), "{}", stderr(&o));
}

#[test]
fn render_writes_an_exr_with_luminance_alpha_and_attributes_and_a_png() {
    let dir = tempfile::tempdir().expect("temp dir");
    let exr_path = dir.path().join("sky.exr");
    let png_path = dir.path().join("sky.png");
    let o = skyglow(&[
        "render",
        "-o",
        exr_path.to_str().expect("utf8"),
        "--png",
        png_path.to_str().expect("utf8"),
        "--size",
        "48x40",
        "--method",
        "uniform",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let image = exr::prelude::read_all_flat_layers_from_file(&exr_path).expect("a readable EXR");
    let layer = &image.layer_data[0];
    assert_eq!(layer.size.width(), 48);
    assert_eq!(layer.size.height(), 40);
    let names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    assert_eq!(names, ["A", "Y"]);
    let attrs: Vec<String> = layer
        .attributes
        .other
        .keys()
        .map(|k| k.to_string())
        .collect();
    for key in [
        "skyglow.method",
        "skyglow.scene",
        "skyglow.units",
        "skyglow.plan",
    ] {
        assert!(attrs.iter().any(|a| a == key), "missing {key} in {attrs:?}");
    }
    let (alpha, y) = (
        &layer.channel_data.list[0].sample_data,
        &layer.channel_data.list[1].sample_data,
    );
    let (alpha, y): (Vec<f32>, Vec<f32>) =
        (alpha.values_as_f32().collect(), y.values_as_f32().collect());
    // The centre looks at the zenith; the corners are outside the all-sky disk.
    let centre = 20 * 48 + 24;
    assert_eq!(alpha[centre], 1.0);
    assert!(y[centre] > 0.0);
    assert_eq!(alpha[0], 0.0);
    assert_eq!(y[0], 0.0);
    assert!(y.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(std::fs::metadata(&png_path).expect("png").len() > 100);
}

/// A bad scene: non-zero exit, a message naming the key and line, no panic, no output file.
fn rejects(scene_text: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, scene_text).expect("write scene");
    let out = dir.path().join("out.exr");
    let o = skyglow(&[
        "render",
        scene.to_str().expect("utf8"),
        "-o",
        out.to_str().expect("utf8"),
        "--size",
        "8x8",
    ]);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "exit code (101 would be a panic): {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    for word in expect {
        assert!(err.contains(word), "`{word}` not in: {err}");
    }
    assert!(!out.exists(), "no output file may be written");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "only the scene file remains: {leftovers:?}"
    );
    // eval fails the same way.
    let o = skyglow(&[
        "eval",
        scene.to_str().expect("utf8"),
        "--zenith",
        "10",
        "--azimuth",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn each_kind_of_invalid_scene_fails_cleanly() {
    rejects(
        "[atmosphere]\nk = 1\nhaze = 2\n",
        &["bad.toml:3", "atmosphere.haze", "unknown key"],
    );
    rejects(
        "[atmosphere]\nk = \"x\"\n",
        &["bad.toml:2", "atmosphere.k", "number"],
    );
    rejects(
        "[atmosphere]\nk = nan\n",
        &["bad.toml:2", "atmosphere.k", "finite"],
    );
    rejects(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 1\npopulation = -1\n",
        &["bad.toml:5", "city[0].population"],
    );
    rejects(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 1\npopulation = 1\nradius_km = -2\n",
        &["bad.toml:6", "city[0].radius_km"],
    );
    rejects(
        "[atmosphere]\nk = -0.5\n",
        &["bad.toml:2", "atmosphere.k", "out of range"],
    );
    rejects(
        "[emission]\nf = 1.2\ng = -1\n",
        &["bad.toml:2", "emission.f", "bad.toml:3", "emission.g"],
    );
    rejects("[observer\naltitude_km = 0\n", &["bad.toml:1", "syntax"]);
}

#[test]
fn an_unwritable_destination_fails_without_leaving_files() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("no/such/dir/sky.exr");
    let o = skyglow(&[
        "render",
        "-o",
        out.to_str().expect("utf8"),
        "--size",
        "8x8",
        "--method",
        "uniform",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot"));
    assert!(!Path::new(&out).exists());
}

#[test]
fn bad_options_are_refused_with_a_message() {
    for args in [
        vec!["render", "--size", "0x10"],
        vec!["render", "--size", "banana"],
        vec![
            "eval",
            "--zenith",
            "10",
            "--azimuth",
            "0",
            "--method",
            "magic",
        ],
        vec![
            "eval",
            "--zenith",
            "10",
            "--azimuth",
            "0",
            "--method",
            "paper",
            "--samples",
            "10",
        ],
        vec![
            "eval",
            "no-such-scene.toml",
            "--zenith",
            "10",
            "--azimuth",
            "0",
        ],
    ] {
        let o = skyglow(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}

fn read_luminance(path: &Path) -> Vec<f32> {
    exr_channels(path).remove("Y").expect("a Y channel")
}

/// A render at 40x40 with `paper` on `backend` into `dir/name`, with `env` set.
fn render_on(dir: &Path, backend: &str, name: &str, env: &[(&str, &str)]) -> Output {
    let path = dir.join(name);
    common::command()
        .args(["render", "--size", "40x40", "--method", "paper", "-o"])
        .arg(&path)
        .args(["--backend", backend])
        .envs(env.iter().copied())
        .output()
        .expect("the skyglow binary runs")
}

/// The one `backend: ...` line of a render's stderr.
fn backend_line(o: &Output) -> String {
    let said: Vec<String> = stderr(o)
        .lines()
        .filter(|l| l.starts_with("backend: "))
        .map(str::to_string)
        .collect();
    assert_eq!(
        said.len(),
        1,
        "one line saying which backend: {}",
        stderr(o)
    );
    said[0].clone()
}

/// A loud skip, past the test harness's capture of `eprintln!`.
fn skipped(what: &str) {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: {what}; install mesa-vulkan-drivers libvulkan1 for lavapipe, or set \
         SKYGLOW_REQUIRE_GPU=1 to make this a failure"
    );
}

/// The backend policy end to end. `auto` renders on the GPU only on a hardware adapter: on a
/// software one (lavapipe) or without a usable one it renders on the CPU, and its one `backend:`
/// line says why. `--backend gpu` renders on any usable adapter, lavapipe too, the image of
/// `--backend cpu` (to the GPU's f32 tolerance); without one it fails with a message, which
/// SKYGLOW_REQUIRE_GPU=1 (CI) turns into a test failure.
#[test]
fn the_backends_follow_the_policy_and_say_why() {
    let dir = tempfile::tempdir().expect("temp dir");
    let auto = render_on(dir.path(), "auto", "auto.exr", &[]);
    assert!(auto.status.success(), "{}", stderr(&auto));
    let auto_line = backend_line(&auto);
    let gpu = render_on(dir.path(), "gpu", "gpu.exr", &[]);
    if !gpu.status.success() {
        let err = stderr(&gpu);
        assert!(
            err.contains("error: ") && !err.contains("panicked"),
            "{err}"
        );
        assert!(
            !dir.path().join("gpu.exr").exists(),
            "a file despite the error"
        );
        assert!(
            auto_line.starts_with("backend: cpu (auto: no"),
            "{auto_line}"
        );
        if std::env::var("SKYGLOW_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("SKYGLOW_REQUIRE_GPU=1 but --backend gpu failed: {err}");
        }
        skipped(&format!(
            "--backend gpu: no usable GPU adapter ({auto_line})"
        ));
        return;
    }
    let gpu_line = backend_line(&gpu);
    assert!(gpu_line.starts_with("backend: gpu: "), "{gpu_line}");
    if gpu_line.contains("software adapter on the CPU") {
        assert!(
            auto_line.starts_with("backend: cpu (auto: the GPU adapter")
                && auto_line.contains("is a software one"),
            "auto on a software adapter: {auto_line}"
        );
    } else {
        assert!(auto_line.starts_with("backend: gpu: "), "{auto_line}");
    }
    let cpu = render_on(dir.path(), "cpu", "cpu.exr", &[]);
    assert!(cpu.status.success(), "{}", stderr(&cpu));
    assert_eq!(
        backend_line(&cpu),
        "backend: cpu (asked for with --backend cpu)"
    );
    let (c, g) = (
        read_luminance(&dir.path().join("cpu.exr")),
        read_luminance(&dir.path().join("gpu.exr")),
    );
    assert_eq!(c.len(), g.len());
    let wide = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>();
    let worst = skyglow_core::render::compare::ErrorStats::compare(
        &wide(&g),
        &wide(&c),
        skyglow_core::render::compare::ERROR_FLOOR_CD_M2,
    )
    .max;
    println!("gpu against cpu, paper at 40x40: max relative difference {worst:.2e}");
    assert!(
        worst < 1e-2,
        "the GPU image differs from the CPU's by {worst}"
    );
}

/// wgpu's OpenGL adapter (`WGPU_BACKEND=gl`: Mesa's llvmpipe on Linux, with or without Vulkan)
/// is refused by `--backend gpu` with a message saying why, and passed over by `auto`, which
/// renders on the CPU.
#[test]
fn an_opengl_adapter_is_refused_by_gpu_and_passed_over_by_auto() {
    let dir = tempfile::tempdir().expect("temp dir");
    let gl = [("WGPU_BACKEND", "gl")];
    let gpu = render_on(dir.path(), "gpu", "gpu.exr", &gl);
    let err = stderr(&gpu);
    assert!(!gpu.status.success(), "--backend gpu rendered on GL: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        !dir.path().join("gpu.exr").exists(),
        "a file despite the error"
    );
    let auto = render_on(dir.path(), "auto", "auto.exr", &gl);
    assert!(auto.status.success(), "{}", stderr(&auto));
    let auto_line = backend_line(&auto);
    assert!(
        auto_line.starts_with("backend: cpu (auto: no"),
        "{auto_line}"
    );
    if !err.contains("is an OpenGL adapter") {
        assert!(err.contains("no GPU adapter"), "{err}");
        skipped("no OpenGL adapter to refuse");
        return;
    }
    assert!(
        err.contains("GL compute is not trusted") && err.contains("--backend cpu"),
        "{err}"
    );
    assert!(auto_line.contains("is an OpenGL one"), "{auto_line}");
}

/// A reader that goes away (`skyglow plan towns-1000 | head`) ends the command quietly with
/// status 0, as Unix tools do; a closed stderr loses render's messages, not the render.
#[test]
fn a_closed_stdout_or_stderr_ends_quietly_with_status_0() {
    use std::process::Stdio;
    let eval = ["eval", "--zenith", "60", "--azimuth", "45"];
    for args in [
        &["plan", "towns-1000"][..],
        &["plan", "towns-1000", "--json"],
        &eval,
        &[&eval[..], &["--json"]].concat(),
    ] {
        let mut child = common::command()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the skyglow binary runs");
        // The reader goes away before the first write: every write to stdout fails (EPIPE).
        drop(child.stdout.take());
        let o = child.wait_with_output().expect("it ends");
        assert!(
            o.status.success(),
            "{args:?}: {:?}: {}",
            o.status,
            stderr(&o)
        );
        assert_eq!(stderr(&o), "", "{args:?} should end quietly");
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sky.exr");
    let mut child = common::command()
        .args(["render", "--size", "16x16", "--backend", "cpu", "-o"])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the skyglow binary runs");
    drop(child.stderr.take());
    let status = child.wait().expect("it ends");
    assert!(status.success(), "render with a closed stderr: {status:?}");
    assert!(path.exists(), "the render was written");
}

/// `skyglow plan --json` follows its contract: every effect with enabled, forced, reason and
/// estimated_error; every city with a model of point, disk or culled.
#[test]
fn plan_json_has_the_documented_fields() {
    let o = skyglow(&["plan", "hard", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["tolerance"].as_f64(), Some(0.01));
    for effect in [
        "aerosol_scattering",
        "double_scattering",
        "earth_curvature",
        "extended_cities",
    ] {
        let e = &v["effects"][effect];
        assert!(e["enabled"].is_boolean(), "{effect}: {e}");
        assert!(e["forced"].is_boolean(), "{effect}: {e}");
        assert!(e["reason"].is_string(), "{effect}: {e}");
        assert!(e["estimated_error"].as_f64().is_some(), "{effect}: {e}");
    }
    let cities = v["cities"].as_array().expect("cities");
    assert_eq!(cities.len(), 5);
    for c in cities {
        assert!(
            ["point", "disk", "culled"].contains(&c["model"].as_str().unwrap_or("")),
            "{c}"
        );
        assert!(c["name"].is_string() && c["reason"].is_string());
        assert!(c["estimated_error"].as_f64().is_some());
    }
    // The observer stands inside `home`: it stays a disk.
    assert_eq!(cities[0]["name"], "home");
    assert_eq!(cities[0]["model"], "disk");
    let text = skyglow(&["plan", "hard"]);
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("city home"));
}

#[test]
fn cache_shows_the_kernel_files_and_clear_removes_only_them() {
    let dir = tempfile::tempdir().expect("temp dir");
    let kernels = dir.path().join("kernels");
    std::fs::create_dir_all(&kernels).expect("kernels dir");
    std::fs::write(kernels.join("0123456789abcdef.rings"), [0u8; 100]).expect("a ring file");
    std::fs::write(kernels.join("0123456789abcdef.field"), [0u8; 40]).expect("a field record");
    std::fs::write(kernels.join("notes.txt"), "not the cache's").expect("another file");
    let run = |args: &[&str]| {
        common::command()
            .args(args)
            .env("SKYGLOW_CACHE_DIR", dir.path())
            .output()
            .expect("the skyglow binary runs")
    };
    let o = run(&["cache"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("2 files of kernel rings and field records"),
        "{out}"
    );
    let o = run(&["cache", "--clear"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("removed 2 files"));
    assert!(!kernels.join("0123456789abcdef.rings").exists());
    assert!(!kernels.join("0123456789abcdef.field").exists());
    assert!(kernels.join("notes.txt").exists(), "other files stay");
    let o = common::command()
        .arg("cache")
        .env("SKYGLOW_CACHE_DIR", "off")
        .output()
        .expect("runs");
    assert!(String::from_utf8_lossy(&o.stdout).contains("memory only"));
}
