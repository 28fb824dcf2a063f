//! The report observers and planners read (`skyglow report`, the viewer's report panel): a sky
//! measured on the indicators' quadrature grid and on one of half its resolution, and every
//! indicator derived from it, with its unit and its quadrature error. One definition for both
//! the command line and the viewer.

use crate::plan::{RenderPlan, Views};
use crate::products::indicators::{
    Grid, GridSpec, Linear, Measured, PerCity, SkyFractions, bortle_class,
    naked_eye_limiting_magnitude,
};
use crate::products::natural::NaturalSky;
use crate::scene::Scene;
use crate::sky::Sky;
use skyglow_model::methods::Method;
use skyglow_model::units::cd_m2_to_mag_arcsec2;

/// Cities listed by name in a report; the rest are summed in one line.
pub(crate) const LISTED_CITIES: usize = 20;

/// A sky measured twice, on the report's grid and on one of half its resolution.
pub struct Measurement {
    /// The prepared sky.
    pub sky: Sky,
    /// The natural sky compared with.
    pub natural: NaturalSky,
    /// On the fine grid (the values reported).
    pub fine: Measured,
    /// On the coarse grid (their difference is the quadrature error stated).
    pub coarse: Measured,
    /// Directions evaluated, both grids.
    pub directions: usize,
}

/// Measure `scene` with `method` (per direction, so that each city's share is known) on `spec`
/// and on half of it. The reference method is refused: it would take hours.
pub fn measure(scene: &Scene, method: &Method, spec: GridSpec) -> Result<Measurement, String> {
    if matches!(method, Method::Reference(_)) {
        return Err(
            "the report integrates tens of thousands of directions: use --method fast (or paper, uniform), not the reference"
                .to_string(),
        );
    }
    let sky = Sky::prepare(
        scene,
        &RenderPlan::for_method(scene, &Views::hemisphere(), method),
    );
    let natural = NaturalSky::for_scene(scene);
    // The cities' tables are built once and serve both grids.
    let (fine, coarse) = {
        let cities = PerCity::new(&sky, method);
        (
            cities.measure(&Grid::new(spec), &natural),
            cities.measure(&Grid::new(spec.halved()), &natural),
        )
    };
    Ok(Measurement {
        directions: spec.directions() + spec.halved().directions(),
        sky,
        natural,
        fine,
        coarse,
    })
}

/// The unit of an indicator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Luminance, cd/m² (also given in mag/arcsec²).
    CdPerM2,
    /// Illuminance, lux.
    Lux,
}

impl Unit {
    /// How the unit is written.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::CdPerM2 => "cd/m²",
            Unit::Lux => "lx",
        }
    }
}

/// One indicator: the artificial light's value, the natural sky's, and the quadrature error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indicator {
    /// The stem of its JSON keys (`zenith` → `zenith_cd_m2`, ...).
    pub key: &'static str,
    /// What it is, for people.
    pub label: &'static str,
    /// Its unit.
    pub unit: Unit,
    /// The artificial light's value.
    pub artificial: f64,
    /// The natural sky's value.
    pub natural: f64,
    /// |fine − coarse grid| of the artificial value (the method's own tolerance comes on top).
    pub quadrature_error: f64,
}

impl Indicator {
    /// Artificial plus natural.
    pub fn total(&self) -> f64 {
        self.artificial + self.natural
    }

    /// Artificial over natural (the World Atlas's and the IAU 10 % limit's measure).
    pub fn ratio_to_natural(&self) -> f64 {
        self.artificial / self.natural
    }

    /// The total in mag/arcsec² (luminances only).
    pub fn total_mag_arcsec2(&self) -> Option<f64> {
        match self.unit {
            Unit::CdPerM2 => cd_m2_to_mag_arcsec2(self.total()),
            Unit::Lux => None,
        }
    }

    /// The artificial light alone in mag/arcsec² (luminances only; `None` for a dark sky).
    pub fn artificial_mag_arcsec2(&self) -> Option<f64> {
        match self.unit {
            Unit::CdPerM2 => cd_m2_to_mag_arcsec2(self.artificial),
            Unit::Lux => None,
        }
    }
}

/// One line of the cities' shares.
#[derive(Debug, Clone, PartialEq)]
pub struct CityShare {
    /// The city's name (or "the other N cities").
    pub name: String,
    /// Share of the zenith luminance (0 to 1).
    pub zenith_share: f64,
    /// Share of the all-sky mean luminance (0 to 1).
    pub all_sky_share: f64,
}

/// The natural sky the report compares with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaturalSummary {
    /// Its zenith luminance, cd/m².
    pub zenith_cd_m2: f64,
    /// Its extinction coefficient, mag per airmass.
    pub extinction_mag_per_airmass: f64,
}

/// How the natural sky is modelled, in words.
pub const NATURAL_SKY_MODEL: &str = "Krisciunas & Schaefer 1991 dark-sky term: B(Z) = B_zen X 10^(-0.4 k (X-1)), X = (1 - 0.96 sin^2 Z)^(-1/2)";

/// How the SQM reading is modelled, in words.
pub const SQM_MODEL: &str = "SQM-L: the total sky weighted by a Gaussian response of 10 deg HWHM about the zenith, V band (no SQM colour term)";

/// Every indicator of a measured sky.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Falchi et al. 2023's four luminances: zenith, mean at 60° zenith distance, all-sky mean,
    /// mean of the 10° above the horizon.
    pub luminances: [Indicator; 4],
    /// Illuminance on a horizontal surface (Falchi et al. 2023's fifth indicator).
    pub horizontal_illuminance: Indicator,
    /// The largest illuminance on a vertical surface.
    pub max_vertical_illuminance: Indicator,
    /// The azimuth the brightest vertical surface faces, degrees.
    pub max_vertical_facing_deg: f64,
    /// The SQM-L's zenith reading, natural sky included, mag/arcsec².
    pub sqm_zenith_mag_arcsec2: f64,
    /// The Bortle class of that reading.
    pub bortle_class: u8,
    /// The naked-eye limiting magnitude at the zenith, mag.
    pub nelm_mag: f64,
    /// Where the artificial light exceeds the natural (only for the sky as it is).
    pub fractions: Option<SkyFractions>,
    /// The cities' shares, largest all-sky share first, the rest after [`LISTED_CITIES`] summed
    /// (only for the sky as it is).
    pub cities: Vec<CityShare>,
    /// The natural sky.
    pub natural: NaturalSummary,
    /// The grids (fine, coarse) and the directions both evaluated.
    pub grids: (GridSpec, GridSpec, usize),
}

/// The four luminance indicators: (key stem, label).
pub const LUMINANCE_LABELS: [(&str, &str); 4] = [
    ("zenith", "zenith"),
    ("zenith_60", "mean at 60° zenith distance"),
    ("all_sky_mean", "all-sky mean"),
    ("horizon_10deg_mean", "mean of the 10° above the horizon"),
];

/// Each of [`LUMINANCE_LABELS`]' values in a [`Linear`].
type Field = fn(&Linear) -> f64;
const LUMINANCE_FIELDS: [Field; 4] = [
    |l| l.zenith_cd_m2,
    |l| l.zenith_60_cd_m2,
    |l| l.all_sky_mean_cd_m2,
    |l| l.horizon_10deg_mean_cd_m2,
];

impl Report {
    /// The report of `m`; with `factors`, of the sky with each city's light scaled by its factor
    /// (then without the fractions and the shares, which are not linear).
    pub fn new(m: &Measurement, factors: Option<&[f64]>) -> Report {
        let art = m.fine.artificial(factors);
        let err = art.abs_difference(&m.coarse.artificial(factors));
        let nat = &m.fine.natural;
        let luminances = std::array::from_fn(|k| {
            let ((key, label), get) = (LUMINANCE_LABELS[k], LUMINANCE_FIELDS[k]);
            Indicator {
                key,
                label,
                unit: Unit::CdPerM2,
                artificial: get(&art),
                natural: get(nat),
                quadrature_error: get(&err),
            }
        });
        let (ev, facing) = art.max_vertical_illuminance();
        let sqm_total = art.sqm_weighted_cd_m2 + nat.sqm_weighted_cd_m2;
        let sqm = cd_m2_to_mag_arcsec2(sqm_total).unwrap_or(f64::INFINITY);
        Report {
            luminances,
            horizontal_illuminance: Indicator {
                key: "horizontal_illuminance",
                label: "horizontal illuminance",
                unit: Unit::Lux,
                artificial: art.horizontal_illuminance_lux,
                natural: nat.horizontal_illuminance_lux,
                quadrature_error: err.horizontal_illuminance_lux,
            },
            max_vertical_illuminance: Indicator {
                key: "max_vertical_illuminance",
                label: "largest vertical illuminance",
                unit: Unit::Lux,
                artificial: ev,
                natural: nat.max_vertical_illuminance().0,
                quadrature_error: err.vertical_illuminance_lux.first().copied().unwrap_or(0.0),
            },
            max_vertical_facing_deg: facing,
            sqm_zenith_mag_arcsec2: sqm,
            bortle_class: bortle_class(sqm),
            nelm_mag: naked_eye_limiting_magnitude(sqm),
            fractions: factors.is_none().then_some(m.fine.fractions),
            cities: if factors.is_none() {
                shares(m)
            } else {
                Vec::new()
            },
            natural: NaturalSummary {
                zenith_cd_m2: m.natural.zenith_cd_m2,
                extinction_mag_per_airmass: m.natural.extinction_mag_per_airmass,
            },
            grids: (m.fine.grid, m.coarse.grid, m.directions),
        }
    }

    /// The six indicators with a value in a unit: the four luminances and the two illuminances.
    pub fn indicators(&self) -> impl Iterator<Item = &Indicator> {
        self.luminances
            .iter()
            .chain([&self.horizontal_illuminance, &self.max_vertical_illuminance])
    }
}

/// Each city's share of the zenith and of the all-sky mean, largest all-sky share first; the
/// cities after [`LISTED_CITIES`] summed into one entry.
fn shares(m: &Measurement) -> Vec<CityShare> {
    let mut rows: Vec<CityShare> = m
        .sky
        .cities
        .iter()
        .zip(m.fine.shares())
        .map(|(c, s)| CityShare {
            name: c.name.clone(),
            zenith_share: s.zenith_share,
            all_sky_share: s.all_sky_share,
        })
        .collect();
    rows.sort_by(|a, b| {
        b.all_sky_share
            .total_cmp(&a.all_sky_share)
            .then(b.zenith_share.total_cmp(&a.zenith_share))
    });
    if rows.len() > LISTED_CITIES {
        let rest = rows.split_off(LISTED_CITIES);
        rows.push(CityShare {
            name: format!("the other {} cities", rest.len()),
            zenith_share: rest.iter().map(|r| r.zenith_share).sum(),
            all_sky_share: rest.iter().map(|r| r.all_sky_share).sum(),
        });
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyglow_model::methods::FastParams;

    const SMALL: GridSpec = GridSpec {
        zenith_nodes_per_panel: 4,
        azimuth_steps: 72,
    };

    #[test]
    fn the_report_of_the_default_scene_has_every_indicator_in_its_unit() {
        let scene = Scene::default();
        let fast = Method::Fast(FastParams { tolerance: 0.05 });
        let m = measure(&scene, &fast, SMALL).expect("measured");
        let r = Report::new(&m, None);
        let art = m.fine.artificial(None);
        assert_eq!(r.luminances[0].artificial, art.zenith_cd_m2);
        assert_eq!(r.luminances[2].artificial, art.all_sky_mean_cd_m2);
        assert_eq!(
            r.horizontal_illuminance.artificial,
            art.horizontal_illuminance_lux
        );
        assert_eq!(r.indicators().count(), 6);
        for i in r.indicators() {
            assert!(i.artificial > 0.0 && i.natural > 0.0, "{i:?}");
            assert!(i.quadrature_error.is_finite(), "{i:?}");
            assert_eq!(i.total_mag_arcsec2().is_some(), i.unit == Unit::CdPerM2);
        }
        let shares: f64 = r.cities.iter().map(|c| c.all_sky_share).sum();
        assert!((shares - 1.0).abs() < 1e-9, "{shares}");
        assert_eq!(r.bortle_class, bortle_class(r.sqm_zenith_mag_arcsec2));
        assert!(r.fractions.is_some());
        // Dimmed by half: every linear indicator halves, and the non-linear parts are left out.
        let half = vec![0.5; m.sky.cities.len()];
        let dimmed = Report::new(&m, Some(&half));
        let z = (dimmed.luminances[0].artificial / r.luminances[0].artificial - 0.5).abs();
        assert!(z < 1e-12, "{z}");
        assert!(dimmed.fractions.is_none() && dimmed.cities.is_empty());
    }

    #[test]
    fn the_reference_method_is_refused() {
        let why = measure(
            &Scene::default(),
            &Method::Reference(skyglow_model::methods::ReferenceParams { rel_tol: 1e-6 }),
            SMALL,
        )
        .err()
        .unwrap_or_default();
        assert!(why.contains("reference"), "{why}");
    }
}
