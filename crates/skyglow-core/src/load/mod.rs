//! Reading scene files: the TOML with every value's line, checked against the format's rules
//! (docs/scene-format.md), every problem reported at once as `file:line: key: message`; a
//! `[cities]` table, a `site =` and the dataset are resolved through `crate::world`.

pub mod scene_arg;

use crate::error::{Problem, SceneError};
use crate::scene::natural::NaturalSettings;
use crate::scene::*;
use skyglow_model::atmosphere::{
    AerosolPhase, Atmosphere, DEFAULT_ANGSTROM_EXPONENT, DEFAULT_EARTH_RADIUS_KM,
    DEFAULT_FLAT_EARTH_TOP_KM, KReference,
};
use skyglow_model::spectrum::{Lamp, builtin_lamp_names};
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

impl Scene {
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
                    let more = crate::world::cities_spec::load_spec(
                        spec,
                        &scene,
                        base_dir,
                        source_name,
                        *line,
                    )?;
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
    cities_spec: Option<(crate::world::cities_spec::CitiesSpec, usize)>,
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
                crate::world::sites::MAX_SITE_RADIUS_KM,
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
            && name != crate::world::dataset::DATASET_NAME
        {
            let message = format!(
                "no built-in dataset \"{name}\" (the one there is: \"{}\")",
                crate::world::dataset::DATASET_NAME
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
        let law = crate::world::cities_file::RadiusLaw {
            people_per_km2: density.unwrap_or(crate::world::cities_file::DEFAULT_PEOPLE_PER_KM2),
        };
        let spec = crate::world::cities_spec::CitiesSpec {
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
        let Some(site) = crate::world::sites::find_site(name) else {
            let names: Vec<&str> = crate::world::sites::SITES.iter().map(|s| s.name).collect();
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
