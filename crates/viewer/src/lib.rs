//! skyglow-viewer: an egui desktop app to edit cities and look around the sky lit by them, live.
//!
//! The state ([`state`]) is apart from the drawing ([`app`]) so that it can be tested without a
//! window; renders run on a worker thread ([`worker`]) through a [`backend::Backend`]: the CPU
//! one, or (built with `--features gpu`) the GPU renderer of `skyglow-gpu` on eframe's own wgpu
//! device, where skyglow-gpu's backend policy picks it.

pub mod app;
pub mod backend;
pub mod display;
pub mod fonts;
pub mod labels;
pub mod map;
pub mod panels;
pub mod report;
pub mod rim;
pub mod screenshot;
pub mod site;
pub mod state;
pub mod view;
pub mod worker;
