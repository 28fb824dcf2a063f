//! Named sites: the built-in observatories, a site given as `LAT,LON[,ALT_KM]`, and the scene of
//! every dataset city within a radius of a site (`skyglow render --site "Kitt Peak"`).
//!
//! The coordinates and altitudes are astropy's observatory list, `coordinates/sites.json` of the
//! astropy-data repository (https://github.com/astropy/astropy-data, commit 1ec3f59 of
//! 2024-10-14), each entry's own source in [`Site::source`]; longitudes there east of 180° are
//! written here as negative (west).

use crate::error::{Problem, SceneError};
use crate::scene::{Observer, Scene};
use crate::world::cities_file::RadiusLaw;
use crate::world::dataset;
use skyglow_model::geo::{self, GeoPoint};

/// The default radius around a site within which the dataset's cities make the scene, km (the
/// issue's; far cities still light the horizon, and `--radius-km` takes more).
pub const DEFAULT_SITE_RADIUS_KM: f64 = 300.0;

/// A dataset city further than this many of its radii is made a point before planning. At the
/// zenith the disk's glow exceeds the point's by 14 % at 2 radii and 5 % at 4 (docs/model.md 9),
/// falling about as (R/D)^1.5, so by about 0.16 % at 40 radii. Low over the horizon toward the
/// city a point is a narrower, brighter peak than the disk (the plan measures up to 24 % there for
/// a town at 34 radii, within a few degrees of its azimuth). The plan would weigh every city as a
/// disk first: a disk costs its probes 1 to 1.6 s of CPU (an element kernel per zenith angle; 10 to
/// 15 s integrated directly) against 0.1 s for a point, five minutes for a site's 200 cities, and
/// a disk's table costs the render more than a point's. So the dataset's far cities are points and
/// the near ones (Tucson and Phoenix from Kitt Peak) are left to the plan.
pub(crate) const POINT_BEYOND_RADII: f64 = 40.0;

/// The largest radius accepted, km: a quarter of the way round the Earth is the scene's limit.
pub const MAX_SITE_RADIUS_KM: f64 = 10_000.0;

/// A built-in observatory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Its name (what `--site` takes, case and punctuation aside).
    pub name: &'static str,
    /// Its key in astropy's list (also accepted by `--site`).
    pub key: &'static str,
    /// Other names accepted.
    pub aliases: &'static [&'static str],
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Altitude above sea level, km.
    pub altitude_km: f64,
    /// Where astropy's list took the entry from.
    pub source: &'static str,
}

/// The built-in observatories (astropy-data's `coordinates/sites.json`).
pub const SITES: &[Site] = &[
    Site {
        name: "Kitt Peak",
        key: "kpno",
        aliases: &["KPNO"],
        latitude_deg: 31.963333,
        longitude_deg: -111.600000,
        altitude_km: 2.1200,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Mauna Kea",
        key: "keck",
        aliases: &["Keck"],
        latitude_deg: 19.828333,
        longitude_deg: -155.478333,
        altitude_km: 4.1600,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Cerro Tololo",
        key: "ctio",
        aliases: &["CTIO"],
        latitude_deg: -30.165278,
        longitude_deg: -70.815000,
        altitude_km: 2.2150,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "La Silla",
        key: "lasilla",
        aliases: &[],
        latitude_deg: -29.256667,
        longitude_deg: -70.730000,
        altitude_km: 2.3470,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Paranal",
        key: "paranal",
        aliases: &["VLT", "Cerro Paranal"],
        latitude_deg: -24.627439,
        longitude_deg: -70.404987,
        altitude_km: 2.6690,
        source: "Official reference in VLTI raw data products",
    },
    Site {
        name: "Roque de los Muchachos",
        key: "lapalma",
        aliases: &["La Palma"],
        latitude_deg: 28.758333,
        longitude_deg: -17.880000,
        altitude_km: 2.3270,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Calar Alto",
        key: "CAHA",
        aliases: &[],
        latitude_deg: 37.223611,
        longitude_deg: -2.546111,
        altitude_km: 2.1680,
        source: "CAHA Wikipedia page (https://en.wikipedia.org/wiki/Calar_Alto_Observatory)",
    },
    Site {
        name: "Mount Graham",
        key: "lbt",
        aliases: &["Mt Graham", "LBT"],
        latitude_deg: 32.701600,
        longitude_deg: -109.871900,
        altitude_km: 2.9020,
        source: "LBT website",
    },
    Site {
        name: "Palomar",
        key: "Palomar",
        aliases: &["Mount Palomar"],
        latitude_deg: 33.356000,
        longitude_deg: -116.863000,
        altitude_km: 1.7060,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Siding Spring",
        key: "sso",
        aliases: &[],
        latitude_deg: -31.273361,
        longitude_deg: 149.061194,
        altitude_km: 1.1490,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "McDonald",
        key: "mcdonald",
        aliases: &["McDonald Observatory"],
        latitude_deg: 30.671667,
        longitude_deg: -104.021667,
        altitude_km: 2.0750,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Mount Wilson",
        key: "mwo",
        aliases: &["Mt Wilson"],
        latitude_deg: 34.222580,
        longitude_deg: -118.061684,
        altitude_km: 1.7420,
        source: "CHARA website",
    },
    Site {
        name: "Las Campanas",
        key: "lco",
        aliases: &[],
        latitude_deg: -29.003333,
        longitude_deg: -70.701667,
        altitude_km: 2.2820,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Cerro Pachon",
        key: "gemini_south",
        aliases: &["Gemini South", "Rubin"],
        latitude_deg: -30.240742,
        longitude_deg: -70.736683,
        altitude_km: 2.7500,
        source: "CTIO Website",
    },
    Site {
        name: "Lick",
        key: "lick",
        aliases: &["Mount Hamilton"],
        latitude_deg: 37.343333,
        longitude_deg: -121.636667,
        altitude_km: 1.2900,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Apache Point",
        key: "apo",
        aliases: &[],
        latitude_deg: 32.780000,
        longitude_deg: -105.820000,
        altitude_km: 2.7980,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Haleakala",
        key: "haleakala",
        aliases: &[],
        latitude_deg: 20.715520,
        longitude_deg: -156.169000,
        altitude_km: 3.0480,
        source: "Ifa/University of Hawaii website",
    },
    Site {
        name: "Teide",
        key: "teide",
        aliases: &["Izana"],
        latitude_deg: 28.300000,
        longitude_deg: -16.509722,
        altitude_km: 2.3900,
        source: "Instituto de Astrofisica de Canarias website (http://research.iac.es/OOCC/observatorio-del-teide/ot/)",
    },
    Site {
        name: "Sutherland",
        key: "salt",
        aliases: &["SALT", "SAAO"],
        latitude_deg: -32.375823,
        longitude_deg: 20.810808,
        altitude_km: 1.7980,
        source: "SALT website & google maps",
    },
    Site {
        name: "Mount Hopkins",
        key: "flwo",
        aliases: &["Whipple"],
        latitude_deg: 31.680944,
        longitude_deg: -110.877500,
        altitude_km: 2.3200,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "San Pedro Martir",
        key: "spm",
        aliases: &[],
        latitude_deg: 31.029167,
        longitude_deg: -115.486944,
        altitude_km: 2.8300,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Anderson Mesa",
        key: "lowell",
        aliases: &["Lowell"],
        latitude_deg: 35.096667,
        longitude_deg: -111.535000,
        altitude_km: 2.1980,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Mount John",
        key: "Otehiwai Observatory",
        aliases: &["Otehiwai"],
        latitude_deg: -43.985741,
        longitude_deg: 170.465062,
        altitude_km: 1.0290,
        source: "https://www.geodesy.linz.govt.nz/gdb/index.cgi?code=6702",
    },
    Site {
        name: "Haute-Provence",
        key: "ohp",
        aliases: &[],
        latitude_deg: 43.930833,
        longitude_deg: 5.713333,
        altitude_km: 0.6500,
        source: "OHP website",
    },
    Site {
        name: "Mount Stromlo",
        key: "mso",
        aliases: &[],
        latitude_deg: -35.320650,
        longitude_deg: 149.024333,
        altitude_km: 0.7670,
        source: "IRAF Observatory Database",
    },
    Site {
        name: "Cerro Armazones",
        key: "oca",
        aliases: &["ELT"],
        latitude_deg: -24.598670,
        longitude_deg: -70.201280,
        altitude_km: 2.8170,
        source: "https://araucaria.camk.edu.pl/index.php/observatory-cerro-armazones/",
    },
    Site {
        name: "Greenwich",
        key: "greenwich",
        aliases: &["Royal Observatory Greenwich"],
        latitude_deg: 51.477811,
        longitude_deg: -0.001475,
        altitude_km: 0.0460,
        source: "Ordnance Survey via http://gpsinformation.net/main/greenwich.htm and UNESCO",
    },
];

/// A name without case, spaces or punctuation, so that "kitt peak", "Kitt-Peak" and "KittPeak"
/// are one.
fn fold(name: &str) -> String {
    name.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_lowercase)
        .collect()
}

/// The built-in site called `name` (its name, astropy key or an alias).
pub fn find_site(name: &str) -> Option<&'static Site> {
    let wanted = fold(name);
    SITES.iter().find(|s| {
        std::iter::once(s.name)
            .chain(std::iter::once(s.key))
            .chain(s.aliases.iter().copied())
            .any(|n| fold(n) == wanted)
    })
}

/// Where an observer stands: a built-in site or a position.
#[derive(Debug, Clone, PartialEq)]
pub struct SitePosition {
    /// The site's name, or the position as given.
    pub name: String,
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Altitude above sea level, km.
    pub altitude_km: f64,
}

impl SitePosition {
    /// Its point on the globe.
    pub fn point(&self) -> GeoPoint {
        GeoPoint::new(self.latitude_deg, self.longitude_deg)
    }
}

impl From<&Site> for SitePosition {
    fn from(s: &Site) -> Self {
        SitePosition {
            name: s.name.to_string(),
            latitude_deg: s.latitude_deg,
            longitude_deg: s.longitude_deg,
            altitude_km: s.altitude_km,
        }
    }
}

/// Read `LAT,LON[,ALT_KM]` (degrees north, degrees east, km above sea level; altitude 0 when
/// left out) or the name of a built-in site.
pub fn parse_site(text: &str) -> Result<SitePosition, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let numbers: Option<Vec<f64>> = parts.iter().map(|p| p.parse::<f64>().ok()).collect();
    match (parts.len(), numbers) {
        (2 | 3, Some(n)) => position(text, &n),
        _ if parts.len() > 1 && parts.iter().any(|p| p.parse::<f64>().is_ok()) => Err(format!(
            "`{text}` is neither a site name nor LAT,LON[,ALT_KM] (numbers: degrees north, degrees east, km)"
        )),
        _ => find_site(text).map(SitePosition::from).ok_or_else(|| {
            let names: Vec<&str> = SITES.iter().map(|s| s.name).collect();
            format!(
                "no built-in site `{text}` (give LAT,LON[,ALT_KM] or one of: {}; `skyglow sites` lists them)",
                names.join(", ")
            )
        }),
    }
}

fn position(text: &str, n: &[f64]) -> Result<SitePosition, String> {
    let (lat, lon) = (n[0], n[1]);
    let alt = n.get(2).copied().unwrap_or(0.0);
    if let Some(why) = geo::check_latitude(lat).or_else(|| geo::check_longitude(lon)) {
        return Err(format!("site `{text}`: {why}"));
    }
    // The observer's altitude range of the scene file.
    if !(-0.5..=30.0).contains(&alt) {
        return Err(format!(
            "site `{text}`: altitude {alt} km is out of range [-0.5, 30] (the model's atmosphere)"
        ));
    }
    Ok(SitePosition {
        name: text.to_string(),
        latitude_deg: lat,
        longitude_deg: lon,
        altitude_km: alt,
    })
}

/// A scene around a site, and what went into it.
#[derive(Debug, Clone)]
pub struct SiteScene {
    /// The scene: `base`'s atmosphere, emission, effects and render settings, the observer at the
    /// site, and every dataset city within the radius.
    pub scene: Scene,
    /// The radius searched, km.
    pub radius_km: f64,
}

impl SiteScene {
    /// One line on what the scene holds: the number of cities and the brightest.
    pub fn describe(&self, site: &SitePosition) -> String {
        let scene = &self.scene;
        let head = format!(
            "site {} ({}, {:.3} km)",
            site.name,
            compass(site.latitude_deg, site.longitude_deg),
            site.altitude_km
        );
        if scene.cities.is_empty() {
            return format!(
                "{head}: no city of the dataset within {} km; the sky has no artificial light (natural darkness only)",
                self.radius_km
            );
        }
        let total: f64 = scene.cities.iter().map(population).sum();
        let mut largest: Vec<&crate::scene::City> = scene.cities.iter().collect();
        largest.sort_by(|a, b| population(b).total_cmp(&population(a)));
        let named: Vec<String> = largest
            .iter()
            .take(3)
            .map(|c| {
                format!(
                    "{} ({:.0} people, {:.0} km)",
                    c.name,
                    population(c),
                    scene.bearing(c).distance_km
                )
            })
            .collect();
        format!(
            "{head}: {} cities within {} km, {:.0} people; largest: {}",
            scene.cities.len(),
            self.radius_km,
            total,
            named.join(", ")
        )
    }
}

/// "31.96333° N, 111.60000° W": the way people read a position.
fn compass(latitude_deg: f64, longitude_deg: f64) -> String {
    // 0..360 east reads as -180..180.
    let lon = if longitude_deg > 180.0 {
        longitude_deg - 360.0
    } else {
        longitude_deg
    };
    format!(
        "{:.5}° {}, {:.5}° {}",
        latitude_deg.abs(),
        if latitude_deg < 0.0 { "S" } else { "N" },
        lon.abs(),
        if lon < 0.0 { "W" } else { "E" }
    )
}

fn population(c: &crate::scene::City) -> f64 {
    match c.output {
        crate::scene::CityOutput::Population { population } => population,
        crate::scene::CityOutput::UpwardFlux { .. } => 0.0,
    }
}

/// Why a radius is not one, or `None`.
pub fn check_site_radius(radius_km: f64) -> Option<String> {
    (!(radius_km > 0.0 && radius_km <= MAX_SITE_RADIUS_KM)).then(|| {
        format!("the radius must be above 0 and at most {MAX_SITE_RADIUS_KM} km, got {radius_km}")
    })
}

/// The scene at `site`: `base` with the observer moved there and its cities replaced by every
/// dataset city within `radius_km`. No city within the radius is a scene without cities (a sky of
/// natural darkness), not an error.
pub fn site_scene(
    site: &SitePosition,
    radius_km: f64,
    law: RadiusLaw,
    base: &Scene,
) -> Result<SiteScene, SceneError> {
    site_scene_reporting(site, radius_km, law, base, &|_| {})
}

/// [`site_scene`], calling `progress` with the fraction of the dataset read (the viewer's bar).
pub fn site_scene_reporting(
    site: &SitePosition,
    radius_km: f64,
    law: RadiusLaw,
    base: &Scene,
    progress: &dyn Fn(f64),
) -> Result<SiteScene, SceneError> {
    if let Some(why) = check_site_radius(radius_km) {
        return Err(invalid("--radius-km", &why));
    }
    if !(law.people_per_km2 > 0.0 && law.people_per_km2.is_finite()) {
        return Err(invalid(
            "people_per_km2",
            "the urban density must be a positive number of people per km²",
        ));
    }
    let cities = dataset::cities_within_reporting(
        site.point(),
        radius_km,
        base.atmosphere.earth_radius_km,
        law,
        progress,
    )?;
    let mut scene = Scene {
        observer: Observer {
            altitude_km: site.altitude_km,
            latitude_deg: Some(site.latitude_deg),
            longitude_deg: Some(site.longitude_deg),
        },
        cities,
        ..base.clone()
    };
    far_cities_as_points(&mut scene);
    Ok(SiteScene { scene, radius_km })
}

/// Make every city further than [`POINT_BEYOND_RADII`] radii a point (radius 0).
pub(crate) fn far_cities_as_points(scene: &mut Scene) {
    let far: Vec<bool> = scene
        .cities
        .iter()
        .map(|c| scene.bearing(c).distance_km > POINT_BEYOND_RADII * c.radius_km)
        .collect();
    for (city, far) in scene.cities.iter_mut().zip(far) {
        if far {
            city.radius_km = 0.0;
        }
    }
}

fn invalid(key: &str, message: &str) -> SceneError {
    SceneError::Invalid {
        file: "site".to_string(),
        problems: vec![Problem::new("site", None, key, message)],
    }
}
