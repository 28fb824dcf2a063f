//! Scenes: the observer, the atmosphere, the emission defaults, the effects, the render settings
//! and the cities, built in code or read from scene TOML (docs/scene-format.md).
//! Reading validates everything and reports every problem at once, each with the file, the line
//! and the key; nothing is clamped.

mod builtin;
pub mod natural;
mod write;

pub use builtin::{RANDOM_TOWNS_FARTHEST_KM, RANDOM_TOWNS_NEAREST_KM, builtin_scenes};

use crate::error::Problem;
use natural::NaturalSettings;
use serde::Serialize;
use skyglow_model::atmosphere::Atmosphere;
use skyglow_model::spectrum::Lamp;

/// The nearest a point city (radius 0) may be to the observer, km (straight-line distance).
/// Nearer than this the point model's 1/s² is meaningless: give the city a radius (disk model).
pub(crate) const MIN_POINT_CITY_DISTANCE_KM: f64 = 0.01;

/// The observer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observer {
    /// Altitude above sea level, km.
    pub altitude_km: f64,
    /// Latitude, degrees north (needed when cities are given by latitude and longitude).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latitude_deg: Option<f64>,
    /// Longitude, degrees east.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub longitude_deg: Option<f64>,
}

impl Default for Observer {
    fn default() -> Self {
        Observer {
            altitude_km: 0.0,
            latitude_deg: None,
            longitude_deg: None,
        }
    }
}

/// Emission defaults for every city (a city may override each).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EmissionDefaults {
    /// Lumens emitted per person, L.
    pub lumens_per_person: f64,
    /// Fraction of the light emitted directly above the horizontal, F.
    pub f: f64,
    /// Reflectance of the ground, G.
    pub g: f64,
    /// The lamp of cities that name none (used by colour renders only).
    pub lamp: Lamp,
}

impl Default for EmissionDefaults {
    /// docs/model.md's standard emission: L = 1000 lm per person, F = 0.10, G = 0.15.
    fn default() -> Self {
        EmissionDefaults {
            lumens_per_person: 1000.0,
            f: 0.10,
            g: 0.15,
            lamp: Lamp::default(),
        }
    }
}

/// How an effect is chosen: by the render plan, or forced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EffectSetting {
    /// The render plan decides (the default).
    #[default]
    Auto,
    /// Always simulated.
    On,
    /// Never simulated.
    Off,
}

impl Serialize for EffectSetting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            EffectSetting::Auto => s.serialize_str("auto"),
            EffectSetting::On => s.serialize_bool(true),
            EffectSetting::Off => s.serialize_bool(false),
        }
    }
}

/// The `[effects]` table: each effect "auto", true or false.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Effects {
    /// Scattering (and extinction) by aerosols.
    pub aerosol_scattering: EffectSetting,
    /// Garstang's double-scattering correction DS.
    pub double_scattering: EffectSetting,
    /// Curved-Earth geometry and optical depths.
    pub earth_curvature: EffectSetting,
    /// Cities with a radius integrated as disks (otherwise as points at their centres).
    pub extended_cities: EffectSetting,
}

/// The `[render]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RenderSettings {
    /// Target relative error that the render plan keeps to.
    pub tolerance: f64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings { tolerance: 0.01 }
    }
}

/// Where a city is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CityPosition {
    /// In the observer's local frame, km.
    Local {
        /// Kilometres east of the observer.
        east_km: f64,
        /// Kilometres north of the observer.
        north_km: f64,
    },
    /// On the globe (needs the observer's latitude and longitude).
    Geographic {
        /// Latitude, degrees north.
        latitude_deg: f64,
        /// Longitude, degrees east.
        longitude_deg: f64,
    },
}

/// How much light a city sends out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CityOutput {
    /// A population, with lumens per person (docs/model.md 5.1: the total output is L·P).
    Population {
        /// Number of inhabitants.
        population: f64,
    },
    /// A measured upward flux, lm (docs/model.md 5.2, Cinzano's normalisation).
    UpwardFlux {
        /// Upward flux, lumens.
        upward_flux_lm: f64,
    },
}

/// One city.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct City {
    /// Its name (shown in reports).
    pub name: String,
    /// Where it is.
    #[serde(flatten)]
    pub position: CityPosition,
    /// Altitude of its ground above sea level, km.
    pub altitude_km: f64,
    /// How much light it sends out.
    #[serde(flatten)]
    pub output: CityOutput,
    /// Radius of its disk, km (0 = a point source).
    pub radius_km: f64,
    /// Overrides [`EmissionDefaults::lumens_per_person`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lumens_per_person: Option<f64>,
    /// Overrides [`EmissionDefaults::f`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f: Option<f64>,
    /// Overrides [`EmissionDefaults::g`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// Overrides [`EmissionDefaults::lamp`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lamp: Option<Lamp>,
}

impl City {
    /// A point city of `population` at (east, north) km on the ground at sea level.
    pub fn point(name: &str, east_km: f64, north_km: f64, population: f64) -> Self {
        City {
            name: name.to_string(),
            position: CityPosition::Local { east_km, north_km },
            altitude_km: 0.0,
            output: CityOutput::Population { population },
            radius_km: 0.0,
            lumens_per_person: None,
            f: None,
            g: None,
            lamp: None,
        }
    }

    /// The same city as a disk of `radius_km`.
    pub fn with_radius(mut self, radius_km: f64) -> Self {
        self.radius_km = radius_km;
        self
    }

    /// The same city at `altitude_km` above sea level.
    pub fn with_altitude(mut self, altitude_km: f64) -> Self {
        self.altitude_km = altitude_km;
        self
    }
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// The observer.
    pub observer: Observer,
    /// The atmosphere.
    pub atmosphere: Atmosphere,
    /// Emission defaults.
    pub emission: EmissionDefaults,
    /// Which effects are simulated.
    pub effects: Effects,
    /// Render settings.
    pub render: RenderSettings,
    /// The cities.
    #[serde(rename = "city")]
    pub cities: Vec<City>,
    /// The natural sky (`[natural]`): added to outputs only when enabled.
    pub natural: NaturalSettings,
}

impl Default for Scene {
    /// The built-in default scene: the paper's Table 1 (three point cities) with docs/model.md's standard
    /// atmosphere (K = 1, L = 1000 lm per person, F = 0.10, G = 0.15, Garstang 1986 aerosols).
    fn default() -> Self {
        Scene {
            observer: Observer::default(),
            atmosphere: Atmosphere::default(),
            emission: EmissionDefaults::default(),
            effects: Effects::default(),
            render: RenderSettings::default(),
            cities: vec![
                City::point("A", 10.0, 10.0, 5000.0),
                City::point("B", 2.0, 10.0, 1000.0),
                City::point("C", 0.0, 5.0, 1000.0),
            ],
            natural: NaturalSettings::default(),
        }
    }
}

/// A city as the observer sees it: ground distance and bearing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bearing {
    /// Ground distance, km (great-circle arc for geographic positions).
    pub distance_km: f64,
    /// Azimuth clockwise from north, radians.
    pub azimuth_rad: f64,
}

impl Scene {
    /// The name of the built-in default scene.
    pub const DEFAULT_NAME: &'static str = "default (paper Table 1)";

    /// Where `city` is as seen by the observer.
    pub fn bearing(&self, city: &City) -> Bearing {
        match city.position {
            CityPosition::Local { east_km, north_km } => Bearing {
                distance_km: east_km.hypot(north_km),
                azimuth_rad: east_km.atan2(north_km).rem_euclid(std::f64::consts::TAU),
            },
            CityPosition::Geographic {
                latitude_deg,
                longitude_deg,
            } => {
                // Great-circle distance and initial bearing on a sphere of the scene's radius
                // (geo.rs, docs/geography.md).
                let observer = skyglow_model::geo::GeoPoint::new(
                    self.observer.latitude_deg.unwrap_or(0.0),
                    self.observer.longitude_deg.unwrap_or(0.0),
                );
                let city = skyglow_model::geo::GeoPoint::new(latitude_deg, longitude_deg);
                Bearing {
                    distance_km: skyglow_model::geo::great_circle_km(
                        observer,
                        city,
                        self.atmosphere.earth_radius_km,
                    ),
                    azimuth_rad: skyglow_model::geo::initial_bearing_rad(observer, city),
                }
            }
        }
    }

    /// Rules that involve several keys (checked once every value is valid on its own).
    pub(crate) fn check_consistency(
        &self,
        problems: &mut Vec<Problem>,
        file: &str,
        city_lines: &[usize],
    ) {
        for (i, city) in self.cities.iter().enumerate() {
            let key = format!("city[{i}] ({})", city.name);
            let line = city_lines.get(i).copied();
            if let CityPosition::Geographic { .. } = city.position
                && (self.observer.latitude_deg.is_none() || self.observer.longitude_deg.is_none())
            {
                problems.push(Problem::new(
                        file,
                        None,
                        &format!("{key}.latitude_deg"),
                        "a city given by latitude and longitude needs observer.latitude_deg and observer.longitude_deg",
                    ));
                continue;
            }
            let b = self.bearing(city);
            let a = self.observer.altitude_km - city.altitude_km;
            let l = b.distance_km.hypot(a);
            let point = city.radius_km == 0.0 || self.effects.extended_cities == EffectSetting::Off;
            if point && l < MIN_POINT_CITY_DISTANCE_KM {
                problems.push(Problem::new(
                    file,
                    line,
                    &key,
                    &format!(
                        "a point city {l:.4} km from the observer is below the point model's validity \
                         (at least {MIN_POINT_CITY_DISTANCE_KM} km): give it a radius_km (and leave effects.extended_cities \
                         on) so that it is integrated as a disk"
                    ),
                ));
            }
            if b.distance_km > 0.5 * std::f64::consts::PI * self.atmosphere.earth_radius_km {
                problems.push(Problem::new(
                    file,
                    None,
                    &key,
                    &format!(
                        "{:.0} km away: further than a quarter of the way round the Earth",
                        b.distance_km
                    ),
                ));
            }
        }
    }
}
