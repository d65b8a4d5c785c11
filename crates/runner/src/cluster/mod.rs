//! Where a run stands, per level and per shard ([`status`]), for `airgem
//! status` and `airgem slurm --resubmit`.

pub mod status;
