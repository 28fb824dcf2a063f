//! # skyglow-core
//!
//! Garstang's model of the night sky lit by city lights (artificial skyglow), as specified in the
//! project's model specification: flat and curved Earth, extinction, double scattering, point and
//! disk cities, in physical units. It is the ground truth of the project: pure Rust, f64.
//!
//! ```
//! use skyglow_core::{Direction, Method, Scene, Sky};
//!
//! // The built-in default scene: the paper's three point cities, standard atmosphere.
//! let scene = Scene::default();
//! let sky = Sky::prepare(&scene, &skyglow_core::RenderPlan::for_scene(&scene));
//! let zenith = sky.eval(Direction::from_degrees(0.0, 0.0), &Method::from_name("reference").unwrap());
//! assert!(zenith.luminance_cd_m2 > 0.0);
//! println!("zenith: {:.3e} cd/m2 from {} integrand evaluations", zenith.luminance_cd_m2, zenith.evaluations);
//! ```

pub mod aggregate;
pub mod atmosphere;
pub mod camera;
pub mod cities_file;
pub mod colour;
pub mod colour_tables;
pub mod compare;
pub mod dataset;
pub mod disk;
pub mod edit;
pub mod emission;
pub mod error;
pub mod extinction;
pub mod geo;
pub mod geometry;
pub mod indicators;
pub mod integrand;
pub mod kernel;
pub mod kernel_cache;
pub mod methods;
pub mod natural;
pub mod output;
pub mod plan;
pub mod prepared;
pub mod quadrature;
pub mod render;
pub mod report;
pub mod scene;
pub mod sites;
pub mod sky;
pub mod spectrum;
pub mod tables;
pub mod units;

pub use atmosphere::{AerosolPhase, Atmosphere, KReference};
pub use camera::{Camera, Frame};
pub use error::{OutputError, Problem, SceneError};
pub use methods::Method;
pub use plan::RenderPlan;
pub use render::{
    Cancel, CpuRenderer, Image, PreparedRenderer, Progress, RenderError, Rendered, render,
};
pub use scene::{City, EffectSetting, Scene};
pub use sky::{Direction, Evaluation, Sky};
