//! The panel on the right: the city table (with the lamps) and the map under it.

use super::ViewerApp;
use crate::state::CityEdit;
use crate::{fonts, map};
use eframe::egui::{self, RichText};
use skyglow_core::Scene;
use skyglow_core::scene::CityPosition;
use skyglow_model::spectrum::BUILTIN_LAMPS;

impl ViewerApp {
    pub(super) fn cities(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("Cities");
            if ui.button("+ Add city").clicked() {
                let _ = self.state.add_city();
            }
        });
        let mut edits: Vec<(usize, CityEdit)> = Vec::new();
        let mut remove = None;
        let scene = self.state.scene().clone();
        ui.horizontal(|ui| {
            ui.label("Lamp of cities without their own");
            let default = scene.emission.lamp.name.as_str();
            if let Some(Some(name)) = lamp_choice(ui, "default lamp", Some(default), None) {
                let _ = self.state.set_default_lamp(&name);
            }
        })
        .response
        .on_hover_text("[emission] lamp: the spectrum of the light (the colour display mode; the luminance is the lumens' whatever the lamp)");
        egui::ScrollArea::vertical()
            .max_height(0.45 * ui.available_height())
            .id_salt("cities")
            .show(ui, |ui| {
                egui::Grid::new("city table")
                    .num_columns(8)
                    .striped(true)
                    .spacing([6.0, 3.0])
                    .show(ui, |ui| {
                        for h in [
                            "name",
                            "east / lat",
                            "north / lon",
                            "people / lm",
                            "radius km",
                            "lm/person",
                            "lamp",
                            "",
                        ] {
                            ui.label(RichText::new(h).small().strong());
                        }
                        ui.end_row();
                        for (i, city) in scene.cities.iter().enumerate() {
                            self.city_row(ui, i, city, &scene, &mut edits, &mut remove);
                            ui.end_row();
                        }
                    });
            });
        for (i, edit) in edits {
            let _ = self.state.edit_city(i, edit);
        }
        if let Some(i) = remove {
            let _ = self.state.remove_city(i);
            self.name_draft = None;
        }
        ui.separator();
        ui.label(RichText::new("Map (north up; drag a city to move it, scroll to zoom)").weak());
        map::show(ui, &mut self.state, &mut self.map);
    }

    fn city_row(
        &mut self,
        ui: &mut egui::Ui,
        i: usize,
        city: &skyglow_core::City,
        scene: &Scene,
        edits: &mut Vec<(usize, CityEdit)>,
        remove: &mut Option<usize>,
    ) {
        let id = ui.scope_id().with(("city name", i));
        let draft = match &self.name_draft {
            Some((j, text)) if *j == i => Some(text.clone()),
            _ => None,
        };
        let shown = fonts::shown_name(ui.ctx(), &egui::FontId::default(), &city.name);
        if shown != city.name && draft.is_none() && !ui.memory(|m| m.has_focus(id)) {
            // A name that no font draws all of is shown as fonts.rs shows it (no boxes); a click
            // edits it as it is.
            let size = egui::vec2(64.0, ui.spacing().interact_size.y);
            let hover = format!("{}; click to edit", fonts::hover_name(&city.name, &shown));
            let b = ui.add_sized(size, egui::Button::new(shown.as_ref()).truncate());
            if b.on_hover_text(hover).clicked() {
                ui.memory_mut(|m| m.request_focus(id));
            }
        } else {
            let mut name = draft.unwrap_or_else(|| city.name.clone());
            let r = ui.add(
                egui::TextEdit::singleline(&mut name)
                    .id(id)
                    .desired_width(56.0),
            );
            if r.changed() {
                self.name_draft = Some((i, name));
            }
            if r.lost_focus()
                && let Some((j, text)) = self.name_draft.take()
                && j == i
            {
                edits.push((i, CityEdit::Name(text)));
            }
        }
        let number = |ui: &mut egui::Ui, value: f64, speed: f64, edit: fn(f64) -> CityEdit| {
            let mut v = value;
            let r = ui.add(egui::DragValue::new(&mut v).speed(speed).max_decimals(4));
            r.changed().then(|| edit(v))
        };
        let mut row: Vec<Option<CityEdit>> = Vec::new();
        match city.position {
            CityPosition::Local { east_km, north_km } => {
                row.push(number(ui, east_km, 0.05, CityEdit::EastKm));
                row.push(number(ui, north_km, 0.05, CityEdit::NorthKm));
            }
            CityPosition::Geographic {
                latitude_deg,
                longitude_deg,
            } => {
                row.push(number(ui, latitude_deg, 0.001, CityEdit::LatitudeDeg));
                row.push(number(ui, longitude_deg, 0.001, CityEdit::LongitudeDeg));
            }
        }
        match city.output {
            skyglow_core::scene::CityOutput::Population { population } => {
                row.push(number(
                    ui,
                    population,
                    (population * 0.005).max(1.0),
                    CityEdit::Population,
                ));
            }
            skyglow_core::scene::CityOutput::UpwardFlux { upward_flux_lm } => {
                row.push(number(
                    ui,
                    upward_flux_lm,
                    (upward_flux_lm * 0.005).max(1.0),
                    CityEdit::UpwardFluxLm,
                ));
            }
        }
        row.push(number(ui, city.radius_km, 0.02, CityEdit::RadiusKm));
        match city.output {
            skyglow_core::scene::CityOutput::Population { .. } => {
                let effective = city
                    .lumens_per_person
                    .unwrap_or(scene.emission.lumens_per_person);
                let r = number(ui, effective, 5.0, |v| CityEdit::LumensPerPerson(Some(v)));
                row.push(r);
            }
            skyglow_core::scene::CityOutput::UpwardFlux { .. } => {
                ui.label("—");
            }
        }
        let own = city.lamp.as_ref().map(|l| l.name.as_str());
        if let Some(choice) = lamp_choice(ui, ("lamp", i), own, Some("default")) {
            row.push(Some(CityEdit::Lamp(choice)));
        }
        if ui.small_button("×").on_hover_text("remove").clicked() {
            *remove = Some(i);
        }
        edits.extend(row.into_iter().flatten().map(|e| (i, e)));
    }
}

/// The lamp combo boxes' width, points: the longest built-in name fits, the city table stays
/// narrow enough to leave the sky view its room.
const LAMP_COMBO_WIDTH: f32 = 76.0;

/// A combo box of the built-in lamps (and `current`, a lamp file's name, if it is not one of
/// them), with "the scene's default" (`None`) first when `default` labels it; the lamp picked, if
/// it is not `current`.
fn lamp_choice(
    ui: &mut egui::Ui,
    id: impl egui::AsIdSalt,
    current: Option<&str>,
    default: Option<&str>,
) -> Option<Option<String>> {
    let mut options: Vec<(Option<&str>, &str, &str)> = Vec::new();
    if let Some(label) = default {
        options.push((None, label, "the scene's [emission] lamp"));
    }
    options.extend(
        BUILTIN_LAMPS
            .iter()
            .map(|(n, _, what)| (Some(*n), *n, *what)),
    );
    if let Some(name) = current
        && !options.iter().any(|(n, _, _)| *n == Some(name))
    {
        options.push((Some(name), name, "a lamp file"));
    }
    let selected = options
        .iter()
        .find(|(n, _, _)| *n == current)
        .map_or("?", |(_, label, _)| *label);
    let mut chosen = None;
    egui::ComboBox::from_id_salt(id)
        .width(LAMP_COMBO_WIDTH)
        .selected_text(selected)
        .show_ui(ui, |ui| {
            for &(name, label, what) in &options {
                if ui
                    .selectable_label(name == current, label)
                    .on_hover_text(what)
                    .clicked()
                    && name != current
                {
                    chosen = Some(name.map(str::to_string));
                }
            }
        });
    chosen
}
