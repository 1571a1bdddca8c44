//! The CIE 1931 2° standard colorimetric observer: embedded colour-matching functions and a loader
//! for the CIE's CSV tables.
//!
//! The embedded table ([`CMF_1931_2DEG`]) holds x̄, ȳ, z̄ from 360 to 830 nm at 1 nm, exactly as the
//! CIE publishes them (International Commission on Illumination (CIE), Vienna,
//! DOI 10.25039/CIE.DS.xvudnb9b, CC BY-SA 4.0). The loader ([`read_table`], [`load_table`]) reads
//! the same CSV layout (no header, `λ, v1, v2, …`, CRLF or LF) for users who want another table,
//! such as the 1964 10° observer or an illuminant.

use std::io::BufRead;
use std::path::Path;

use glam::Vec3;

pub use crate::cie_tables::{CMF_1931_2DEG, CMF_START_NM, D65_SPD, D65_START_NM};

/// Last wavelength of [`CMF_1931_2DEG`], in nm.
pub const CMF_END_NM: u32 = CMF_START_NM + CMF_1931_2DEG.len() as u32 - 1;

/// The CIE 1931 2° colour-matching functions (x̄, ȳ, z̄) at `wavelength_nm`, linearly
/// interpolated between the 1 nm rows; zero outside 360–830 nm (and for NaN).
#[must_use]
pub fn cmf_1931(wavelength_nm: f32) -> Vec3 {
    let t = wavelength_nm - CMF_START_NM as f32;
    if t.is_nan() || t < 0.0 || t > (CMF_1931_2DEG.len() - 1) as f32 {
        return Vec3::ZERO;
    }
    let i = (t as usize).min(CMF_1931_2DEG.len() - 2);
    let f = t - i as f32;
    let a = Vec3::from_array(CMF_1931_2DEG[i]);
    let b = Vec3::from_array(CMF_1931_2DEG[i + 1]);
    a + (b - a) * f
}

/// The CIE 1931 2° colour-matching functions at a whole wavelength in nm (no interpolation);
/// `None` outside 360–830 nm.
#[must_use]
pub fn cmf_1931_at(wavelength_nm: u32) -> Option<Vec3> {
    let i = wavelength_nm.checked_sub(CMF_START_NM)? as usize;
    CMF_1931_2DEG.get(i).map(|v| Vec3::from_array(*v))
}

/// A table read from a CIE CSV file: whole-nanometre wavelengths and one or more value columns.
#[derive(Debug, Clone, PartialEq)]
pub struct CieTable {
    /// Wavelength of each row, in nm, strictly increasing.
    pub wavelength_nm: Vec<u32>,
    /// `columns[c][row]`: the value columns after the wavelength, in file order.
    pub columns: Vec<Vec<f64>>,
}

impl CieTable {
    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.wavelength_nm.len()
    }

    /// True when the table has no rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.wavelength_nm.is_empty()
    }

    /// The value of column `column` at `wavelength_nm`, if the table has that row.
    #[must_use]
    pub fn value_at(&self, column: usize, wavelength_nm: u32) -> Option<f64> {
        let row = self.wavelength_nm.binary_search(&wavelength_nm).ok()?;
        self.columns.get(column)?.get(row).copied()
    }
}

/// Why a CIE table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file or reader failed.
    #[error("cannot read CIE table: {0}")]
    Io(#[from] std::io::Error),
    /// A line does not have the expected number of comma-separated fields.
    #[error("line {line}: expected {expected} comma-separated fields, found {found}")]
    FieldCount {
        /// 1-based line number.
        line: usize,
        /// Fields expected (wavelength plus value columns).
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a number (or the wavelength is not a whole number of nm).
    #[error("line {line}, field {field}: {text:?} is not a valid number")]
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The offending text.
        text: String,
    },
    /// Wavelengths are not strictly increasing.
    #[error("line {line}: wavelength {wavelength_nm} nm does not increase")]
    NotIncreasing {
        /// 1-based line number.
        line: usize,
        /// The offending wavelength.
        wavelength_nm: u32,
    },
    /// The input has no data rows.
    #[error("the CIE table is empty")]
    Empty,
}

/// Reads a CIE CSV table (no header; `λ, v1, v2, …` per line; CRLF or LF; blank lines ignored).
/// Every line must have as many fields as the first. Empty value cells (the CIE leaves some blank)
/// read as NaN.
///
/// # Errors
/// [`DataError`] when the reader fails or a line is malformed.
pub fn read_table<R: BufRead>(reader: R) -> Result<CieTable, DataError> {
    let mut table = CieTable {
        wavelength_nm: Vec::new(),
        columns: Vec::new(),
    };
    let mut fields_per_line = 0;
    for (index, line) in reader.lines().enumerate() {
        let line_no = index + 1;
        let line = line?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields_per_line == 0 {
            if fields.len() < 2 {
                return Err(DataError::FieldCount {
                    line: line_no,
                    expected: 2,
                    found: fields.len(),
                });
            }
            fields_per_line = fields.len();
            table.columns = vec![Vec::new(); fields_per_line - 1];
        } else if fields.len() != fields_per_line {
            return Err(DataError::FieldCount {
                line: line_no,
                expected: fields_per_line,
                found: fields.len(),
            });
        }
        let bad = |field: usize| DataError::BadNumber {
            line: line_no,
            field: field + 1,
            text: fields[field].to_owned(),
        };
        let wavelength: u32 = fields[0].parse().map_err(|_| bad(0))?;
        if table.wavelength_nm.last().is_some_and(|&w| w >= wavelength) {
            return Err(DataError::NotIncreasing {
                line: line_no,
                wavelength_nm: wavelength,
            });
        }
        table.wavelength_nm.push(wavelength);
        for (c, text) in fields[1..].iter().enumerate() {
            let value = if text.is_empty() || text.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                let v: f64 = text.parse().map_err(|_| bad(c + 1))?;
                if !v.is_finite() {
                    return Err(bad(c + 1));
                }
                v
            };
            table.columns[c].push(value);
        }
    }
    if table.is_empty() {
        return Err(DataError::Empty);
    }
    Ok(table)
}

/// Opens and reads a CIE CSV table from `path` (see [`read_table`]), e.g.
/// `../shared/data/cie/CIE_xyz_1931_2deg.csv` for the full 1 nm observer.
///
/// # Errors
/// [`DataError`] when the file cannot be opened or is malformed.
pub fn load_table(path: &Path) -> Result<CieTable, DataError> {
    let file = std::fs::File::open(path)?;
    read_table(std::io::BufReader::new(file))
}
