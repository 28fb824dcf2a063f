//! The CPU f32 twin of the WGSL: every shader function, under the same name, with the same f32
//! formulation, so that the shaders can be tested against it stage by stage and it can be tested
//! against the core's f64 (the ground truth) on the CPU, without a GPU.
//!
//! Each function names its core twin. Where the WGSL cannot do what the core does (no `expm1`, no
//! infinity, no recursion), the formulation here is the WGSL's, not the core's:
//! * [`one_minus_exp_ratio`] is a Taylor series near 0 instead of `expm1`;
//! * infinite ends are [`UNBOUNDED_KM`](crate::layout::UNBOUNDED_KM) plus a flag, infinite bounds
//!   [`HUGE_BOUND`](crate::layout::HUGE_BOUND);
//! * the paper sampler's recursion is an explicit stack with the same samples in the same order;
//! * sums are compensated (Kahan), so that thousands of f32 terms stay accurate;
//! * `sinh`, `cosh`, `asinh` are written out so that they never overflow and stay accurate near 0.
//!
//! One file per WGSL file, named after it (`common.rs` twins `shaders/common.wgsl`, and so on for
//! `geometry`, `extinction`, `atmosphere`, `integrand`, `methods`, `sky`, `render` and
//! `fast_tables`); every item is re-exported here, so that its path is `twin::name` whatever its
//! file. `layout.wgsl`'s twins are the structs of [`crate::layout`], `leaf.wgsl`'s
//! [`crate::harness::twin_leaf`].

mod atmosphere;
mod common;
mod extinction;
mod fast_tables;
mod geometry;
mod integrand;
mod methods;
mod render;
mod sky;

pub use atmosphere::*;
pub use common::*;
pub use extinction::*;
pub use fast_tables::*;
pub use geometry::*;
pub use integrand::*;
pub use methods::*;
pub use render::*;
pub use sky::*;
