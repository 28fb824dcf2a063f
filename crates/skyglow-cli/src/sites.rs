//! `skyglow sites`: the built-in observatory sites, one a line.

use anyhow::Result;
use skyglow_core::world::sites::SITES;
use std::fmt::Write as _;

pub fn run() -> Result<()> {
    let mut out = format!(
        "{:<24} {:>11} {:>12} {:>12}  source (via astropy-data coordinates/sites.json)\n",
        "name", "lat_deg", "lon_deg", "altitude_km"
    );
    for s in SITES {
        let _ = writeln!(
            out,
            "{} {:>11.6} {:>12.6} {:>12.3}  {}",
            crate::table::left(s.name, 24),
            s.latitude_deg,
            s.longitude_deg,
            s.altitude_km,
            s.source
        );
    }
    crate::out::stdout(&out)?;
    Ok(())
}
