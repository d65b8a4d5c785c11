//! `airgem schema`: print the manifest's JSON Schema (generated from the
//! manifest's input types, [`crate::experiment::schema`]), or write it to
//! a file. What it prints is byte for byte `docs/manifest.schema.json`.

use crate::cli::error::CliError;
use crate::experiment::schema::manifest_schema_text;
use clap::Args;
use std::path::{Path, PathBuf};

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
            // Whole or not at all (a temporary file renamed into place), as
            // every file airgem writes.
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            let name = path.file_name().unwrap_or_default();
            crate::store::confined::write_atomic(dir, &dir.join(name), text.as_bytes())
                .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", path.display())))?;
            Ok(format!(
                "{}: the manifest schema ({} bytes)\n",
                path.display(),
                text.len()
            ))
        }
    }
}
