//! One module per subcommand; each turns parsed arguments into output text.

pub mod gem;
pub mod model_args;
pub mod report;
pub mod run;
pub mod schema;
pub mod shot;
pub mod slurm;
pub mod solve;
pub mod status;
pub mod summarize;
pub mod trajectory;
pub mod verify;
