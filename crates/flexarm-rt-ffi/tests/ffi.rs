//! The integration tests of flexarm-rt-ffi: the C functions called as C calls them, and the
//! committed header against cbindgen's output.

#[path = "ffi/abi.rs"]
mod abi;
#[path = "ffi/guard.rs"]
mod guard;
#[path = "ffi/header.rs"]
mod header;
