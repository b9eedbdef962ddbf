//! netCDF files, as the Exodus II reader needs them: the header (dimensions, variables, attributes)
//! and contiguous runs of a variable's values.
//!
//! The netCDF-3 formats (classic, 64-bit offset and CDF-5) are read here in Rust (`classic`): they are
//! a short, fully specified big-endian layout, and a reader of our own can be fuzzed and holds the
//! readers' contract (bounded memory and time, one-line errors) for any bytes. netCDF-4 files are HDF5
//! inside; those go through Debian's libnetcdf (`libnetcdf`), linked when `build.rs` finds it, with one
//! clear message naming the package when it did not.

pub mod classic;
#[cfg(netcdf_linked)]
mod libnetcdf;

use crate::error::{Error, Result};
use std::path::Path;

/// A variable's external type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NcType {
    Byte,
    Char,
    Short,
    Int,
    Float,
    Double,
    UByte,
    UShort,
    UInt,
    Int64,
    UInt64,
}

impl NcType {
    pub fn from_code(code: u32) -> Option<NcType> {
        use NcType::*;
        Some(match code {
            1 => Byte,
            2 => Char,
            3 => Short,
            4 => Int,
            5 => Float,
            6 => Double,
            7 => UByte,
            8 => UShort,
            9 => UInt,
            10 => Int64,
            11 => UInt64,
            _ => return None,
        })
    }

    pub fn size(self) -> u64 {
        use NcType::*;
        match self {
            Byte | Char | UByte => 1,
            Short | UShort => 2,
            Int | Float | UInt => 4,
            Double | Int64 | UInt64 => 8,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    pub name: String,
    /// The current length; for the record (unlimited) dimension, the number of records.
    pub len: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum AttrValue {
    Text(String),
    Numbers(Vec<f64>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    /// Indices into `Header::dims`, outermost first.
    pub dims: Vec<usize>,
    pub attrs: Vec<(String, AttrValue)>,
    pub ty: NcType,
    /// Where the netCDF-3 data starts (for a record variable, its first record's slab).
    pub begin: u64,
}

impl Variable {
    pub fn text_attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find_map(|(n, v)| match v {
            AttrValue::Text(t) if n == name => Some(t.as_str()),
            _ => None,
        })
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    pub dims: Vec<Dimension>,
    pub attrs: Vec<(String, AttrValue)>,
    pub vars: Vec<Variable>,
    /// The record (unlimited) dimension, if any.
    pub record_dim: Option<usize>,
}

impl Header {
    pub fn dim(&self, name: &str) -> Option<u64> {
        self.dims.iter().find(|d| d.name == name).map(|d| d.len)
    }

    pub fn var(&self, name: &str) -> Option<&Variable> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The variable's dimension lengths, outermost first (the record dimension: the record count).
    pub fn shape(&self, var: &Variable) -> Vec<u64> {
        var.dims.iter().map(|&d| self.dims[d].len).collect()
    }

    pub fn is_record(&self, var: &Variable) -> bool {
        self.record_dim.is_some() && var.dims.first() == self.record_dim.as_ref()
    }

    pub fn records(&self) -> u64 {
        self.record_dim.map_or(0, |d| self.dims[d].len)
    }
}

/// An open netCDF file: its header, and reads of values.
pub struct NcFile {
    pub header: Header,
    source: Source,
}

enum Source {
    Classic(classic::Classic),
    #[cfg(netcdf_linked)]
    Library(libnetcdf::Library),
}

/// The 8 bytes every HDF5 file (and so every netCDF-4 file) starts with.
const HDF5_SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";

impl NcFile {
    /// Open a file on disk: netCDF-3 in Rust, netCDF-4 through libnetcdf.
    pub fn open(path: &Path) -> Result<NcFile> {
        let mut start = [0u8; 8];
        let n = {
            use std::io::Read;
            let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            f.read(&mut start).map_err(|e| Error::io(path, e))?
        };
        if n == 8 && &start == HDF5_SIGNATURE {
            return Self::open_hdf5(path);
        }
        let c = classic::Classic::open(path)?;
        Ok(NcFile { header: c.header.clone(), source: Source::Classic(c) })
    }

    /// Parse netCDF-3 bytes held in memory (the fuzz targets' entry).
    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Result<NcFile> {
        if data.starts_with(HDF5_SIGNATURE) {
            return Err(Error::format(path, None, "a netCDF-4/HDF5 file is read through libnetcdf (C), from disk: render it with the tetvr command line, or convert it to netCDF-3 (nccopy -k classic)"));
        }
        let c = classic::Classic::from_bytes(path, data)?;
        Ok(NcFile { header: c.header.clone(), source: Source::Classic(c) })
    }

    #[cfg(netcdf_linked)]
    fn open_hdf5(path: &Path) -> Result<NcFile> {
        let l = libnetcdf::Library::open(path)?;
        Ok(NcFile { header: l.header.clone(), source: Source::Library(l) })
    }

    #[cfg(not(netcdf_linked))]
    fn open_hdf5(path: &Path) -> Result<NcFile> {
        Err(Error::format(
            path,
            None,
            "this is a netCDF-4/HDF5 file, and this tetvr was built without libnetcdf: install libnetcdf-dev (Debian) and rebuild, or convert it with `nccopy -k classic IN OUT`",
        ))
    }

    /// The values of `name` whose leading indices are `leading` (one per outer dimension, a record index
    /// first for a record variable), over all of its remaining dimensions, as f64.
    pub fn values(&self, name: &str, leading: &[u64]) -> Result<Vec<f64>> {
        let (var, count) = self.slab(name, leading)?;
        if var.ty == NcType::Char {
            return Err(self.error(format!("variable '{name}' holds text, not numbers")));
        }
        match &self.source {
            Source::Classic(c) => c.values(&self.header, var, leading, count),
            #[cfg(netcdf_linked)]
            Source::Library(l) => l.values(&self.header, var, leading, count),
        }
    }

    /// The text of a char variable's rows below `leading` (names: `eb_names`, `name_nod_var`), each cut
    /// at its first NUL and trimmed.
    pub fn strings(&self, name: &str) -> Result<Vec<String>> {
        let var = self.header.var(name).ok_or_else(|| self.error(format!("no variable '{name}'")))?;
        if var.ty != NcType::Char {
            return Err(self.error(format!("variable '{name}' holds numbers, not text")));
        }
        let shape = self.header.shape(var);
        let width = shape.last().copied().unwrap_or(1).max(1);
        let bytes = match &self.source {
            Source::Classic(c) => c.bytes(&self.header, var, &[], self.header.shape(var).iter().product())?,
            #[cfg(netcdf_linked)]
            Source::Library(l) => l.text(&self.header, var)?,
        };
        Ok(bytes
            .chunks(width as usize)
            .map(|row| {
                let end = row.iter().position(|&b| b == 0).unwrap_or(row.len());
                String::from_utf8_lossy(&row[..end]).trim().to_string()
            })
            .collect())
    }

    fn slab(&self, name: &str, leading: &[u64]) -> Result<(&Variable, u64)> {
        let var = self.header.var(name).ok_or_else(|| self.error(format!("no variable '{name}'")))?;
        let shape = self.header.shape(var);
        if leading.len() > shape.len() {
            return Err(self.error(format!("variable '{name}' has {} dimensions, not {}", shape.len(), leading.len())));
        }
        for (k, (&i, &n)) in leading.iter().zip(&shape).enumerate() {
            if i >= n {
                return Err(self.error(format!("variable '{name}': index {i} of dimension {k} is past its length {n}")));
            }
        }
        let count = shape[leading.len()..].iter().try_fold(1u64, |a, &n| a.checked_mul(n)).ok_or_else(|| self.error(format!("variable '{name}' is too large")))?;
        Ok((var, count))
    }

    fn error(&self, message: String) -> Error {
        match &self.source {
            Source::Classic(c) => Error::format(c.path(), None, message),
            #[cfg(netcdf_linked)]
            Source::Library(l) => Error::format(l.path(), None, message),
        }
    }
}
