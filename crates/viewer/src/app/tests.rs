//! The app's tests, without a window: egui runs headless, input is made up.

use super::*;
use crate::backend::CpuBackend;
use crate::state::CityEdit;
use crate::view::CameraKind;
use eframe::egui::{Pos2, Vec2};
use skyglow_core::Scene;
use skyglow_core::scene::CityPosition;

/// The app without a window: egui runs headless, input is made up.
struct Harness {
    ctx: egui::Context,
    app: ViewerApp,
    frame: eframe::Frame,
    time: f64,
}

impl Harness {
    fn new(state: ViewerState) -> Self {
        let ctx = egui::Context::default();
        let options = AppOptions {
            screenshot: None,
            exit_after_render: false,
            timeout: Duration::from_secs(600),
            renderer: "none (headless)".into(),
            outcome: Outcome::default(),
        };
        let app = ViewerApp::new(&ctx, state, Box::new(CpuBackend::default()), None, options);
        let mut h = Harness {
            ctx,
            app,
            frame: eframe::Frame::_new_kittest(),
            time: 0.0,
        };
        for _ in 0..3 {
            h.step(Vec::new());
        }
        h
    }

    fn step(&mut self, events: Vec<egui::Event>) {
        let raw = egui::RawInput {
            screen_rect: Some(Rect::from_min_size(Pos2::ZERO, Vec2::new(1280.0, 800.0))),
            time: Some(self.time),
            events,
            ..Default::default()
        };
        self.time += 1.0 / 30.0;
        let (app, frame) = (&mut self.app, &mut self.frame);
        let mut output = self.ctx.run_ui(raw, |ui| eframe::App::ui(app, ui, frame));
        // No renderer takes the textures here.
        output.textures_delta.clear();
    }

    /// Press at `from`, move to `to` in a few steps, release.
    fn drag(&mut self, from: Pos2, to: Pos2) {
        let button = |pos, pressed| egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        self.step(vec![egui::Event::PointerMoved(from)]);
        self.step(vec![button(from, true)]);
        for k in 1..=6 {
            let p = from + (to - from) * (k as f32 / 6.0);
            self.step(vec![egui::Event::PointerMoved(p)]);
        }
        self.step(vec![button(to, false)]);
        self.step(Vec::new());
    }
}

#[test]
fn dragging_a_city_on_the_map_moves_it_and_asks_for_a_new_render() {
    let mut h = Harness::new(ViewerState::new(Scene::default(), None));
    let projection = h.app.map.last.expect("the map was drawn");
    let CityPosition::Local { east_km, north_km } = h.app.state.scene().cities[0].position else {
        panic!("the default cities are placed in km");
    };
    let from = projection.to_screen(east_km, north_km);
    let revision = h.app.state.revision();
    h.drag(from, from + Vec2::new(30.0, 0.0));
    let CityPosition::Local {
        east_km: e,
        north_km: n,
    } = h.app.state.scene().cities[0].position
    else {
        panic!("still placed in km");
    };
    let moved = f64::from(30.0 / projection.points_per_km);
    assert!(
        (e - east_km - moved).abs() < 0.2 * moved,
        "{east_km} -> {e}, expected +{moved}"
    );
    assert!(
        (n - north_km).abs() < 0.2 * moved,
        "north: {north_km} -> {n}"
    );
    assert!(h.app.state.revision() > revision);
    let submitted = h.app.submitted.as_ref().expect("a request");
    assert_eq!(
        submitted.scene_revision,
        h.app.state.revision(),
        "the new scene is rendering"
    );
}

#[test]
fn dragging_the_sky_turns_the_perspective_camera_and_scrolling_zooms() {
    let mut state = ViewerState::new(Scene::default(), None);
    state.view.kind = CameraKind::Perspective;
    let mut h = Harness::new(state);
    let (rect, _) = h.app.sky.expect("the sky view was drawn");
    let yaw = h.app.state.view.yaw_deg;
    h.drag(rect.center(), rect.center() + Vec2::new(-60.0, 0.0));
    let turned = (h.app.state.view.yaw_deg - yaw).rem_euclid(360.0);
    assert!(
        turned > 5.0 && turned < 90.0,
        "dragging left looks right: {yaw} -> {}",
        h.app.state.view.yaw_deg
    );
    let fov = h.app.state.view.fov_deg;
    h.step(vec![egui::Event::PointerMoved(rect.center())]);
    h.step(vec![egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: Vec2::new(0.0, 200.0),
        modifiers: egui::Modifiers::NONE,
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Wheel,
    }]);
    for _ in 0..20 {
        h.step(Vec::new());
    }
    assert!(
        h.app.state.view.fov_deg < fov,
        "scrolling up zooms in: {fov} -> {}",
        h.app.state.view.fov_deg
    );
}

#[test]
fn the_readout_gives_the_direction_and_the_luminance_in_both_units() {
    let mut h = Harness::new(ViewerState::new(Scene::default(), None));
    // Wait for a frame from the worker (a failure, not a timing, if it never comes).
    for _ in 0..3000 {
        h.step(Vec::new());
        if h.app.state.render.shown.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(h.app.state.render.shown.is_some(), "no frame came");
    assert!(h.app.texture.is_some(), "the frame became a texture");
    let text = h
        .app
        .readout("Pointer", Some(Direction::from_degrees(60.0, 45.0)));
    for part in ["zenith 60.0°", "azimuth 45.0°", "cd/m²", "mag/arcsec²"] {
        assert!(text.contains(part), "{text:?} lacks {part:?}");
    }
    assert_eq!(h.app.readout("Pinned", None), "Pinned: —");
}

#[test]
fn the_colour_mode_draws_the_colour_frame_reads_out_its_bands_and_marks_it_stale_after_a_lamp_change()
 {
    let mut state = ViewerState::new(Scene::default(), None);
    // A loose tolerance and a quarter of the resolution keep the node skies' tables quick.
    state.set_tolerance(0.1).expect("valid");
    state.display.mode = DisplayMode::Colour;
    let mut h = Harness::new(state);
    h.app.render_scale = 0.25;
    // Wait for the full-resolution colour frame (a failure, not a timing, if it never comes).
    for _ in 0..60_000 {
        h.step(Vec::new());
        if h.app.current_frame_is_final() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(h.app.current_frame_is_final(), "no colour frame came");
    h.step(Vec::new());
    let texture = h.app.texture.as_ref().expect("a texture");
    assert!(
        matches!(texture.scale, Scale::Colour(_)),
        "{:?}",
        texture.scale
    );
    let text = h
        .app
        .readout("Pointer", Some(Direction::from_degrees(60.0, 45.0)));
    for part in ["cd/m²", "; B ", " V ", "scotopic/photopic"] {
        assert!(text.contains(part), "{text:?} lacks {part:?}");
    }
    let line = h.app.colour_line().expect("the colour mode's line");
    assert!(line.contains("full resolution"), "{line}");
    assert!(!line.contains("earlier"), "{line}");
    h.app
        .state
        .edit_city(0, CityEdit::Lamp(Some("led-5000k".into())))
        .expect("valid");
    h.step(Vec::new());
    let line = h.app.colour_line().expect("the colour mode's line");
    assert!(
        line.contains("of an earlier version of the scene"),
        "{line}"
    );
}

#[test]
fn loading_a_site_reads_its_cities_off_the_ui_thread_and_makes_them_the_scene() {
    let mut h = Harness::new(ViewerState::new(Scene::default(), None));
    h.app.site.radius_km = 50.0;
    h.app.load_site();
    assert!(
        h.app.site_load.is_some(),
        "the dataset is read on its own thread"
    );
    for _ in 0..6000 {
        if h.app.site_load.is_none() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
        h.step(Vec::new());
    }
    assert!(h.app.site_load.is_none(), "the load finished");
    let scene = h.app.state().scene();
    let kitt_peak = &skyglow_core::world::sites::SITES[0];
    assert_eq!(scene.observer.latitude_deg, Some(kitt_peak.latitude_deg));
    // GUIDE.md's "What a site costs", 50 km: three cities, Valencia West the largest.
    assert_eq!(scene.cities.len(), 3, "{:?}", scene.cities);
    assert!(scene.cities.iter().any(|c| c.name == "Valencia West"));
    assert!(h.app.state().scene_name().contains("Kitt Peak"));
}

#[test]
fn durations_read_naturally() {
    assert_eq!(format_duration(Duration::from_millis(12)), "12 ms");
    assert_eq!(format_duration(Duration::from_millis(1250)), "1.25 s");
}

#[test]
fn the_sky_view_names_a_few_of_ten_thousand_towns_and_the_one_under_the_pointer() {
    let mut h = Harness::new(ViewerState::new(Scene::random_towns(10_000, 1), None));
    let named = h.app.rim.named.clone();
    assert!(
        !named.is_empty() && named.len() <= crate::labels::MAX_LABELS,
        "{} names",
        named.len()
    );
    for (i, (_, a)) in named.iter().enumerate() {
        for (_, b) in &named[i + 1..] {
            assert!(!a.intersects(*b), "{a:?} overlaps {b:?}");
        }
    }
    let (rect, frame) = h.app.sky.expect("the sky view was drawn");
    let points = crate::rim::rim_points(h.app.state.scene(), &frame, rect);
    let brightest = points
        .iter()
        .max_by(|a, b| a.importance.total_cmp(&b.importance))
        .expect("cities on the rim");
    assert!(named.iter().any(|(c, _)| *c == brightest.city));
    // A town that has no name of its own is named under the pointer.
    let unnamed = points
        .iter()
        .find(|p| named.iter().all(|(c, _)| *c != p.city))
        .expect("an unnamed town");
    h.step(vec![egui::Event::PointerMoved(unnamed.at)]);
    h.step(Vec::new());
    assert_eq!(h.app.rim.hovered, Some(unnamed.city));
}

#[test]
fn the_sky_view_names_every_city_of_a_small_scene() {
    let h = Harness::new(ViewerState::new(Scene::default(), None));
    let mut named: Vec<usize> = h.app.rim.named.iter().map(|(c, _)| *c).collect();
    named.sort_unstable();
    assert_eq!(named, vec![0, 1, 2]);
    let fonts = h
        .app
        .state
        .messages()
        .iter()
        .any(|m| m.text.starts_with("names: "));
    assert!(fonts, "the start-up says which fonts draw the names");
}
