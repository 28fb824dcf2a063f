//! # skyglow-model
//!
//! Garstang's model of the night sky lit by city lights (artificial skyglow), as the project's
//! [model description](https://example.invalid/skyglow/docs/model.md) (`docs/model.md`) states it:
//! the atmosphere's scattering and extinction, a city's emission, the geometry of a line of sight
//! over a flat or curved Earth, the integrand along it, the quadratures and the line-of-sight
//! integrators (`reference`, `paper`, `uniform`, `fast`), disk cities and lamp spectra. f64
//! throughout; no scene, no files, no cache.
//!
//! ```
//! use skyglow_model::atmosphere::rayleigh_phase;
//!
//! // Rayleigh scattering's phase function integrates to 1 over the sphere: 2π ∫ P(μ) dμ, μ = cos ω.
//! let n = 2000;
//! let dmu = 2.0 / n as f64;
//! let integral: f64 = (0..n)
//!     .map(|i| rayleigh_phase(-1.0 + (i as f64 + 0.5) * dmu) * dmu)
//!     .sum::<f64>()
//!     * std::f64::consts::TAU;
//! assert!((integral - 1.0).abs() < 1e-6);
//! ```

pub mod atmosphere;
pub mod direction;
pub mod disk;
pub mod emission;
pub mod extinction;
pub mod geo;
pub mod geometry;
pub mod integrand;
pub mod methods;
pub mod quadrature;
pub mod spectrum;
pub mod units;

pub use atmosphere::{AerosolPhase, Atmosphere, KReference};
pub use direction::{Direction, wrap_angle};
pub use methods::Method;

/// A fingerprint of the model's source: a cache of results computed with this model (the kernel
/// cache) is keyed by it, so that a change to any equation invalidates what was computed before.
pub const SOURCE: &[&str] = &[
    include_str!("atmosphere.rs"),
    include_str!("direction.rs"),
    include_str!("disk.rs"),
    include_str!("emission.rs"),
    include_str!("extinction.rs"),
    include_str!("geometry.rs"),
    include_str!("integrand.rs"),
    include_str!("quadrature.rs"),
    include_str!("methods/mod.rs"),
    include_str!("methods/fast.rs"),
];
