//! The conversion of latitude and longitude to the model's ground distance and bearing
//! (docs/geography.md): against a published worked example on the sphere, and against the WGS84
//! ellipsoid's geodesics (Karney's algorithm, geographiclib-rs) from 50 to 11,000 km.

use geographiclib_rs::{Geodesic, InverseGeodesic};
use skyglow_core::Scene;
use skyglow_core::scene::{City, CityOutput, CityPosition, Observer};
use skyglow_model::geo::{GeoPoint, central_angle_rad, great_circle_km, initial_bearing_rad};

const EARTH_RADIUS_KM: f64 = 6371.0;

fn dms(deg: f64, min: f64) -> f64 {
    deg.signum() * (deg.abs() + min / 60.0)
}

/// Well-known places (WGS84 degrees).
const PLACES: &[(&str, f64, f64)] = &[
    ("Kitt Peak", 31.963333, -111.6),
    ("Tucson", 32.22174, -110.92648),
    ("Phoenix", 33.44838, -112.07404),
    ("London", 51.50853, -0.12574),
    ("Paris", 48.85341, 2.3488),
    ("New York", 40.71427, -74.00597),
    ("Sydney", -33.86785, 151.20732),
    ("Santiago", -33.45694, -70.64827),
    ("Cerro Paranal", -24.627439, -70.404987),
    ("Reykjavik", 64.13548, -21.89541),
    ("Quito", -0.22985, -78.52495),
];

fn place(name: &str) -> GeoPoint {
    let (_, lat, lon) = PLACES
        .iter()
        .find(|(n, _, _)| *n == name)
        .copied()
        .unwrap_or(("", f64::NAN, f64::NAN));
    GeoPoint::new(lat, lon)
}

#[test]
fn lax_to_jfk_matches_the_aviation_formulary_worked_example() {
    // Ed Williams, "Aviation Formulary" (edwilliams.org/avform147.htm), worked example: LAX
    // (33°57' N, 118°24' W) to JFK (40°38' N, 73°47' W) is d = 0.623585 rad (2144 nm) with an
    // initial true course of 1.150035 rad (66°). Given there to 6 decimals.
    let lax = GeoPoint::new(dms(33.0, 57.0), dms(-118.0, 24.0));
    let jfk = GeoPoint::new(dms(40.0, 38.0), dms(-73.0, 47.0));
    assert!((central_angle_rad(lax, jfk) - 0.623585).abs() < 1e-6);
    assert!((initial_bearing_rad(lax, jfk) - 1.150035).abs() < 1e-6);
    let nautical_miles = central_angle_rad(lax, jfk).to_degrees() * 60.0;
    assert!((nautical_miles - 2144.0).abs() < 0.5);
}

#[test]
fn a_quarter_of_the_equator_is_the_arc_not_the_chord() {
    // At long range the model needs the ground (arc) distance: the chord would be 10 % short here.
    let d = great_circle_km(
        GeoPoint::new(0.0, 0.0),
        GeoPoint::new(0.0, 90.0),
        EARTH_RADIUS_KM,
    );
    assert!((d - EARTH_RADIUS_KM * std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    let b = initial_bearing_rad(GeoPoint::new(0.0, 0.0), GeoPoint::new(0.0, 90.0));
    assert!((b.to_degrees() - 90.0).abs() < 1e-9);
}

#[test]
fn bearings_point_to_the_compass_directions() {
    let here = GeoPoint::new(10.0, 20.0);
    for (there, azimuth_deg) in [
        (GeoPoint::new(11.0, 20.0), 0.0),
        (GeoPoint::new(9.0, 20.0), 180.0),
        (GeoPoint::new(10.0, 20.01), 90.0),
        (GeoPoint::new(10.0, 19.99), 270.0),
    ] {
        let got = initial_bearing_rad(here, there).to_degrees();
        let err = (got - azimuth_deg + 540.0).rem_euclid(360.0) - 180.0;
        assert!(err.abs() < 0.01, "{azimuth_deg}: got {got}");
    }
}

/// How far the sphere of 6371 km may be from the WGS84 ellipsoid. Distance: the ellipsoid's
/// meridian radius of curvature runs from 6335 km (equator) to 6400 km (poles), so a sphere of
/// the mean radius is off by up to about 0.56 %. Bearing: the geodesic's azimuth differs from the
/// great circle's by up to about 0.2° at mid-latitudes.
const MAX_DISTANCE_ERROR: f64 = 0.006;
const MAX_BEARING_ERROR_DEG: f64 = 0.25;

#[test]
fn the_sphere_is_within_0_6_percent_of_the_wgs84_geodesic_from_50_to_11000_km() {
    let wgs84 = Geodesic::wgs84();
    let pairs = [
        ("Kitt Peak", "Tucson"),
        ("Kitt Peak", "Phoenix"),
        ("London", "Paris"),
        ("London", "New York"),
        ("Reykjavik", "London"),
        ("Cerro Paranal", "Santiago"),
        ("Quito", "Santiago"),
        ("Sydney", "Santiago"),
    ];
    let mut longest = 0.0_f64;
    for (a, b) in pairs {
        let (p, q) = (place(a), place(b));
        let (s12_m, azi1_deg, _azi2, _a12): (f64, f64, f64, f64) = wgs84.inverse(
            p.latitude_deg,
            p.longitude_deg,
            q.latitude_deg,
            q.longitude_deg,
        );
        let ours = great_circle_km(p, q, EARTH_RADIUS_KM);
        let ellipsoid = s12_m / 1000.0;
        let rel = (ours - ellipsoid).abs() / ellipsoid;
        assert!(
            rel < MAX_DISTANCE_ERROR,
            "{a} to {b}: {ours:.1} km on the sphere, {ellipsoid:.1} km on WGS84 ({:.3} %)",
            rel * 100.0
        );
        let ours_deg = initial_bearing_rad(p, q).to_degrees();
        let err = (ours_deg - azi1_deg + 540.0).rem_euclid(360.0) - 180.0;
        assert!(
            err.abs() < MAX_BEARING_ERROR_DEG,
            "{a} to {b}: bearing {ours_deg:.3}° on the sphere, {azi1_deg:.3}° on WGS84"
        );
        println!(
            "{a} to {b}: {ellipsoid:.1} km on WGS84, sphere {:+.3} %, bearing {err:+.3}°",
            (ours - ellipsoid) / ellipsoid * 100.0
        );
        longest = longest.max(ellipsoid);
    }
    assert!(longest > 10_000.0, "the table must reach long distances");
}

#[test]
fn the_comparison_sees_a_one_percent_error() {
    // Negative test of the comparator above: a sphere 1 % too large fails it.
    let wgs84 = Geodesic::wgs84();
    let (p, q) = (place("London"), place("New York"));
    let s12_m: f64 = wgs84.inverse(
        p.latitude_deg,
        p.longitude_deg,
        q.latitude_deg,
        q.longitude_deg,
    );
    let wrong = great_circle_km(p, q, EARTH_RADIUS_KM * 1.01);
    assert!((wrong - s12_m / 1000.0).abs() / (s12_m / 1000.0) > MAX_DISTANCE_ERROR);
}

#[test]
fn a_scene_places_a_city_given_by_latitude_and_longitude_by_great_circle() {
    let (kp, tucson) = (place("Kitt Peak"), place("Tucson"));
    let scene = Scene {
        observer: Observer {
            altitude_km: 2.12,
            latitude_deg: Some(kp.latitude_deg),
            longitude_deg: Some(kp.longitude_deg),
        },
        cities: vec![City {
            position: CityPosition::Geographic {
                latitude_deg: tucson.latitude_deg,
                longitude_deg: tucson.longitude_deg,
            },
            output: CityOutput::Population {
                population: 531_641.0,
            },
            ..City::point("Tucson", 0.0, 0.0, 1.0)
        }],
        ..Scene::default()
    };
    let b = scene.bearing(&scene.cities[0]);
    assert!((b.distance_km - great_circle_km(kp, tucson, EARTH_RADIUS_KM)).abs() < 1e-9);
    // Tucson is about 70 km east-north-east of Kitt Peak.
    assert!((65.0..75.0).contains(&b.distance_km), "{}", b.distance_km);
    assert!((60.0..75.0).contains(&b.azimuth_rad.to_degrees()));
    assert!(scene.validate().is_ok());
}
