pub mod ffi;
pub mod sumo;
