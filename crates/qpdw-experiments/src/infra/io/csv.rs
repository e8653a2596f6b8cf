//! CSV tables: numeric tables and serde records, written atomically.
//!
//! Numbers are written with Rust's shortest round-trip formatting (`{}` of `f64`), which
//! parses back bit for bit; non-finite values appear as `NaN`, `inf` and `-inf`.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::atomic::{tmp_path, write_atomic_with};
use super::error::{IoError, io_err};

/// Formats one CSV number: shortest representation that parses back to the same bits.
fn fmt_f64(x: f64) -> String {
    format!("{x}")
}

/// Atomically writes a numeric table: one header line, then one line per row.
///
/// Every row must have `headers.len()` fields. Numbers use the shortest round-trip
/// formatting (see the module docs).
pub fn write_csv<S: AsRef<str>, R: AsRef<[f64]>>(
    path: impl AsRef<Path>,
    headers: &[S],
    rows: &[R],
) -> Result<(), IoError> {
    let path = path.as_ref();
    for (i, row) in rows.iter().enumerate() {
        let n = row.as_ref().len();
        if n != headers.len() {
            return Err(IoError::Shape {
                path: path.to_path_buf(),
                what: format!("row {i} has {n} fields, the header has {}", headers.len()),
            });
        }
    }
    write_atomic_with(path, |w| {
        let csv_err = |source| IoError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut writer = ::csv::Writer::from_writer(w);
        writer
            .write_record(headers.iter().map(|h| h.as_ref()))
            .map_err(csv_err)?;
        for row in rows {
            writer
                .write_record(row.as_ref().iter().map(|&x| fmt_f64(x)))
                .map_err(csv_err)?;
        }
        writer.flush().map_err(|e| io_err(&tmp_path(path), e))
    })
}

/// Atomically writes equal-length numeric columns as a table (`columns[j][i]` is row `i`,
/// column `j`), e.g. `["episode", "mean", "q25", "q75"]` beside four series.
pub fn write_csv_columns<S: AsRef<str>, C: AsRef<[f64]>>(
    path: impl AsRef<Path>,
    headers: &[S],
    columns: &[C],
) -> Result<(), IoError> {
    let path = path.as_ref();
    if columns.len() != headers.len() {
        return Err(IoError::Shape {
            path: path.to_path_buf(),
            what: format!("{} columns for {} headers", columns.len(), headers.len()),
        });
    }
    let n = columns.first().map_or(0, |c| c.as_ref().len());
    if let Some((j, c)) = columns
        .iter()
        .enumerate()
        .find(|(_, c)| c.as_ref().len() != n)
    {
        return Err(IoError::Shape {
            path: path.to_path_buf(),
            what: format!(
                "column {j} ({}) has {} values, column 0 has {n}",
                headers[j].as_ref(),
                c.as_ref().len()
            ),
        });
    }
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| columns.iter().map(|c| c.as_ref()[i]).collect())
        .collect();
    write_csv(path, headers, &rows)
}

/// Atomically writes serde records as CSV; the header comes from the first record's field
/// names (structs with named, non-nested fields). An empty slice writes an empty file.
pub fn write_csv_records<T: Serialize>(
    path: impl AsRef<Path>,
    records: &[T],
) -> Result<(), IoError> {
    let path = path.as_ref();
    write_atomic_with(path, |w| {
        let csv_err = |source| IoError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut writer = ::csv::Writer::from_writer(w);
        for record in records {
            writer.serialize(record).map_err(csv_err)?;
        }
        writer.flush().map_err(|e| io_err(&tmp_path(path), e))
    })
}

/// Reads a CSV file with a header line into serde records.
pub fn read_csv_records<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<Vec<T>, IoError> {
    let path = path.as_ref();
    let csv_err = |source| IoError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut reader = ::csv::Reader::from_path(path).map_err(csv_err)?;
    reader
        .deserialize()
        .collect::<Result<Vec<T>, _>>()
        .map_err(csv_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use std::fs;

    use crate::infra::io::read_text;
    use crate::infra::io::test_dirs::{no_tmp_files, scratch};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Rec {
        n: usize,
        theta: f64,
        stumble: bool,
    }

    #[test]
    fn csv_rows_round_trip_bits() {
        let dir = scratch("csv");
        let path = dir.join("series.csv");
        let rows = vec![
            vec![0.0, 0.1 + 0.2, -1e-300],
            vec![1.0, 1.0 / 3.0, f64::NAN],
            vec![2.0, f64::INFINITY, f64::NEG_INFINITY],
        ];
        write_csv(&path, &["episode", "mean", "spread"], &rows).unwrap();
        let text = read_text(&path).unwrap();
        assert!(text.starts_with("episode,mean,spread\n"), "{text}");
        let parsed: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).collect())
            .collect();
        for (r, p) in rows.iter().zip(&parsed) {
            for (a, b) in r.iter().zip(p) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
        assert!(no_tmp_files(&dir));

        let err = write_csv(&path, &["a", "b"], &[vec![1.0]]).unwrap_err();
        assert!(matches!(err, IoError::Shape { .. }));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_columns_and_records() {
        let dir = scratch("csvcols");
        let path = dir.join("cols.csv");
        write_csv_columns(&path, &["x", "y"], &[vec![1.0, 2.0], vec![3.0, 4.5]]).unwrap();
        assert_eq!(read_text(&path).unwrap(), "x,y\n1,3\n2,4.5\n");
        let err = write_csv_columns(&path, &["x", "y"], &[vec![1.0, 2.0], vec![3.0]]).unwrap_err();
        assert!(err.to_string().contains("column 1"), "{err}");

        let recs = vec![
            Rec {
                n: 0,
                theta: std::f64::consts::FRAC_PI_6,
                stumble: false,
            },
            Rec {
                n: 1,
                theta: 0.1 + 0.2,
                stumble: true,
            },
        ];
        let rpath = dir.join("recs.csv");
        write_csv_records(&rpath, &recs).unwrap();
        assert!(read_text(&rpath).unwrap().starts_with("n,theta,stumble\n"));
        let back: Vec<Rec> = read_csv_records(&rpath).unwrap();
        assert_eq!(back, recs);
        assert_eq!(back[1].theta.to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(no_tmp_files(&dir));
        fs::remove_dir_all(&dir).unwrap();
    }
}
