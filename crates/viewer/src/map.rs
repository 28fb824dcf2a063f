//! The top-down map: the observer at the centre, north up, the cities around; a city is dragged
//! to move it. The projection is kept apart from the drawing so that it can be tested.

use crate::fonts;
use crate::labels::{self, MAX_LABELS};
use crate::state::{CityEdit, ViewerState, city_east_north_km};
use crate::view::CameraKind;
use eframe::egui::{self, Align2, Color32, FontId, Pos2, Sense, Stroke, Vec2};

/// Kilometres ↔ points on the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapProjection {
    /// Where the observer is drawn.
    pub centre: Pos2,
    /// Points per kilometre.
    pub points_per_km: f32,
}

impl MapProjection {
    /// The point where (east, north) km is drawn (north up).
    pub fn to_screen(&self, east_km: f64, north_km: f64) -> Pos2 {
        Pos2::new(
            self.centre.x + east_km as f32 * self.points_per_km,
            self.centre.y - north_km as f32 * self.points_per_km,
        )
    }

    /// The (east, north) km drawn at `p`.
    pub fn to_km(&self, p: Pos2) -> [f64; 2] {
        [
            f64::from((p.x - self.centre.x) / self.points_per_km),
            f64::from((self.centre.y - p.y) / self.points_per_km),
        ]
    }
}

/// The extent (km from the observer) that shows every city with a margin.
pub fn fitting_extent_km(cities: &[([f64; 2], f64)]) -> f64 {
    let far = cities
        .iter()
        .map(|([e, n], r)| e.hypot(*n) + r)
        .fold(0.0f64, f64::max);
    (far * 1.2).max(2.0)
}

/// The largest "nice" number (1, 2 or 5 times a power of ten) at most `x`.
pub fn nice_below(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v <= x)
        .unwrap_or(p)
}

/// The scale bar: a nice length (1, 2 or 5 × 10^k km) at most `max_points` long; (km, points).
pub fn scale_bar(points_per_km: f32, max_points: f32) -> (f64, f32) {
    let km = nice_below(f64::from(max_points / points_per_km));
    (km, km as f32 * points_per_km)
}

/// The map's own state: its zoom, and the city being dragged.
#[derive(Debug, Clone, Default)]
pub struct MapState {
    /// Extra magnification from scrolling (1 = fit every city).
    pub zoom: f32,
    /// The city being dragged and the projection frozen for the drag.
    dragging: Option<(usize, MapProjection)>,
    /// The projection of the last frame drawn.
    pub last: Option<MapProjection>,
}

impl MapState {
    /// A map that fits every city.
    pub fn new() -> Self {
        MapState {
            zoom: 1.0,
            dragging: None,
            last: None,
        }
    }

    /// The city being dragged, if any (the sky view marks it whatever its rank).
    pub fn dragged(&self) -> Option<usize> {
        self.dragging.map(|(i, _)| i)
    }
}

/// The nearest city to `p` within `radius` points, by index.
pub fn hit_city(points: &[Pos2], p: Pos2, radius: f32) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .map(|(i, q)| (i, q.distance(p)))
        .filter(|(_, d)| *d <= radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// Draw the map into the space left in `ui` and handle dragging cities.
pub fn show(ui: &mut egui::Ui, state: &mut ViewerState, map: &mut MapState) {
    let avail = ui.available_size();
    let size = Vec2::new(avail.x, avail.y.min(avail.x * 1.1)).max(Vec2::new(120.0, 120.0));
    let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
    let scene = state.scene();
    let cities: Vec<([f64; 2], f64)> = scene
        .cities
        .iter()
        .map(|c| (city_east_north_km(scene, c), c.radius_km))
        .collect();
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            map.zoom = (map.zoom * (scroll * 0.003).exp()).clamp(0.2, 50.0);
        }
    }
    let extent = fitting_extent_km(&cities);
    let fitted = MapProjection {
        centre: rect.center(),
        points_per_km: 0.5 * rect.width().min(rect.height()) / extent as f32 * map.zoom,
    };
    let projection = map.dragging.map_or(fitted, |(_, p)| p);
    map.last = Some(projection);
    let screen: Vec<Pos2> = cities
        .iter()
        .map(|([e, n], _)| projection.to_screen(*e, *n))
        .collect();

    if response.drag_started()
        && let Some(p) = response.interact_pointer_pos()
        && let Some(i) = hit_city(&screen, p, 14.0)
    {
        map.dragging = Some((i, projection));
    }
    if response.dragged()
        && let Some((i, frozen)) = map.dragging
        && let Some(p) = response.interact_pointer_pos()
    {
        let [east_km, north_km] = frozen.to_km(p);
        // A refused position (too near the observer, ...) leaves the city where it was, with a
        // message.
        let _ = state.edit_city(i, CityEdit::MoveTo { east_km, north_km });
    }
    if response.drag_stopped() {
        map.dragging = None;
    }

    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, Color32::from_rgb(16, 20, 28));
    let visuals = ui.visuals();
    let faint = Color32::from_gray(70);
    let text = visuals.text_color();
    let font = FontId::proportional(11.0);
    // Distance rings at nice radii.
    let reach_km = f64::from(0.5 * rect.width().max(rect.height()) / projection.points_per_km);
    let step = nice_below(reach_km / 3.0);
    for k in 1..=4 {
        let r_km = step * f64::from(k);
        let r = r_km as f32 * projection.points_per_km;
        painter.circle_stroke(projection.centre, r, Stroke::new(1.0, faint));
        painter.text(
            projection.centre + Vec2::new(r * 0.707, -r * 0.707),
            Align2::LEFT_BOTTOM,
            format!("{r_km} km"),
            font.clone(),
            faint,
        );
    }
    painter.text(
        Pos2::new(rect.center().x, rect.top() + 2.0),
        Align2::CENTER_TOP,
        "N",
        FontId::proportional(13.0),
        text,
    );
    // The perspective camera's field of view, as a wedge from the observer.
    if state.view.kind == CameraKind::Perspective {
        let half = 0.5 * state.view.fov_deg.to_radians();
        let yaw = state.view.yaw_deg.to_radians();
        let len = 0.45 * rect.width().min(rect.height());
        for a in [yaw - half, yaw + half] {
            let tip = projection.centre + Vec2::new(a.sin() as f32, -a.cos() as f32) * len;
            painter.line_segment(
                [projection.centre, tip],
                Stroke::new(1.0, Color32::from_rgb(90, 140, 200)),
            );
        }
    }
    // The observer.
    let o = projection.centre;
    let cross = Stroke::new(1.5, Color32::WHITE);
    painter.line_segment([o - Vec2::new(6.0, 0.0), o + Vec2::new(6.0, 0.0)], cross);
    painter.line_segment([o - Vec2::new(0.0, 6.0), o + Vec2::new(0.0, 6.0)], cross);
    // The cities: a disk of their radius (at least a dot), sized by their light otherwise.
    let hovered = response
        .hover_pos()
        .and_then(|p| hit_city(&screen, p, 14.0));
    let scene = state.scene();
    let mut ranked = Vec::with_capacity(scene.cities.len());
    let mut dots = Vec::with_capacity(scene.cities.len());
    for (i, city) in scene.cities.iter().enumerate() {
        let p = screen[i];
        let light = labels::city_light(city);
        let dot = (city.radius_km as f32 * projection.points_per_km)
            .max(2.0 + light.max(1.0).log10() as f32);
        let active = hovered == Some(i) || map.dragged() == Some(i);
        let fill = if active {
            Color32::from_rgb(255, 210, 120)
        } else {
            Color32::from_rgba_unmultiplied(250, 170, 70, 200)
        };
        painter.circle_filled(p, dot, fill);
        let [e, n] = cities[i].0;
        ranked.push((i, labels::label_importance(light, e.hypot(n))));
        dots.push(dot);
    }
    // Names for the brightest and nearest, without overlaps, the city being dragged first.
    let chosen = labels::choose_labels(ranked, map.dragged(), rect, MAX_LABELS, |i| {
        let galley = fonts::name_galley(&painter, &scene.cities[i].name, &font, text);
        (
            screen[i] + Vec2::new(dots[i] + 3.0, 0.0),
            galley.size(),
            galley,
        )
    });
    for c in chosen {
        painter.galley(c.label.rect().min, c.drawn, text);
    }
    // The scale bar, bottom left.
    let (bar_km, bar_points) = scale_bar(projection.points_per_km, 0.3 * rect.width());
    let left = rect.left_bottom() + Vec2::new(10.0, -12.0);
    let right = left + Vec2::new(bar_points, 0.0);
    let bar = Stroke::new(2.0, text);
    painter.line_segment([left, right], bar);
    for end in [left, right] {
        painter.line_segment([end - Vec2::new(0.0, 4.0), end + Vec2::new(0.0, 4.0)], bar);
    }
    painter.text(
        left + Vec2::new(0.5 * bar_points, -5.0),
        Align2::CENTER_BOTTOM,
        format!("{bar_km} km"),
        font.clone(),
        text,
    );
    if let Some(i) = hovered
        && map.dragging.is_none()
    {
        let scene = state.scene();
        let text = labels::hover_text(ui.ctx(), scene, &scene.cities[i]);
        response.on_hover_text(format!("{text} (drag to move)"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_round_trips_with_north_up_and_east_right() {
        let p = MapProjection {
            centre: Pos2::new(100.0, 80.0),
            points_per_km: 4.0,
        };
        let north = p.to_screen(0.0, 10.0);
        assert!(north.y < p.centre.y && (north.x - p.centre.x).abs() < 1e-4);
        let east = p.to_screen(5.0, 0.0);
        assert!(east.x > p.centre.x);
        let [e, n] = p.to_km(p.to_screen(-3.5, 7.25));
        assert!((e + 3.5).abs() < 1e-4 && (n - 7.25).abs() < 1e-4);
    }

    #[test]
    fn the_fitted_extent_shows_the_farthest_city_and_its_disk() {
        let extent = fitting_extent_km(&[([3.0, 4.0], 0.0), ([0.0, -10.0], 2.0)]);
        assert!((12.0..20.0).contains(&extent), "{extent}");
        assert_eq!(fitting_extent_km(&[]), 2.0);
    }

    #[test]
    fn the_scale_bar_is_a_nice_length_that_fits() {
        let (km, points) = scale_bar(2.0, 150.0);
        assert_eq!(km, 50.0);
        assert!((points - 100.0).abs() < 1e-4);
        let (km, points) = scale_bar(0.4, 100.0);
        assert_eq!(km, 200.0);
        assert!(points <= 100.0);
    }

    #[test]
    fn nice_numbers_and_hits() {
        assert_eq!(nice_below(7.3), 5.0);
        assert_eq!(nice_below(0.25), 0.2);
        assert_eq!(nice_below(10.0), 10.0);
        let points = [Pos2::new(0.0, 0.0), Pos2::new(10.0, 0.0)];
        assert_eq!(hit_city(&points, Pos2::new(8.0, 1.0), 5.0), Some(1));
        assert_eq!(hit_city(&points, Pos2::new(50.0, 50.0), 5.0), None);
    }
}
