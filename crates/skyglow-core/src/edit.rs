//! A tabulated sky after a few of its cities were edited (moved, resized, added): the old tables,
//! less what the edited cities gave in them, plus what they give now, each edited city integrated
//! directly. It is what an editor shows at once while the scene's own plan and tables are built:
//! 10,000 towns take seconds to plan and tabulate, one moved town two small tables.
//!
//! Its error: the base tables' (their tolerance of the old sky) plus the removed cities' table
//! error, which the subtraction leaves in. Relative to the new sky that is the tolerance times the
//! old sky's over the new one's brightness: about the tolerance, unless the edit took away most
//! of the light (the observer's own city moved far off). So it is a preview, and says so.
//! (The edited cities' own tables add their tolerance on their share of the light.)

use crate::methods::FastParams;
use crate::prepared::PreparedCity;
use crate::scene::{City, Scene};
use crate::sky::{Direction, Sky, effects_of};
use crate::tables::FastSky;
use std::sync::Arc;

/// The most cities an edit may change: beyond it the direct integrals cost more than new tables.
pub const MAX_EDITED_CITIES: usize = 8;

/// `base`'s tables with some cities taken out and others put in.
pub struct EditedSky {
    base: Arc<FastSky>,
    /// Tables of the base sky's cities taken out (those it simulated).
    removed: FastSky,
    /// Tables of the cities put in, prepared with the base plan's effects.
    added: FastSky,
}

impl EditedSky {
    /// `base` (tabulated for `base_scene`) edited into `scene`, if the two differ in at most
    /// [`MAX_EDITED_CITIES`] cities and in nothing else (the observer, the atmosphere, the effects
    /// and the render settings are the tables'). Cities are matched by position in the list: an
    /// edited or appended city is one change, a city removed from the end another.
    ///
    /// The edited cities get tables of their own, at the base's tolerance: a city's table costs
    /// tens of thousands of evaluations, its direct rule about fifty a pixel (a 200x150 preview
    /// took 1.8 s with two cities integrated directly, against 0.09 s from the tables).
    pub fn new(base: Arc<FastSky>, base_scene: &Scene, scene: &Scene) -> Option<Self> {
        let same_but_cities = Scene {
            cities: base_scene.cities.clone(),
            ..scene.clone()
        };
        if same_but_cities != *base_scene {
            return None;
        }
        let changed = changed_cities(&base_scene.cities, &scene.cities);
        if changed.len() > MAX_EDITED_CITIES {
            return None;
        }
        let sky = base.sky();
        let removed = (changed.iter())
            .filter(|&&i| i < base_scene.cities.len() && sky.simulated[i])
            .map(|&i| sky.cities[i].clone())
            .collect();
        let effects = effects_of(&sky.plan);
        let added = (changed.iter())
            .filter_map(|&i| scene.cities.get(i))
            .map(|c| PreparedCity::new(scene, c, effects, c.radius_km > 0.0))
            .collect();
        let params = FastParams {
            tolerance: base.tolerance(),
        };
        let tables = |cities: Vec<PreparedCity>| {
            let sky = Sky {
                simulated: vec![true; cities.len()],
                cities,
                plan: sky.plan.clone(),
            };
            FastSky::build(&sky, &params)
        };
        let (removed, added) = rayon::join(|| tables(removed), || tables(added));
        Some(EditedSky {
            base,
            removed,
            added,
        })
    }

    /// The cities edited (taken out and put in).
    pub fn edited_cities(&self) -> (usize, usize) {
        (
            self.removed.sky().cities.len(),
            self.added.sky().cities.len(),
        )
    }

    /// Integrand evaluations spent on the edited cities' tables.
    pub fn build_evaluations(&self) -> u64 {
        self.removed.build_evaluations() + self.added.build_evaluations()
    }

    /// The worst of the tables' own error estimates (see the module's note on what the edit
    /// adds).
    pub fn estimated_error(&self) -> f64 {
        (self.base.estimated_error())
            .max(self.removed.estimated_error())
            .max(self.added.estimated_error())
    }

    /// Luminance (cd/m²) in `dir` and the integrand evaluations it took.
    pub fn luminance(&self, dir: Direction) -> (f64, u64) {
        let (base, n_base) = self.base.luminance(dir);
        let (removed, n_removed) = self.removed.luminance(dir);
        let (added, n_added) = self.added.luminance(dir);
        // The tables hold a removed city to their tolerance, not exactly: the difference can dip
        // below zero where it was nearly all the light.
        (
            (base - removed + added).max(0.0),
            n_base + n_removed + n_added,
        )
    }
}

/// The positions where `new` differs from `old` (an element changed, added or removed).
fn changed_cities(old: &[City], new: &[City]) -> Vec<usize> {
    (0..old.len().max(new.len()))
        .filter(|&i| old.get(i) != new.get(i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_cities_are_the_positions_that_differ() {
        let a = City::point("a", 10.0, 0.0, 1e4);
        let b = City::point("b", 0.0, 20.0, 1e5);
        let c = City::point("c", -30.0, 0.0, 1e3);
        let moved = City::point("b", 5.0, 20.0, 1e5);
        let old = vec![a.clone(), b.clone(), c.clone()];
        assert!(changed_cities(&old, &old).is_empty());
        assert_eq!(
            changed_cities(&old, &[a.clone(), moved, c.clone()]),
            vec![1]
        );
        assert_eq!(changed_cities(&old, &[a.clone(), b.clone()]), vec![2]);
        let mut more = old.clone();
        more.push(a.clone());
        assert_eq!(changed_cities(&old, &more), vec![3]);
    }
}
