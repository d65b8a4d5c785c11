//! The dataset's typed errors.

use crate::store::lock::LockError;
use crate::store::read::PartProblem;
use std::path::PathBuf;

/// Why a results folder cannot be created, resumed, read or summarized.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file or folder could not be read, written or listed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The path exists and is not a folder.
    #[error("{} exists and is not a folder", path.display())]
    NotAFolder {
        /// The path given.
        path: PathBuf,
    },
    /// The folder does not exist.
    #[error("{} does not exist", path.display())]
    NoSuchFolder {
        /// The path given.
        path: PathBuf,
    },
    /// The folder is not empty and holds no `manifest.json`.
    #[error("{} is not empty and holds no manifest.json: it is not an airgem results folder", path.display())]
    NotResults {
        /// The folder.
        path: PathBuf,
    },
    /// `manifest.json` is missing.
    #[error("{}: missing; not an airgem results folder (run `airgem run MANIFEST --out ...` first)", path.display())]
    MissingRecord {
        /// The path of the missing file.
        path: PathBuf,
    },
    /// `manifest.json` is not a valid experiment record.
    #[error("{}: {message}", path.display())]
    BadRecord {
        /// The record's path.
        path: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The folder holds an experiment this manifest neither equals nor
    /// extends.
    #[error("{} holds a different experiment ('{name}'); this manifest differs in {fields}: use another --out or remove it", path.display())]
    DifferentExperiment {
        /// The folder.
        path: PathBuf,
        /// The stored experiment's name.
        name: String,
        /// The fields that differ.
        fields: String,
    },
    /// The folder was written by another engine version.
    #[error("{} was written by {stored}, this is {this}: results would not be bit-identical; use another --out", path.display())]
    OtherEngine {
        /// The folder.
        path: PathBuf,
        /// The engine recorded in the folder.
        stored: String,
        /// This engine.
        this: &'static str,
    },
    /// This binary computes different derived quantities than the folder's.
    #[error("{}: this binary derives different quantities from the same manifest ({what}); the part files were computed with the stored ones, so resuming would mix them: use another --out", path.display())]
    DerivedDiffers {
        /// The folder.
        path: PathBuf,
        /// The first difference.
        what: String,
    },
    /// Growing the dataset would rename its partitions or parts.
    #[error("{}: growing it would rename what is on disk ({from} → {to}: names are padded to the widest index), which would orphan every existing part: run the grown manifest into a new --out (this folder is unchanged)", path.display())]
    Renames {
        /// The folder.
        path: PathBuf,
        /// The first name on disk.
        from: String,
        /// What it would become.
        to: String,
    },
    /// A part file is damaged or does not belong where it is.
    #[error("{}: {problem}", path.display())]
    BadPart {
        /// The part file.
        path: PathBuf,
        /// What is wrong with it.
        problem: PartProblem,
    },
    /// A file in `shots/` or `digests/` that the plan does not name.
    #[error("{}: not a file of this experiment (readers of shots/ would pick it up): move it out of the folder", path.display())]
    Stray {
        /// The file.
        path: PathBuf,
    },
    /// Something that is not a folder where the layout needs one, or a
    /// folder where airgem writes a temporary file.
    #[error("{}: {what} is in the way: move it out of the results folder", path.display())]
    InTheWay {
        /// The path.
        path: PathBuf,
        /// What is there (`a file`, `a folder`).
        what: &'static str,
    },
    /// A symbolic link inside the results folder, where airgem reads or
    /// writes: never followed.
    #[error("{}: a symbolic link inside the results folder: airgem never reads or writes through one (it could point outside the folder); remove it, or replace it with the real file or folder", path.display())]
    Symlink {
        /// The link.
        path: PathBuf,
    },
    /// The folder is locked by a live run.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// A run stopped on a signal; every part it wrote is complete.
    #[error("interrupted by {} after {done} of {total} files; rerun the same command to resume", crate::interrupt::signal_name(*signal))]
    Interrupted {
        /// The signal number.
        signal: i32,
        /// Part files of the run's share complete on disk.
        done: u64,
        /// Part files of the run's share.
        total: u64,
    },
    /// A command other than a run's computing phase stopped on a signal.
    #[error(transparent)]
    Stopped(#[from] crate::interrupt::Stopped),
}

impl DatasetError {
    /// The signal that stopped the command, if that is what this is.
    pub fn signal(&self) -> Option<i32> {
        match self {
            DatasetError::Interrupted { signal, .. } => Some(*signal),
            DatasetError::Stopped(s) => Some(s.signal),
            _ => None,
        }
    }

    /// Is this an error in what the user asked for (a wrong folder or a
    /// foreign one), as opposed to a failure of the environment or the data?
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            DatasetError::NotAFolder { .. }
                | DatasetError::NoSuchFolder { .. }
                | DatasetError::NotResults { .. }
                | DatasetError::MissingRecord { .. }
                | DatasetError::DifferentExperiment { .. }
                | DatasetError::OtherEngine { .. }
                | DatasetError::DerivedDiffers { .. }
                | DatasetError::Renames { .. }
        )
    }

    /// An I/O error at `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> DatasetError {
        let path = path.into();
        move |source| DatasetError::Io { path, source }
    }
}

/// Why the columns of a part are not rows of its schema and chunk.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RowsError {
    /// The file has fewer columns than the schema.
    #[error("too few columns")]
    TooFewColumns,
    /// A column is not of its field's kind.
    #[error("column {column} is not {expected}")]
    Kind {
        /// The column.
        column: String,
        /// The kind it should be.
        expected: &'static str,
    },
    /// A status that is neither `ok` nor a failure class.
    #[error("unknown status '{0}'")]
    UnknownStatus(String),
    /// A shot part's shot indices are not its chunk's.
    #[error("shot indices are not {start}..{end}")]
    ShotIndices {
        /// First shot of the chunk.
        start: u64,
        /// One past its last.
        end: u64,
    },
    /// A `disturbed` value that is neither 0 nor 1.
    #[error("disturbed column holds {0}, not 0 or 1")]
    Disturbed(u32),
    /// A shot part's noise column is not its level's multiplier.
    #[error("noise column is not the level's multiplier {0}")]
    Noise(f64),
    /// A trial part's (sequence, trial) indices are not its chunk's.
    #[error("(sequence, trial) indices are not sequences {start}..{end} of {trials} trials each")]
    TrialIndices {
        /// First sequence of the chunk.
        start: u64,
        /// One past its last.
        end: u64,
        /// Trials per sequence.
        trials: u64,
    },
}
