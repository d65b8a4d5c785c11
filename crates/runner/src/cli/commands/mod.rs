//! One module per subcommand; each turns parsed arguments into output text.

pub(crate) mod compare;
pub(crate) mod eval;
pub(crate) mod eval_csv;
pub(crate) mod eval_parquet;
pub(crate) mod eval_parquet_out;
pub(crate) mod eval_table;
pub(crate) mod gem;
pub(crate) mod gem_plane;
pub(crate) mod model_args;
pub(crate) mod report;
pub(crate) mod run;
pub(crate) mod schema;
pub(crate) mod shot;
pub(crate) mod shot_driven;
pub(crate) mod slurm;
pub(crate) mod solve;
pub(crate) mod status;
pub(crate) mod summarize;
pub(crate) mod trajectory;
pub(crate) mod verify;
