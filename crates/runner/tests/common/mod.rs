//! The fixture shared by the runner's integration tests, by concern:
//!
//! * [`binary`]: running the `airgem` binary (`airgem`, `run`, `run_ok`,
//!   `spawn`, `assert_ok`, `text`);
//! * [`manifests`]: writing manifests, the shipped ones, preparing them;
//! * [`files`]: what a folder holds (walkers that follow links or list
//!   them, with or without the leases), temporary files, fresh folders,
//!   the byte-for-byte comparison of two folders;
//! * [`dataset`]: a results folder's parts and digests, counted cheaply
//!   or read through the verifying reader, and the report's files;
//! * [`rng`]: a seeded random stream for the tests' own choices.
//!
//! Every helper is defined here once; a test file keeps only what is its
//! own (its manifests, its checks).

#![allow(dead_code)] // each test crate uses its own subset
#![allow(unused_imports)]

pub mod binary;
pub mod dataset;
pub mod files;
pub mod manifests;
pub mod rng;

pub use binary::*;
pub use dataset::*;
pub use files::*;
pub use manifests::*;
pub use rng::*;
