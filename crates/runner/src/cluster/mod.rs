//! Runs on a cluster: where a run stands, per level and per shard
//! ([`status`]), and Slurm job arrays of its shards ([`slurm`]).

pub(crate) mod slurm;
pub(crate) mod status;

pub use status::{status, Status};
