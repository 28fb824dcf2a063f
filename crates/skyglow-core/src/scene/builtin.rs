//! The built-in scenes: the paper's Table 1 (`default`), `hard`, and fixtures of many towns
//! (random, clustered, on their own ground) that the bench and the tests use.

use super::{City, Scene};
use std::collections::BTreeMap;

/// Named built-in scenes: `default` (also `paper-table1`): the paper's Table 1; `hard`: the hard cases
/// together (cities low over the horizon, one within 2 km, one beyond 100 km, and the observer inside
/// an extended city).
pub fn builtin_scenes() -> BTreeMap<&'static str, Scene> {
    let mut map = BTreeMap::new();
    map.insert("default", Scene::default());
    map.insert("paper-table1", Scene::default());
    map.insert("hard", Scene::hard());
    map.insert("towns-1000", Scene::towns(1000));
    map.insert("towns-10000", Scene::random_towns(10_000, 1));
    map.insert("towns-100000", Scene::random_towns(100_000, 1));
    map
}

impl Scene {
    /// The built-in hard scene: the observer inside a 3 km town, a village 1.5 km away, towns and a
    /// city low over the horizon at 30 to 60 km, and a metropolis 150 km away.
    pub fn hard() -> Scene {
        Scene {
            cities: vec![
                City::point("home", 0.8, -0.6, 40_000.0).with_radius(3.0),
                City::point("village", 1.2, 0.9, 2_000.0),
                City::point("lakeside", -25.0, 35.0, 300_000.0),
                City::point("ridge town", 40.0, -10.0, 60_000.0)
                    .with_radius(2.5)
                    .with_altitude(0.4),
                City::point("metropolis", -51.3, -141.0, 3_000_000.0).with_radius(12.0),
            ],
            ..Scene::default()
        }
    }

    /// A region of `count` point towns, 5 to 200 km from the observer in every direction, with
    /// populations from 500 to 500,000 (log-uniform), spread by a fixed low-discrepancy sequence so
    /// that the scene is the same on every machine: the many-sources benchmark scene.
    pub fn towns(count: usize) -> Scene {
        let golden = 0.618_033_988_749_894_9_f64;
        let cities = (0..count).map(|i| {
            let k = i as f64 + 0.5;
            // Area-uniform in distance between 5 and 200 km, golden-angle azimuths.
            let fraction = k / count as f64;
            let distance_km = (25.0 + fraction * (40_000.0 - 25.0)).sqrt();
            let azimuth = std::f64::consts::TAU * (k * golden).fract();
            let population = 500.0 * 1000f64.powf((k * 0.754_877_666_246_692_7).fract());
            (distance_km, azimuth, population)
        });
        Scene::of_towns(cities)
    }

    #[cfg(feature = "fixtures")]
    /// `count` point towns within `spread_km` of a point `centre_km` away at azimuth `azimuth_deg`
    /// (degrees east of north), area-uniform about it at golden-angle bearings, their populations
    /// log-uniform from 500 to 500,000: a town region seen from outside, nothing else in the sky.
    pub fn town_cluster(count: usize, centre_km: f64, azimuth_deg: f64, spread_km: f64) -> Scene {
        let (sin, cos) = azimuth_deg.to_radians().sin_cos();
        let towns = (0..count).map(move |i| {
            let k = i as f64 + 0.5;
            let r = spread_km * (k / count as f64).sqrt();
            let a = std::f64::consts::TAU * (k * 0.618_033_988_749_895).fract();
            let (east, north) = (centre_km * sin + r * a.sin(), centre_km * cos + r * a.cos());
            let population = 500.0 * 1000f64.powf((k * 0.754_877_666_246_693).fract());
            (east.hypot(north), east.atan2(north), population)
        });
        Scene::of_towns(towns)
    }

    /// Point towns "town 0", "town 1", ... at (distance km, azimuth rad, population) around the
    /// observer, in the default atmosphere.
    pub fn of_towns(towns: impl Iterator<Item = (f64, f64, f64)>) -> Scene {
        let cities = towns
            .enumerate()
            .map(|(i, (distance_km, azimuth, population))| {
                City::point(
                    &format!("town {i}"),
                    distance_km * azimuth.sin(),
                    distance_km * azimuth.cos(),
                    population.round(),
                )
            })
            .collect();
        Scene {
            cities,
            ..Scene::default()
        }
    }

    /// `count` point towns around the observer, their distances log-uniform from
    /// [`RANDOM_TOWNS_NEAREST_KM`] to [`RANDOM_TOWNS_FARTHEST_KM`] and their populations log-uniform
    /// from 500 to 500,000, at uniform azimuths; `seed` picks the draw. The draws are a rotated
    /// low-discrepancy sequence (each coordinate i·α + shift(seed) mod 1, α an irrational), so a
    /// seed gives the same scene on every machine and the towns fill the region evenly at any count.
    pub fn random_towns(count: usize, seed: u64) -> Scene {
        // The plastic-number sequence of R3 (Roberts 2018): 1/φ3, 1/φ3², 1/φ3³.
        const ALPHA: [f64; 3] = [
            0.819_172_513_396_164_4,
            0.671_043_606_703_789_3,
            0.549_700_477_901_970_5,
        ];
        let shift = |axis: usize| {
            // A hash of (seed, axis) in [0, 1): splitmix64's finaliser.
            let mut z = seed
                .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                .wrapping_add(axis as u64 + 1);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let shifts = [shift(0), shift(1), shift(2)];
        let ln_near = RANDOM_TOWNS_NEAREST_KM.ln();
        let ln_far = RANDOM_TOWNS_FARTHEST_KM.ln();
        let cities = (0..count).map(|i| {
            let u = |axis: usize| ((i as f64 + 1.0) * ALPHA[axis] + shifts[axis]).fract();
            let distance_km = (ln_near + u(0) * (ln_far - ln_near)).exp();
            let azimuth = std::f64::consts::TAU * u(1);
            let population = 500.0 * 1000f64.powf(u(2));
            (distance_km, azimuth, population)
        });
        Scene::of_towns(cities)
    }

    #[cfg(feature = "fixtures")]
    /// [`Scene::random_towns`] on uneven ground, as a real site's towns are: each town's altitude
    /// spread evenly (a low-discrepancy sequence) from 0 to `highest_km`, the observer at
    /// `observer_km` above sea level.
    pub fn random_towns_on_ground(
        count: usize,
        seed: u64,
        highest_km: f64,
        observer_km: f64,
    ) -> Scene {
        let mut scene = Scene::random_towns(count, seed);
        scene.observer.altitude_km = observer_km;
        for (i, town) in scene.cities.iter_mut().enumerate() {
            // The golden-ratio sequence, apart from the generator's three axes.
            let u = ((i as f64 + 1.0) * 0.618_033_988_749_895 + 0.3).fract();
            town.altitude_km = highest_km * u;
        }
        scene
    }
}

/// The nearest town of [`Scene::random_towns`], km.
pub const RANDOM_TOWNS_NEAREST_KM: f64 = 3.0;
/// The farthest town of [`Scene::random_towns`], km.
pub const RANDOM_TOWNS_FARTHEST_KM: f64 = 500.0;
