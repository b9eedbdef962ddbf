//! The netCDF-3 formats in Rust: classic (`CDF\x01`), 64-bit offset (`CDF\x02`) and CDF-5
//! (`CDF\x05`, 64-bit counts and types), after Unidata's "NetCDF Classic and 64-bit Offset File
//! Formats" grammar. Big-endian; the header lists dimensions, attributes and variables, each variable's
//! data starts at its `begin`, and record variables interleave one slab per record after the others.
//!
//! Every count in the header is checked against the bytes left before anything is allocated, and every
//! data run against the file's length, so a lying header is an error naming what lied.

use super::{AttrValue, Dimension, Header, NcType, Variable};
use crate::error::{Error, Location, Result};
use std::path::{Path, PathBuf};

const NC_DIMENSION: u32 = 0x0A;
const NC_VARIABLE: u32 = 0x0B;
const NC_ATTRIBUTE: u32 = 0x0C;
const STREAMING: u64 = 0xFFFF_FFFF;

pub struct Classic {
    path: PathBuf,
    data: Data,
    pub header: Header,
    /// Bytes from one record's slab of a record variable to the next record's.
    record_size: u64,
}

enum Data {
    Bytes(Vec<u8>),
    File(std::fs::File, u64),
}

impl Data {
    fn len(&self) -> u64 {
        match self {
            Data::Bytes(b) => b.len() as u64,
            Data::File(_, n) => *n,
        }
    }

    fn read_at(&self, path: &Path, offset: u64, len: u64) -> Result<Vec<u8>> {
        let end = offset.checked_add(len).filter(|&e| e <= self.len());
        let Some(end) = end else {
            return Err(Error::format(path, Some(Location::Byte(offset as usize)), format!("{len} bytes of data at byte {offset} run past the end of the file ({} bytes): is it truncated?", self.len())));
        };
        match self {
            Data::Bytes(b) => Ok(b[offset as usize..end as usize].to_vec()),
            Data::File(f, _) => {
                let mut buf = vec![0u8; len as usize];
                read_exact_at(f, &mut buf, offset).map_err(|e| Error::io(path, e))?;
                Ok(buf)
            }
        }
    }
}

#[cfg(unix)]
fn read_exact_at(f: &std::fs::File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    std::os::unix::fs::FileExt::read_exact_at(f, buf, offset)
}

/// Where there is no positioned read (the browser has no files, only bytes; this is for the rest).
#[cfg(not(unix))]
fn read_exact_at(mut f: &std::fs::File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::io::{Read, Seek};
    f.seek(std::io::SeekFrom::Start(offset))?;
    f.read_exact(buf)
}

impl Classic {
    /// Open a file on disk, reading only its header; values are read when asked for.
    pub fn open(path: &Path) -> Result<Classic> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        Self::with_data(path, Data::File(file, len))
    }

    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Result<Classic> {
        Self::with_data(path, Data::Bytes(data))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn with_data(path: &Path, data: Data) -> Result<Classic> {
        // The header is read in growing prefixes: Exodus headers are kilobytes, the data gigabytes.
        let mut prefix = 64 << 10;
        let header = loop {
            let take = prefix.min(data.len());
            let bytes = data.read_at(path, 0, take)?;
            let mut p = Parser { path, data: &bytes, pos: 0, version: 1, file_len: data.len() };
            match p.header() {
                Err(Parsed::Truncated(_)) if take < data.len() => prefix = prefix.saturating_mul(8),
                Err(Parsed::Truncated(at)) => return Err(Error::format(path, Some(Location::Byte(at)), "the header ends early: the file is truncated or not netCDF")),
                Err(Parsed::Bad(e)) => return Err(e),
                Ok(h) => break h,
            }
        };
        let mut c = Classic { path: path.to_path_buf(), data, header, record_size: 0 };
        c.record_size = c.record_size_of()?;
        // Every record holds at least a byte of some variable; a count past that is a lie.
        if c.header.records() > c.data.len() {
            return Err(c.bad(format!("the header claims {} records, more than the file's {} bytes can hold", c.header.records(), c.data.len())));
        }
        c.check_extents()?;
        Ok(c)
    }

    /// The per-record size, by the format's rule: each record variable's slab padded to 4 bytes, except
    /// when there is only one record variable.
    fn record_size_of(&mut self) -> Result<u64> {
        let h = &self.header;
        let record: Vec<&Variable> = h.vars.iter().filter(|v| h.is_record(v)).collect();
        let mut total = 0u64;
        for v in &record {
            let slab = self.slab_bytes(v, 1)?;
            let padded = if record.len() == 1 { slab } else { slab.div_ceil(4) * 4 };
            total = total.checked_add(padded).ok_or_else(|| self.bad("the record size overflows"))?;
        }
        // A streaming file's record count is what the file's length holds.
        if let Some(d) = h.record_dim {
            if h.dims[d].len == STREAMING {
                let first = record.iter().map(|v| v.begin).min().unwrap_or(self.data.len());
                let n = self.data.len().saturating_sub(first).checked_div(total).unwrap_or(0);
                self.header.dims[d].len = n;
            }
        }
        Ok(total)
    }

    /// Bytes of `var`'s values below its first `outer` dimensions.
    fn slab_bytes(&self, var: &Variable, outer: usize) -> Result<u64> {
        let shape = self.header.shape(var);
        let skip = if self.header.is_record(var) { outer.max(1) } else { outer };
        shape.iter().skip(skip).try_fold(var.ty.size(), |a, &n| a.checked_mul(n)).ok_or_else(|| self.bad(format!("variable '{}' is too large", var.name)))
    }

    /// Every variable's data lies inside the file: checked once here, so a read never runs past it.
    fn check_extents(&self) -> Result<()> {
        let h = &self.header;
        for v in &h.vars {
            let slab = self.slab_bytes(v, 0)?;
            let end = if h.is_record(v) {
                let records = h.records();
                if records == 0 {
                    continue;
                }
                (records - 1).checked_mul(self.record_size).and_then(|r| r.checked_add(v.begin)).and_then(|s| s.checked_add(slab))
            } else {
                v.begin.checked_add(slab)
            };
            match end {
                Some(e) if e <= self.data.len() => {}
                _ => return Err(self.bad(format!("variable '{}' (at byte {}) runs past the end of the file ({} bytes): is it truncated?", v.name, v.begin, self.data.len()))),
            }
        }
        Ok(())
    }

    fn bad(&self, message: impl Into<String>) -> Error {
        Error::format(&self.path, None, message)
    }

    /// The raw bytes of `count` values of `var` from the slab its `leading` indices pick (all records in
    /// turn for a record variable read with no leading index).
    pub fn bytes(&self, h: &Header, var: &Variable, leading: &[u64], count: u64) -> Result<Vec<u8>> {
        let size = var.ty.size();
        if h.is_record(var) {
            let per_record = self.slab_bytes(var, 1)?;
            if leading.is_empty() {
                let mut out = Vec::new();
                for r in 0..h.records() {
                    out.extend(self.data.read_at(&self.path, var.begin + r * self.record_size, per_record)?);
                }
                return Ok(out);
            }
            let inner = self.offset_within(h, var, &leading[1..], 1)?;
            self.data.read_at(&self.path, var.begin + leading[0] * self.record_size + inner, count * size)
        } else {
            let inner = self.offset_within(h, var, leading, 0)?;
            self.data.read_at(&self.path, var.begin + inner, count * size)
        }
    }

    /// The byte offset of the slab `leading` picks, below `var`'s first `skip` dimensions.
    fn offset_within(&self, h: &Header, var: &Variable, leading: &[u64], skip: usize) -> Result<u64> {
        let shape = &h.shape(var)[skip..];
        let mut offset = 0u64;
        for (k, &i) in leading.iter().enumerate() {
            offset = offset * shape[k] + i;
        }
        let below: u64 = shape[leading.len()..].iter().product();
        Ok(offset * below * var.ty.size())
    }

    pub fn values(&self, h: &Header, var: &Variable, leading: &[u64], count: u64) -> Result<Vec<f64>> {
        let bytes = self.bytes(h, var, leading, count)?;
        Ok(decode(var.ty, &bytes))
    }
}

/// Big-endian values of `ty` as f64 (64-bit integers past 2^53 round, as any f64 does).
pub fn decode(ty: NcType, bytes: &[u8]) -> Vec<f64> {
    use NcType::*;
    let n = ty.size() as usize;
    bytes
        .chunks_exact(n)
        .map(|c| match ty {
            Byte => c[0] as i8 as f64,
            Char | UByte => c[0] as f64,
            Short => i16::from_be_bytes([c[0], c[1]]) as f64,
            UShort => u16::from_be_bytes([c[0], c[1]]) as f64,
            Int => i32::from_be_bytes(c.try_into().unwrap()) as f64,
            UInt => u32::from_be_bytes(c.try_into().unwrap()) as f64,
            Float => f32::from_be_bytes(c.try_into().unwrap()) as f64,
            Double => f64::from_be_bytes(c.try_into().unwrap()),
            Int64 => i64::from_be_bytes(c.try_into().unwrap()) as f64,
            UInt64 => u64::from_be_bytes(c.try_into().unwrap()) as f64,
        })
        .collect()
}

enum Parsed {
    /// The prefix read so far ended at this byte: read more, or the file is truncated.
    Truncated(usize),
    Bad(Error),
}

type Step<T> = std::result::Result<T, Parsed>;

struct Parser<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    version: u8,
    /// The whole file's length (the parser may hold only a prefix).
    file_len: u64,
}

impl Parser<'_> {
    fn bad(&self, message: impl Into<String>) -> Parsed {
        Parsed::Bad(Error::format(self.path, Some(Location::Byte(self.pos)), message))
    }

    fn take(&mut self, n: usize) -> Step<&[u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or(Parsed::Truncated(self.pos))?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u32(&mut self) -> Step<u32> {
        Ok(u32::from_be_bytes(self.take(4)?.try_into().unwrap()))
    }

    fn u64(&mut self) -> Step<u64> {
        Ok(u64::from_be_bytes(self.take(8)?.try_into().unwrap()))
    }

    /// NON_NEG: 4 bytes, or 8 in CDF-5.
    fn count(&mut self) -> Step<u64> {
        if self.version == 5 {
            self.u64()
        } else {
            self.u32().map(u64::from)
        }
    }

    /// A count of items of at least `min_bytes` each, refused where the file cannot hold that many.
    fn items(&mut self, min_bytes: u64, what: &str) -> Step<usize> {
        let n = self.count()?;
        let left = self.file_len.saturating_sub(self.pos as u64);
        if n > left / min_bytes.max(1) {
            return Err(self.bad(format!("{what} count {n} is more than the {left} bytes left in the file can hold")));
        }
        Ok(n as usize)
    }

    fn padded(&mut self, n: usize) -> Step<&[u8]> {
        let start = self.pos;
        self.take(n.div_ceil(4) * 4)?;
        Ok(&self.data[start..start + n])
    }

    fn name(&mut self) -> Step<String> {
        let n = self.items(1, "name length")?;
        let bytes = self.padded(n)?;
        Ok(String::from_utf8_lossy(bytes).into_owned())
    }

    fn header(&mut self) -> Step<Header> {
        let magic = self.take(4)?;
        if &magic[..3] != b"CDF" || ![1, 2, 5].contains(&magic[3]) {
            return Err(Parsed::Bad(Error::format(self.path, Some(Location::Byte(0)), "not a netCDF file: it does not start with CDF\\x01, CDF\\x02, CDF\\x05 or the HDF5 signature")));
        }
        self.version = magic[3];
        let numrecs = self.count()?;
        let numrecs = if self.version == 5 && numrecs == u64::MAX || self.version != 5 && numrecs == STREAMING { STREAMING } else { numrecs };
        let dims = self.list(NC_DIMENSION, 8, "dimension", |p| {
            let name = p.name()?;
            let len = p.count()?;
            Ok(Dimension { name, len })
        })?;
        let mut h = Header { dims, ..Header::default() };
        for (i, d) in h.dims.iter_mut().enumerate() {
            if d.len == 0 {
                if h.record_dim.is_some() {
                    return Err(self.bad(format!("dimension '{}' is a second record dimension", d.name)));
                }
                h.record_dim = Some(i);
                d.len = numrecs;
            }
        }
        h.attrs = self.attributes()?;
        let dims = h.dims.len();
        h.vars = self.list(NC_VARIABLE, 16, "variable", |p| p.variable(dims))?;
        for v in &h.vars {
            if let Some(k) = v.dims.iter().skip(1).position(|&d| Some(d) == h.record_dim) {
                return Err(self.bad(format!("variable '{}' has the record dimension at position {}, not first", v.name, k + 1)));
            }
        }
        Ok(h)
    }

    /// ABSENT (two zero words) or `tag` and a list of items.
    fn list<T>(&mut self, tag: u32, min_bytes: u64, what: &str, mut item: impl FnMut(&mut Self) -> Step<T>) -> Step<Vec<T>> {
        let t = self.u32()?;
        if t == 0 {
            if self.count()? != 0 {
                return Err(self.bad(format!("an absent {what} list has a non-zero count")));
            }
            return Ok(Vec::new());
        }
        if t != tag {
            return Err(self.bad(format!("expected the {what} list (tag {tag:#x}), found tag {t:#x}")));
        }
        let n = self.items(min_bytes, what)?;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            out.push(item(self)?);
        }
        Ok(out)
    }

    fn attributes(&mut self) -> Step<Vec<(String, AttrValue)>> {
        self.list(NC_ATTRIBUTE, 12, "attribute", |p| {
            let name = p.name()?;
            let code = p.u32()?;
            let ty = NcType::from_code(code).ok_or_else(|| p.bad(format!("attribute '{name}' has unknown type {code}")))?;
            let n = p.items(ty.size(), "attribute value")?;
            let bytes = p.padded(n * ty.size() as usize)?;
            let value = if ty == NcType::Char {
                let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
                AttrValue::Text(String::from_utf8_lossy(&bytes[..end]).into_owned())
            } else {
                AttrValue::Numbers(decode(ty, bytes))
            };
            Ok((name, value))
        })
    }

    fn variable(&mut self, dims: usize) -> Step<Variable> {
        let name = self.name()?;
        let n = self.items(4, "dimension id")?;
        let mut ids = Vec::with_capacity(n);
        for _ in 0..n {
            let id = self.count()?;
            if id >= dims as u64 {
                return Err(self.bad(format!("variable '{name}' names dimension {id}; the file has {dims}")));
            }
            ids.push(id as usize);
        }
        let attrs = self.attributes()?;
        let code = self.u32()?;
        let ty = NcType::from_code(code).filter(|_| self.version == 5 || code <= 6).ok_or_else(|| self.bad(format!("variable '{name}' has unknown type {code}")))?;
        self.count()?; // vsize: recomputed from the shape, since it saturates for big variables
        let begin = if self.version == 1 { self.u32()? as u64 } else { self.u64()? };
        Ok(Variable { name, dims: ids, attrs, ty, begin })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A classic file written by hand: a record dimension, a fixed and a record variable.
    fn tiny(version: u8) -> Vec<u8> {
        let mut b = Vec::new();
        let w = |b: &mut Vec<u8>, v: u32| b.extend(v.to_be_bytes());
        let name = |b: &mut Vec<u8>, s: &str| {
            b.extend((s.len() as u32).to_be_bytes());
            b.extend(s.as_bytes());
            b.resize(b.len().div_ceil(4) * 4, 0);
        };
        b.extend(b"CDF");
        b.push(version);
        w(&mut b, 2); // records
        w(&mut b, NC_DIMENSION);
        w(&mut b, 2);
        name(&mut b, "time");
        w(&mut b, 0);
        name(&mut b, "n");
        w(&mut b, 3);
        w(&mut b, 0);
        w(&mut b, 0); // no global attributes
        w(&mut b, NC_VARIABLE);
        w(&mut b, 2);
        let begin_at = |b: &mut Vec<u8>| {
            let at = b.len();
            if version == 1 {
                w(b, 0)
            } else {
                b.extend(0u64.to_be_bytes())
            }
            at
        };
        name(&mut b, "x");
        w(&mut b, 1);
        w(&mut b, 1);
        w(&mut b, NC_ATTRIBUTE);
        w(&mut b, 1);
        name(&mut b, "units");
        w(&mut b, 2);
        w(&mut b, 1);
        b.extend(b"m\0\0\0");
        w(&mut b, 6);
        w(&mut b, 24);
        let x_begin = begin_at(&mut b);
        name(&mut b, "v");
        w(&mut b, 2);
        w(&mut b, 0);
        w(&mut b, 1);
        w(&mut b, 0);
        w(&mut b, 0);
        w(&mut b, 5);
        w(&mut b, 12);
        let v_begin = begin_at(&mut b);
        let patch = |b: &mut Vec<u8>, at: usize, value: usize| {
            if version == 1 {
                b[at..at + 4].copy_from_slice(&(value as u32).to_be_bytes())
            } else {
                b[at..at + 8].copy_from_slice(&(value as u64).to_be_bytes())
            }
        };
        let x = b.len();
        patch(&mut b, x_begin, x);
        for v in [1.0f64, 2.0, 3.0] {
            b.extend(v.to_be_bytes());
        }
        let v = b.len();
        patch(&mut b, v_begin, v);
        for v in [10.0f32, 11.0, 12.0, 20.0, 21.0, 22.0] {
            b.extend(v.to_be_bytes());
        }
        b
    }

    #[test]
    fn reads_fixed_and_record_variables_in_classic_and_64_bit_offset() {
        for version in [1, 2] {
            let c = Classic::from_bytes(Path::new("t.nc"), tiny(version)).unwrap();
            let h = &c.header;
            assert_eq!(h.records(), 2);
            let x = h.var("x").unwrap();
            assert_eq!(x.text_attr("units"), Some("m"));
            assert_eq!(c.values(h, x, &[], 3).unwrap(), vec![1.0, 2.0, 3.0]);
            let v = h.var("v").unwrap();
            assert_eq!(c.values(h, v, &[1], 3).unwrap(), vec![20.0, 21.0, 22.0]);
            assert_eq!(c.values(h, v, &[], 3).unwrap(), vec![10.0, 11.0, 12.0, 20.0, 21.0, 22.0]);
        }
    }

    #[test]
    fn truncated_and_lying_files_are_errors_naming_what_is_wrong() {
        let full = tiny(2);
        let e = Classic::from_bytes(Path::new("t.nc"), full[..full.len() - 4].to_vec()).err().unwrap().to_string();
        assert!(e.contains("'v'") && e.contains("truncated"), "{e}");
        let e = Classic::from_bytes(Path::new("t.nc"), full[..40].to_vec()).err().unwrap().to_string();
        assert!(e.contains("truncated"), "{e}");
        let mut lying = full.clone();
        lying[15] = 0xff; // the dimension count
        let e = Classic::from_bytes(Path::new("t.nc"), lying).err().unwrap().to_string();
        assert!(e.contains("dimension count"), "{e}");
        let e = Classic::from_bytes(Path::new("t.nc"), b"HDF5 not really".to_vec()).err().unwrap().to_string();
        assert!(e.contains("not a netCDF file"), "{e}");
    }
}
