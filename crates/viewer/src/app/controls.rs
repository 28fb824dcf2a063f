//! The controls panel on the left: its sections (the scene file and the exports, the site, the
//! view, the display, the atmosphere and effects with the plan, the quality, the report).

use super::{ViewerApp, format_duration};
use crate::display::DisplayMode;
use crate::fonts;
use crate::report::ReportRun;
use crate::site::SiteLoad;
use crate::state::{Effect, ExportKind};
use crate::view::{CameraKind, MAX_ALLSKY_ZOOM, MAX_FOV_DEG, MIN_FOV_DEG, MIN_PITCH_DEG};
use eframe::egui::{self, Color32, RichText};
use skyglow_core::plan::CityModel;
use skyglow_core::{AerosolPhase, EffectSetting, KReference, Scene};
use skyglow_model::methods::METHOD_NAMES;
use std::path::PathBuf;

/// A section of the controls panel.
type Section = fn(&mut ViewerApp, &mut egui::Ui);

impl ViewerApp {
    pub(super) fn controls(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            let sections: [(&str, Section); 7] = [
                ("Scene file", Self::file_controls),
                ("Site", Self::site_controls),
                ("View", Self::view_controls),
                ("Display", Self::display_controls),
                ("Atmosphere and effects", Self::atmosphere_controls),
                ("Quality", Self::quality_controls),
                ("Report", Self::report_controls),
            ];
            for (title, show) in sections {
                egui::CollapsingHeader::new(title)
                    .default_open(true)
                    .show(ui, |ui| show(self, ui));
            }
        });
    }

    fn file_controls(&mut self, ui: &mut egui::Ui) {
        let name = format!(
            "{}{}",
            self.state.scene_name(),
            if self.state.unsaved() {
                " (unsaved changes)"
            } else {
                ""
            }
        );
        ui.label(RichText::new(name).strong());
        ui.horizontal(|ui| {
            ui.label("TOML");
            ui.add(egui::TextEdit::singleline(&mut self.paths.scene).desired_width(170.0));
        });
        ui.horizontal(|ui| {
            if ui.button("Open").clicked() {
                let path = PathBuf::from(self.paths.scene.trim());
                let _ = self.state.open(&path);
            }
            if ui.button("Save").clicked() {
                let path = PathBuf::from(self.paths.scene.trim());
                let _ = self.state.save(&path);
            }
            if ui
                .button("Default scene")
                .on_hover_text("the paper's Table 1")
                .clicked()
            {
                self.state.replace_scene(Scene::default(), None);
            }
        });
        ui.label(RichText::new("…or drop a scene file on the window.").weak());
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("EXR");
            ui.add(egui::TextEdit::singleline(&mut self.paths.exr).desired_width(120.0));
            if ui.button("Export").clicked() {
                self.export(ExportKind::Exr);
            }
        });
        ui.horizontal(|ui| {
            ui.label("PNG");
            ui.add(egui::TextEdit::singleline(&mut self.paths.png).desired_width(120.0));
            if ui.button("Export").clicked() {
                self.export(ExportKind::Png);
            }
        });
    }

    fn export(&mut self, kind: ExportKind) {
        let text = match kind {
            ExportKind::Exr => &self.paths.exr,
            ExportKind::Png => &self.paths.png,
        };
        let path = PathBuf::from(text.trim());
        let Ok(job) = self.state.export_job(kind, &path) else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        // Off the UI thread: big images take a moment to compress.
        std::thread::spawn(move || {
            let _ = tx.send(job());
        });
        self.exports.push(rx);
    }

    fn view_controls(&mut self, ui: &mut egui::Ui) {
        let view = &mut self.state.view;
        ui.horizontal(|ui| {
            ui.label("Camera");
            for kind in CameraKind::ALL {
                ui.selectable_value(&mut view.kind, kind, kind.name());
            }
        });
        match view.kind {
            CameraKind::Perspective => {
                egui::Grid::new("perspective")
                    .num_columns(2)
                    .show(ui, |ui| {
                        ui.label("Azimuth (yaw)");
                        ui.add(
                            egui::DragValue::new(&mut view.yaw_deg)
                                .range(0.0..=360.0)
                                .suffix("°"),
                        );
                        ui.end_row();
                        ui.label("Elevation (pitch)");
                        ui.add(
                            egui::DragValue::new(&mut view.pitch_deg)
                                .range(MIN_PITCH_DEG..=90.0)
                                .suffix("°"),
                        );
                        ui.end_row();
                        ui.label("Field of view");
                        ui.add(
                            egui::Slider::new(&mut view.fov_deg, MIN_FOV_DEG..=MAX_FOV_DEG)
                                .suffix("°"),
                        );
                        ui.end_row();
                    });
            }
            CameraKind::AllSky => {
                ui.horizontal(|ui| {
                    ui.label("Zoom");
                    let mut zoom = view.zoom;
                    if ui
                        .add(egui::Slider::new(&mut zoom, 1.0..=MAX_ALLSKY_ZOOM).logarithmic(true))
                        .changed()
                        && let Some((_, frame)) = self.sky
                    {
                        view.zoom_by(zoom / view.zoom, frame.width, frame.height);
                    }
                });
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Reset view").clicked() {
                *view = crate::view::SkyView {
                    kind: view.kind,
                    ..Default::default()
                };
            }
            ui.label("Resolution");
            ui.add(egui::Slider::new(&mut self.render_scale, 0.25..=1.0).show_value(true));
        });
        ui.label(
            RichText::new("Drag the sky to look around, scroll to zoom, click to pin a direction.")
                .weak(),
        );
    }

    fn display_controls(&mut self, ui: &mut egui::Ui) {
        let display = &mut self.state.display;
        for mode in DisplayMode::ALL {
            ui.radio_value(&mut display.mode, mode, mode.label());
        }
        match display.mode {
            DisplayMode::FalseColour | DisplayMode::Colour => {
                if display.mode == DisplayMode::Colour {
                    ui.label(
                        RichText::new(
                            "brightness logarithmic over the range, the light's own hue \
                             (as --colour-png); lamps: the city table",
                        )
                        .weak(),
                    );
                }
                ui.checkbox(&mut display.auto_range, "Fit the range to the image");
                ui.add_enabled_ui(!display.auto_range, |ui| {
                    ui.horizontal(|ui| {
                        ui.label("Bright");
                        ui.add(egui::DragValue::new(&mut display.range.bright).speed(0.05));
                        ui.label("Faint");
                        ui.add(egui::DragValue::new(&mut display.range.faint).speed(0.05));
                        ui.label("mag/arcsec²");
                    });
                });
                if display.range.faint <= display.range.bright + 0.1 {
                    display.range.faint = display.range.bright + 0.1;
                }
            }
            DisplayMode::ToneMapped => {
                ui.add(
                    egui::Slider::new(&mut display.exposure_ev, -8.0..=8.0)
                        .text("exposure (EV from auto)"),
                );
            }
        }
    }

    fn atmosphere_controls(&mut self, ui: &mut egui::Ui) {
        let atmosphere = self.state.scene().atmosphere;
        let mut k = atmosphere.k;
        if ui
            .add(egui::Slider::new(&mut k, 0.0..=10.0).text("K (aerosol clarity)"))
            .changed()
        {
            let _ = self.state.set_k(k);
        }
        let phases =
            [AerosolPhase::Garstang1986, AerosolPhase::Garstang1991].map(|p| (p, p.name()));
        if let Some(phase) = ui
            .horizontal(|ui| choose(ui, "Phase function", &phases, atmosphere.aerosol_phase))
            .inner
        {
            let _ = self.state.set_phase(phase);
        }
        let references = [KReference::SeaLevel, KReference::City].map(|r| (r, r.name()));
        if let Some(r) = ui
            .horizontal(|ui| choose(ui, "K refers to", &references, atmosphere.k_reference))
            .inner
        {
            let _ = self.state.set_k_reference(r);
        }
        ui.separator();
        let plan = self
            .state
            .render
            .plan
            .as_ref()
            .filter(|(revision, _)| *revision == self.state.revision())
            .map(|(_, p)| p.clone());
        egui::Grid::new("effects")
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for effect in Effect::ALL {
                    let settings = [
                        (EffectSetting::Auto, "auto"),
                        (EffectSetting::On, "on"),
                        (EffectSetting::Off, "off"),
                    ];
                    let current = effect.setting(self.state.scene());
                    let label = effect.key().replace('_', " ");
                    if let Some(setting) = choose(ui, &label, &settings, current) {
                        let _ = self.state.set_effect(effect, setting);
                    }
                    match &plan {
                        Some(plan) => {
                            let d = effect.decision(plan);
                            let (mark, colour) = if d.enabled {
                                ("simulated", Color32::from_rgb(120, 200, 120))
                            } else {
                                ("left out", Color32::from_rgb(220, 160, 90))
                            };
                            let error = if d.estimated_error.is_nan() {
                                "error unknown".to_string()
                            } else {
                                format!("est. error {:.2} %", 100.0 * d.estimated_error)
                            };
                            ui.colored_label(colour, mark)
                                .on_hover_text(format!("{}; {error}", d.reason));
                        }
                        None => {
                            ui.label(RichText::new("planning…").weak());
                        }
                    }
                    ui.end_row();
                }
            });
        if let Some(plan) = &plan {
            ui.label(format!(
                "Plan: estimated error {:.3} % (tolerance {:.2} %)",
                100.0 * plan.estimated_error(),
                100.0 * plan.tolerance
            ))
            .on_hover_text("the sum of the estimates of what the plan leaves out; hover an effect for its reason");
            ui.label(RichText::new("Plan for the cities").strong());
            for c in &plan.cities {
                let model = match c.model {
                    CityModel::Point => "point",
                    CityModel::Disk => "disk",
                    CityModel::Culled => "culled",
                };
                let name = fonts::shown_name(ui.ctx(), &egui::FontId::default(), &c.name);
                ui.label(format!("{name}: {model}")).on_hover_text(format!(
                    "{} (est. error {:.2} %)",
                    c.reason,
                    100.0 * c.estimated_error
                ));
            }
        }
    }

    fn quality_controls(&mut self, ui: &mut egui::Ui) {
        let method = self.state.method();
        ui.horizontal(|ui| {
            ui.label("Method");
            egui::ComboBox::from_id_salt("method")
                .selected_text(method.name())
                .show_ui(ui, |ui| {
                    for name in METHOD_NAMES {
                        if ui.selectable_label(method.name() == name, name).clicked() {
                            let _ = self.state.set_method(name);
                        }
                    }
                });
        });
        let mut tolerance = self.state.scene().render.tolerance;
        if ui
            .add(
                egui::Slider::new(&mut tolerance, 1e-4..=0.5)
                    .logarithmic(true)
                    .text("target error"),
            )
            .on_hover_text("the scene's [render] tolerance: the plan keeps to it, and it is the fast method's knob")
            .changed()
        {
            let _ = self.state.set_tolerance(tolerance);
        }
        if let Some(knob) = self.state.knob() {
            let mut value = knob.value;
            if ui
                .add(
                    egui::Slider::new(&mut value, knob.min..=knob.max)
                        .logarithmic(knob.logarithmic)
                        .text(knob.label),
                )
                .changed()
            {
                let _ = self.state.set_knob(value);
            }
        }
        ui.label(RichText::new(method.describe()).weak());
        ui.separator();
        let render = &self.state.render;
        if let Some(f) = &render.last_final {
            let per_px = f.render_time.as_secs_f64()
                / f.image.width.max(1) as f64
                / f.image.height.max(1) as f64;
            ui.label(format!(
                "Full frame: {}×{} in {} ({:.2} µs/pixel)",
                f.image.width,
                f.image.height,
                format_duration(f.render_time),
                per_px * 1e6
            ));
            ui.label(format!(
                "Request to full frame: {} · {:.3e} evaluations",
                format_duration(f.since_request),
                f.evaluations as f64
            ));
        }
        if let Some(p) = &render.preparation {
            let error = p.estimated_error.map_or(String::new(), |e| {
                format!(", self-checked to {:.3} %", 100.0 * e)
            });
            ui.label(format!(
                "Prepared ({}) in {}{error}{}",
                p.stage,
                format_duration(p.prepare_time),
                if p.more_to_come {
                    "; building the fast tables…"
                } else {
                    ""
                }
            ));
        }
        match (&render.probes, method.name()) {
            (_, "reference") => {
                ui.label("Estimated error: the reference is the ground truth");
            }
            (Some(p), _) => {
                ui.label(format!(
                    "Estimated error: max {:.3} %, mean {:.3} % ({} pixels checked against the reference)",
                    100.0 * p.max_relative_error,
                    100.0 * p.mean_relative_error,
                    p.probes
                ));
            }
            (None, _) => {
                ui.label(format!(
                    "Estimated error: target {:.2} % (checking…)",
                    100.0 * self.state.scene().render.tolerance
                ));
            }
        }
        if let Some(worker) = &self.worker {
            ui.label(RichText::new(format!("Backend: {}", worker.backend_name())).weak());
        }
        ui.label(RichText::new(format!("Window: {}", self.options.renderer)).weak());
        let t = &self.timing;
        ui.label(
            RichText::new(format!(
                "UI: longest frame {:.1} ms, longest gap {:.0} ms",
                t.longest_ui.as_secs_f64() * 1e3,
                t.longest_gap.as_secs_f64() * 1e3
            ))
            .weak(),
        )
        .on_hover_text("the window's own work per frame; renders run on the worker thread");
    }

    fn site_controls(&mut self, ui: &mut egui::Ui) {
        let loading = self.site_load.as_ref().map(SiteLoad::progress);
        if crate::panels::site_picker(ui, &mut self.site, loading) {
            self.load_site();
        }
    }

    fn report_controls(&mut self, ui: &mut egui::Ui) {
        let running = self.report_run.as_ref().map(ReportRun::elapsed);
        crate::panels::report_panel(ui, &mut self.state, running);
    }
}

/// A label and a row of exclusive choices; the one clicked, if it is not `current`.
fn choose<T: Copy + PartialEq>(
    ui: &mut egui::Ui,
    label: &str,
    options: &[(T, &str)],
    current: T,
) -> Option<T> {
    ui.label(label);
    let mut chosen = None;
    ui.horizontal(|ui| {
        for &(value, text) in options {
            if ui.selectable_label(current == value, text).clicked() && value != current {
                chosen = Some(value);
            }
        }
    });
    chosen
}
