//! Scenes: the observer, the atmosphere, the emission defaults, the effects, the render settings
//! and the cities, built in code or read from the TOML of the design (design.md, "Scene file").
//! Reading validates everything and reports every problem at once, each with the file, the line
//! and the key; nothing is clamped.

use crate::atmosphere::{
    AerosolPhase, Atmosphere, DEFAULT_ANGSTROM_EXPONENT, DEFAULT_EARTH_RADIUS_KM,
    DEFAULT_FLAT_EARTH_TOP_KM, KReference,
};
use crate::error::{Problem, SceneError};
use crate::natural::NaturalSettings;
use crate::spectrum::{Lamp, builtin_lamp_names};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The nearest a point city (radius 0) may be to the observer, km (straight-line distance).
/// Nearer than this the point model's 1/s² is meaningless: give the city a radius (disk model).
pub const MIN_POINT_CITY_DISTANCE_KM: f64 = 0.01;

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
    /// model.md's standard emission: L = 1000 lm per person, F = 0.10, G = 0.15.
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
    /// A population, with lumens per person (model.md 5.1: the total output is L·P).
    Population {
        /// Number of inhabitants.
        population: f64,
    },
    /// A measured upward flux, lm (model.md 5.2, Cinzano's normalisation).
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
    /// The built-in default scene: the paper's Table 1 (three point cities) with model.md's standard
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

    /// Read and validate a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            file: name.clone(),
            message: e.to_string(),
        })?;
        Scene::from_toml_str_in(&text, &name, path.parent())
    }

    /// Parse and validate scene TOML; `source_name` names it in error messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Scene, SceneError> {
        Scene::from_toml_str_in(text, source_name, None)
    }

    /// As [`Scene::from_toml_str`], with a `[cities] file` relative to `base_dir` (the current
    /// folder when `None`).
    pub fn from_toml_str_in(
        text: &str,
        source_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<Scene, SceneError> {
        let mut reader = Reader::new(text, source_name);
        reader.base_dir = base_dir.map(Path::to_path_buf);
        let root = match DeTable::parse(text) {
            Ok(root) => root,
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                reader.problem(&span, "", &format!("TOML syntax error: {}", e.message()));
                return Err(reader.finish());
            }
        };
        let scene = reader.scene(root.get_ref());
        match scene {
            Some(mut scene) if reader.problems.is_empty() => {
                // [cities]: the file's or the dataset's cities follow the [[city]] tables.
                if let Some((spec, line)) = &reader.cities_spec {
                    let more =
                        crate::cities_file::load_spec(spec, &scene, base_dir, source_name, *line)?;
                    scene.cities.extend(more);
                }
                let mut problems = Vec::new();
                let lines: Vec<usize> = reader
                    .city_spans
                    .iter()
                    .map(|s| reader.line_of(s))
                    .collect();
                scene.check_consistency(&mut problems, source_name, &lines);
                if problems.is_empty() {
                    Ok(scene)
                } else {
                    Err(SceneError::Invalid {
                        file: source_name.to_string(),
                        problems,
                    })
                }
            }
            _ => Err(reader.finish()),
        }
    }

    /// Check a scene built in code: the same rules as a file, without line numbers.
    pub fn validate(&self) -> Result<(), SceneError> {
        let text = self.to_toml();
        Scene::from_toml_str(&text, "<scene built in code>").map(|_| ())
    }

    /// The scene as TOML in the format of the design (reads back to an equal scene).
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        let o = &self.observer;
        let _ = writeln!(out, "[observer]\naltitude_km = {}", fmt_f64(o.altitude_km));
        if let Some(lat) = o.latitude_deg {
            let _ = writeln!(out, "latitude_deg = {}", fmt_f64(lat));
        }
        if let Some(lon) = o.longitude_deg {
            let _ = writeln!(out, "longitude_deg = {}", fmt_f64(lon));
        }
        let a = &self.atmosphere;
        let _ = writeln!(
            out,
            "\n[atmosphere]\nk = {}\naerosol_phase = \"{}\"\nk_reference = \"{}\"\nearth_radius_km = {}\nflat_earth_top_km = {}",
            fmt_f64(a.k),
            a.aerosol_phase.name(),
            a.k_reference.name(),
            fmt_f64(a.earth_radius_km),
            fmt_f64(a.flat_earth_top_km)
        );
        if a.angstrom_exponent != DEFAULT_ANGSTROM_EXPONENT {
            let _ = writeln!(out, "angstrom_exponent = {}", fmt_f64(a.angstrom_exponent));
        }
        let e = &self.emission;
        let _ = writeln!(
            out,
            "\n[emission]\nlumens_per_person = {}\nf = {}\ng = {}",
            fmt_f64(e.lumens_per_person),
            fmt_f64(e.f),
            fmt_f64(e.g)
        );
        if e.lamp != Lamp::default() {
            let _ = writeln!(out, "lamp = {}", toml_string(&e.lamp.name));
        }
        let fx = &self.effects;
        let _ = writeln!(
            out,
            "\n[effects]\naerosol_scattering = {}\ndouble_scattering = {}\nearth_curvature = {}\nextended_cities = {}",
            fmt_effect(fx.aerosol_scattering),
            fmt_effect(fx.double_scattering),
            fmt_effect(fx.earth_curvature),
            fmt_effect(fx.extended_cities)
        );
        let _ = writeln!(
            out,
            "\n[render]\ntolerance = {}",
            fmt_f64(self.render.tolerance)
        );
        if self.natural != NaturalSettings::default() {
            let _ = writeln!(
                out,
                "\n[natural]\nenabled = {}\nzenith_mag_arcsec2 = {}",
                self.natural.enabled,
                fmt_f64(self.natural.zenith_mag_arcsec2)
            );
        }
        for c in &self.cities {
            let _ = writeln!(out, "\n[[city]]\nname = {}", toml_string(&c.name));
            match c.position {
                CityPosition::Local { east_km, north_km } => {
                    let _ = writeln!(
                        out,
                        "east_km = {}\nnorth_km = {}",
                        fmt_f64(east_km),
                        fmt_f64(north_km)
                    );
                }
                CityPosition::Geographic {
                    latitude_deg,
                    longitude_deg,
                } => {
                    let _ = writeln!(
                        out,
                        "latitude_deg = {}\nlongitude_deg = {}",
                        fmt_f64(latitude_deg),
                        fmt_f64(longitude_deg)
                    );
                }
            }
            let _ = writeln!(out, "altitude_km = {}", fmt_f64(c.altitude_km));
            match c.output {
                CityOutput::Population { population } => {
                    let _ = writeln!(out, "population = {}", fmt_f64(population));
                }
                CityOutput::UpwardFlux { upward_flux_lm } => {
                    let _ = writeln!(out, "upward_flux_lm = {}", fmt_f64(upward_flux_lm));
                }
            }
            let _ = writeln!(out, "radius_km = {}", fmt_f64(c.radius_km));
            for (key, value) in [
                ("lumens_per_person", c.lumens_per_person),
                ("f", c.f),
                ("g", c.g),
            ] {
                if let Some(v) = value {
                    let _ = writeln!(out, "{key} = {}", fmt_f64(v));
                }
            }
            if let Some(lamp) = &c.lamp {
                let _ = writeln!(out, "lamp = {}", toml_string(&lamp.name));
            }
        }
        out
    }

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
                let observer = crate::geo::GeoPoint::new(
                    self.observer.latitude_deg.unwrap_or(0.0),
                    self.observer.longitude_deg.unwrap_or(0.0),
                );
                let city = crate::geo::GeoPoint::new(latitude_deg, longitude_deg);
                Bearing {
                    distance_km: crate::geo::great_circle_km(
                        observer,
                        city,
                        self.atmosphere.earth_radius_km,
                    ),
                    azimuth_rad: crate::geo::initial_bearing_rad(observer, city),
                }
            }
        }
    }

    /// Rules that involve several keys (checked once every value is valid on its own).
    fn check_consistency(&self, problems: &mut Vec<Problem>, file: &str, city_lines: &[usize]) {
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

fn fmt_f64(v: f64) -> String {
    // `{:?}` keeps a decimal point or exponent so TOML reads a float back; exact round trip.
    format!("{v:?}")
}

fn fmt_effect(e: EffectSetting) -> &'static str {
    match e {
        EffectSetting::Auto => "\"auto\"",
        EffectSetting::On => "true",
        EffectSetting::Off => "false",
    }
}

fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

type Span = std::ops::Range<usize>;

/// Walks the spanned TOML tree, converting and checking every value, and collecting problems.
struct Reader<'s> {
    text: &'s str,
    /// The byte offset of each newline in `text`, for [`Reader::line_of`] (counting them from the
    /// start for each city's line made reading 20,000 cities take 14 s).
    newlines: Vec<usize>,
    file: String,
    problems: Vec<Problem>,
    /// Where each [[city]] table is, for the problems found after reading.
    city_spans: Vec<Span>,
    /// The `[cities]` table, and its line.
    cities_spec: Option<(crate::cities_file::CitiesSpec, usize)>,
    /// The folder that relative file names (a lamp's CSV) are relative to.
    base_dir: Option<std::path::PathBuf>,
}

/// The allowed range of a number, with the reason given when it is outside.
struct Range {
    min: f64,
    max: f64,
    min_inclusive: bool,
    max_inclusive: bool,
    why: &'static str,
}

const fn range(min: f64, max: f64, why: &'static str) -> Range {
    Range {
        min,
        max,
        min_inclusive: true,
        max_inclusive: true,
        why,
    }
}

/// [min, max): longitudes, where 360 is 0 again.
const fn half_open(min: f64, max: f64, why: &'static str) -> Range {
    Range {
        max_inclusive: false,
        ..range(min, max, why)
    }
}

const fn positive(max: f64, why: &'static str) -> Range {
    Range {
        min: 0.0,
        max,
        min_inclusive: false,
        max_inclusive: true,
        why,
    }
}

impl<'s> Reader<'s> {
    fn new(text: &'s str, file: &str) -> Self {
        Reader {
            text,
            newlines: (text.bytes().enumerate())
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i)
                .collect(),
            file: file.to_string(),
            problems: Vec::new(),
            city_spans: Vec::new(),
            cities_spec: None,
            base_dir: None,
        }
    }

    /// The line (from 1) where `span` starts.
    fn line_of(&self, span: &Span) -> usize {
        let end = span.start.min(self.text.len());
        self.newlines.partition_point(|&i| i < end) + 1
    }

    fn problem(&mut self, span: &Span, key: &str, message: &str) {
        let line = self.line_of(span);
        self.problems
            .push(Problem::new(&self.file, Some(line), key, message));
    }

    fn finish(mut self) -> SceneError {
        self.problems.sort_by_key(|p| p.line);
        SceneError::Invalid {
            file: self.file,
            problems: self.problems,
        }
    }

    /// Reject every key of `table` not in `allowed`.
    fn check_keys(&mut self, table: &DeTable, path: &str, allowed: &[&str]) {
        for (key, _) in table.iter() {
            let name: &str = key.get_ref();
            if !allowed.contains(&name) {
                let full = join(path, name);
                self.problem(
                    &key.span(),
                    &full,
                    &format!("unknown key (expected one of: {})", allowed.join(", ")),
                );
            }
        }
    }

    fn sub_table<'t>(&mut self, root: &'t DeTable<'s>, name: &str) -> Option<&'t DeTable<'s>> {
        let (key, value) = find(root, name)?;
        match value.get_ref() {
            DeValue::Table(t) => Some(t),
            other => {
                let message = format!("must be a table, found {}", other.type_str());
                self.problem(&key.span(), name, &message);
                None
            }
        }
    }

    fn number(
        &mut self,
        table: &DeTable,
        path: &str,
        name: &str,
        range: &Range,
    ) -> Option<Option<f64>> {
        let Some((_, value)) = find(table, name) else {
            return Some(None);
        };
        let key = join(path, name);
        let span = value.span();
        let parsed = match value.get_ref() {
            DeValue::Integer(i) => {
                let digits = i.as_str().replace('_', "");
                i64::from_str_radix(&digits, i.radix())
                    .ok()
                    .map(|v| v as f64)
            }
            DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
            other => {
                let message = format!("must be a number, found {}", other.type_str());
                self.problem(&span, &key, &message);
                return None;
            }
        };
        let Some(v) = parsed else {
            self.problem(&span, &key, "is not a number that can be read");
            return None;
        };
        if !v.is_finite() {
            self.problem(&span, &key, &format!("must be finite, found {v}"));
            return None;
        }
        let below = if range.min_inclusive {
            v < range.min
        } else {
            v <= range.min
        };
        let above = if range.max_inclusive {
            v > range.max
        } else {
            v >= range.max
        };
        if below || above {
            let lo = if range.min_inclusive { "[" } else { "(" };
            let hi = if range.max_inclusive { "]" } else { ")" };
            let message = format!(
                "{v} is out of range {lo}{}, {}{hi}: {}",
                range.min, range.max, range.why
            );
            self.problem(&span, &key, &message);
            return None;
        }
        Some(Some(v))
    }

    fn string(
        &mut self,
        table: &DeTable,
        path: &str,
        name: &str,
    ) -> Option<Option<(String, Span)>> {
        let Some((_, value)) = find(table, name) else {
            return Some(None);
        };
        match value.get_ref() {
            DeValue::String(s) => Some(Some((s.to_string(), value.span()))),
            other => {
                let message = format!("must be a string, found {}", other.type_str());
                self.problem(&value.span(), &join(path, name), &message);
                None
            }
        }
    }

    /// A `lamp` key: a built-in lamp's name or a CSV file of `wavelength_nm,relative_power`.
    fn lamp(&mut self, table: &DeTable, path: &str) -> Option<Option<Lamp>> {
        let Some((name, span)) = self.string(table, path, "lamp")? else {
            return Some(None);
        };
        let key = join(path, "lamp");
        if let Some(lamp) = Lamp::builtin(&name) {
            return Some(Some(lamp));
        }
        if !name.to_ascii_lowercase().ends_with(".csv") {
            let message = format!(
                "unknown lamp \"{name}\" (lamps: {}, or a .csv file of wavelength_nm,relative_power)",
                builtin_lamp_names()
            );
            self.problem(&span, &key, &message);
            return None;
        }
        let file = match &self.base_dir {
            Some(dir) => dir.join(&name),
            None => std::path::PathBuf::from(&name),
        };
        let shown = file.display().to_string();
        let loaded = std::fs::read_to_string(&file)
            .map_err(|e| format!("cannot read lamp spectrum {shown}: {e}"))
            .and_then(|text| {
                Lamp::from_csv(&shown, &text).map_err(|(line, m)| match line {
                    0 => format!("lamp spectrum {shown}: {m}"),
                    _ => format!("lamp spectrum {shown}:{line}: {m}"),
                })
            });
        match loaded {
            Ok(lamp) => Some(Some(lamp)),
            Err(message) => {
                self.problem(&span, &key, &message);
                None
            }
        }
    }

    fn effect(&mut self, table: &DeTable, name: &str) -> Option<EffectSetting> {
        let Some((_, value)) = find(table, name) else {
            return Some(EffectSetting::Auto);
        };
        let key = join("effects", name);
        match value.get_ref() {
            DeValue::Boolean(true) => Some(EffectSetting::On),
            DeValue::Boolean(false) => Some(EffectSetting::Off),
            DeValue::String(s) if s.as_ref() == "auto" => Some(EffectSetting::Auto),
            other => {
                let found = match other {
                    DeValue::String(s) => format!("\"{s}\""),
                    o => o.type_str().to_string(),
                };
                self.problem(
                    &value.span(),
                    &key,
                    &format!("must be \"auto\", true or false, found {found}"),
                );
                None
            }
        }
    }

    fn scene(&mut self, root: &DeTable<'s>) -> Option<Scene> {
        self.check_keys(
            root,
            "",
            &[
                "observer",
                "atmosphere",
                "emission",
                "effects",
                "render",
                "city",
                "natural",
                "cities",
            ],
        );
        let observer = self.observer(root);
        let atmosphere = self.atmosphere(root);
        let emission = self.emission(root);
        let effects = self.effects(root);
        let render = self.render(root);
        let cities = self.cities(root);
        let natural = self.natural(root);
        // Read every table before giving up on any, so that all problems are reported at once.
        self.cities_table(root)?;
        Some(Scene {
            observer: observer?,
            atmosphere: atmosphere?,
            emission: emission?,
            effects: effects?,
            render: render?,
            cities: cities?,
            natural: natural?,
        })
    }

    fn natural(&mut self, root: &DeTable<'s>) -> Option<NaturalSettings> {
        let mut natural = NaturalSettings::default();
        let Some(t) = self.sub_table(root, "natural") else {
            return find(root, "natural").is_none().then_some(natural);
        };
        self.check_keys(t, "natural", &["enabled", "zenith_mag_arcsec2"]);
        let enabled = match find(t, "enabled") {
            None => Some(natural.enabled),
            Some((_, v)) => match v.get_ref() {
                DeValue::Boolean(b) => Some(*b),
                other => {
                    let message = format!("must be true or false, found {}", other.type_str());
                    self.problem(&v.span(), "natural.enabled", &message);
                    None
                }
            },
        };
        // 16 to 23 mag/arcsec² spans every natural sky on record, bright aurora to the darkest site.
        let mag = self.number(
            t,
            "natural",
            "zenith_mag_arcsec2",
            &range(
                16.0,
                23.0,
                "a natural zenith V brightness, 16 to 23 mag/arcsec2",
            ),
        );
        natural.enabled = enabled?;
        natural.zenith_mag_arcsec2 = mag?.unwrap_or(natural.zenith_mag_arcsec2);
        Some(natural)
    }

    /// The `[cities]` table (kept in `cities_spec`); `None` when it is bad.
    fn cities_table(&mut self, root: &DeTable<'s>) -> Option<()> {
        let Some(t) = self.sub_table(root, "cities") else {
            return find(root, "cities").is_none().then_some(());
        };
        let line = find(root, "cities").map_or(1, |(k, _)| self.line_of(&k.span()));
        self.check_keys(
            t,
            "cities",
            &["file", "dataset", "radius_km", "people_per_km2"],
        );
        let file = self.string(t, "cities", "file");
        let dataset = self.string(t, "cities", "dataset");
        let radius = self.number(
            t,
            "cities",
            "radius_km",
            &positive(
                crate::sites::MAX_SITE_RADIUS_KM,
                "km around the observer within which cities are read",
            ),
        );
        let density = self.number(
            t,
            "cities",
            "people_per_km2",
            &positive(1.0e6, "an urban population density, people per km²"),
        );
        let (file, dataset, radius, density) = (file?, dataset?, radius?, density?);
        if let Some((name, span)) = &dataset
            && name != crate::dataset::DATASET_NAME
        {
            let message = format!(
                "no built-in dataset \"{name}\" (the one there is: \"{}\")",
                crate::dataset::DATASET_NAME
            );
            self.problem(span, "cities.dataset", &message);
            return None;
        }
        if file.is_none() && dataset.is_none() {
            let span = find(root, "cities").map_or(0..0, |(k, _)| k.span());
            self.problem(
                &span,
                "cities",
                "give file = \"towns.csv\" or dataset = \"cities1000\"",
            );
            return None;
        }
        let law = crate::cities_file::RadiusLaw {
            people_per_km2: density.unwrap_or(crate::cities_file::DEFAULT_PEOPLE_PER_KM2),
        };
        let spec = crate::cities_file::CitiesSpec {
            file: file.map(|(f, _)| f),
            dataset: dataset.map(|(d, _)| d),
            radius_km: radius,
            law,
        };
        self.cities_spec = Some((spec, line));
        Some(())
    }

    fn observer(&mut self, root: &DeTable<'s>) -> Option<Observer> {
        let mut observer = Observer::default();
        let Some(t) = self.sub_table(root, "observer") else {
            return find(root, "observer").is_none().then_some(observer);
        };
        self.check_keys(
            t,
            "observer",
            &["altitude_km", "latitude_deg", "longitude_deg", "site"],
        );
        let alt = self.number(
            t,
            "observer",
            "altitude_km",
            &range(
                -0.5,
                30.0,
                "the model's atmosphere is followed from -0.5 to 30 km",
            ),
        );
        let lat = self.number(
            t,
            "observer",
            "latitude_deg",
            &range(-90.0, 90.0, "a latitude"),
        );
        let lon = self.number(
            t,
            "observer",
            "longitude_deg",
            &half_open(-180.0, 360.0, "a longitude"),
        );
        let site = self.string(t, "observer", "site");
        observer.altitude_km = alt?.unwrap_or(0.0);
        observer.latitude_deg = lat?;
        observer.longitude_deg = lon?;
        if let Some((name, span)) = site? {
            self.site(&mut observer, &name, &span, alt?.is_some())?;
        }
        Some(observer)
    }

    /// `[observer] site`: a built-in site's position, and its altitude unless `altitude_km` is
    /// given (an observer on a tower).
    fn site(
        &mut self,
        observer: &mut Observer,
        name: &str,
        span: &Span,
        altitude_given: bool,
    ) -> Option<()> {
        if observer.latitude_deg.is_some() || observer.longitude_deg.is_some() {
            self.problem(
                span,
                "observer.site",
                "give a site or latitude_deg and longitude_deg, not both",
            );
            return None;
        }
        let Some(site) = crate::sites::find_site(name) else {
            let names: Vec<&str> = crate::sites::SITES.iter().map(|s| s.name).collect();
            let message = format!("no built-in site \"{name}\" (sites: {})", names.join(", "));
            self.problem(span, "observer.site", &message);
            return None;
        };
        observer.latitude_deg = Some(site.latitude_deg);
        observer.longitude_deg = Some(site.longitude_deg);
        if !altitude_given {
            observer.altitude_km = site.altitude_km;
        }
        Some(())
    }

    fn atmosphere(&mut self, root: &DeTable<'s>) -> Option<Atmosphere> {
        let mut atmosphere = Atmosphere::default();
        let Some(t) = self.sub_table(root, "atmosphere") else {
            return find(root, "atmosphere").is_none().then_some(atmosphere);
        };
        self.check_keys(
            t,
            "atmosphere",
            &[
                "k",
                "aerosol_phase",
                "k_reference",
                "earth_radius_km",
                "flat_earth_top_km",
                "angstrom_exponent",
            ],
        );
        let angstrom = self.number(
            t,
            "atmosphere",
            "angstrom_exponent",
            &range(
                0.0,
                4.0,
                "an Ångström exponent, 0 (grey aerosols) to 4 (Rayleigh-like)",
            ),
        );
        let k = self.number(
            t,
            "atmosphere",
            "k",
            &range(
                0.0,
                10.0,
                "K is a clarity scale factor, 0 (no aerosols) to 10 (visibility about 3 km)",
            ),
        );
        let radius = self.number(
            t,
            "atmosphere",
            "earth_radius_km",
            &range(1000.0, 1.0e7, "a planetary radius"),
        );
        let top = self.number(
            t,
            "atmosphere",
            "flat_earth_top_km",
            &positive(1000.0, "a height in km above the city"),
        );
        let phase = self.string(t, "atmosphere", "aerosol_phase");
        let reference = self.string(t, "atmosphere", "k_reference");
        let mut ok = true;
        if let Some(Some((name, span))) = &phase {
            match name.as_str() {
                "garstang1986" => atmosphere.aerosol_phase = AerosolPhase::Garstang1986,
                "garstang1991" => atmosphere.aerosol_phase = AerosolPhase::Garstang1991,
                _ => {
                    self.problem(
                        span,
                        "atmosphere.aerosol_phase",
                        &format!("must be \"garstang1986\" or \"garstang1991\", found \"{name}\""),
                    );
                    ok = false;
                }
            }
        }
        if let Some(Some((name, span))) = &reference {
            match name.as_str() {
                "sea-level" => atmosphere.k_reference = KReference::SeaLevel,
                "city" => atmosphere.k_reference = KReference::City,
                _ => {
                    self.problem(
                        span,
                        "atmosphere.k_reference",
                        &format!("must be \"sea-level\" or \"city\", found \"{name}\""),
                    );
                    ok = false;
                }
            }
        }
        atmosphere.k = k?.unwrap_or(1.0);
        atmosphere.earth_radius_km = radius?.unwrap_or(DEFAULT_EARTH_RADIUS_KM);
        atmosphere.flat_earth_top_km = top?.unwrap_or(DEFAULT_FLAT_EARTH_TOP_KM);
        atmosphere.angstrom_exponent = angstrom?.unwrap_or(DEFAULT_ANGSTROM_EXPONENT);
        (ok && phase.is_some() && reference.is_some()).then_some(atmosphere)
    }

    fn emission(&mut self, root: &DeTable<'s>) -> Option<EmissionDefaults> {
        let mut emission = EmissionDefaults::default();
        let Some(t) = self.sub_table(root, "emission") else {
            return find(root, "emission").is_none().then_some(emission);
        };
        self.check_keys(t, "emission", &["lumens_per_person", "f", "g", "lamp"]);
        let lamp = self.lamp(t, "emission");
        let l = self.number(
            t,
            "emission",
            "lumens_per_person",
            &range(0.0, 1.0e6, "lumens per person"),
        );
        let f = self.number(t, "emission", "f", &range(0.0, 1.0, "F is a fraction"));
        let g = self.number(t, "emission", "g", &range(0.0, 1.0, "G is a reflectance"));
        emission.lumens_per_person = l?.unwrap_or(emission.lumens_per_person);
        emission.f = f?.unwrap_or(emission.f);
        emission.g = g?.unwrap_or(emission.g);
        if let Some(lamp) = lamp? {
            emission.lamp = lamp;
        }
        Some(emission)
    }

    fn effects(&mut self, root: &DeTable<'s>) -> Option<Effects> {
        let mut effects = Effects::default();
        let Some(t) = self.sub_table(root, "effects") else {
            return find(root, "effects").is_none().then_some(effects);
        };
        let names = [
            "aerosol_scattering",
            "double_scattering",
            "earth_curvature",
            "extended_cities",
        ];
        self.check_keys(t, "effects", &names);
        let values: Vec<Option<EffectSetting>> = names.iter().map(|n| self.effect(t, n)).collect();
        effects.aerosol_scattering = values[0]?;
        effects.double_scattering = values[1]?;
        effects.earth_curvature = values[2]?;
        effects.extended_cities = values[3]?;
        Some(effects)
    }

    fn render(&mut self, root: &DeTable<'s>) -> Option<RenderSettings> {
        let mut render = RenderSettings::default();
        let Some(t) = self.sub_table(root, "render") else {
            return find(root, "render").is_none().then_some(render);
        };
        self.check_keys(t, "render", &["tolerance"]);
        let tol = self.number(
            t,
            "render",
            "tolerance",
            &positive(0.5, "a relative error, above 0 and at most 0.5"),
        );
        render.tolerance = tol?.unwrap_or(render.tolerance);
        Some(render)
    }

    fn cities(&mut self, root: &DeTable<'s>) -> Option<Vec<City>> {
        let Some((key, value)) = find(root, "city") else {
            return Some(Vec::new());
        };
        let DeValue::Array(items) = value.get_ref() else {
            self.problem(&key.span(), "city", "must be an array of tables ([[city]])");
            return None;
        };
        let mut cities = Vec::new();
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            let path = format!("city[{i}]");
            let DeValue::Table(t) = item.get_ref() else {
                self.problem(&item.span(), &path, "must be a table");
                ok = false;
                continue;
            };
            self.city_spans.push(item.span());
            match self.city(t, &path, &item.span()) {
                Some(c) => cities.push(c),
                None => ok = false,
            }
        }
        ok.then_some(cities)
    }

    fn city(&mut self, t: &DeTable<'s>, path: &str, span: &Span) -> Option<City> {
        self.check_keys(
            t,
            path,
            &[
                "name",
                "east_km",
                "north_km",
                "latitude_deg",
                "longitude_deg",
                "altitude_km",
                "population",
                "upward_flux_lm",
                "radius_km",
                "lumens_per_person",
                "f",
                "g",
                "lamp",
            ],
        );
        let lamp = self.lamp(t, path);
        let name = self.string(t, path, "name");
        let far = range(-20000.0, 20000.0, "kilometres from the observer");
        let east = self.number(t, path, "east_km", &far);
        let north = self.number(t, path, "north_km", &far);
        let lat = self.number(t, path, "latitude_deg", &range(-90.0, 90.0, "a latitude"));
        let lon = self.number(
            t,
            path,
            "longitude_deg",
            &half_open(-180.0, 360.0, "a longitude"),
        );
        let alt = self.number(
            t,
            path,
            "altitude_km",
            &range(-0.5, 6.0, "city ground from -0.5 to 6 km above sea level"),
        );
        let pop = self.number(
            t,
            path,
            "population",
            &range(0.0, 1.0e10, "a number of people, not negative"),
        );
        let flux = self.number(
            t,
            path,
            "upward_flux_lm",
            &range(0.0, 1.0e15, "lumens, not negative"),
        );
        let radius = self.number(
            t,
            path,
            "radius_km",
            &range(
                0.0,
                500.0,
                "a disk radius in km, not negative (0 = point city)",
            ),
        );
        let l = self.number(
            t,
            path,
            "lumens_per_person",
            &range(0.0, 1.0e6, "lumens per person"),
        );
        let f = self.number(t, path, "f", &range(0.0, 1.0, "F is a fraction"));
        let g = self.number(t, path, "g", &range(0.0, 1.0, "G is a reflectance"));
        let (name, east, north, lat, lon, alt, pop, flux, radius, l, f, g, lamp) = (
            name?, east?, north?, lat?, lon?, alt?, pop?, flux?, radius?, l?, f?, g?, lamp?,
        );
        let mut ok = true;
        let name = match name {
            Some((n, _)) if !n.trim().is_empty() => n,
            Some((_, s)) => {
                self.problem(&s, &join(path, "name"), "must not be empty");
                ok = false;
                String::new()
            }
            None => {
                self.problem(span, &join(path, "name"), "missing required key");
                ok = false;
                String::new()
            }
        };
        let label = if name.is_empty() {
            path.to_string()
        } else {
            format!("{path} ({name})")
        };
        let position = match (east, north, lat, lon) {
            (Some(e), Some(n), None, None) => Some(CityPosition::Local {
                east_km: e,
                north_km: n,
            }),
            (None, None, Some(la), Some(lo)) => Some(CityPosition::Geographic {
                latitude_deg: la,
                longitude_deg: lo,
            }),
            (None, None, None, None) => {
                self.problem(span, &label, "missing position: give east_km and north_km, or latitude_deg and longitude_deg");
                None
            }
            _ => {
                self.problem(
                    span,
                    &label,
                    "give either both east_km and north_km, or both latitude_deg and longitude_deg",
                );
                None
            }
        };
        let output = match (pop, flux) {
            (Some(p), None) => Some(CityOutput::Population { population: p }),
            (None, Some(e)) => Some(CityOutput::UpwardFlux { upward_flux_lm: e }),
            (None, None) => {
                self.problem(
                    span,
                    &join(path, "population"),
                    "missing required key (or give upward_flux_lm)",
                );
                None
            }
            (Some(_), Some(_)) => {
                self.problem(span, &label, "give population or upward_flux_lm, not both");
                None
            }
        };
        if let Some(CityOutput::UpwardFlux { .. }) = output
            && l.is_some()
        {
            self.problem(
                span,
                &join(path, "lumens_per_person"),
                "has no meaning with upward_flux_lm",
            );
            ok = false;
        }
        let city = City {
            name,
            position: position?,
            altitude_km: alt.unwrap_or(0.0),
            output: output?,
            radius_km: radius.unwrap_or(0.0),
            lumens_per_person: l,
            f,
            g,
            lamp,
        };
        ok.then_some(city)
    }
}

fn find<'t, 's>(
    table: &'t DeTable<'s>,
    name: &str,
) -> Option<(
    &'t Spanned<std::borrow::Cow<'s, str>>,
    &'t Spanned<DeValue<'s>>,
)> {
    table.iter().find(|(k, _)| {
        let key: &str = k.get_ref();
        key == name
    })
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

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
