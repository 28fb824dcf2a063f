//! The real window, under Xvfb: the viewer renders, takes its own screenshot, writes the sidecar
//! and exits; the sky in the screenshot must be brighter toward the bright city than away from it.
//!
//! Needs `xvfb-run` (apt: xvfb xauth), Mesa (mesa-vulkan-drivers libvulkan1 for wgpu on lavapipe;
//! libegl1 libegl-mesa0 libgl1-mesa-dri for glow) and winit's X libraries (libxkbcommon-x11-0
//! libxcursor1 libxi6 libxrandr2). Without xvfb-run the tests skip, loudly, unless
//! SKYGLOW_REQUIRE_DISPLAY or SKYGLOW_REQUIRE_GPU is set: then they fail.

use skyglow_viewer::screenshot::Sidecar;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

fn find_on_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

/// xvfb-run, or `None` when the test may skip (it says so on stderr).
fn xvfb_run() -> Option<PathBuf> {
    if let Some(p) = find_on_path("xvfb-run") {
        return Some(p);
    }
    let required = ["SKYGLOW_REQUIRE_DISPLAY", "SKYGLOW_REQUIRE_GPU"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    assert!(
        !required,
        "xvfb-run is not installed but SKYGLOW_REQUIRE_DISPLAY / SKYGLOW_REQUIRE_GPU is set: \
         apt-get install xvfb xauth"
    );
    // Straight to the process's stderr: the test harness captures `eprintln!` of passing tests.
    let _ = writeln!(
        std::io::stderr(),
        "\n*** SKIPPED: the window test needs xvfb-run (apt-get install xvfb xauth); \
         set SKYGLOW_REQUIRE_DISPLAY=1 to make this a failure ***\n"
    );
    None
}

/// Mean luma of the (2r+1)² pixels around (x, y).
fn mean_luma(image: &image::RgbImage, x: f64, y: f64, r: i64) -> f64 {
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    let (mut sum, mut n) = (0.0, 0.0);
    for py in cy - r..=cy + r {
        for px in cx - r..=cx + r {
            if px < 0 || py < 0 || px >= i64::from(image.width()) || py >= i64::from(image.height())
            {
                continue;
            }
            let p = image.get_pixel(px as u32, py as u32).0;
            sum += 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2]);
            n += 1.0;
        }
    }
    sum / n
}

/// The screenshot's sky is brighter toward the bright city than away from it, by `margin` in luma
/// (0–255); the reason when it is not.
fn glow_points_toward_the_city(
    image: &image::RgbImage,
    sidecar: &Sidecar,
    margin: f64,
) -> Result<(f64, f64), String> {
    let (Some(toward), Some(away)) = (&sidecar.toward, &sidecar.away) else {
        return Err("the sidecar locates no directions".into());
    };
    let t = mean_luma(image, toward.x, toward.y, 3);
    let a = mean_luma(image, away.x, away.y, 3);
    if t > a + margin {
        Ok((t, a))
    } else {
        Err(format!(
            "toward {:?} (az {:.0}°) luma {t:.1} is not above away (az {:.0}°) luma {a:.1} + {margin}",
            sidecar.bright_city, toward.azimuth_deg, away.azimuth_deg
        ))
    }
}

/// Distinct colours inside the sky rectangle (a blank or failed view has very few).
fn distinct_colours(image: &image::RgbImage, rect: [f64; 4]) -> usize {
    let mut seen = std::collections::HashSet::new();
    let (x0, y0) = (rect[0].max(0.0) as u32, rect[1].max(0.0) as u32);
    let x1 = ((rect[0] + rect[2]) as u32).min(image.width());
    let y1 = ((rect[1] + rect[3]) as u32).min(image.height());
    for y in (y0..y1).step_by(2) {
        for x in (x0..x1).step_by(2) {
            seen.insert(image.get_pixel(x, y).0);
        }
    }
    seen.len()
}

/// Run the viewer under Xvfb to take its screenshot; the screenshot and its sidecar.
fn screenshot(
    xvfb: &Path,
    dir: &Path,
    extra: &[&str],
    scene: Option<&Path>,
) -> (image::RgbImage, Sidecar) {
    let png = dir.join("shot.png");
    let runtime = dir.join("xdg");
    std::fs::create_dir_all(&runtime).expect("runtime dir");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700));
    }
    let mut cmd = Command::new(xvfb);
    cmd.args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_skyglow-viewer"))
        .arg("--screenshot")
        .arg(&png)
        .args([
            "--exit-after-render",
            "--window",
            "1240x780",
            "--timeout-s",
            "500",
        ])
        .args(extra)
        .env("XDG_RUNTIME_DIR", &runtime)
        // The kernel cache in the test's own directory, never the user's.
        .env("SKYGLOW_CACHE_DIR", dir.join("kernel-cache"));
    if let Some(scene) = scene {
        cmd.arg(scene);
    }
    let out = cmd.output().expect("xvfb-run runs");
    let log = format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the viewer failed under Xvfb:\n{log}");
    let sidecar: Sidecar = serde_json::from_str(
        &std::fs::read_to_string(png.with_extension("json")).expect("the sidecar was written"),
    )
    .expect("the sidecar parses");
    let image = image::open(&png)
        .expect("the screenshot is a PNG")
        .to_rgb8();
    eprintln!("{log}\nsidecar: {sidecar:#?}");
    (image, sidecar)
}

fn check(image: &image::RgbImage, sidecar: &Sidecar) -> (f64, f64) {
    assert_eq!(
        [image.width() as usize, image.height() as usize],
        sidecar.image_size
    );
    let [x, y, w, h] = sidecar.sky_rect;
    assert!(
        x >= 0.0 && y >= 0.0 && w > 100.0 && h > 100.0,
        "{:?}",
        sidecar.sky_rect
    );
    assert!(
        x + w <= f64::from(image.width()) + 1.0 && y + h <= f64::from(image.height()) + 1.0,
        "the sky view lies inside the window: {:?}",
        sidecar.sky_rect
    );
    let colours = distinct_colours(image, sidecar.sky_rect);
    assert!(colours > 50, "the sky view looks blank ({colours} colours)");
    let (toward, away) = (
        sidecar.toward.as_ref().expect("toward"),
        sidecar.away.as_ref().expect("away"),
    );
    assert!(
        toward.luminance_cd_m2 > 2.0 * away.luminance_cd_m2,
        "the model: {} vs {} cd/m2",
        toward.luminance_cd_m2,
        away.luminance_cd_m2
    );
    glow_points_toward_the_city(image, sidecar, 25.0).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn window_screenshot_of_the_default_scene_glows_toward_its_cities_with_wgpu() {
    let Some(xvfb) = xvfb_run() else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let (image, sidecar) = screenshot(&xvfb, dir.path(), &["--renderer", "wgpu"], None);
    assert!(sidecar.renderer.starts_with("wgpu"), "{}", sidecar.renderer);
    // The paper's cities all lie between north and north-east.
    assert!(
        matches!(sidecar.bright_city.as_deref(), Some("A" | "B" | "C")),
        "{:?}",
        sidecar.bright_city
    );
    let toward = sidecar.toward.as_ref().expect("toward");
    assert!(toward.azimuth_deg < 50.0, "{toward:?}");
    assert_eq!(sidecar.frame_size[0] as f64, sidecar.sky_rect[2].round());
    let (t, a) = check(&image, &sidecar);
    eprintln!("luma toward {:?} {t:.1}, away {a:.1}", sidecar.bright_city);
}

#[test]
fn window_screenshot_of_a_scene_file_glows_toward_its_southern_city_with_glow() {
    let Some(xvfb) = xvfb_run() else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("south.toml");
    std::fs::write(
        &scene,
        "[[city]]\nname = \"Big\"\neast_km = 2.0\nnorth_km = -12.0\npopulation = 200000\n\n\
         [[city]]\nname = \"Small\"\neast_km = -3.0\nnorth_km = 20.0\npopulation = 2000\n",
    )
    .expect("scene written");
    let (image, sidecar) = screenshot(&xvfb, dir.path(), &["--renderer", "glow"], Some(&scene));
    assert_eq!(sidecar.renderer, "glow");
    assert_eq!(sidecar.bright_city.as_deref(), Some("Big"));
    assert!(sidecar.scene.ends_with("south.toml"), "{}", sidecar.scene);
    check(&image, &sidecar);
}

/// With the `gpu` feature (the default): skyglow-gpu's renderer on eframe's own wgpu device (on
/// lavapipe here).
#[cfg(feature = "gpu")]
#[test]
fn window_screenshot_rendered_by_the_gpu_backend_on_eframes_device_glows_toward_the_cities() {
    let Some(xvfb) = xvfb_run() else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    // The default test window: a smaller one leaves the sky view under 100 pixels beside the
    // panels.
    let extra = ["--renderer", "wgpu", "--backend", "gpu"];
    let (image, sidecar) = screenshot(&xvfb, dir.path(), &extra, None);
    // eframe draws on OpenGL where there is no Vulkan driver; skyglow does not compute on GL.
    if !sidecar.backend.starts_with("gpu:") && sidecar.renderer.starts_with("wgpu (Gl") {
        assert!(
            std::env::var_os("SKYGLOW_REQUIRE_GPU").is_none_or(|v| v.is_empty()),
            "SKYGLOW_REQUIRE_GPU is set but the window's device is OpenGL ({}): install \
             mesa-vulkan-drivers libvulkan1",
            sidecar.renderer
        );
        let _ = writeln!(
            std::io::stderr(),
            "\n*** SKIPPED: the GPU backend's window test: the window's device is OpenGL ({}), \
             which skyglow does not compute on; install mesa-vulkan-drivers libvulkan1, or set \
             SKYGLOW_REQUIRE_GPU=1 to make this a failure ***\n",
            sidecar.renderer
        );
        return;
    }
    assert!(sidecar.backend.starts_with("gpu:"), "{}", sidecar.backend);
    // The GPU renders directly at first, then from the fast method's tables ("gpu tables").
    assert!(
        sidecar.method.ends_with("gpu") || sidecar.method.ends_with("gpu tables"),
        "{}",
        sidecar.method
    );
    check(&image, &sidecar);
}

/// Red over blue of the screenshot's mean colour around (x, y) (+1 each: a sodium sky's blue is
/// near 0).
fn red_over_blue(image: &image::RgbImage, x: f64, y: f64) -> f64 {
    let (mut red, mut blue) = (0.0, 0.0);
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    for py in cy - 3..=cy + 3 {
        for px in cx - 3..=cx + 3 {
            if px >= 0 && py >= 0 && px < i64::from(image.width()) && py < i64::from(image.height())
            {
                let p = image.get_pixel(px as u32, py as u32).0;
                red += f64::from(p[0]);
                blue += f64::from(p[2]);
            }
        }
    }
    (red + 1.0) / (blue + 1.0)
}

#[test]
fn window_screenshot_in_colour_shows_a_sodium_city_redder_than_an_led_city() {
    let Some(xvfb) = xvfb_run() else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("lamps.toml");
    // The big city south under the default lamp (sodium), a small one north under a 4000 K LED.
    std::fs::write(
        &scene,
        "[[city]]\nname = \"Sodium\"\neast_km = 0.0\nnorth_km = -12.0\npopulation = 300000\n\n\
         [[city]]\nname = \"White\"\neast_km = 0.0\nnorth_km = 12.0\npopulation = 30000\n\
         lamp = \"led-4000k\"\n",
    )
    .expect("scene written");
    let extra = ["--display", "colour"];
    let (image, sidecar) = screenshot(&xvfb, dir.path(), &extra, Some(&scene));
    assert_eq!(sidecar.display, "colour");
    assert_eq!(sidecar.bright_city.as_deref(), Some("Sodium"));
    // Not `check`: its luma comparison does not hold across hues (orange light of a brightness
    // has less luma than white light of the same brightness).
    let colours = distinct_colours(&image, sidecar.sky_rect);
    assert!(colours > 50, "the sky view looks blank ({colours} colours)");
    let (toward, away) = (
        sidecar.toward.as_ref().expect("toward"),
        sidecar.away.as_ref().expect("away"),
    );
    let (sodium, white) = (
        red_over_blue(&image, toward.x, toward.y),
        red_over_blue(&image, away.x, away.y),
    );
    assert!(
        toward.luminance_cd_m2 > 2.0 * away.luminance_cd_m2,
        "the model: {} vs {} cd/m2",
        toward.luminance_cd_m2,
        away.luminance_cd_m2
    );
    eprintln!("red/blue toward {sodium:.2}, away {white:.2}");
    assert!(
        sodium > 1.5 && sodium > white,
        "the sodium side is redder than the LED side: red/blue {sodium:.2} vs {white:.2}"
    );
}

#[test]
fn the_glow_comparator_fails_when_the_city_is_on_the_dark_side() {
    // A synthetic screenshot: bright on the left, dark on the right.
    let image = image::RgbImage::from_fn(100, 50, |x, _| {
        let v = if x < 50 { 220 } else { 20 };
        image::Rgb([v, v, v])
    });
    let point = |x: f64| skyglow_viewer::screenshot::SidecarPoint {
        zenith_deg: 70.0,
        azimuth_deg: 0.0,
        x,
        y: 25.0,
        luminance_cd_m2: 1.0,
        mag_arcsec2: None,
    };
    let mut sidecar = Sidecar {
        screenshot: String::new(),
        image_size: [100, 50],
        pixels_per_point: 1.0,
        sky_rect: [0.0, 0.0, 100.0, 50.0],
        camera: "allsky".into(),
        display: "false-colour".into(),
        method: String::new(),
        backend: String::new(),
        renderer: String::new(),
        scene: String::new(),
        frame_size: [100, 50],
        render_ms: 0.0,
        since_request_ms: 0.0,
        bright_city: Some("X".into()),
        toward: Some(point(20.0)),
        away: Some(point(80.0)),
        ui_frames: 0,
        ui_longest_frame_ms: 0.0,
        ui_longest_gap_ms: 0.0,
    };
    assert!(glow_points_toward_the_city(&image, &sidecar, 25.0).is_ok());
    std::mem::swap(&mut sidecar.toward, &mut sidecar.away);
    assert!(glow_points_toward_the_city(&image, &sidecar, 25.0).is_err());
    sidecar.away = None;
    assert!(glow_points_toward_the_city(&image, &sidecar, 25.0).is_err());
}
