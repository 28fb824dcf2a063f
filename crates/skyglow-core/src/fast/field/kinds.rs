//! The grouping keys: which point towns are of one kind and can share a kernel (or a kernel over
//! heights), and each town's output as a scale times a unit emission.

use super::tuning::AGGREGATE_MIN_CITIES;
use crate::sky::PreparedCity;

/// Whether two prepared point cities can share a kernel: everything but their position and their
/// output the same.
pub fn kernel_key(city: &PreparedCity) -> Option<String> {
    if city.disk_radius_km.is_some() {
        return None;
    }
    let (_, unit) = unit_emission(city)?;
    let optics = without_emission(&city.optics);
    let psi4_share = psi4_share(&unit);
    Some(format!(
        "{optics:?}|{psi4_share}|{:?}",
        city.observer_height_km.to_bits()
    ))
}

/// Whether two prepared point cities can share a field over heights
/// ([`HeightAxis`](super::heights::HeightAxis)): everything but their position, their output and
/// their ground's altitude the same (the coefficients and the sphere of their ground moved to the
/// observer's height, to 9 digits: they come from different altitudes).
pub fn height_kind_key(city: &PreparedCity) -> Option<String> {
    if city.disk_radius_km.is_some() {
        return None;
    }
    let (_, unit) = unit_emission(city)?;
    let level = city.with_observer_height(0.0);
    let c = level.optics.coefficients;
    let sphere = match level.optics.earth {
        skyglow_model::geometry::Earth::Flat => "flat".to_string(),
        skyglow_model::geometry::Earth::Curved { sphere_radius_km } => {
            format!("{sphere_radius_km:.9e}")
        }
    };
    let optics = skyglow_model::integrand::Optics {
        coefficients: skyglow_model::atmosphere::Coefficients {
            molecular_per_km: 0.0,
            aerosol_scattering_per_km: 0.0,
            aerosol_extinction_per_km: 0.0,
            ..c
        },
        earth: skyglow_model::geometry::Earth::Flat,
        ..without_emission(&level.optics)
    };
    Some(format!(
        "{optics:?}|{:.9e}|{:.9e}|{:.9e}|{sphere}|{}",
        c.molecular_per_km,
        c.aerosol_scattering_per_km,
        c.aerosol_extinction_per_km,
        psi4_share(&unit)
    ))
}

/// `optics` without its emission: what towns of one kind share (their outputs differ).
fn without_emission(optics: &skyglow_model::integrand::Optics) -> skyglow_model::integrand::Optics {
    skyglow_model::integrand::Optics {
        emission: skyglow_model::emission::Emission {
            lambertian_cd: 0.0,
            psi4_cd: 0.0,
        },
        ..*optics
    }
}

/// The share of the ψ⁴ term of a unit emission to 12 digits: cities of one emission law differ in
/// its last bits.
fn psi4_share(unit: &skyglow_model::emission::Emission) -> String {
    format!("{:.12e}", unit.psi4_cd)
}

/// The cities (indices into `cities`, those `include` takes) that share a kernel, in groups of
/// at least [`AGGREGATE_MIN_CITIES`]: the fields of `fast` and the plan's shared probes.
pub fn kernel_groups(
    cities: &[PreparedCity],
    include: impl Fn(usize) -> bool + Sync,
) -> Vec<Vec<usize>> {
    // Each city is first compared with the previous one's group (towns of a scene mostly come in
    // runs of one kind); only a city of another kind than that gets its key, a formatted string
    // (a million towns' keys were about 8 % of a million-town plan, three times over).
    let mut groups: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
    let mut last: Option<(usize, String)> = None;
    for (i, city) in cities.iter().enumerate() {
        if !include(i) {
            continue;
        }
        let key = match &last {
            Some((j, key)) if same_kind(&cities[*j], city) => key.clone(),
            _ => match kernel_key(city) {
                Some(key) => key,
                None => continue,
            },
        };
        groups.entry(key.clone()).or_default().push(i);
        last = Some((i, key));
    }
    groups
        .into_values()
        .filter(|g| g.len() >= AGGREGATE_MIN_CITIES)
        .collect()
}

/// Whether two point cities have the same [`kernel_key`] for certain, without formatting it: all
/// but their output the same, bit for bit (false does not mean that the keys differ).
fn same_kind(a: &PreparedCity, b: &PreparedCity) -> bool {
    let (Some((_, unit_a)), Some((_, unit_b))) = (unit_emission(a), unit_emission(b)) else {
        return false;
    };
    a.disk_radius_km.is_none()
        && b.disk_radius_km.is_none()
        && a.observer_height_km.to_bits() == b.observer_height_km.to_bits()
        && without_emission(&a.optics) == without_emission(&b.optics)
        && (unit_a.psi4_cd.to_bits() == unit_b.psi4_cd.to_bits()
            || psi4_share(&unit_a) == psi4_share(&unit_b))
}

/// `city` with a unit output at azimuth 0: the kernel's city, whose distance each ring sets.
pub(super) fn unit_city(city: &PreparedCity) -> PreparedCity {
    let mut unit = city.clone();
    unit.azimuth_rad = 0.0;
    if let Some((_, emission)) = unit_emission(city) {
        unit.optics.emission = emission;
    }
    unit
}

/// A city's output scale and its emission per unit of it (None when it emits nothing).
pub(super) fn unit_emission(
    city: &PreparedCity,
) -> Option<(f64, skyglow_model::emission::Emission)> {
    let e = city.optics.emission;
    let scale = e.lambertian_cd + e.psi4_cd;
    (scale > 0.0 && scale.is_finite()).then(|| {
        (
            scale,
            skyglow_model::emission::Emission {
                lambertian_cd: e.lambertian_cd / scale,
                psi4_cd: e.psi4_cd / scale,
            },
        )
    })
}
