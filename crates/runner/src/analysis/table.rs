//! A summary table: named columns computed from the finished summary rows
//! of an analysis (one row per partition), and its one encoding as
//! `summary.parquet`. Every analysis declares its columns with
//! [`Columns`]; nothing else writes a summary table.
//!
//! Conventions every table follows: a statistic with an interval is
//! followed by `<name>_lo` and `<name>_hi` ([`Columns::with_interval`]), and
//! the rows' failure counts are one u64 column per failure class, in
//! [`Status::FAILURES`] order ([`Columns::failures`]).

use crate::analysis::level::Interval;
use crate::store::parquet_file::{encode, Values};
use crate::store::parts_digest::PARTS_DIGEST_KEY;
use airgem_core::status::Status;

/// A value of type `V` read off a summary row of type `T`.
type Get<T, V> = Box<dyn Fn(&T) -> V>;

/// How one column is read off a summary row.
enum Getter<T> {
    U32(Get<T, u32>),
    U64(Get<T, u64>),
    F64(Get<T, f64>),
    OptionalF64(Get<T, Option<f64>>),
    Utf8(Get<T, String>),
}

/// The columns of a summary table over rows of type `T`, in file order.
pub struct Columns<T> {
    columns: Vec<(String, Getter<T>)>,
}

impl<T> Default for Columns<T> {
    fn default() -> Self {
        Columns {
            columns: Vec::new(),
        }
    }
}

impl<T: 'static> Columns<T> {
    /// No columns yet.
    pub fn new() -> Columns<T> {
        Columns::default()
    }

    /// A u32 column.
    pub fn u32(&mut self, name: &str, f: impl Fn(&T) -> u32 + 'static) -> &mut Self {
        self.columns.push((name.into(), Getter::U32(Box::new(f))));
        self
    }

    /// A u64 column.
    pub fn u64(&mut self, name: &str, f: impl Fn(&T) -> u64 + 'static) -> &mut Self {
        self.columns.push((name.into(), Getter::U64(Box::new(f))));
        self
    }

    /// A float column that is never null.
    pub fn f64(&mut self, name: &str, f: impl Fn(&T) -> f64 + 'static) -> &mut Self {
        self.columns.push((name.into(), Getter::F64(Box::new(f))));
        self
    }

    /// A nullable float column.
    pub fn opt(&mut self, name: &str, f: impl Fn(&T) -> Option<f64> + 'static) -> &mut Self {
        self.columns
            .push((name.into(), Getter::OptionalF64(Box::new(f))));
        self
    }

    /// A string column.
    pub fn utf8(&mut self, name: &str, f: impl Fn(&T) -> String + 'static) -> &mut Self {
        self.columns.push((name.into(), Getter::Utf8(Box::new(f))));
        self
    }

    /// A nullable float `name` and its 95% interval, `name_lo`, `name_hi`.
    pub fn with_interval(
        &mut self,
        name: &str,
        f: impl Fn(&T) -> Option<f64> + 'static,
        ci: impl Fn(&T) -> Interval + Copy + 'static,
    ) -> &mut Self {
        self.opt(name, f);
        self.opt(&format!("{name}_lo"), move |t| ci(t).map(|c| c.0));
        self.opt(&format!("{name}_hi"), move |t| ci(t).map(|c| c.1))
    }

    /// One count per failure class, named by its status.
    pub fn failures(&mut self, f: impl Fn(&T) -> [u64; 4] + Copy + 'static) -> &mut Self {
        for (j, s) in Status::FAILURES.iter().enumerate() {
            self.u64(s.as_str(), move |t| f(t)[j]);
        }
        self
    }

    /// The bytes of `summary.parquet` for `rows`, written by `engine`,
    /// recording `parts_digest` under the footer key [`PARTS_DIGEST_KEY`]
    /// (see [`parquet_file`](crate::store::parquet_file) for the encoding).
    pub fn encode(&self, rows: &[T], engine: &str, parts_digest: &str) -> std::io::Result<Vec<u8>> {
        enum Cells {
            U32(Vec<u32>),
            U64(Vec<u64>),
            F64(Vec<f64>),
            OptionalF64(Vec<Option<f64>>),
            Utf8(Vec<String>),
        }
        let cells: Vec<Cells> = self
            .columns
            .iter()
            .map(|(_, g)| match g {
                Getter::U32(f) => Cells::U32(rows.iter().map(f).collect()),
                Getter::U64(f) => Cells::U64(rows.iter().map(f).collect()),
                Getter::F64(f) => Cells::F64(rows.iter().map(f).collect()),
                Getter::OptionalF64(f) => Cells::OptionalF64(rows.iter().map(f).collect()),
                Getter::Utf8(f) => Cells::Utf8(rows.iter().map(f).collect()),
            })
            .collect();
        let strings: Vec<Vec<&str>> = cells
            .iter()
            .map(|c| match c {
                Cells::Utf8(v) => v.iter().map(String::as_str).collect(),
                _ => Vec::new(),
            })
            .collect();
        let columns: Vec<(&str, Values<'_>)> = self
            .columns
            .iter()
            .zip(cells.iter().zip(&strings))
            .map(|((name, _), (c, s))| {
                let v = match c {
                    Cells::U32(v) => Values::U32(v),
                    Cells::U64(v) => Values::U64(v),
                    Cells::F64(v) => Values::F64(v),
                    Cells::OptionalF64(v) => Values::OptionalF64(v),
                    Cells::Utf8(_) => Values::Utf8(s),
                };
                (name.as_str(), v)
            })
            .collect();
        encode(
            &columns,
            engine,
            vec![(PARTS_DIGEST_KEY.to_string(), parts_digest.to_string())],
        )
        .map_err(std::io::Error::other)
    }
}
