//! The controller's allocation guard: the one implementation lives in `armloop_rt::alloc_guard`
//! (shared with the plant binary); this module only re-exports it under its old path.

pub use armloop_rt::alloc_guard::*;
