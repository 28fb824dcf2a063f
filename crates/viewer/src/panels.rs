//! Two sections of the controls: the site picker ([`crate::site`]) and the report panel
//! ([`crate::report`]). They only draw and collect clicks; the app starts the threads.

use crate::fonts;
use crate::report::{indicator_rows, share_rows, summary_lines};
use crate::site::{SiteChoice, SitePicker};
use crate::state::ViewerState;
use eframe::egui::{self, RichText};
use skyglow_core::world::sites::{MAX_SITE_RADIUS_KM, SITES};
use std::time::Duration;

/// The site picker; whether "Load cities" was clicked. `loading`: the fraction read and the time
/// so far of a load in progress (the button waits for it).
pub fn site_picker(
    ui: &mut egui::Ui,
    picker: &mut SitePicker,
    loading: Option<(f64, Duration)>,
) -> bool {
    ui.horizontal(|ui| {
        ui.radio_value(&mut picker.choice, SiteChoice::Named, "Observatory");
        ui.radio_value(
            &mut picker.choice,
            SiteChoice::Position,
            "Latitude, longitude",
        );
    });
    match picker.choice {
        SiteChoice::Named => {
            let current = SITES.get(picker.site_index).map_or("?", |s| s.name);
            egui::ComboBox::from_id_salt("site name")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for (i, site) in SITES.iter().enumerate() {
                        ui.selectable_value(&mut picker.site_index, i, site.name);
                    }
                });
            if let Some(site) = SITES.get(picker.site_index) {
                ui.label(
                    RichText::new(format!(
                        "{:.4}°, {:.4}°, {:.3} km ({})",
                        site.latitude_deg, site.longitude_deg, site.altitude_km, site.source
                    ))
                    .weak()
                    .small(),
                );
            }
        }
        SiteChoice::Position => {
            egui::Grid::new("site position")
                .num_columns(2)
                .show(ui, |ui| {
                    ui.label("Latitude");
                    ui.add(
                        egui::DragValue::new(&mut picker.latitude_deg)
                            .speed(0.01)
                            .range(-90.0..=90.0)
                            .suffix("° N"),
                    );
                    ui.end_row();
                    ui.label("Longitude");
                    ui.add(
                        egui::DragValue::new(&mut picker.longitude_deg)
                            .speed(0.01)
                            .range(-180.0..=359.999)
                            .suffix("° E"),
                    );
                    ui.end_row();
                    ui.label("Altitude");
                    ui.add(
                        egui::DragValue::new(&mut picker.altitude_km)
                            .speed(0.01)
                            .range(-0.5..=30.0)
                            .suffix(" km"),
                    );
                    ui.end_row();
                });
        }
    }
    let mut clicked = false;
    ui.horizontal(|ui| {
        ui.label("Radius");
        ui.add(
            egui::DragValue::new(&mut picker.radius_km)
                .speed(1.0)
                .range(1.0..=MAX_SITE_RADIUS_KM)
                .suffix(" km"),
        );
        clicked = ui
            .add_enabled(loading.is_none(), egui::Button::new("Load cities"))
            .on_hover_text("every GeoNames city within the radius becomes the scene (as --site)")
            .clicked();
    });
    if let Some((fraction, elapsed)) = loading {
        ui.add(egui::ProgressBar::new(fraction as f32).text(format!(
            "reading the dataset… {:.0} % ({:.1} s)",
            100.0 * fraction,
            elapsed.as_secs_f64()
        )));
    }
    clicked
}

/// The report panel: the switch, then the indicators of the newest report with their units.
/// `running`: how long the report in progress has taken.
pub fn report_panel(ui: &mut egui::Ui, state: &mut ViewerState, running: Option<Duration>) {
    ui.checkbox(
        &mut state.report.wanted,
        "Keep a report (as skyglow report) once the sky has converged",
    );
    if let Some(t) = running {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(format!(
                "measuring the hemisphere… {:.1} s",
                t.as_secs_f64()
            ));
        });
    }
    let Some((report, current)) = state.shown_report() else {
        if state.report.wanted && running.is_none() {
            ui.label(RichText::new("waiting for the full-resolution frame…").weak());
        }
        return;
    };
    if !current {
        ui.label(RichText::new("(of an earlier version of the scene)").weak());
    }
    egui::Grid::new("report indicators")
        .num_columns(5)
        .striped(true)
        .show(ui, |ui| {
            for h in ["indicator", "artificial", "natural", "art/nat", "total"] {
                ui.label(RichText::new(h).small().strong());
            }
            ui.end_row();
            for row in indicator_rows(report) {
                ui.label(row.label)
                    .on_hover_text(format!("quadrature error {}", row.quadrature_error));
                ui.label(row.artificial);
                ui.label(row.natural);
                ui.label(row.ratio);
                ui.label(row.total_mag);
                ui.end_row();
            }
        });
    egui::Grid::new("report summary")
        .num_columns(2)
        .show(ui, |ui| {
            for (what, value) in summary_lines(report) {
                ui.label(what);
                ui.label(value);
                ui.end_row();
            }
        });
    egui::CollapsingHeader::new("Each city's share")
        .default_open(false)
        .show(ui, |ui| {
            egui::Grid::new("report shares")
                .num_columns(3)
                .striped(true)
                .show(ui, |ui| {
                    for h in ["city", "zenith", "all-sky"] {
                        ui.label(RichText::new(h).small().strong());
                    }
                    ui.end_row();
                    for (name, zenith, all_sky) in share_rows(report) {
                        fonts::name_label(ui, &name);
                        ui.label(zenith);
                        ui.label(all_sky);
                        ui.end_row();
                    }
                });
        });
}
