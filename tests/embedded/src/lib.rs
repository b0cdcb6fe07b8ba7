//! Generated robodyn code in a `#![no_std]` crate: the build fails if the generated code needs
//! `std` or the runtime crate. The integration tests check the numbers.
#![no_std]
#![allow(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/robodyn/planar_2r_elastic.rs"));
include!(concat!(env!("OUT_DIR"), "/robodyn/planar_4r.rs"));
include!(concat!(env!("OUT_DIR"), "/robodyn/floating_2r_elastic.rs"));
