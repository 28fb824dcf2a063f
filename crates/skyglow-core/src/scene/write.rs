//! A scene as TOML, in the format that reading takes (docs/scene-format.md): writing it and
//! reading it back gives an equal scene.

use super::natural::NaturalSettings;
use super::{CityOutput, CityPosition, EffectSetting, Scene};
use skyglow_model::atmosphere::DEFAULT_ANGSTROM_EXPONENT;
use skyglow_model::spectrum::Lamp;
use std::fmt::Write as _;

impl Scene {
    /// The scene as TOML in the format of docs/scene-format.md (reads back to an equal scene).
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
