//! Scattered samples as CSV: a header row naming the columns, then x, y, z and any value columns.

use crate::error::{Error, Location, Result};
use std::path::Path;

pub struct Samples {
    pub points: Vec<[f64; 3]>,
    /// (column name, one value per point).
    pub values: Vec<(String, Vec<f64>)>,
}

pub fn read_points_csv(path: &Path) -> Result<Samples> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_points_csv(path, &data)
}

/// Samples from the bytes of a CSV file (the path names it in errors).
pub fn parse_points_csv(path: &Path, data: &[u8]) -> Result<Samples> {
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(data);
    let headers = reader.headers().map_err(|e| Error::format(path, Some(Location::Line(1)), e.to_string()))?.clone();
    let names: Vec<String> = headers.iter().map(|h| h.to_string()).collect();
    let axis = |k: &str| names.iter().position(|n| n.eq_ignore_ascii_case(k));
    let (Some(ix), Some(iy), Some(iz)) = (axis("x"), axis("y"), axis("z")) else {
        return Err(Error::format(path, Some(Location::Line(1)), format!("the header must name columns x, y and z; it has {}", names.join(", "))));
    };
    let value_cols: Vec<usize> = (0..names.len()).filter(|&i| i != ix && i != iy && i != iz).collect();
    let mut s = Samples { points: Vec::new(), values: value_cols.iter().map(|&i| (names[i].clone(), Vec::new())).collect() };
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| Error::format(path, Some(Location::Line(line)), e.to_string()))?;
        let get = |i: usize| -> Result<f64> {
            let field = record.get(i).unwrap_or("");
            field.parse().map_err(|_| Error::format(path, Some(Location::Line(line)), format!("column '{}': '{field}' is not a number", names[i])))
        };
        s.points.push([get(ix)?, get(iy)?, get(iz)?]);
        for (slot, &i) in s.values.iter_mut().zip(&value_cols) {
            slot.1.push(get(i)?);
        }
    }
    Ok(s)
}
