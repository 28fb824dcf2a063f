//! Spectra: the lamps' spectral power distributions and the response curves of the outputs (CIE
//! photopic and scotopic luminous efficiency, the CIE 1931 colour-matching functions, Bessell's
//! Johnson-Cousins B, V, R), all on one 1-nm grid. The tables are the CIE's and Bessell's, as
//! shipped by colour-science/colour and desihub/speclite (data/spectra/ATTRIBUTION.md), rebuilt
//! by scripts/build_spectra.py.

use std::sync::{Arc, OnceLock};

/// First wavelength of the grid, nm (where the CIE 1931 tables start).
pub const GRID_START_NM: f64 = 360.0;
/// Number of 1-nm samples of the grid: 360 to 830 nm (where the CIE 1931 tables end).
pub const GRID_LEN: usize = 471;

/// Maximum luminous efficacy of photopic vision, lm/W (CIE: 683 lm/W at 555 nm).
pub const PHOTOPIC_EFFICACY_LM_PER_W: f64 = 683.0;
/// Maximum luminous efficacy of scotopic vision, lm/W (CIE 1951: 1700 lm/W at 507 nm).
pub const SCOTOPIC_EFFICACY_LM_PER_W: f64 = 1700.0;

/// The wavelength of grid sample `i`, nm.
pub fn grid_nm(i: usize) -> f64 {
    GRID_START_NM + i as f64
}

/// A function of wavelength sampled on the grid (0 where its table has no data).
pub type Sampled = [f64; GRID_LEN];

/// Linear interpolation of (wavelength nm, value) rows, sorted by wavelength, onto the grid;
/// 0 outside the rows' range.
pub fn resample(rows: &[(f64, f64)]) -> Sampled {
    let mut out = [0.0; GRID_LEN];
    for (i, v) in out.iter_mut().enumerate() {
        let w = grid_nm(i);
        let j = rows.partition_point(|r| r.0 < w);
        *v = match (j.checked_sub(1).map(|k| rows[k]), rows.get(j)) {
            (_, Some(&(w1, y1))) if w1 == w => y1,
            (Some((w0, y0)), Some(&(w1, y1))) => y0 + (y1 - y0) * (w - w0) / (w1 - w0),
            _ => 0.0,
        };
    }
    out
}

/// ∫ f g dλ over the grid (1-nm steps, each sample the middle of its nanometre).
pub fn integral(f: &Sampled, g: &Sampled) -> f64 {
    f.iter().zip(g).map(|(a, b)| a * b).sum()
}

/// One row of a spectrum table: the wavelength, nm, and the values of its columns.
pub type Row = (f64, Vec<f64>);

/// Parse a spectrum table: `#` comments, an optional header line, then rows of
/// `wavelength_nm,value` (more columns are read by `columns`). Wavelengths must increase and
/// values be finite and ≥ 0. Errors name the line (1-based).
pub fn parse_table(text: &str, columns: usize) -> Result<Vec<Row>, (usize, String)> {
    let mut rows: Vec<Row> = Vec::new();
    let mut header_allowed = true;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let Some(numbers) = numbers else {
            if header_allowed {
                header_allowed = false;
                continue;
            }
            return Err((
                line_no,
                format!("expected {} numbers, found `{line}`", columns + 1),
            ));
        };
        header_allowed = false;
        if numbers.len() != columns + 1 {
            return Err((
                line_no,
                format!("expected {} columns, found {}", columns + 1, numbers.len()),
            ));
        }
        if numbers.iter().any(|v| !v.is_finite()) || numbers[1..].iter().any(|&v| v < 0.0) {
            return Err((
                line_no,
                "values must be finite and not negative".to_string(),
            ));
        }
        if let Some(last) = rows.last()
            && numbers[0] <= last.0
        {
            return Err((line_no, "wavelengths must increase".to_string()));
        }
        rows.push((numbers[0], numbers[1..].to_vec()));
    }
    if rows.len() < 2 {
        return Err((0, "a spectrum needs at least two rows".to_string()));
    }
    Ok(rows)
}

fn builtin_column(text: &str, columns: usize, column: usize) -> Sampled {
    let rows = parse_table(text, columns).expect("a built-in spectrum table parses");
    let pairs: Vec<(f64, f64)> = rows.iter().map(|(w, v)| (*w, v[column])).collect();
    resample(&pairs)
}

/// The response curves of the outputs, on the grid.
#[derive(Debug)]
pub struct Curves {
    /// CIE 1931 x̄.
    pub x_bar: Sampled,
    /// CIE 1931 ȳ, the photopic luminous efficiency V(λ).
    pub y_bar: Sampled,
    /// CIE 1931 z̄.
    pub z_bar: Sampled,
    /// CIE 1951 scotopic luminous efficiency V′(λ).
    pub scotopic: Sampled,
    /// Bessell 1990 Johnson-Cousins B, V, R responses (maximum 1).
    pub johnson: [Sampled; 3],
}

/// The curves, parsed once.
pub fn curves() -> &'static Curves {
    static CURVES: OnceLock<Curves> = OnceLock::new();
    CURVES.get_or_init(|| {
        let cmf = include_str!("../data/spectra/cie1931_2deg.csv");
        Curves {
            x_bar: builtin_column(cmf, 3, 0),
            y_bar: builtin_column(cmf, 3, 1),
            z_bar: builtin_column(cmf, 3, 2),
            scotopic: builtin_column(include_str!("../data/spectra/cie1951_scotopic.csv"), 1, 0),
            johnson: [
                builtin_column(include_str!("../data/spectra/bessell_B.csv"), 1, 0),
                builtin_column(include_str!("../data/spectra/bessell_V.csv"), 1, 0),
                builtin_column(include_str!("../data/spectra/bessell_R.csv"), 1, 0),
            ],
        }
    })
}

/// The built-in lamps: scene name, table, what it is.
pub const BUILTIN_LAMPS: [(&str, &str, &str); 7] = [
    (
        "hps",
        include_str!("../data/spectra/hps.csv"),
        "high-pressure sodium (CIE HP1)",
    ),
    (
        "lps",
        include_str!("../data/spectra/lps.csv"),
        "low-pressure sodium (the Na D line)",
    ),
    (
        "mh",
        include_str!("../data/spectra/mh.csv"),
        "metal halide (CIE HP3)",
    ),
    (
        "led-2700k",
        include_str!("../data/spectra/led-2700k.csv"),
        "2700 K white LED (CIE LED-B1)",
    ),
    (
        "led-3000k",
        include_str!("../data/spectra/led-3000k.csv"),
        "3000 K white LED (CIE LED-B2)",
    ),
    (
        "led-4000k",
        include_str!("../data/spectra/led-4000k.csv"),
        "4000 K white LED (CIE LED-B3)",
    ),
    (
        "led-5000k",
        include_str!("../data/spectra/led-5000k.csv"),
        "5000 K white LED (CIE LED-B4)",
    ),
];

/// The lamp a city without a `lamp` key has when `[emission]` names none: high-pressure sodium,
/// the street lighting of Garstang's time (it changes nothing unless colour is rendered).
pub const DEFAULT_LAMP: &str = "hps";

/// A lamp: its name in the scene (a built-in name or a CSV file's path) and its spectral power
/// per photopic lumen, W/nm, on the grid: 683 lm/W · ∫ S V dλ = 1 lm, so a city's lumens stay
/// its photopic lumens whatever its lamp.
#[derive(Debug, Clone, PartialEq)]
pub struct Lamp {
    /// The scene's name for it.
    pub name: String,
    /// Spectral power per lumen, W/nm per lm, on the grid.
    pub watts_per_nm_per_lm: Arc<Sampled>,
}

impl serde::Serialize for Lamp {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name)
    }
}

impl Default for Lamp {
    fn default() -> Self {
        Lamp::builtin(DEFAULT_LAMP).expect("the default lamp is built in")
    }
}

impl Lamp {
    /// A built-in lamp by its scene name.
    pub fn builtin(name: &str) -> Option<Lamp> {
        let (_, table, _) = BUILTIN_LAMPS.iter().find(|(n, _, _)| *n == name)?;
        let rows = parse_table(table, 1).expect("a built-in lamp table parses");
        Lamp::from_rows(name, &rows).ok()
    }

    /// A lamp from a CSV file's text (`wavelength_nm,relative_power` rows); errors name the line.
    pub fn from_csv(name: &str, text: &str) -> Result<Lamp, (usize, String)> {
        let rows = parse_table(text, 1)?;
        Lamp::from_rows(name, &rows).map_err(|m| (0, m))
    }

    fn from_rows(name: &str, rows: &[Row]) -> Result<Lamp, String> {
        let pairs: Vec<(f64, f64)> = rows.iter().map(|(w, v)| (*w, v[0])).collect();
        let relative = resample(&pairs);
        let lumens_per_unit = PHOTOPIC_EFFICACY_LM_PER_W * integral(&relative, &curves().y_bar);
        if !(lumens_per_unit > 0.0 && lumens_per_unit.is_finite()) {
            return Err(
                "the spectrum has no visible light between 360 and 830 nm (683 ∫ S V dλ = 0)"
                    .to_string(),
            );
        }
        let mut per_lumen = relative;
        per_lumen.iter_mut().for_each(|v| *v /= lumens_per_unit);
        Ok(Lamp {
            name: name.to_string(),
            watts_per_nm_per_lm: Arc::new(per_lumen),
        })
    }

    /// Photopic lumens per unit of the stored spectrum: 683 ∫ S V dλ (1 by construction).
    pub fn photopic_lumens(&self) -> f64 {
        PHOTOPIC_EFFICACY_LM_PER_W * integral(&self.watts_per_nm_per_lm, &curves().y_bar)
    }

    /// Whether this is one of the built-in lamps (a file lamp's name is its path).
    pub fn is_builtin(&self) -> bool {
        BUILTIN_LAMPS.iter().any(|(n, _, _)| *n == self.name)
    }
}

/// The names of the built-in lamps, for messages.
pub fn builtin_lamp_names() -> String {
    let names: Vec<&str> = BUILTIN_LAMPS.iter().map(|(n, _, _)| *n).collect();
    names.join(", ")
}
