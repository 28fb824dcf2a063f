//! The sky view in the middle: the image, its input (drag to look around, scroll to zoom, click
//! to pin a direction), the compass points and the cities' azimuths, the legend, and the readouts
//! under it.

use super::{SkyTexture, ViewerApp, format_duration};
use crate::display::{DisplayMode, Scale, colour_legend_grey, colourize, colourize_colour};
use crate::screenshot;
use crate::worker::ColourFrame;
use crate::{fonts, labels, rim};
use eframe::egui::{
    self, Align2, Color32, ColorImage, FontId, Pos2, Rect, Sense, Stroke, TextureOptions, Vec2,
};
use skyglow_core::sky::Direction;
use skyglow_model::units::cd_m2_to_mag_arcsec2;

/// The most pixels rendered for the sky view (the view is rendered at a lower resolution beyond).
const MAX_FRAME_PIXELS: f64 = 1.5e6;

impl ViewerApp {
    pub(super) fn sky_view(&mut self, ui: &mut egui::Ui) {
        let legend_width = 96.0;
        // Three lines of readouts; the colour mode's line of its own, and room for its longer
        // readouts to wrap.
        let info_height = if self.state.display.mode == DisplayMode::Colour {
            96.0
        } else {
            58.0
        };
        let area = ui.available_rect_before_wrap();
        let rect = Rect::from_min_max(
            area.min,
            Pos2::new(
                (area.max.x - legend_width).max(area.min.x + 32.0),
                (area.max.y - info_height).max(area.min.y + 32.0),
            ),
        );
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let mut px = f64::from(rect.width() * ppp * self.render_scale);
        let mut py = f64::from(rect.height() * ppp * self.render_scale);
        let limit = (MAX_FRAME_PIXELS / (px * py)).sqrt();
        if limit < 1.0 {
            px *= limit;
            py *= limit;
        }
        let (w, h) = ((px.round() as usize).max(8), (py.round() as usize).max(8));
        let to_frame_px = f64::from(w as f32 / rect.width().max(1.0));
        // Input first, so that this frame already asks for the new view.
        if response.dragged() {
            let d = response.drag_delta();
            self.state.view.drag(
                f64::from(d.x) * to_frame_px,
                f64::from(d.y) * to_frame_px,
                w,
                h,
            );
        }
        if response.hovered() {
            let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = f64::from((scroll * 0.003).exp() * pinch);
            if factor != 1.0 {
                self.state.view.zoom_by(factor, w, h);
            }
        }
        let frame = self.state.view.frame(w, h);
        self.sky = Some((rect, frame));
        self.submit_if_changed(frame);
        self.update_texture(ui.ctx());

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::from_rgb(10, 10, 14));
        if let Some(t) = &self.texture {
            let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
            painter.image(t.handle.id(), rect, uv, Color32::WHITE);
        }
        let uv_of = |p: Pos2| {
            (
                f64::from((p.x - rect.min.x) / rect.width()),
                f64::from((p.y - rect.min.y) / rect.height()),
            )
        };
        let at = |uv: [f64; 2]| {
            Pos2::new(
                rect.min.x + uv[0] as f32 * rect.width(),
                rect.min.y + uv[1] as f32 * rect.height(),
            )
        };
        // Compass points on the horizon, and each city's azimuth just above it.
        let font = FontId::proportional(13.0);
        for (label, az) in [("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0)] {
            if let Some(uv) = frame.position_of(Direction::from_degrees(86.0, az)) {
                painter.text(
                    at(uv),
                    Align2::CENTER_CENTER,
                    label,
                    font.clone(),
                    Color32::WHITE,
                );
            }
        }
        // The cities on the rim (rim.rs): a marker and a name only for those that light the sky
        // most and whose names do not overlap a brighter one's, so that a site's thousands of
        // towns leave the horizon glow in sight; the city dragged on the map always; the one
        // nearest the pointer on hover.
        let scene = self.state.scene();
        let cyan = Color32::from_rgb(120, 220, 255);
        let small = FontId::proportional(11.0);
        let points = rim::rim_points(scene, &frame, rect);
        let keep = self.map.dragged();
        let named = rim::rim_labels(&points, keep, rect, |city| {
            let galley = fonts::name_galley(&painter, &scene.cities[city].name, &small, cyan);
            (galley.size(), galley)
        });
        let marker = Stroke::new(1.0, cyan);
        for n in &named {
            painter.circle_stroke(n.marker, 3.0, marker);
            painter.galley(n.label.rect().min, n.drawn.clone(), cyan);
        }
        // The dragged city's marker even where its name does not fit.
        if let Some(p) = points.iter().find(|p| Some(p.city) == keep) {
            painter.circle_stroke(p.at, 3.0, marker);
        }
        let on_rim = response.hover_pos().and_then(|p| rim::hovered(&points, p));
        if let Some(city) = on_rim
            && let Some(p) = points.iter().find(|p| p.city == city)
        {
            let galley =
                fonts::name_galley(&painter, &scene.cities[city].name, &small, Color32::WHITE);
            let at =
                rim::name_anchor(p.at, galley.size(), rect) - Vec2::new(0.0, 0.5 * galley.size().y);
            let back = Rect::from_min_size(at, galley.size()).expand(2.0);
            painter.rect_filled(back, 2.0, Color32::from_black_alpha(190));
            painter.galley(at, galley, Color32::WHITE);
            painter.circle_filled(p.at, 3.5, Color32::WHITE);
        }
        self.rim = rim::RimShown {
            named: named.iter().map(|n| (n.city, n.label.rect())).collect(),
            hovered: on_rim,
        };
        let response = match on_rim {
            Some(city) => {
                let scene = self.state.scene();
                response.on_hover_text(labels::hover_text(ui.ctx(), scene, &scene.cities[city]))
            }
            None => response,
        };
        if let Some(dir) = self.pinned
            && let Some(uv) = frame.position_of(dir)
        {
            let p = at(uv);
            painter.circle_stroke(p, 6.0, Stroke::new(2.0, Color32::from_rgb(80, 255, 120)));
        }
        let hover = response.hover_pos().and_then(|p| {
            let (u, v) = uv_of(p);
            frame.direction_at(u, v)
        });
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let (u, v) = uv_of(p);
            self.pinned = frame.direction_at(u, v);
        }
        self.legend(
            ui,
            Rect::from_min_max(
                Pos2::new(rect.max.x + 6.0, rect.min.y),
                Pos2::new(area.max.x, rect.max.y),
            ),
        );

        // The readouts under the view.
        let info = Rect::from_min_max(Pos2::new(area.min.x, rect.max.y + 4.0), area.max);
        let mut info_ui = ui.new_child(egui::UiBuilder::new().max_rect(info));
        info_ui.label(self.readout("Pointer", hover));
        info_ui.label(self.readout("Pinned", self.pinned));
        info_ui.label(self.progress_line());
        if let Some(line) = self.colour_line() {
            info_ui.label(line);
        }
    }

    /// "zenith …, azimuth …: … cd/m² = … mag/arcsec²" for `dir`, read from the image on screen.
    pub(super) fn readout(&self, what: &str, dir: Option<Direction>) -> String {
        let Some(dir) = dir else {
            return format!("{what}: —");
        };
        let place = format!(
            "{what}: zenith {:.1}°, azimuth {:.1}°",
            dir.zenith_rad.to_degrees(),
            dir.azimuth_rad.to_degrees()
        );
        let Some(shown) = &self.state.render.shown else {
            return place;
        };
        match screenshot::sample(shown, dir) {
            Some((l, _)) => {
                let mag = cd_m2_to_mag_arcsec2(l)
                    .map_or("no light".to_string(), |m| format!("{m:.2} mag/arcsec²"));
                let preview = if shown.scale > 1 {
                    format!(" (1/{} preview)", shown.scale)
                } else {
                    String::new()
                };
                format!(
                    "{place}: {l:.4e} cd/m² = {mag}{preview}{}",
                    self.bands_at(dir)
                )
            }
            None => format!("{place}: not in the image"),
        }
    }

    /// "; B … V … mag/arcsec², scotopic/photopic …" of the colour frame on screen in `dir` (empty without one).
    fn bands_at(&self, dir: Direction) -> String {
        let Some(c) = self.colour_on_screen() else {
            return String::new();
        };
        let Some(b) = screenshot::pixel_of(&c.report, dir).and_then(|(i, _)| c.bands.get(i)) else {
            return String::new();
        };
        let [mb, mv, _] = b.johnson_mag_arcsec2();
        let mag = |m: Option<f64>| m.map_or("—".to_string(), |m| format!("{m:.2}"));
        format!(
            "; B {} V {} mag/arcsec², scotopic/photopic {:.2}",
            mag(mb),
            mag(mv),
            b.scotopic_photopic_ratio()
        )
    }

    /// What the colour mode is doing: the level in progress, or the frame on screen and whether
    /// it is of the scene as it is now.
    pub(super) fn colour_line(&self) -> Option<String> {
        if self.state.display.mode != DisplayMode::Colour {
            return None;
        }
        let latest = self.worker.as_ref().map(|w| w.latest_generation());
        let progress = self
            .state
            .render
            .colour_progress
            .filter(|(g, _, _)| Some(*g) == latest);
        let shown = self.state.shown_colour();
        let on_screen = match shown {
            Some((c, current)) => format!(
                "colour: {} in {} ({} node skies{}{})",
                if c.report.scale > 1 {
                    format!("1/{} preview", c.report.scale)
                } else {
                    "full resolution".to_string()
                },
                format_duration(c.report.render_time),
                c.skies,
                if current {
                    ""
                } else {
                    ", of an earlier version of the scene"
                },
                if self.colour_on_screen().is_some() {
                    ""
                } else {
                    ", another view"
                },
            ),
            None => "colour: none yet (grey: the luminance)".to_string(),
        };
        Some(match progress {
            Some((_, scale, fraction)) => format!(
                "{on_screen} · rendering the {} colour level… {:.0} %",
                if scale > 1 {
                    format!("1/{scale}")
                } else {
                    "full-resolution".to_string()
                },
                100.0 * fraction
            ),
            None => on_screen,
        })
    }

    fn progress_line(&self) -> String {
        let Some(shown) = &self.state.render.shown else {
            return "rendering…".to_string();
        };
        let waiting =
            self.state.render.waiting == self.worker.as_ref().map(|w| w.latest_generation());
        let status = if self.current_frame_is_final() {
            "done".to_string()
        } else if waiting && shown.generation == self.state.render.waiting.unwrap_or(0) {
            format!(
                "1/{} preview; full resolution once the fast tables are built…",
                shown.scale
            )
        } else if shown.is_final {
            "updating…".to_string()
        } else {
            format!("refining (1/{} resolution)…", shown.scale)
        };
        format!(
            "Frame {}×{} in {} · {} · {status}",
            shown.image.width,
            shown.image.height,
            format_duration(shown.render_time),
            shown.method
        )
    }

    fn legend(&self, ui: &mut egui::Ui, rect: Rect) {
        let Some(t) = &self.texture else {
            return;
        };
        let painter = ui.painter_at(rect);
        let text = ui.visuals().text_color();
        let bar = Rect::from_min_max(
            Pos2::new(rect.min.x + 4.0, rect.min.y + 34.0),
            Pos2::new(rect.min.x + 22.0, rect.max.y - 12.0),
        );
        let steps = 128;
        let colour_at = |t: f64| -> Color32 {
            match &self.texture.as_ref().map(|t| t.scale) {
                Some(Scale::ToneMap { .. }) => {
                    let v = (t.powf(1.0 / 2.2) * 255.0).round() as u8;
                    Color32::from_gray(v)
                }
                Some(Scale::Colour(range)) => Color32::from_gray(colour_legend_grey(t, *range)),
                _ => {
                    let [r, g, b] = skyglow_output::magma(t);
                    Color32::from_rgb(r, g, b)
                }
            }
        };
        for k in 0..steps {
            let t0 = k as f32 / steps as f32;
            let y1 = bar.max.y - t0 * bar.height();
            let y0 = bar.max.y - (k + 1) as f32 / steps as f32 * bar.height();
            let band = Rect::from_min_max(Pos2::new(bar.min.x, y0), Pos2::new(bar.max.x, y1 + 0.5));
            painter.rect_filled(band, 0.0, colour_at(f64::from(t0) + 0.5 / f64::from(steps)));
        }
        let font = FontId::proportional(11.0);
        let tick = |t: f64, label: String| {
            let y = bar.max.y - t as f32 * bar.height();
            painter.line_segment(
                [Pos2::new(bar.max.x, y), Pos2::new(bar.max.x + 4.0, y)],
                Stroke::new(1.0, text),
            );
            painter.text(
                Pos2::new(bar.max.x + 6.0, y),
                Align2::LEFT_CENTER,
                label,
                font.clone(),
                text,
            );
        };
        match t.scale {
            Scale::Magnitudes(range) | Scale::Colour(range) => {
                painter.text(
                    rect.min,
                    Align2::LEFT_TOP,
                    "mag/\narcsec²",
                    font.clone(),
                    text,
                );
                let span = range.faint - range.bright;
                let step = if span > 12.0 {
                    2.0
                } else if span > 0.0 {
                    1.0
                } else {
                    return;
                };
                let mut m = range.bright.ceil();
                while m <= range.faint + 1e-9 {
                    tick((range.faint - m) / span, format!("{m:.0}"));
                    m += step;
                }
            }
            Scale::ToneMap { exposure_per_cd_m2 } => {
                painter.text(rect.min, Align2::LEFT_TOP, "cd/m²", font.clone(), text);
                for v in [0.1, 0.3, 0.5, 0.7, 0.9] {
                    let l = Scale::tone_map_luminance(exposure_per_cd_m2, v);
                    tick(v, format!("{l:.1e}"));
                }
            }
        }
    }

    /// The colour frame to draw: in the colour mode, the newest one if it shows the view being
    /// rendered (an edit's stale one included); a frame of another view waits for its own.
    fn colour_on_screen(&self) -> Option<&ColourFrame> {
        let c = self.state.render.colour.as_ref()?;
        let request = self.submitted.as_ref()?;
        (self.state.display.mode == DisplayMode::Colour
            && c.report.frame == request.frame.scaled(c.report.scale))
        .then_some(c)
    }

    fn update_texture(&mut self, ctx: &egui::Context) {
        let display = self.state.display;
        let Some(shown) = &self.state.render.shown else {
            return;
        };
        if !self.state.render.image_changed && self.texture_display == Some(display) {
            return;
        }
        // The colour mode shows the luminance as grey light until its colour frame is there.
        let ((rgba, scale), source) = match self.colour_on_screen() {
            Some(c) => (
                colourize_colour(&c.report.image, Some(&c.bands), &display),
                &c.report.image,
            ),
            None => (colourize(&shown.image, &display), &shown.image),
        };
        let image = ColorImage::from_rgba_unmultiplied([source.width, source.height], &rgba);
        match &mut self.texture {
            Some(t) => {
                t.handle.set(image, TextureOptions::LINEAR);
                t.scale = scale;
            }
            None => {
                self.texture = Some(SkyTexture {
                    handle: ctx.load_texture("sky", image, TextureOptions::LINEAR),
                    scale,
                });
            }
        }
        self.state.render.image_changed = false;
        self.texture_display = Some(display);
    }
}
