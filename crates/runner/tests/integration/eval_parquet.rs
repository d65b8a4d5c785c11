//! `airgem eval` on Parquet input: files written with the parquet crate as
//! pandas and polars write them (several row groups, float64, float32,
//! int64 and int32 columns, nullable columns, an index column) give the
//! rows the same values give from CSV; a truncated or corrupted file is a
//! one-line error, never a panic.

use parquet::basic::{Repetition, Type as PhysicalType};
use parquet::data_type::{DoubleType, FloatType, Int32Type, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::path::Path;
use std::sync::Arc;
use tempfile::TempDir;

use crate::common::{airgem, assert_ok, assert_one_line_error, s};

fn column(name: &str, t: PhysicalType, optional: bool) -> Arc<Type> {
    let rep = if optional {
        Repetition::OPTIONAL
    } else {
        Repetition::REQUIRED
    };
    Arc::new(
        Type::primitive_type_builder(name, t)
            .with_repetition(rep)
            .build()
            .unwrap(),
    )
}

/// One row group's values: the index (int64), kappa_o (optional float64),
/// kA (float32), c_a (int64), cO (int32).
struct Group {
    index: Vec<i64>,
    kappa_o: Vec<Option<f64>>,
    k_a: Vec<f32>,
    c_a: Vec<i64>,
    c_o: Vec<i32>,
}

/// A Parquet file of `groups`, one row group each, as pandas writes a
/// DataFrame with its index (`__index_level_0__`, last).
fn parquet_file(groups: &[Group]) -> Vec<u8> {
    let schema = Type::group_type_builder("schema")
        .with_fields(vec![
            column("kappa_o", PhysicalType::DOUBLE, true),
            column("kA", PhysicalType::FLOAT, false),
            column("c_a", PhysicalType::INT64, true),
            column("cO", PhysicalType::INT32, false),
            column("__index_level_0__", PhysicalType::INT64, true),
        ])
        .build()
        .unwrap();
    let mut buf = Vec::new();
    let props = Arc::new(WriterProperties::builder().build());
    let mut w = SerializedFileWriter::new(&mut buf, Arc::new(schema), props).unwrap();
    for g in groups {
        let mut rg = w.next_row_group().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        let present: Vec<f64> = g.kappa_o.iter().flatten().copied().collect();
        let defs: Vec<i16> = g.kappa_o.iter().map(|x| i16::from(x.is_some())).collect();
        col.typed::<DoubleType>()
            .write_batch(&present, Some(&defs), None)
            .unwrap();
        col.close().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<FloatType>()
            .write_batch(&g.k_a, None, None)
            .unwrap();
        col.close().unwrap();
        let ones = vec![1i16; g.index.len()];
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<Int64Type>()
            .write_batch(&g.c_a, Some(&ones), None)
            .unwrap();
        col.close().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<Int32Type>()
            .write_batch(&g.c_o, None, None)
            .unwrap();
        col.close().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<Int64Type>()
            .write_batch(&g.index, Some(&ones), None)
            .unwrap();
        col.close().unwrap();
        rg.close().unwrap();
    }
    w.close().unwrap();
    buf
}

fn groups() -> Vec<Group> {
    vec![
        Group {
            index: vec![0, 1],
            kappa_o: vec![Some(10.0), Some(10.5)],
            k_a: vec![10.0, 9.75],
            c_a: vec![5, 5],
            c_o: vec![5, 4],
        },
        Group {
            index: vec![2, 3, 4],
            kappa_o: vec![None, Some(11.25), Some(9.5)],
            k_a: vec![10.1, 10.0, 10.5],
            c_a: vec![5, 6, 5],
            c_o: vec![5, 5, 6],
        },
        Group {
            index: vec![5],
            kappa_o: vec![Some(10.0)],
            k_a: vec![10.25],
            c_a: vec![4],
            c_o: vec![5],
        },
    ]
}

/// The same rows as CSV, each value as the file holds it (float32 widened).
fn as_csv(groups: &[Group]) -> String {
    let mut out = String::from("kappa_o,kA,c_a,cO,__index_level_0__\n");
    for g in groups {
        for i in 0..g.index.len() {
            let k = g.kappa_o[i].map(|x| format!("{x:?}")).unwrap_or_default();
            out += &format!(
                "{k},{:?},{},{},{}\n",
                f64::from(g.k_a[i]),
                g.c_a[i],
                g.c_o[i],
                g.index[i]
            );
        }
    }
    out
}

fn eval(input: &Path, extra: &[&str]) -> String {
    let out = airgem(&[&["eval", "--in", s(input)], extra].concat());
    assert_ok(&out, "airgem eval")
}

#[test]
fn a_parquet_file_gives_the_rows_its_values_give_from_csv() {
    let d = TempDir::new().unwrap();
    let pq = d.path().join("q.parquet");
    std::fs::write(&pq, parquet_file(&groups())).unwrap();
    let csv = d.path().join("q.csv");
    std::fs::write(&csv, as_csv(&groups())).unwrap();
    let from_parquet = eval(&pq, &["--keep", "--jacobian"]);
    assert_eq!(from_parquet, eval(&csv, &["--keep", "--jacobian"]));
    let lines: Vec<&str> = from_parquet.lines().collect();
    assert_eq!(lines.len(), 7, "{from_parquet}");
    assert!(lines[0].starts_with("__index_level_0__,kappa_o,"));
    assert!(
        lines[3].starts_with("2,,"),
        "a null is invalid: {}",
        lines[3]
    );
    assert!(lines[3].contains(",invalid_input,"));
    assert!(lines[6].starts_with("5,10,"));
    // The float32 10.1 is the float64 it widens to.
    assert!(lines[3].contains(&format!(",{:?},", f64::from(10.1f32))));
    // Found by its bytes under another name; and without --keep the index
    // column is an unknown one.
    let other = d.path().join("q.data");
    std::fs::copy(&pq, &other).unwrap();
    assert_eq!(eval(&other, &["--keep", "--jacobian"]), from_parquet);
    assert_one_line_error(
        &airgem(&["eval", "--in", s(&pq)]),
        "unknown column '__index_level_0__'",
    );
}

#[test]
fn a_truncated_or_corrupted_parquet_file_is_a_one_line_error_never_a_panic() {
    let d = TempDir::new().unwrap();
    let bytes = parquet_file(&groups());
    let pq = d.path().join("bad.parquet");
    for cut in [
        0,
        3,
        4,
        8,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        std::fs::write(&pq, &bytes[..cut]).unwrap();
        let out = airgem(&["eval", "--in", s(&pq), "--keep"]);
        assert_one_line_error(&out, "bad.parquet");
    }
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    for _ in 0..60 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let mut b = bytes.clone();
        let at = (x % b.len() as u64) as usize;
        b[at] ^= 1 << (x >> 60 & 7);
        std::fs::write(&pq, &b).unwrap();
        let out = airgem(&["eval", "--in", s(&pq), "--keep"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "byte {at}: {err}");
        match out.status.code() {
            Some(0) => assert!(err.is_empty(), "{err}"),
            _ => assert_one_line_error(&out, "bad.parquet"),
        }
    }
}

#[test]
fn parquet_output_holds_the_csv_outputs_numbers_and_nulls() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let d = TempDir::new().unwrap();
    let input = d.path().join("q.csv");
    std::fs::write(
        &input,
        "tag,kO,yP0\n\"a, b\",10,0.4466\nx,abc,0.45\ny,11,0.45\n",
    )
    .unwrap();
    let csv = eval(&input, &["--keep", "--jacobian"]);
    let target = d.path().join("f.parquet");
    let said = eval(&input, &["--keep", "--jacobian", "--out", s(&target)]);
    assert!(said.contains("3 rows"), "{said}");
    let reader = SerializedFileReader::new(std::fs::File::open(&target).unwrap()).unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema()
        .get_fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    let mut lines = csv.lines();
    assert_eq!(names.join(","), lines.next().unwrap());
    let rows: Vec<_> = reader.get_row_iter(None).unwrap().collect();
    assert_eq!(rows.len(), 3);
    let expected_tags = ["a, b", "x", "y"];
    for ((row, line), tag) in rows.into_iter().zip(lines).zip(expected_tags) {
        let row = row.unwrap();
        // The kept cell, unquoted; the rest split on commas.
        let line = line.strip_prefix("\"a, b\"").map_or_else(
            || line.split_once(',').unwrap().1.to_string(),
            |r| r[1..].to_string(),
        );
        let fields: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        assert_eq!(fields[0], &Field::Str(tag.to_string()));
        for (f, cell) in fields[1..].iter().zip(line.split(',')) {
            match f {
                Field::Null => assert_eq!(cell, ""),
                Field::Double(x) => assert_eq!(x.to_bits(), cell.parse::<f64>().unwrap().to_bits()),
                Field::Str(v) => assert_eq!(v, cell),
                other => panic!("{other:?}"),
            }
        }
    }
}
