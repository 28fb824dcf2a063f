//! The cities on the sky view's horizon rim. Each city lies at its bearing just above the
//! horizon; only those that light the sky most are marked and named, as the map names them
//! ([`labels::choose_labels`]), so that a site's thousands of towns do not hide the horizon glow,
//! the brightest part of the sky. The city being dragged on the map is always marked, and the city
//! nearest the pointer on the rim is named on hover.

use crate::labels::{self, LabelCandidate, MAX_LABELS};
use crate::map::hit_city;
use eframe::egui::{Pos2, Rect, Vec2};
use skyglow_core::sky::Direction;
use skyglow_core::{Frame, Scene};

/// Zenith angle of the rim, degrees: just above the horizon, inside the all-sky disk.
pub const RIM_ZENITH_DEG: f64 = 80.0;

/// How near the pointer must come to a city's place on the rim to name it, points.
pub const HOVER_RADIUS: f32 = 10.0;

/// Points between a marker and the bottom of its name above it.
const NAME_GAP: f32 = 5.0;

/// A city's place on the rim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimPoint {
    /// The city, by index in the scene.
    pub city: usize,
    /// Where its bearing meets the rim in the view, points.
    pub at: Pos2,
    /// How much it lights the sky ([`labels::label_importance`]).
    pub importance: f64,
}

/// Where each city of `scene` meets the rim in the view `frame`, drawn in `rect`; the cities
/// whose bearing is out of the view are left out.
pub fn rim_points(scene: &Scene, frame: &Frame, rect: Rect) -> Vec<RimPoint> {
    scene
        .cities
        .iter()
        .enumerate()
        .filter_map(|(city, c)| {
            let b = scene.bearing(c);
            let dir = Direction::from_degrees(RIM_ZENITH_DEG, b.azimuth_rad.to_degrees());
            let [u, v] = frame.position_of(dir)?;
            Some(RimPoint {
                city,
                at: Pos2::new(
                    rect.min.x + u as f32 * rect.width(),
                    rect.min.y + v as f32 * rect.height(),
                ),
                importance: labels::label_importance(labels::city_light(c), b.distance_km),
            })
        })
        .collect()
}

/// A city marked and named on the rim.
#[derive(Debug, Clone)]
pub struct RimLabel<G> {
    /// The city, by index in the scene.
    pub city: usize,
    /// Its marker, on the rim.
    pub marker: Pos2,
    /// Its name, centred above the marker.
    pub label: LabelCandidate,
    /// What draws the name.
    pub drawn: G,
}

/// The cities to mark and name: at most [`MAX_LABELS`], those that light the sky most, none
/// where its name would overlap a brighter one's or leave `rect`; `keep` (the city being dragged
/// on the map) first of all. `lay_out` gives a city's name's size and what draws it.
pub fn rim_labels<G>(
    points: &[RimPoint],
    keep: Option<usize>,
    rect: Rect,
    mut lay_out: impl FnMut(usize) -> (Vec2, G),
) -> Vec<RimLabel<G>> {
    let ranked = points
        .iter()
        .enumerate()
        .map(|(k, p)| (k, p.importance))
        .collect();
    let keep = keep.and_then(|city| points.iter().position(|p| p.city == city));
    labels::choose_labels(ranked, keep, rect, MAX_LABELS, |k| {
        let (size, drawn) = lay_out(points[k].city);
        (name_anchor(points[k].at, size, rect), size, drawn)
    })
    .into_iter()
    .map(|c| RimLabel {
        city: points[c.key].city,
        marker: points[c.key].at,
        label: c.label,
        drawn: c.drawn,
    })
    .collect()
}

/// The left-centre anchor of a name of `size` centred above a marker at `at`, moved inside
/// `bounds` where it would leave them (a city at the view's edge keeps its name).
pub fn name_anchor(at: Pos2, size: Vec2, bounds: Rect) -> Pos2 {
    let above = at + Vec2::new(-0.5 * size.x, -NAME_GAP - 0.5 * size.y);
    Pos2::new(
        above.x.min(bounds.max.x - size.x).max(bounds.min.x),
        above
            .y
            .min(bounds.max.y - 0.5 * size.y)
            .max(bounds.min.y + 0.5 * size.y),
    )
}

/// The city whose place on the rim is nearest `pointer`, within [`HOVER_RADIUS`].
pub fn hovered(points: &[RimPoint], pointer: Pos2) -> Option<usize> {
    let at: Vec<Pos2> = points.iter().map(|p| p.at).collect();
    hit_city(&at, pointer, HOVER_RADIUS).map(|k| points[k].city)
}

/// What the sky view drew on the rim in its last frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RimShown {
    /// The cities named, with where their names went.
    pub named: Vec<(usize, Rect)>,
    /// The city named on hover.
    pub hovered: Option<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::SkyView;
    use skyglow_core::City;

    /// An 11-point name's size, near enough: 6.5 points a character, 13 high.
    fn size_of(scene: &Scene, city: usize) -> Vec2 {
        Vec2::new(6.5 * scene.cities[city].name.chars().count() as f32, 13.0)
    }

    /// The rim of `scene`'s all-sky view in a `side`-point square, and its names.
    fn named(scene: &Scene, side: f32, keep: Option<usize>) -> (Vec<RimPoint>, Vec<RimLabel<()>>) {
        let rect = Rect::from_min_size(Pos2::new(20.0, 30.0), Vec2::splat(side));
        let frame = SkyView::default().frame(side as usize, side as usize);
        let points = rim_points(scene, &frame, rect);
        let labels = rim_labels(&points, keep, rect, |city| (size_of(scene, city), ()));
        (points, labels)
    }

    #[test]
    fn ten_thousand_towns_get_at_most_24_names_none_overlapping_the_brightest_among_them() {
        let scene = Scene::random_towns(10_000, 1);
        let (points, labels) = named(&scene, 600.0, None);
        assert_eq!(points.len(), 10_000, "every bearing is on the all-sky rim");
        assert!(
            (10..=MAX_LABELS).contains(&labels.len()),
            "{} names",
            labels.len()
        );
        for (i, a) in labels.iter().enumerate() {
            for b in &labels[i + 1..] {
                assert!(!a.label.rect().intersects(b.label.rect()), "{a:?} {b:?}");
            }
        }
        let brightest = points
            .iter()
            .max_by(|a, b| a.importance.total_cmp(&b.importance))
            .expect("cities");
        let light = |c: &City| labels::city_light(c) / scene.bearing(c).distance_km.powi(2);
        let by_hand = (0..scene.cities.len())
            .max_by(|&a, &b| light(&scene.cities[a]).total_cmp(&light(&scene.cities[b])))
            .expect("cities");
        assert_eq!(brightest.city, by_hand, "light over squared distance");
        assert!(labels.iter().any(|l| l.city == by_hand));
        // The city being dragged on the map is marked whatever its rank.
        let dimmest = points
            .iter()
            .min_by(|a, b| a.importance.total_cmp(&b.importance))
            .expect("cities")
            .city;
        let (_, labels) = named(&scene, 600.0, Some(dimmest));
        assert!(labels.iter().any(|l| l.city == dimmest));
        assert!(labels.len() <= MAX_LABELS);
    }

    #[test]
    fn a_scene_of_three_cities_marks_all_three() {
        let scene = Scene::default();
        assert_eq!(scene.cities.len(), 3);
        let (_, labels) = named(&scene, 400.0, None);
        let mut cities: Vec<usize> = labels.iter().map(|l| l.city).collect();
        cities.sort_unstable();
        assert_eq!(cities, vec![0, 1, 2]);
        // A city at the view's edge keeps its name, moved inside.
        let bounds = Rect::from_min_size(Pos2::ZERO, Vec2::splat(100.0));
        let a = name_anchor(Pos2::new(99.0, 50.0), Vec2::new(40.0, 10.0), bounds);
        assert_eq!(a, Pos2::new(60.0, 40.0));
        let a = name_anchor(Pos2::new(50.0, 3.0), Vec2::new(40.0, 10.0), bounds);
        assert_eq!(a, Pos2::new(30.0, 5.0));
    }

    #[test]
    fn hovering_near_a_bearing_names_that_city() {
        let scene = Scene::random_towns(10_000, 1);
        let (points, _) = named(&scene, 600.0, None);
        let p = points[1234];
        assert_eq!(hovered(&points, p.at), Some(p.city));
        assert_eq!(
            hovered(&points, Pos2::new(320.0, 330.0)),
            None,
            "the zenith"
        );
        let text = labels::city_facts(&scene, &scene.cities[p.city]);
        assert!(
            text.contains("people") && text.contains(" km at azimuth "),
            "{text}"
        );
        // Near a city's bearing, a few points off it, among cities far apart.
        let scene = Scene::default();
        let (points, _) = named(&scene, 400.0, None);
        for p in &points {
            let near = p.at + Vec2::new(4.0, -3.0);
            assert_eq!(hovered(&points, near), Some(p.city));
            assert_eq!(scene.cities[p.city].name, ["A", "B", "C"][p.city]);
        }
    }
}
