//! A tabulated sky after a few of its cities were edited (moved, resized, added): the old tables,
//! less what the edited cities gave in them, plus what they give now. It is what an editor shows
//! at once while the scene's own plan and tables are built:
//! 10,000 towns take seconds to plan and tabulate; one moved town is two lookups in their field's
//! kernel a pixel (or two small tables, for a city of another kind).
//!
//! Its error: the base tables' (their tolerance of the old sky) plus the removed cities' table
//! error, which the subtraction leaves in. Relative to the new sky that is the tolerance times the
//! old sky's over the new one's brightness: about the tolerance, unless the edit took away most
//! of the light (the observer's own city moved far off). So it is a preview, and says so.
//! (The edited cities' own tables add their tolerance on their share of the light.)

use crate::fast::sky::FastSky;
use crate::scene::{City, Scene};
use crate::sky::prepared::PreparedCity;
use crate::sky::{Direction, Sky, effects_of};
use skyglow_model::methods::FastParams;
use skyglow_model::units::CD_M2_PER_CD_KM2;
use std::sync::Arc;

/// The most cities an edit may change: a preview of more would spend on their lookups and tables
/// what the scene's own tables cost.
pub const MAX_EDITED_CITIES: usize = 8;

/// `base`'s tables with some cities taken out and others put in.
pub struct EditedSky {
    base: Arc<FastSky>,
    /// The point towns taken out (`Taken::Out`) and put in that a field's kernel looks up.
    looked_up: Vec<(Taken, usize, PreparedCity)>,
    /// Tables of the other cities taken out (those the base sky simulated).
    removed: FastSky,
    /// Tables of the other cities put in, prepared with the base plan's effects.
    added: FastSky,
}

/// Whether an edited city is taken out of the sky or put in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Taken {
    Out,
    In,
}

impl EditedSky {
    /// `base` (tabulated for `base_scene`) edited into `scene`, if the two differ in at most
    /// [`MAX_EDITED_CITIES`] cities and in nothing else (the observer, the atmosphere, the effects
    /// and the render settings are the tables'). Cities are matched by position in the list: an
    /// edited or appended city is one change, a city removed from the end another.
    ///
    /// A point town of a field's kind within its kernel's distances is looked up in the kernel
    /// (integrated directly in the horizon band); any other edited city gets a table of its own at
    /// the base's tolerance. A city's direct rule costs about fifty evaluations a pixel: a 200x150
    /// preview took 1.8 s with two cities integrated directly, 0.33 s with their tables.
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
        let effects = effects_of(&sky.plan);
        let out = (changed.iter())
            .filter(|&&i| i < base_scene.cities.len() && sky.simulated[i])
            .map(|&i| (Taken::Out, sky.cities[i].clone()));
        let put_in = (changed.iter())
            .filter_map(|&i| scene.cities.get(i))
            .map(|c| {
                (
                    Taken::In,
                    PreparedCity::new(scene, c, effects, c.radius_km > 0.0),
                )
            });
        let mut looked_up = Vec::new();
        let (mut removed, mut added) = (Vec::new(), Vec::new());
        for (taken, city) in out.chain(put_in) {
            match base.fields().iter().position(|f| f.can_look_up(&city)) {
                Some(field) => looked_up.push((taken, field, city)),
                None if taken == Taken::Out => removed.push(city),
                None => added.push(city),
            }
        }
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
            looked_up,
            removed,
            added,
        })
    }

    /// The cities edited: taken out and put in.
    pub fn edited_cities(&self) -> (usize, usize) {
        let looked_up = |t: Taken| self.looked_up.iter().filter(|e| e.0 == t).count();
        (
            self.removed.sky().cities.len() + looked_up(Taken::Out),
            self.added.sky().cities.len() + looked_up(Taken::In),
        )
    }

    /// Of them, those looked up in a field's kernel (the others have tables).
    pub fn looked_up_cities(&self) -> usize {
        self.looked_up.len()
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
        let (base, mut evaluations) = self.base.luminance(dir);
        if !dir.is_above_horizon() {
            return (0.0, evaluations);
        }
        let (removed, n_removed) = self.removed.luminance(dir);
        let (added, n_added) = self.added.luminance(dir);
        evaluations += n_removed + n_added;
        let mut looked_up = 0.0;
        for (taken, field, city) in &self.looked_up {
            let value = match self.base.fields()[*field].town_value(city, dir) {
                Some(v) => v,
                None => {
                    let r = city.integral(dir, self.base.direct_method());
                    evaluations += r.evaluations;
                    r.value
                }
            };
            looked_up += if *taken == Taken::In { value } else { -value };
        }
        // The tables hold a removed city to their tolerance, not exactly: the difference can dip
        // below zero where it was nearly all the light.
        let total = base - removed + added + looked_up * CD_M2_PER_CD_KM2;
        (total.max(0.0), evaluations)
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
