//! The world's cities shipped with the project: crates/skyglow-core/data/cities1000.csv.gz (GeoNames' cities of about
//! 1,000 people and more, CC BY 4.0; its data/README.md), built into the library so that a site's
//! scene needs no network and no file beside the binary.

use crate::error::SceneError;
use crate::scene::City;
use crate::world::cities_file::{RadiusLaw, read_csv};
use skyglow_model::geo::{GeoPoint, great_circle_km};

/// The dataset's name (`[cities] dataset = "cities1000"`).
pub(crate) const DATASET_NAME: &str = "cities1000";

/// Its attribution, as CC BY 4.0 asks it to be given where the data are used.
pub const ATTRIBUTION: &str = "cities: GeoNames (geonames.org), CC BY 4.0";

/// The compressed CSV (2.3 MB), in the columns of a cities file.
static CITIES1000_CSV_GZ: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/cities1000.csv.gz"
));

/// Every city of the dataset within `radius_km` (great-circle distance on a sphere of
/// `earth_radius_km`) of `centre`, each with its radius from `law`.
pub fn cities_within(
    centre: GeoPoint,
    radius_km: f64,
    earth_radius_km: f64,
    law: RadiusLaw,
) -> Result<Vec<City>, SceneError> {
    cities_within_reporting(centre, radius_km, earth_radius_km, law, &|_| {})
}

/// [`cities_within`], calling `progress` with the fraction of the dataset read (0 to 1) as it
/// goes (reading all of it takes about 0.1 s of CPU, more on a busy machine: the viewer shows how
/// far it is).
pub(crate) fn cities_within_reporting(
    centre: GeoPoint,
    radius_km: f64,
    earth_radius_km: f64,
    law: RadiusLaw,
    progress: &dyn Fn(f64),
) -> Result<Vec<City>, SceneError> {
    let keep = |at: GeoPoint| great_circle_km(centre, at, earth_radius_km) <= radius_km;
    let counted = Counted {
        rest: CITIES1000_CSV_GZ,
        since_report: 0,
        progress,
    };
    let gz = flate2::read::GzDecoder::new(counted);
    let cities = read_csv(gz, "data/cities1000.csv.gz (built in)", law, &keep)?;
    progress(1.0);
    Ok(cities)
}

/// The compressed dataset, read with the fraction read so far reported every [`REPORT_BYTES`].
struct Counted<'a> {
    rest: &'a [u8],
    since_report: usize,
    progress: &'a dyn Fn(f64),
}

/// Compressed bytes between two progress reports (about 1 % of the dataset).
const REPORT_BYTES: usize = 1 << 15;

impl std::io::Read for Counted<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = std::io::Read::read(&mut self.rest, buf)?;
        self.since_report += n;
        if self.since_report >= REPORT_BYTES {
            self.since_report = 0;
            let done = CITIES1000_CSV_GZ.len() - self.rest.len();
            (self.progress)(done as f64 / CITIES1000_CSV_GZ.len() as f64);
        }
        Ok(n)
    }
}

/// Every city of the dataset whose position passes `keep`.
pub(crate) fn read_dataset(
    law: RadiusLaw,
    keep: &dyn Fn(GeoPoint) -> bool,
) -> Result<Vec<City>, SceneError> {
    let gz = flate2::read::GzDecoder::new(CITIES1000_CSV_GZ);
    read_csv(gz, "data/cities1000.csv.gz (built in)", law, keep)
}
