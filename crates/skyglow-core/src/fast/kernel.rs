//! A disk city's element kernel for one zenith angle: the line integral of one element, as a
//! function of its ground distance ρ and its relative azimuth b, tabulated on a grid and
//! interpolated, so that the fast tables can integrate a disk at a node from a few hundred
//! lookups instead of a few hundred line integrals.
//!
//! Why it works: every element of a disk shares the city's height, emission and optics, so at one
//! zenith angle their integrals differ only by (ρ, b). In (ln ρ, w(b)) with the warp of
//! [`crate::fast::interp::Warp`] that function is smooth: ln f falls nearly linearly with ln ρ, and its
//! peak towards the element (b → 0, as narrow as the elevation of the line of sight) is spread by
//! the warp. One row of a city's table (about 30 nodes at 1 %) shares one kernel of a few
//! thousand line integrals, against about 700 per node when each element is integrated directly.
//! The table's self-check compares the result with the direct disk rule.

use crate::fast::interp::{Warp, catmull_rom};
use crate::sky::{Direction, PreparedCity, wrap_angle};
use rayon::prelude::*;
use skyglow_model::disk::Disk;
use skyglow_model::integrand::ObserverLeg;
use skyglow_model::methods::Method;
use skyglow_model::quadrature::Integral;
use std::f64::consts::{FRAC_PI_2, PI};

/// The nearest tabulated element, as a fraction of the disk radius: closer elements (only the
/// first radial node of the finest disk rules, for an observer inside the disk) are integrated
/// directly.
const NEAREST_OF_RADIUS: f64 = 1e-3;

/// Cells across the disk in ρ at least: a far disk spans a narrow range of ln ρ, but its elements'
/// light can switch on across it (a town above the observer, low in the sky).
const MIN_RHO_CELLS: usize = 8;

/// Values below this fraction of the kernel's largest are floored (their elements add nothing).
const FLOOR_OF_MAX: f64 = 1e-9;

/// The line integral of one element of a disk city, tabulated over (ln ρ, w(b)) at one zenith angle.
pub struct ElementKernel<'a> {
    city: &'a PreparedCity,
    method: &'a Method,
    zenith: f64,
    /// The observer's leg at `zenith`, shared by every element integrated here.
    observer_leg: Option<ObserverLeg>,
    rho_lo_km: f64,
    rho_hi_km: f64,
    step_ln_rho: f64,
    warp: Warp,
    step_b: f64,
    /// ρ nodes, one ghost at each end.
    rhos: usize,
    /// b nodes at (j + ½) step_b in w (j ≥ 0, mirrored below 0: the kernel is even in b), with two
    /// ghosts beyond π.
    columns: usize,
    /// ln(f + floor), row-major in ρ.
    values: Vec<f64>,
    floor: f64,
    /// ln(floor): the value of a node whose element sends no light this way.
    ln_floor: f64,
}

impl<'a> ElementKernel<'a> {
    /// The kernel of `disk` (the city's) at `zenith` on a grid of `step` in ln ρ and in w(b); returns
    /// it and the integrand evaluations it took.
    pub fn build(
        city: &'a PreparedCity,
        disk: &Disk,
        zenith: f64,
        step: f64,
        method: &'a Method,
    ) -> (Self, u64) {
        let (d, r) = (disk.centre_distance_km, disk.radius_km);
        let rho_hi_km = d + r;
        let rho_lo_km = (d - r).max(NEAREST_OF_RADIUS * r).min(rho_hi_km);
        let span_ln_rho = (rho_hi_km / rho_lo_km).ln();
        let real_rhos = ((span_ln_rho / step).ceil() as usize).max(MIN_RHO_CELLS) + 1;
        let step_ln_rho = (span_ln_rho / (real_rhos - 1) as f64).max(1e-12);
        // The peak towards an element is about as wide as the line of sight's elevation.
        let elevation = (FRAC_PI_2 - zenith).abs();
        let warp = Warp {
            fine_rad: (0.5 * elevation).clamp(0.05f64.to_radians(), 0.5f64.to_radians()),
            coarse_rad: 30f64.to_radians(),
        };
        let span_b = warp.forward(PI);
        let cells_b = ((span_b / step).ceil() as usize).max(2);
        let step_b = span_b / cells_b as f64;
        let rhos = real_rhos + 2;
        let columns = cells_b + 2;
        let mut kernel = ElementKernel {
            city,
            method,
            zenith,
            observer_leg: city.observer_leg(zenith),
            rho_lo_km,
            rho_hi_km,
            step_ln_rho,
            warp,
            step_b,
            rhos,
            columns,
            values: Vec::with_capacity(rhos * columns),
            floor: 0.0,
            ln_floor: f64::NEG_INFINITY,
        };
        let mut evaluations = 0;
        let mut raw = Vec::with_capacity(rhos * columns);
        for i in 0..rhos {
            let rho = rho_lo_km * ((i as f64 - 1.0) * step_ln_rho).exp();
            for j in 0..columns {
                let b = warp.inverse((j as f64 + 0.5) * step_b);
                let f = kernel.direct(rho, b);
                evaluations += f.evaluations;
                raw.push(if f.value.is_finite() {
                    f.value.max(0.0)
                } else {
                    0.0
                });
            }
        }
        let peak = raw.iter().copied().fold(0.0f64, f64::max);
        kernel.floor = (peak * FLOOR_OF_MAX).max(1e-300);
        kernel.ln_floor = kernel.floor.ln();
        kernel.values = raw.iter().map(|&f| (f + kernel.floor).ln()).collect();
        (kernel, evaluations)
    }

    /// The element's line integral, integrated directly.
    fn direct(&self, rho_km: f64, b: f64) -> Integral {
        (self.city).element_integral_along(
            self.zenith,
            b,
            rho_km,
            self.method,
            self.observer_leg.as_ref(),
        )
    }

    /// The line integral of the element at `rho_km` and relative azimuth `b` (radians), and the
    /// integrand evaluations it took (0 when interpolated).
    pub fn value(&self, rho_km: f64, b: f64) -> (f64, u64) {
        let b = wrap_angle(b).abs();
        if !(self.rho_lo_km..=self.rho_hi_km * (1.0 + 1e-12)).contains(&rho_km) {
            let f = self.direct(rho_km, b);
            return (f.value, f.evaluations);
        }
        let fx = (rho_km / self.rho_lo_km).ln() / self.step_ln_rho + 1.0;
        let ix = (fx.floor() as isize).clamp(1, self.rhos as isize - 3) as usize;
        let wx = catmull_rom((fx - ix as f64).clamp(0.0, 1.0));
        let fy = self.warp.forward(b) / self.step_b - 0.5;
        let iy = (fy.floor() as isize).clamp(-1, self.columns as isize - 3);
        let wy = catmull_rom((fy - iy as f64).clamp(0.0, 1.0));
        // Columns below b = 0 mirror those above it (j ↔ −1 − j).
        let column = |k: isize| (if k < 0 { -1 - k } else { k }) as usize;
        let node = |a: usize, c: usize| {
            self.values[(ix - 1 + a) * self.columns + column(iy - 1 + c as isize)]
        };
        // Where the element's light ends (below its horizon plane, for a city above the observer or
        // on a curved Earth) ln f drops to the floor within a cell, which no cubic follows: a cell
        // that is dark at all four corners is dark, and one whose stencil is partly dark is
        // integrated directly.
        let dark = |v: f64| v <= self.ln_floor;
        if dark(node(1, 1)) && dark(node(2, 1)) && dark(node(1, 2)) && dark(node(2, 2)) {
            return (0.0, 0);
        }
        if (0..4).any(|a| (0..4).any(|c| dark(node(a, c)))) {
            let f = self.direct(rho_km, b);
            return (f.value, f.evaluations);
        }
        let mut ln_f = 0.0;
        for (a, wxa) in wx.iter().enumerate() {
            let mut line = 0.0;
            for (c, wyc) in wy.iter().enumerate() {
                line += wyc * node(a, c);
            }
            ln_f += wxa * line;
        }
        ((ln_f.exp() - self.floor).max(0.0), 0)
    }

    /// The disk integral at relative azimuth `beta` (of the city's centre) with the method's disk
    /// rule, its elements interpolated from this kernel.
    pub(crate) fn disk_integral(&self, disk: &Disk, beta: f64) -> Integral {
        // Where the line of sight rises through the city's ground near the disk, the elements
        // there peak like 1 / distance, which no grid follows: the disk is integrated directly.
        let crossing = self.city.ground_crossing(self.zenith);
        if disk.crossing_near(beta, crossing).is_some() {
            let dir = crate::sky::Direction {
                zenith_rad: self.zenith,
                azimuth_rad: self.city.azimuth_rad + beta,
            };
            return self.city.integral(dir, self.method);
        }
        let evaluations = std::cell::Cell::new(0u64);
        let element = |rho: f64, alpha: f64| {
            let (value, n) = self.value(rho, beta - alpha);
            evaluations.set(evaluations.get() + n);
            Integral {
                value,
                error: f64::NAN,
                evaluations: 0,
            }
        };
        let rule = self.method.disk_rule();
        let mut result = disk.integrate_fixed(beta, self.zenith, rule, None, &element);
        result.evaluations = evaluations.get();
        result
    }
}

/// The grid step of the plan's element kernels (see [`disk_probe_values`]) at a probe tolerance of
/// 1 %, in ln ρ and in w(b); finer at smaller tolerances as the cube root (Catmull-Rom's order).
/// Measured on the four disks of Kitt Peak's site (Tucson, Phoenix, Mesa, Nogales; 70 to 171 km,
/// 15 to 40 radii) at the plan's 690 probes, against the direct disk rule (relative, floored at
/// 1e-6 of the disk's brightest probe): at most 1.9e-4 at 0.1, 3.0e-3 at 0.2, 4.1e-2 at 0.4; at
/// 0.1 the probes cost 7 to 11 times less than integrated directly (one thread).
const PROBE_STEP_AT_ONE_PERCENT: f64 = 0.1;

/// Probes at one zenith angle share an element kernel only where there are at least this many of
/// them: a kernel costs about as many line integrals as two or three disk integrals.
const PROBE_KERNEL_MIN_DIRECTIONS: usize = 4;

/// A disk city's integral (cd km⁻²) at each of `probes`, with the `fast` method's disk rule: the
/// probes of one zenith angle (the plan's hemisphere has a dozen or more each) from one element
/// kernel, the others directly. A disk integral is hundreds of line integrals, and the plan probes
/// each disk at about a hundred directions in three variants: integrated directly, the four disks
/// of a real site (Kitt Peak) took most of its plan's 95 s.
pub(crate) fn disk_probe_values(
    city: &PreparedCity,
    probes: &[Direction],
    method: &Method,
) -> Vec<f64> {
    let mut values = vec![0.0; probes.len()];
    let Some(disk) = city.disk() else {
        for (v, &dir) in values.iter_mut().zip(probes) {
            *v = city.integral(dir, method).value.max(0.0);
        }
        return values;
    };
    let by_zenith = probes_by_angle(probes, |dir| {
        dir.is_above_horizon().then_some(dir.zenith_rad)
    });
    let tolerance = match method {
        Method::Fast(p) => p.tolerance,
        _ => 0.01,
    };
    let step = PROBE_STEP_AT_ONE_PERCENT * (tolerance / 0.01).min(1.0).cbrt();
    let rows: Vec<Vec<(usize, f64)>> = (by_zenith.par_iter())
        .map(|&(zenith, ref at)| {
            if at.len() < PROBE_KERNEL_MIN_DIRECTIONS {
                return (at.iter())
                    .map(|&p| (p, city.integral(probes[p], method).value.max(0.0)))
                    .collect();
            }
            let (kernel, _) = ElementKernel::build(city, &disk, zenith, step, method);
            (at.iter())
                .map(|&p| {
                    let beta = wrap_angle(probes[p].azimuth_rad - city.azimuth_rad);
                    (p, kernel.disk_integral(&disk, beta).value.max(0.0))
                })
                .collect()
        })
        .collect();
    for (p, v) in rows.into_iter().flatten() {
        values[p] = v;
    }
    values
}

/// The indices of `probes` grouped by the exact value of `angle` (`None` leaves a probe out), in
/// no particular order of the angle: the probes that share a row, a column or a kernel.
pub(crate) fn probes_by_angle(
    probes: &[Direction],
    angle: impl Fn(&Direction) -> Option<f64>,
) -> Vec<(f64, Vec<usize>)> {
    let mut by_bits: std::collections::BTreeMap<u64, Vec<usize>> = Default::default();
    for (p, dir) in probes.iter().enumerate() {
        if let Some(a) = angle(dir) {
            by_bits.entry(a.to_bits()).or_default().push(p);
        }
    }
    (by_bits.into_iter())
        .map(|(bits, at)| (f64::from_bits(bits), at))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{City, Scene};
    use crate::sky::{Direction, Sky};
    use skyglow_model::methods::FastParams;

    /// A town around the observer and one above it seen from outside, every effect on.
    fn disk_towns(more: Vec<City>) -> Sky {
        let mut cities = vec![
            City::point("home", 0.8, -0.6, 40_000.0).with_radius(3.0),
            City::point("ridge", 40.0, -10.0, 60_000.0)
                .with_radius(2.5)
                .with_altitude(0.4),
        ];
        cities.extend(more);
        let scene = Scene {
            cities,
            ..Scene::default()
        };
        Sky::prepare(&scene, &crate::plan::RenderPlan::everything(&scene))
    }

    /// The disk integral from the kernel agrees with the direct disk rule, for an observer inside a
    /// town and for a town above the observer seen from outside, from the zenith to the horizon.
    #[test]
    fn the_kernel_disk_integral_matches_the_direct_disk_rule() {
        let sky = disk_towns(Vec::new());
        let method = Method::Fast(FastParams { tolerance: 0.01 });
        for city in &sky.cities {
            let disk = city.disk().expect("a disk");
            let open_sky = city
                .integral(
                    Direction {
                        zenith_rad: 85f64.to_radians(),
                        azimuth_rad: city.azimuth_rad,
                    },
                    &method,
                )
                .value;
            for elevation_deg in [90.0, 30.0, 5.0, 1.0, 0.3] {
                let zenith = (90.0f64 - elevation_deg).to_radians();
                let (kernel, _) = ElementKernel::build(city, &disk, zenith, 0.4, &method);
                for beta_deg in [0.0f64, 2.0, 10.0, 45.0, 120.0, 180.0] {
                    let beta = beta_deg.to_radians();
                    let direct = city.integral(
                        Direction {
                            zenith_rad: zenith,
                            azimuth_rad: city.azimuth_rad + beta,
                        },
                        &method,
                    );
                    let from_kernel = kernel.disk_integral(&disk, beta);
                    // Relative, but floored at a millionth of the city's sky at 5° (the faint
                    // onset behind a town above the observer is 1e-15 of that).
                    let error = (from_kernel.value - direct.value).abs()
                        / direct.value.max(1e-6 * open_sky);
                    assert!(
                        from_kernel.value.is_finite() && error < 2e-3,
                        "{} at e = {elevation_deg}°, β = {beta_deg}°: {:e} against {:e}",
                        city.name,
                        from_kernel.value,
                        direct.value
                    );
                }
            }
        }
    }

    /// The plan's disk probes from element kernels agree with the direct disk rule at the
    /// hemisphere's probe zenith angles, for an observer inside a town and for towns seen from
    /// outside (one above the observer), at 1 % (and those outside at 0.1 %; measured: at most
    /// 5.0e-5 and 3.9e-6, against the 1e-3 and 1e-4 held here).
    #[test]
    fn the_plans_disk_probes_match_the_direct_disk_rule() {
        let sky = disk_towns(vec![
            City::point("far", -120.0, 150.0, 900_000.0).with_radius(9.0),
        ]);
        for tolerance in [0.01, 1e-3] {
            let method = Method::Fast(FastParams { tolerance });
            let mut probes = Vec::new();
            for zenith_deg in [0.0, 85.0, 89.9] {
                for k in 0..6 {
                    probes.push(Direction::from_degrees(zenith_deg, 15.0 + 60.0 * k as f64));
                }
                // Towards each town and just beside it, where its light peaks.
                for city in &sky.cities {
                    for offset_deg in [0.0, 0.7] {
                        let azimuth = city.azimuth_rad.to_degrees() + offset_deg;
                        probes.push(Direction::from_degrees(zenith_deg, azimuth));
                    }
                }
            }
            // From inside a disk the direct rule at 0.1 % costs most of a minute here.
            let inside_too = tolerance >= 0.01;
            for city in sky
                .cities
                .iter()
                .filter(|c| inside_too || !c.holds_observer())
            {
                let from_kernels = disk_probe_values(city, &probes, &method);
                let direct: Vec<f64> = (probes.iter())
                    .map(|&dir| city.integral(dir, &method).value)
                    .collect();
                let brightest = direct.iter().copied().fold(0.0, f64::max);
                for ((dir, k), d) in probes.iter().zip(&from_kernels).zip(&direct) {
                    // Relative, floored at a millionth of the town's brightest probe.
                    let error = (k - d).abs() / d.max(1e-6 * brightest);
                    assert!(
                        k.is_finite() && error < 0.1 * tolerance,
                        "{} at {dir:?}, tolerance {tolerance}: {k:e} against {d:e} ({error:.1e})",
                        city.name
                    );
                }
            }
        }
    }
}
