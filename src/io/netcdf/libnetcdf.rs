//! netCDF-4 (HDF5) files through Debian's libnetcdf (`libnetcdf-dev`), linked by `build.rs` when its
//! header is installed. The library is not thread-safe: every call holds one lock.

use super::{AttrValue, Dimension, Header, NcType, Variable};
use crate::error::{Error, Result};
use std::ffi::{c_char, c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

const NC_NOWRITE: c_int = 0;
const NC_GLOBAL: c_int = -1;
const NC_MAX_NAME: usize = 256;
const NC_MAX_VAR_DIMS: usize = 1024;

#[link(name = "netcdf")]
extern "C" {
    fn nc_open(path: *const c_char, mode: c_int, ncid: *mut c_int) -> c_int;
    fn nc_close(ncid: c_int) -> c_int;
    fn nc_inq(ncid: c_int, ndims: *mut c_int, nvars: *mut c_int, natts: *mut c_int, unlimdimid: *mut c_int) -> c_int;
    fn nc_inq_dim(ncid: c_int, dimid: c_int, name: *mut c_char, len: *mut usize) -> c_int;
    fn nc_inq_var(ncid: c_int, varid: c_int, name: *mut c_char, xtype: *mut c_int, ndims: *mut c_int, dimids: *mut c_int, natts: *mut c_int) -> c_int;
    fn nc_inq_attname(ncid: c_int, varid: c_int, attnum: c_int, name: *mut c_char) -> c_int;
    fn nc_inq_att(ncid: c_int, varid: c_int, name: *const c_char, xtype: *mut c_int, len: *mut usize) -> c_int;
    fn nc_get_att_text(ncid: c_int, varid: c_int, name: *const c_char, out: *mut c_char) -> c_int;
    fn nc_get_att_double(ncid: c_int, varid: c_int, name: *const c_char, out: *mut f64) -> c_int;
    fn nc_get_vara_double(ncid: c_int, varid: c_int, start: *const usize, count: *const usize, out: *mut f64) -> c_int;
    fn nc_get_vara_text(ncid: c_int, varid: c_int, start: *const usize, count: *const usize, out: *mut c_char) -> c_int;
    fn nc_strerror(code: c_int) -> *const c_char;
}

static LOCK: Mutex<()> = Mutex::new(());

pub struct Library {
    path: PathBuf,
    ncid: c_int,
    pub header: Header,
    /// Each header variable's netCDF id (types the reader has no use for, such as strings, are left out
    /// of the header).
    ids: Vec<c_int>,
}

impl Drop for Library {
    fn drop(&mut self) {
        let _lock = LOCK.lock();
        unsafe { nc_close(self.ncid) };
    }
}

fn name_of(buf: &[c_char; NC_MAX_NAME + 1]) -> String {
    unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().into_owned()
}

impl Library {
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn check(&self, code: c_int, what: &str) -> Result<()> {
        check(&self.path, code, what)
    }

    pub fn open(path: &Path) -> Result<Library> {
        let _lock = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let c_path = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| Error::format(path, None, "the path holds a NUL byte"))?;
        let mut ncid = 0;
        check(path, unsafe { nc_open(c_path.as_ptr(), NC_NOWRITE, &mut ncid) }, "opening it")?;
        let mut lib = Library { path: path.to_path_buf(), ncid, header: Header::default(), ids: Vec::new() };
        lib.read_header()?;
        Ok(lib)
    }

    fn read_header(&mut self) -> Result<()> {
        let (mut ndims, mut nvars, mut natts, mut unlimited) = (0, 0, 0, -1);
        self.check(unsafe { nc_inq(self.ncid, &mut ndims, &mut nvars, &mut natts, &mut unlimited) }, "reading its header")?;
        let mut name = [0 as c_char; NC_MAX_NAME + 1];
        for d in 0..ndims {
            let mut len = 0usize;
            self.check(unsafe { nc_inq_dim(self.ncid, d, name.as_mut_ptr(), &mut len) }, "reading a dimension")?;
            self.header.dims.push(Dimension { name: name_of(&name), len: len as u64 });
        }
        self.header.record_dim = (unlimited >= 0).then_some(unlimited as usize);
        self.header.attrs = self.attributes(NC_GLOBAL, natts)?;
        let mut dimids = vec![0 as c_int; NC_MAX_VAR_DIMS];
        for v in 0..nvars {
            let (mut xtype, mut nd, mut na) = (0, 0, 0);
            self.check(unsafe { nc_inq_var(self.ncid, v, name.as_mut_ptr(), &mut xtype, &mut nd, dimids.as_mut_ptr(), &mut na) }, "reading a variable")?;
            let Some(ty) = NcType::from_code(xtype as u32) else { continue };
            let attrs = self.attributes(v, na)?;
            let dims = dimids[..nd as usize].iter().map(|&d| d as usize).collect();
            self.header.vars.push(Variable { name: name_of(&name), dims, attrs, ty, begin: 0 });
            self.ids.push(v);
        }
        Ok(())
    }

    fn attributes(&self, varid: c_int, count: c_int) -> Result<Vec<(String, AttrValue)>> {
        let mut out = Vec::new();
        let mut name = [0 as c_char; NC_MAX_NAME + 1];
        for a in 0..count {
            self.check(unsafe { nc_inq_attname(self.ncid, varid, a, name.as_mut_ptr()) }, "reading an attribute")?;
            let (mut xtype, mut len) = (0, 0usize);
            self.check(unsafe { nc_inq_att(self.ncid, varid, name.as_ptr(), &mut xtype, &mut len) }, "reading an attribute")?;
            let value = match NcType::from_code(xtype as u32) {
                Some(NcType::Char) => {
                    let mut buf = vec![0u8; len + 1];
                    self.check(unsafe { nc_get_att_text(self.ncid, varid, name.as_ptr(), buf.as_mut_ptr().cast()) }, "reading an attribute")?;
                    let end = buf.iter().position(|&b| b == 0).unwrap_or(len);
                    AttrValue::Text(String::from_utf8_lossy(&buf[..end]).into_owned())
                }
                Some(_) => {
                    let mut buf = vec![0f64; len];
                    self.check(unsafe { nc_get_att_double(self.ncid, varid, name.as_ptr(), buf.as_mut_ptr()) }, "reading an attribute")?;
                    AttrValue::Numbers(buf)
                }
                None => continue,
            };
            out.push((name_of(&name), value));
        }
        Ok(out)
    }

    fn id(&self, h: &Header, var: &Variable) -> c_int {
        let k = h.vars.iter().position(|v| std::ptr::eq(v, var)).expect("a variable of this header");
        self.ids[k]
    }

    /// The hyperslab: `leading` fixed, everything below it whole.
    fn slab(h: &Header, var: &Variable, leading: &[u64]) -> (Vec<usize>, Vec<usize>) {
        let shape = h.shape(var);
        let start = (0..shape.len()).map(|k| leading.get(k).copied().unwrap_or(0) as usize).collect();
        let count = (0..shape.len()).map(|k| if k < leading.len() { 1 } else { shape[k] as usize }).collect();
        (start, count)
    }

    pub fn values(&self, h: &Header, var: &Variable, leading: &[u64], count: u64) -> Result<Vec<f64>> {
        let _lock = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let (start, counts) = Self::slab(h, var, leading);
        let mut out = vec![0f64; count as usize];
        self.check(unsafe { nc_get_vara_double(self.ncid, self.id(h, var), start.as_ptr(), counts.as_ptr(), out.as_mut_ptr()) }, &format!("reading variable '{}'", var.name))?;
        Ok(out)
    }

    pub fn text(&self, h: &Header, var: &Variable) -> Result<Vec<u8>> {
        let _lock = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let (start, counts) = Self::slab(h, var, &[]);
        let mut out = vec![0u8; counts.iter().product()];
        self.check(unsafe { nc_get_vara_text(self.ncid, self.id(h, var), start.as_ptr(), counts.as_ptr(), out.as_mut_ptr().cast()) }, &format!("reading variable '{}'", var.name))?;
        Ok(out)
    }
}

fn check(path: &Path, code: c_int, what: &str) -> Result<()> {
    if code == 0 {
        return Ok(());
    }
    let message = unsafe { CStr::from_ptr(nc_strerror(code)) }.to_string_lossy().into_owned();
    Err(Error::format(path, None, format!("libnetcdf failed {what}: {message}")))
}
