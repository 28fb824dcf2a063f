//! The atmosphere of docs/model.md section 6: its constants, the two reference levels of K and the
//! scattering phase functions. Every physical constant of the model is defined once, here.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Molecular (Rayleigh) scattering coefficient at sea level in the V band, N_m σ_R, in km⁻¹.
/// N_m = 2.55e19 cm⁻³ and σ_R = 4.6e-27 cm² (docs/model.md 6.1); the factor 1e5 converts cm⁻¹ to km⁻¹,
/// the factor a public implementation forgot (docs/model.md 12.8).
pub const MOLECULAR_SCATTERING_SEA_LEVEL_PER_KM: f64 = 2.55e19 * 4.6e-27 * 1.0e5;

/// Inverse scale height of the molecular atmosphere, c, in km⁻¹ (scale height 9.6 km).
pub const MOLECULAR_INVERSE_SCALE_HEIGHT_PER_KM: f64 = 0.104;

/// Aerosol scattering coefficient at the reference level, in units of the molecular one, per unit K.
pub const AEROSOL_SCATTERING_RATIO: f64 = 11.11;

/// Aerosol extinction coefficient at the reference level, in units of the molecular one, per unit K.
/// The ratio to [`AEROSOL_SCATTERING_RATIO`] (1.0601) is an aerosol single-scattering albedo of 0.943.
pub const AEROSOL_EXTINCTION_RATIO: f64 = 11.778;

/// Weight γ of molecular scattering in the double-scattering factor DS (docs/model.md 7.1).
pub const DOUBLE_SCATTERING_MOLECULAR_WEIGHT: f64 = 1.0 / 3.0;

/// The wavelength the model's V-band constants belong to, nm (docs/model.md 6, "Wavelength").
pub const V_BAND_WAVELENGTH_NM: f64 = 550.0;

/// Exponent of the molecular (Rayleigh) scattering law σ_R ∝ λ^−4.08. A dipole's λ⁻⁴ is steepened
/// by the dispersion of air's refractive index ((n² − 1)² grows towards the blue); 4.08 is the
/// effective exponent across the visible usually quoted for air (Bucholtz 1995, Appl. Opt.
/// 34:2765, fits local exponents of about 4.05 near 550 nm, rising towards the blue). Molecular
/// absorption is neglected (docs/model.md 6.1), so molecular extinction scales the same way.
pub const RAYLEIGH_WAVELENGTH_EXPONENT: f64 = 4.08;

/// Default Ångström exponent α of the aerosols (extinction and scattering ∝ λ^−α): Ångström's
/// (1929, Geogr. Ann. 11:156) average for natural continental air, 1.3. Maritime or dusty air
/// has a smaller α (coarser particles), urban haze up to about 2.
pub const DEFAULT_ANGSTROM_EXPONENT: f64 = 1.3;

/// Default radius of the Earth, km (docs/model.md 4: "other codes use 6371 km").
pub const DEFAULT_EARTH_RADIUS_KM: f64 = 6371.0;

/// Inverse scale height of the aerosols, a = 0.657 + 0.059 K, in km⁻¹ (docs/model.md 6.1).
pub fn aerosol_inverse_scale_height_per_km(k: f64) -> f64 {
    0.657 + 0.059 * k
}

/// The aerosol angular scattering function f(ω), per steradian (docs/model.md 6.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum AerosolPhase {
    /// Garstang 1986, a fit to McClatchey et al. 1972; kinks at 10° and 90°.
    #[default]
    #[serde(rename = "garstang1986")]
    Garstang1986,
    /// Garstang 1991 (Cinzano 2000 eq. 14); small jumps at 10° and 124°.
    #[serde(rename = "garstang1991")]
    Garstang1991,
}

impl AerosolPhase {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            AerosolPhase::Garstang1986 => "garstang1986",
            AerosolPhase::Garstang1991 => "garstang1991",
        }
    }

    /// f(ω) in sr⁻¹ for a scattering angle ω in radians (0 = forward).
    pub fn value(self, omega_rad: f64) -> f64 {
        let w = omega_rad.to_degrees();
        match self {
            AerosolPhase::Garstang1986 => {
                if w <= 10.0 {
                    7.0 * (-0.2462 * w).exp()
                } else if w <= 90.0 {
                    0.9124 * (-0.04245 * w).exp()
                } else {
                    0.02
                }
            }
            AerosolPhase::Garstang1991 => {
                if w <= 10.0 {
                    7.5 * (-0.1249 * w * w / (1.0 + 0.04996 * w * w)).exp()
                } else if w <= 124.0 {
                    1.88 * (-0.07226 * w + 0.0002406 * w * w).exp()
                } else {
                    0.025 + 0.015 * (2.25 * w - 369.0).to_radians().sin()
                }
            }
        }
    }

    /// Scattering angles (radians) where f changes regime: integrators put breakpoints there.
    pub fn kinks_rad(self) -> [f64; 2] {
        match self {
            AerosolPhase::Garstang1986 => [10f64.to_radians(), 90f64.to_radians()],
            AerosolPhase::Garstang1991 => [10f64.to_radians(), 124f64.to_radians()],
        }
    }

    /// An upper bound of f(ω') over all ω' ≥ ω (used by the tail bounds of the integrators).
    pub fn sup_beyond(self, omega_rad: f64) -> f64 {
        let w = omega_rad.to_degrees().clamp(0.0, 180.0);
        match self {
            // Non-increasing everywhere.
            AerosolPhase::Garstang1986 => self.value(omega_rad.clamp(0.0, PI)),
            AerosolPhase::Garstang1991 => {
                // Decreasing on [0, 124] apart from the +0.0008 jump at 10°; at most 0.04 beyond.
                let mut sup: f64 = 0.04;
                if w <= 124.0 {
                    sup = sup.max(self.value(w.to_radians()));
                }
                if w <= 10.0 {
                    sup = sup.max(self.value(10.000_001f64.to_radians()));
                }
                sup
            }
        }
    }
}

/// Rayleigh phase function P_R(ω) = 3 (1 + cos²ω) / (16π), per steradian; integrates to 1 over 4π.
pub fn rayleigh_phase(cos_omega: f64) -> f64 {
    3.0 * (1.0 + cos_omega * cos_omega) / (16.0 * PI)
}

/// The largest value of [`rayleigh_phase`], at ω = 0 and π.
pub const RAYLEIGH_PHASE_MAX: f64 = 3.0 / (8.0 * PI);

/// The level from which the aerosol density of K is measured (docs/model.md 6.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum KReference {
    /// Cinzano / atlas convention: aerosols are 11.11 K times the molecules at sea level, and fall
    /// off with height above sea level. Reproduces Cinzano's K = 1 extinction figures.
    #[default]
    #[serde(rename = "sea-level")]
    SeaLevel,
    /// Garstang 1986 convention: aerosols are 11.11 K times the molecules at each city's altitude.
    #[serde(rename = "city")]
    City,
}

impl KReference {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            KReference::SeaLevel => "sea-level",
            KReference::City => "city",
        }
    }
}

/// The scene's atmosphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Garstang's clarity parameter K (0 = no aerosols), ≥ 0.
    pub k: f64,
    /// The aerosol phase function.
    #[serde(default)]
    pub aerosol_phase: AerosolPhase,
    /// The level K refers to.
    #[serde(default)]
    pub k_reference: KReference,
    /// Radius of the Earth in km (the city's sphere has radius earth_radius_km + city altitude).
    #[serde(default = "default_earth_radius")]
    pub earth_radius_km: f64,
    /// Height above the city's ground where a flat Earth's atmosphere ends, km: docs/model.md 11.2's
    /// reference stops its flat-Earth integrals at u_max = 60 km / cos z. (A curved Earth's line of
    /// sight is followed until the bounded tail is negligible, as 11.2's curved reference does.)
    #[serde(default = "default_flat_top")]
    pub flat_earth_top_km: f64,
    /// Ångström exponent α of the aerosols: their coefficients at wavelength λ are the V-band ones
    /// times (550 nm / λ)^α. It matters only away from 550 nm (colour renders).
    #[serde(default = "default_angstrom")]
    pub angstrom_exponent: f64,
    /// The wavelength the coefficients are for, nm: 550 (the V band, the model as published)
    /// unless a colour render evaluates the sky at one of its wavelength nodes. Not a scene key.
    #[serde(skip, default = "default_wavelength")]
    pub wavelength_nm: f64,
}

fn default_angstrom() -> f64 {
    DEFAULT_ANGSTROM_EXPONENT
}

fn default_wavelength() -> f64 {
    V_BAND_WAVELENGTH_NM
}

fn default_flat_top() -> f64 {
    DEFAULT_FLAT_EARTH_TOP_KM
}

/// Default top of the flat Earth's atmosphere, km (docs/model.md 11.2 and 12.2).
pub const DEFAULT_FLAT_EARTH_TOP_KM: f64 = 60.0;

fn default_earth_radius() -> f64 {
    DEFAULT_EARTH_RADIUS_KM
}

impl Default for Atmosphere {
    /// docs/model.md's standard atmosphere: K = 1, Garstang 1986 aerosols, sea-level reference.
    fn default() -> Self {
        Atmosphere {
            k: 1.0,
            aerosol_phase: AerosolPhase::Garstang1986,
            k_reference: KReference::SeaLevel,
            earth_radius_km: DEFAULT_EARTH_RADIUS_KM,
            flat_earth_top_km: DEFAULT_FLAT_EARTH_TOP_KM,
            angstrom_exponent: DEFAULT_ANGSTROM_EXPONENT,
            wavelength_nm: V_BAND_WAVELENGTH_NM,
        }
    }
}

/// Scattering and extinction coefficients at a city's ground level, with their inverse scale
/// heights: every density the integrand needs is `coefficient · exp(−scale · h)`, with h the height
/// above the city's ground (flat Earth) or the city's sphere (curved Earth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Molecular scattering (= extinction) coefficient at the city's ground, km⁻¹.
    pub molecular_per_km: f64,
    /// Aerosol scattering coefficient at the city's ground, km⁻¹ (0 when aerosols are off).
    pub aerosol_scattering_per_km: f64,
    /// Aerosol extinction coefficient at the city's ground, km⁻¹ (0 when aerosols are off).
    pub aerosol_extinction_per_km: f64,
    /// Molecular inverse scale height c, km⁻¹.
    pub molecular_scale_per_km: f64,
    /// Aerosol inverse scale height a, km⁻¹.
    pub aerosol_scale_per_km: f64,
    /// How fast the aerosol coefficients at the ground fall with the ground's altitude, km⁻¹: a
    /// where K refers to sea level, c where it refers to the city's ground (docs/model.md 6).
    pub aerosol_ground_scale_per_km: f64,
}

impl Coefficients {
    /// The coefficients at a ground `raised_km` higher (lower where negative).
    pub fn at_ground_raised_by(&self, raised_km: f64) -> Coefficients {
        let molecular = (-self.molecular_scale_per_km * raised_km).exp();
        let aerosol = (-self.aerosol_ground_scale_per_km * raised_km).exp();
        Coefficients {
            molecular_per_km: self.molecular_per_km * molecular,
            aerosol_scattering_per_km: self.aerosol_scattering_per_km * aerosol,
            aerosol_extinction_per_km: self.aerosol_extinction_per_km * aerosol,
            ..*self
        }
    }
}

impl Atmosphere {
    /// Inverse aerosol scale height a for this atmosphere, km⁻¹.
    pub fn aerosol_scale_per_km(&self) -> f64 {
        aerosol_inverse_scale_height_per_km(self.k)
    }

    /// The same atmosphere at `wavelength_nm` (a colour render's wavelength node).
    pub fn at_wavelength(&self, wavelength_nm: f64) -> Atmosphere {
        Atmosphere {
            wavelength_nm,
            ..*self
        }
    }

    /// Factors of the molecular and the aerosol coefficients at [`Atmosphere::wavelength_nm`]
    /// relative to the V band: (550/λ)^4.08 and (550/λ)^α. Both are exactly 1 at 550 nm, so the
    /// V-band model is unchanged bit for bit.
    pub fn wavelength_factors(&self) -> (f64, f64) {
        if self.wavelength_nm == V_BAND_WAVELENGTH_NM {
            return (1.0, 1.0);
        }
        let ratio = V_BAND_WAVELENGTH_NM / self.wavelength_nm;
        (
            ratio.powf(RAYLEIGH_WAVELENGTH_EXPONENT),
            ratio.powf(self.angstrom_exponent),
        )
    }

    /// The coefficients at the ground of a city at `city_altitude_km` above sea level, at the
    /// atmosphere's wavelength. `aerosols` false drops the aerosol terms altogether (the same as
    /// K = 0 for scattering). The wavelength changes the coefficients only, not the scale heights
    /// or the phase functions (the aerosol f(ω) is Garstang's V-band fit at every wavelength).
    pub fn coefficients_at(&self, city_altitude_km: f64, aerosols: bool) -> Coefficients {
        let c = MOLECULAR_INVERSE_SCALE_HEIGHT_PER_KM;
        let a = self.aerosol_scale_per_km();
        let (molecular_factor, aerosol_factor) = self.wavelength_factors();
        let molecular_v = MOLECULAR_SCATTERING_SEA_LEVEL_PER_KM * (-c * city_altitude_km).exp();
        let aerosol_ground_scale = match self.k_reference {
            KReference::SeaLevel => a,
            KReference::City => c,
        };
        let aerosol_base = MOLECULAR_SCATTERING_SEA_LEVEL_PER_KM
            * (-aerosol_ground_scale * city_altitude_km).exp()
            * aerosol_factor;
        let k = if aerosols { self.k } else { 0.0 };
        Coefficients {
            molecular_per_km: molecular_v * molecular_factor,
            aerosol_scattering_per_km: AEROSOL_SCATTERING_RATIO * k * aerosol_base,
            aerosol_extinction_per_km: AEROSOL_EXTINCTION_RATIO * k * aerosol_base,
            molecular_scale_per_km: c,
            aerosol_scale_per_km: a,
            aerosol_ground_scale_per_km: aerosol_ground_scale,
        }
    }

    /// Vertical optical depth (extinction) from `altitude_km` above sea level to space, in the
    /// sea-level convention (docs/model.md 6.1's table).
    pub fn vertical_optical_depth(&self, altitude_km: f64) -> f64 {
        let c = self.coefficients_at(altitude_km, true);
        c.molecular_per_km / c.molecular_scale_per_km
            + c.aerosol_extinction_per_km / c.aerosol_scale_per_km
    }

    /// Vertical extinction in magnitudes from `altitude_km` to space: 2.5 log10(e) τ.
    pub fn vertical_extinction_mag(&self, altitude_km: f64) -> f64 {
        2.5 * std::f64::consts::LOG10_E * self.vertical_optical_depth(altitude_km)
    }

    /// Horizontal meteorological visibility at sea level, 3.912 / β_ext, km (Koschmieder, 2 %).
    pub fn sea_level_visibility_km(&self) -> f64 {
        let c = self.coefficients_at(0.0, true);
        3.912 / (c.molecular_per_km + c.aerosol_extinction_per_km)
    }
}
