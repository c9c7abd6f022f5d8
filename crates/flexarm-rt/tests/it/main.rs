//! The integration tests of flexarm-rt, one module per topic. The binary links
//! `allocation-counter`, which installs a counting global allocator (per thread) used by
//! `alloc_free`.

mod alloc_free;
mod command;
mod controller;
mod discrete;
mod plant;
mod props;
mod signal;
mod watchdog;
