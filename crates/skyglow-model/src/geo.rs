//! Positions on the globe: latitude and longitude to the ground distance and bearing the model
//! needs (docs/geography.md). The model's Earth is a sphere of the scene's `earth_radius_km`, so the
//! conversion is spherical (haversine distance, initial great-circle bearing); against the WGS84
//! ellipsoid it is off by at most about 0.5 % in distance (tested).

use std::f64::consts::TAU;

/// The latitudes accepted, degrees: [-90, 90].
pub const LATITUDE_RANGE_DEG: (f64, f64) = (-90.0, 90.0);
/// The longitudes accepted, degrees east: [-180, 360), so that both -180..180 and 0..360
/// conventions are read (astronomical catalogues often use 0..360 east).
pub const LONGITUDE_RANGE_DEG: (f64, f64) = (-180.0, 360.0);

/// A point on the globe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoPoint {
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
}

impl GeoPoint {
    /// The point at (`latitude_deg`, `longitude_deg`), unchecked (see [`check_latitude`]).
    pub fn new(latitude_deg: f64, longitude_deg: f64) -> Self {
        GeoPoint {
            latitude_deg,
            longitude_deg,
        }
    }
}

/// Why a latitude is not one, or `None` when it is in [-90, 90].
pub fn check_latitude(latitude_deg: f64) -> Option<String> {
    let (lo, hi) = LATITUDE_RANGE_DEG;
    (!(lo..=hi).contains(&latitude_deg))
        .then(|| format!("latitude {latitude_deg} is out of range [{lo}, {hi}] degrees"))
}

/// Why a longitude is not one, or `None` when it is in [-180, 360).
pub fn check_longitude(longitude_deg: f64) -> Option<String> {
    let (lo, hi) = LONGITUDE_RANGE_DEG;
    (!(lo..hi).contains(&longitude_deg))
        .then(|| format!("longitude {longitude_deg} is out of range [{lo}, {hi}) degrees east"))
}

/// The angle at the Earth's centre between `a` and `b`, radians (0 to π), by the haversine
/// formula, which keeps its precision for points metres apart (the law of cosines loses it there).
pub fn central_angle_rad(a: GeoPoint, b: GeoPoint) -> f64 {
    let (lat0, lat1) = (a.latitude_deg.to_radians(), b.latitude_deg.to_radians());
    let dlon = (b.longitude_deg - a.longitude_deg).to_radians();
    let h =
        ((lat1 - lat0) / 2.0).sin().powi(2) + lat0.cos() * lat1.cos() * (dlon / 2.0).sin().powi(2);
    // Rounding can lift h a hair above 1 for antipodes: asin would give NaN.
    2.0 * h.sqrt().min(1.0).asin()
}

/// The initial bearing of the great circle from `a` to `b`: radians clockwise from north, in
/// [0, 2π). The azimuth at which the observer at `a` sees `b` on the horizon.
pub fn initial_bearing_rad(a: GeoPoint, b: GeoPoint) -> f64 {
    let (lat0, lat1) = (a.latitude_deg.to_radians(), b.latitude_deg.to_radians());
    let dlon = (b.longitude_deg - a.longitude_deg).to_radians();
    let y = dlon.sin() * lat1.cos();
    let x = lat0.cos() * lat1.sin() - lat0.sin() * lat1.cos() * dlon.cos();
    y.atan2(x).rem_euclid(TAU)
}

/// The ground distance from `a` to `b` along the great circle of a sphere of `radius_km`, km.
pub fn great_circle_km(a: GeoPoint, b: GeoPoint, radius_km: f64) -> f64 {
    central_angle_rad(a, b) * radius_km
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longitudes_are_read_half_open_from_minus_180_to_360() {
        assert!(check_longitude(-180.0).is_none());
        assert!(check_longitude(359.999).is_none());
        assert!(check_longitude(360.0).is_some());
        assert!(check_longitude(-180.001).is_some());
        assert!(check_longitude(f64::NAN).is_some());
        assert!(check_latitude(90.0).is_none());
        assert!(check_latitude(90.0001).is_some());
        assert!(check_latitude(f64::NAN).is_some());
    }

    #[test]
    fn a_longitude_east_of_180_is_the_same_place_as_its_negative_twin() {
        let a = GeoPoint::new(31.96, 248.4);
        let b = GeoPoint::new(31.96, -111.6);
        let c = GeoPoint::new(32.22, -110.93);
        assert!((central_angle_rad(a, c) - central_angle_rad(b, c)).abs() < 1e-12);
        assert!((initial_bearing_rad(a, c) - initial_bearing_rad(b, c)).abs() < 1e-12);
    }

    #[test]
    fn antipodes_are_half_a_circle_apart_not_nan() {
        let a = GeoPoint::new(10.0, 20.0);
        let b = GeoPoint::new(-10.0, -160.0);
        assert!((central_angle_rad(a, b) - std::f64::consts::PI).abs() < 1e-6);
    }
}
