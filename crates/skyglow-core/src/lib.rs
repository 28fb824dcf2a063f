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

// The layers, lowest first: each imports only the layers above it in this list (and the model
// crate); ARCHITECTURE.md draws them and the `layers` test holds the code to it.
pub mod error;
pub mod fast;
pub mod load;
pub mod plan;
pub mod planner;
pub mod products;
pub mod render;
pub mod scene;
pub mod sky;
pub mod world;

pub use error::{OutputError, Problem, SceneError};
pub use plan::RenderPlan;
pub use render::camera::{Camera, Frame};
pub use render::{
    Cancel, CpuRenderer, Image, PreparedRenderer, Progress, RenderError, Rendered, render,
};
pub use scene::{City, EffectSetting, Scene};
pub use sky::{Direction, Evaluation, Sky};
pub use skyglow_model as model;
pub use skyglow_model::atmosphere::{AerosolPhase, Atmosphere, KReference};
pub use skyglow_model::methods::Method;
