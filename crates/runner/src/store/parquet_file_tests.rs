//! The unit tests of [`super`]: the encoder's bytes round-trip through the
//! defensive reader, and damaged files are refused.

use super::*;

fn sample() -> Vec<u8> {
    encode(
        &[
            ("x", Values::F64(&[1.0, -2.5, 3.25])),
            ("o", Values::OptionalF64(&[None, Some(0.5), None])),
            ("n", Values::U64(&[0, u64::MAX, 7])),
            ("m", Values::U32(&[1, u32::MAX, 2])),
            ("s", Values::Utf8(&["ok", "", "é"])),
        ],
        "test",
        vec![("k".into(), "v".into())],
    )
    .unwrap()
}

const KINDS: [(&str, Kind); 5] = [
    ("x", Kind::F64),
    ("o", Kind::OptionalF64),
    ("n", Kind::U64),
    ("m", Kind::U32),
    ("s", Kind::Utf8),
];

#[test]
fn columns_round_trip_bit_for_bit_with_their_metadata() {
    let bytes = sample();
    assert_eq!(bytes, sample(), "the same columns give the same bytes");
    let f = ParquetFile::parse(Bytes::from(bytes)).unwrap();
    assert_eq!(f.key_values(), vec![("k", Some("v"))]);
    assert_eq!(f.num_rows(), 3);
    let cols = f.read(&KINDS, 3).unwrap();
    assert_eq!(cols[0], Column::F64(vec![1.0, -2.5, 3.25]));
    assert_eq!(cols[1], Column::OptionalF64(vec![None, Some(0.5), None]));
    assert_eq!(cols[2], Column::U64(vec![0, u64::MAX, 7]));
    assert_eq!(cols[3], Column::U32(vec![1, u32::MAX, 2]));
    assert_eq!(
        cols[4],
        Column::Utf8(vec!["ok".into(), "".into(), "é".into()])
    );
}

#[test]
fn the_schema_carries_the_logical_types_readers_see() {
    let f = ParquetFile::parse(Bytes::from(sample())).unwrap();
    let schema = f.reader.metadata().file_metadata().schema_descr();
    let col = |i: usize| schema.column(i);
    assert_eq!(col(0).physical_type(), PhysicalType::DOUBLE);
    assert_eq!(col(0).max_def_level(), 0);
    assert_eq!(col(1).max_def_level(), 1);
    assert_eq!(col(2).physical_type(), PhysicalType::INT64);
    assert_eq!(
        col(2).logical_type_ref(),
        Some(&LogicalType::integer(64, false))
    );
    assert_eq!(
        col(3).logical_type_ref(),
        Some(&LogicalType::integer(32, false))
    );
    assert_eq!(col(4).physical_type(), PhysicalType::BYTE_ARRAY);
    assert_eq!(col(4).logical_type_ref(), Some(&LogicalType::String));
    let chunk = f.reader.metadata().row_group(0).column(0);
    assert_eq!(chunk.compression(), Compression::SNAPPY);
    assert!(chunk.dictionary_page_offset().is_none());
}

#[test]
fn another_schema_or_row_count_is_refused_with_the_column_named() {
    let f = ParquetFile::parse(Bytes::from(sample())).unwrap();
    let mut other = KINDS;
    other[2].1 = Kind::F64;
    match f.read(&other, 3) {
        Err(ReadError::Unexpected(m)) => assert!(m.contains("'n' (INT64"), "{m}"),
        r => panic!("{r:?}"),
    }
    other = KINDS;
    other[1].1 = Kind::F64;
    assert!(matches!(f.read(&other, 3), Err(ReadError::Unexpected(_))));
    assert!(matches!(
        f.read(&KINDS[..4], 3),
        Err(ReadError::Unexpected(_))
    ));
    assert!(matches!(f.read(&KINDS, 4), Err(ReadError::Unexpected(_))));
    assert!(matches!(
        ParquetFile::parse(Bytes::from_static(b"PAR1 not parquet PAR1")),
        Err(ReadError::Undecodable(_))
    ));
}

#[test]
fn columns_of_unequal_length_are_not_written() {
    let e = encode(
        &[("a", Values::F64(&[1.0])), ("b", Values::F64(&[1.0, 2.0]))],
        "test",
        Vec::new(),
    );
    assert!(e.is_err());
}
