//! `airgem schema`: print the manifest's JSON Schema (generated from the
//! manifest's input types, [`crate::experiment::schema`]), or write it to
//! a file. What it prints is byte for byte `docs/manifest.schema.json`.

use crate::cli::error::CliError;
use crate::experiment::schema::manifest_schema_text;
use clap::Args;
use std::path::PathBuf;

/// `airgem schema` arguments.
#[derive(Args, Debug)]
pub struct SchemaArgs {
    /// Write the schema to FILE instead of standard output (e.g.
    /// docs/manifest.schema.json).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The `airgem schema` command.
pub fn run(a: &SchemaArgs) -> Result<String, CliError> {
    let text = manifest_schema_text();
    match &a.out {
        None => Ok(text),
        Some(path) => {
            std::fs::write(path, &text)
                .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", path.display())))?;
            Ok(format!(
                "{}: the manifest schema ({} bytes)\n",
                path.display(),
                text.len()
            ))
        }
    }
}
