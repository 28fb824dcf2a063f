//! Which cities are named, on the map and on the sky view's horizon rim alike: those that light
//! the observer's sky most (light over squared distance), each where its name overlaps no brighter
//! one's, at most [`MAX_LABELS`]; every other city is named on hover.

use crate::fonts;
use eframe::egui::{self, Pos2, Rect, Vec2};
use skyglow_core::scene::CityOutput;
use skyglow_core::{City, Scene};

/// The most city names drawn at once on the map, or on the sky view's rim (the rest are named on
/// hover).
pub const MAX_LABELS: usize = 24;

/// How many candidates are laid out for each name that may be drawn: laying out every city's name
/// would cost a site's thousands of cities a frame's time, and the overlaps rarely reach this far
/// down the ranking.
const LAID_OUT_PER_LABEL: usize = 8;

/// A city's name, if drawn: where it would go and how much it matters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelCandidate {
    /// Where the label's left-centre goes.
    pub anchor: Pos2,
    /// The label's size, points.
    pub size: Vec2,
    /// How much the city lights the observer's sky, for ordering (larger first).
    pub importance: f64,
}

impl LabelCandidate {
    /// The rectangle the label covers.
    pub fn rect(&self) -> Rect {
        Rect::from_min_size(self.anchor - Vec2::new(0.0, 0.5 * self.size.y), self.size)
    }
}

/// A city's weight for naming: its light over its squared distance (a point source's
/// illuminance at the observer), so that the brightest and the nearest are named first.
pub fn label_importance(light: f64, distance_km: f64) -> f64 {
    light / (distance_km * distance_km + 1.0)
}

/// A city's light for naming it: its people, or its upward flux over 1,000 lm (a person's share
/// in docs/model.md's standard emission, to within a factor that only orders fluxes among people).
pub fn city_light(city: &City) -> f64 {
    match city.output {
        CityOutput::Population { population } => population,
        CityOutput::UpwardFlux { upward_flux_lm } => upward_flux_lm / 1000.0,
    }
}

/// Which candidates get their label: the most important first, each only where it overlaps no
/// label already placed and lies inside `bounds`, at most `max`.
pub fn place_labels(candidates: &[LabelCandidate], bounds: Rect, max: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| {
        candidates[b]
            .importance
            .total_cmp(&candidates[a].importance)
    });
    let mut placed: Vec<(usize, Rect)> = Vec::new();
    for i in order {
        if placed.len() >= max {
            break;
        }
        let rect = candidates[i].rect();
        if bounds.contains_rect(rect) && placed.iter().all(|(_, r)| !r.intersects(rect)) {
            placed.push((i, rect));
        }
    }
    placed.into_iter().map(|(i, _)| i).collect()
}

/// A name chosen to be drawn.
#[derive(Debug, Clone)]
pub struct Chosen<G> {
    /// The caller's key of the city (as given in the ranking).
    pub key: usize,
    /// Where its label goes.
    pub label: LabelCandidate,
    /// What draws it (a galley), as `lay_out` made it.
    pub drawn: G,
}

/// The names to draw. `ranked` holds each candidate's key and its [`label_importance`]; the most
/// important are named first, each where its label overlaps no name already placed and lies inside
/// `bounds`, at most `max`; `keep` (a key to name whatever its rank, such as the city being
/// dragged) is placed before all others. `lay_out` gives a key's label (left-centre anchor and
/// size) and what draws it; only `keep` and the most important few times `max` are laid out, so
/// that thousands of cities cost no more than a few dozen.
pub fn choose_labels<G>(
    mut ranked: Vec<(usize, f64)>,
    keep: Option<usize>,
    bounds: Rect,
    max: usize,
    mut lay_out: impl FnMut(usize) -> (Pos2, Vec2, G),
) -> Vec<Chosen<G>> {
    for (key, importance) in &mut ranked {
        if Some(*key) == keep {
            *importance = f64::INFINITY;
        }
    }
    let first = |a: &(usize, f64), b: &(usize, f64)| b.1.total_cmp(&a.1);
    let laid_out = LAID_OUT_PER_LABEL * max;
    if ranked.len() > laid_out {
        ranked.select_nth_unstable_by(laid_out, first);
        ranked.truncate(laid_out);
    }
    ranked.sort_by(first);
    let mut laid: Vec<Option<Chosen<G>>> = ranked
        .into_iter()
        .map(|(key, importance)| {
            let (anchor, size, drawn) = lay_out(key);
            Some(Chosen {
                key,
                label: LabelCandidate {
                    anchor,
                    size,
                    importance,
                },
                drawn,
            })
        })
        .collect();
    let candidates: Vec<LabelCandidate> = laid.iter().flatten().map(|c| c.label).collect();
    place_labels(&candidates, bounds, max)
        .into_iter()
        .filter_map(|k| laid[k].take())
        .collect()
}

/// What the hover text says of a city besides its name: "542000 people, 83.2 km at azimuth
/// 12.5°".
pub fn city_facts(scene: &Scene, city: &City) -> String {
    let light = match city.output {
        CityOutput::Population { population } => format!("{population:.0} people"),
        CityOutput::UpwardFlux { upward_flux_lm } => format!("{upward_flux_lm:.3e} lm upward"),
    };
    let b = scene.bearing(city);
    format!(
        "{light}, {:.2} km at azimuth {:.1}°",
        b.distance_km,
        b.azimuth_rad.to_degrees()
    )
}

/// A city's hover text: its name (as [`fonts::name_for_hover`] gives it) and [`city_facts`].
pub fn hover_text(ctx: &egui::Context, scene: &Scene, city: &City) -> String {
    format!(
        "{}: {}",
        fonts::name_for_hover(ctx, &city.name),
        city_facts(scene, city)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f32, y: f32, importance: f64) -> LabelCandidate {
        LabelCandidate {
            anchor: Pos2::new(x, y),
            size: Vec2::new(40.0, 10.0),
            importance,
        }
    }

    #[test]
    fn labels_go_to_the_most_important_cities_first_and_never_overlap() {
        let bounds = Rect::from_min_size(Pos2::ZERO, Vec2::new(200.0, 200.0));
        let candidates = [
            at(10.0, 50.0, 1.0),
            // Overlaps the first and matters more: it wins.
            at(20.0, 52.0, 5.0),
            at(10.0, 100.0, 0.5),
            // Runs off the map.
            at(190.0, 150.0, 9.0),
        ];
        assert_eq!(place_labels(&candidates, bounds, 10), vec![1, 2]);
        assert_eq!(place_labels(&candidates, bounds, 1), vec![1]);
        // Nearer and brighter weigh more.
        assert!(label_importance(1e5, 10.0) > label_importance(1e5, 100.0));
        assert!(label_importance(1e6, 100.0) > label_importance(1e5, 100.0));
    }

    #[test]
    fn the_kept_city_is_named_before_brighter_ones_and_only_the_top_are_laid_out() {
        let bounds = Rect::from_min_size(Pos2::ZERO, Vec2::new(200.0, 200.0));
        // Every label in the same place: one name only.
        let ranked: Vec<(usize, f64)> = (0..1000).map(|k| (k, k as f64)).collect();
        let mut laid_out = 0;
        let chosen = choose_labels(ranked.clone(), None, bounds, 3, |k| {
            laid_out += 1;
            (Pos2::new(10.0, 50.0), Vec2::new(40.0, 10.0), k)
        });
        assert_eq!(chosen.len(), 1);
        assert_eq!(chosen[0].key, 999, "the most important");
        assert_eq!(chosen[0].drawn, 999);
        assert_eq!(laid_out, LAID_OUT_PER_LABEL * 3);
        let chosen = choose_labels(ranked, Some(7), bounds, 3, |k| {
            (Pos2::new(10.0, 50.0), Vec2::new(40.0, 10.0), k)
        });
        assert_eq!(chosen.iter().map(|c| c.key).collect::<Vec<_>>(), vec![7]);
    }
}
