//! # skyglow-core
//!
//! Garstang's model of the night sky lit by city lights (artificial skyglow), as specified in the
//! project's model specification: flat and curved Earth, extinction, double scattering, point and
//! disk cities, in physical units. It is the ground truth of the project: pure Rust, f64.
//!
//! A render is a [`RenderJob`]: the scene, the method, the camera and the image's size. It plans
//! what the scene needs simulated, prepares the sky and renders it on a [`RenderBackend`] (the
//! CPU's [`Cpu`] here; `skyglow-gpu` adds the GPU).
//!
//! ```
//! use skyglow_core::{Camera, Method, RenderJob, Scene};
//!
//! // The paper's three cities in a 32 x 32 all-sky image, with the fast method at 1 %.
//! let scene = Scene::default();
//! let fast = Method::from_name("fast").expect("a method");
//! let job = RenderJob::new(scene.clone(), fast, Camera::AllSky, 32, 32);
//! let done = job.render_on_cpu();
//!
//! // A pixel near the zenith against the reference integrator in its direction.
//! let reference = Method::from_name("reference").expect("a method");
//! let truth = RenderJob::new(scene, reference.clone(), Camera::AllSky, 32, 32).sky();
//! let direction = job.frame.direction(16, 16).expect("in the sky");
//! let exact = truth.eval(direction, &reference).luminance_cd_m2;
//! let pixel = done.rendered.image.get(16, 16) as f64;
//! assert!((pixel - exact).abs() <= 0.01 * exact, "{pixel} cd/m2 against {exact}");
//! println!("zenith: {pixel:.3e} cd/m2, {} on {}", done.rendered.evaluations, done.placement.describe());
//! ```

// The layers, lowest first: each imports only the layers above it in this list (and the model
// crate); ARCHITECTURE.md draws them and the `layers` test holds the code to it.
pub mod error;
pub mod fast;
pub mod files;
pub mod job;
pub mod load;
pub mod plan;
pub mod planner;
pub mod products;
pub mod render;
pub mod scene;
pub mod sky;
pub mod world;

pub use error::{OutputError, Problem, SceneError};
pub use job::{Cpu, RenderBackend, RenderJob};
pub use plan::RenderPlan;
pub use render::camera::{Camera, Frame};
pub use render::{Cancel, CpuRenderer, Image, PreparedRenderer, Progress, RenderError, Rendered};
pub use scene::{City, EffectSetting, Scene};
pub use sky::{Direction, Evaluation, Sky};
pub use skyglow_model as model;
pub use skyglow_model::atmosphere::{AerosolPhase, Atmosphere, KReference};
pub use skyglow_model::methods::Method;
