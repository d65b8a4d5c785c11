//! Runs on a cluster: where a run stands, per level and per shard
//! ([`status`]), and Slurm job arrays of its shards ([`slurm`]).

pub mod slurm;
pub mod status;
