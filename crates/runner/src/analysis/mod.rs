//! Statistics over the rows of a dataset: one-pass mergeable moments, the
//! deterministic block bootstrap, the per-level shot statistics, the
//! per-sequence trial statistics with their linear theory, and the summary
//! tables written from them.

pub(crate) mod bootstrap;
pub(crate) mod goal_stats;
pub(crate) mod goal_tables;
pub(crate) mod groups;
pub(crate) mod level;
pub(crate) mod level_sums;
pub(crate) mod linear_theory;
pub(crate) mod moments;
pub(crate) mod reduce;
pub(crate) mod sample_mean;
pub(crate) mod series;
pub(crate) mod summary;
pub(crate) mod table;
pub(crate) mod trial_summary;
pub(crate) mod trial_tables;

pub use bootstrap::REPLICATES;
pub use goal_stats::{ellipse, ComponentStats, GoalSummary, CHI2_2_95};
pub use level::{dvz, dvz_of, LevelAccumulator, LevelSummary};
pub use moments::Moments;
pub use reduce::{reduce, Accumulator, Blocked, UnitStats};
pub use summary::{summarize, summarize_dataset, write_dataset_summary, Summary};
pub use trial_summary::{summarize_trials, CoordinateStats, Stat, TrialSummary};
