//! Picking a site: a built-in observatory by name, or a latitude and longitude, with a radius;
//! the dataset's cities within it become the scene, through the same core function as the
//! command line's `--site` ([`skyglow_core::world::sites::site_scene_reporting`]). Reading the dataset
//! takes 0.1 s of CPU and longer on a busy machine, so it runs on a thread of its own and reports
//! how far it is.

use skyglow_core::Scene;
use skyglow_core::world::cities_file::RadiusLaw;
use skyglow_core::world::sites::{
    DEFAULT_SITE_RADIUS_KM, SITES, SitePosition, SiteScene, check_site_radius, parse_site,
    site_scene_reporting,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

/// How the site is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SiteChoice {
    /// One of the built-in observatories ([`SITES`]).
    Named,
    /// A latitude, longitude and altitude.
    Position,
}

/// What the site picker's fields hold.
#[derive(Debug, Clone, PartialEq)]
pub struct SitePicker {
    /// Named or by position.
    pub choice: SiteChoice,
    /// The built-in site chosen (an index into [`SITES`]).
    pub site_index: usize,
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Altitude above sea level, km.
    pub altitude_km: f64,
    /// The radius within which the dataset's cities are taken, km.
    pub radius_km: f64,
}

impl Default for SitePicker {
    fn default() -> Self {
        let kitt_peak = &SITES[0];
        SitePicker {
            choice: SiteChoice::Named,
            site_index: 0,
            latitude_deg: kitt_peak.latitude_deg,
            longitude_deg: kitt_peak.longitude_deg,
            altitude_km: kitt_peak.altitude_km,
            radius_km: DEFAULT_SITE_RADIUS_KM,
        }
    }
}

impl SitePicker {
    /// The site the fields describe, checked as `--site` checks it.
    pub fn position(&self) -> Result<SitePosition, String> {
        match self.choice {
            SiteChoice::Named => {
                let site = SITES
                    .get(self.site_index)
                    .ok_or_else(|| format!("there is no built-in site {}", self.site_index))?;
                parse_site(site.name)
            }
            SiteChoice::Position => parse_site(&format!(
                "{},{},{}",
                self.latitude_deg, self.longitude_deg, self.altitude_km
            )),
        }
    }

    /// The radius, checked as `--radius-km` is.
    pub fn radius(&self) -> Result<f64, String> {
        check_site_radius(self.radius_km).map_or(Ok(self.radius_km), Err)
    }
}

/// A site's scene being read on another thread.
pub struct SiteLoad {
    /// The site.
    pub site: SitePosition,
    /// The radius, km.
    pub radius_km: f64,
    /// The fraction of the dataset read, ×1e6.
    progress: Arc<AtomicU32>,
    result: Receiver<Result<SiteScene, String>>,
    started: Instant,
}

/// Where a load stands.
pub enum LoadStatus {
    /// Still reading: the fraction read (0 to 1) and the time so far.
    Running(f64, Duration),
    /// Done.
    Done(Result<SiteScene, String>),
}

impl SiteLoad {
    /// Start reading the scene at `site` (every dataset city within `radius_km`, with `base`'s
    /// atmosphere, emission, effects and render settings) on a thread of its own.
    pub fn start(site: SitePosition, radius_km: f64, base: &Scene) -> Result<SiteLoad, String> {
        let progress = Arc::new(AtomicU32::new(0));
        let (tx, rx) = channel();
        let (p, at, base) = (progress.clone(), site.clone(), base.clone());
        std::thread::Builder::new()
            .name("skyglow-site".into())
            .spawn(move || {
                let report = |f: f64| p.store((f.clamp(0.0, 1.0) * 1e6) as u32, Ordering::Relaxed);
                let _ = tx.send(load(&at, radius_km, &base, &report));
            })
            .map_err(|e| format!("cannot start the thread that reads the cities: {e}"))?;
        Ok(SiteLoad {
            site,
            radius_km,
            progress,
            result: rx,
            started: Instant::now(),
        })
    }

    /// The fraction of the dataset read (0 to 1) and the time so far.
    pub fn progress(&self) -> (f64, Duration) {
        (
            f64::from(self.progress.load(Ordering::Relaxed)) / 1e6,
            self.started.elapsed(),
        )
    }

    /// Where it stands (the result once, then it reads as failed).
    pub fn poll(&self) -> LoadStatus {
        match self.result.try_recv() {
            Ok(result) => LoadStatus::Done(result),
            Err(TryRecvError::Empty) => {
                let (fraction, elapsed) = self.progress();
                LoadStatus::Running(fraction, elapsed)
            }
            Err(TryRecvError::Disconnected) => LoadStatus::Done(Err(
                "the thread reading the cities stopped without finishing".into(),
            )),
        }
    }

    /// Wait for the result (tests, and a screenshot run that starts at a site).
    pub fn wait(self) -> Result<SiteScene, String> {
        self.result
            .recv()
            .unwrap_or_else(|_| Err("the thread reading the cities stopped".into()))
    }
}

/// The scene at `site` as `--site` makes it, with the dataset's default urban density.
pub fn load(
    site: &SitePosition,
    radius_km: f64,
    base: &Scene,
    progress: &dyn Fn(f64),
) -> Result<SiteScene, String> {
    site_scene_reporting(site, radius_km, RadiusLaw::default(), base, progress)
        .map_err(|e| e.to_string())
}
