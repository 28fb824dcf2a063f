//! The `fast` method's precomputation: per-city tables over the sky, town fields (many towns of a
//! kind from one response kernel), the element kernels of disk cities, the kernel cache, and edits
//! of a prepared sky. Nothing here decides what a render simulates: that is the planner's.

pub mod cache;
pub mod edit;
pub mod field;
pub mod horizon;
pub mod interp;
pub mod kernel;
pub mod sky;
pub mod tables;
