//! A C library's reader run in a child process, so a file that makes it abort or crash (libcgns asserts
//! on a malformed ADF header, fuzzing found) is one error naming the file rather than the end of tetvr.
//! The child reads, writes the cell soup (or its error) down a pipe in a plain binary layout, and
//! exits; the parent decodes it, or reports how the child died.

use crate::error::{Error, Result};
use crate::mesh::raw_mesh::RawField;
use crate::mesh::{Association, RawMesh};
use std::io::{Read, Write};
use std::os::fd::FromRawFd;
use std::path::Path;

/// `read` in a forked child; what it returns, or an error naming `path` and `library` if the child died.
pub fn in_child(path: &Path, library: &str, read: impl FnOnce() -> Result<RawMesh>) -> Result<RawMesh> {
    let mut fds = [0; 2];
    if unsafe { libc::pipe(fds.as_mut_ptr()) } != 0 {
        return Err(Error::io(path, std::io::Error::last_os_error()));
    }
    let (reader, writer) = (fds[0], fds[1]);
    match unsafe { libc::fork() } {
        -1 => {
            unsafe {
                libc::close(reader);
                libc::close(writer);
            }
            Err(Error::io(path, std::io::Error::last_os_error()))
        }
        0 => {
            // The child: a crash ends it by the signal's default action (not the parent's handlers:
            // a fuzzer's, Python's), a panic becomes an error; it reads, sends, and leaves without
            // running the parent's exit handlers.
            unsafe {
                libc::close(reader);
                for signal in [libc::SIGABRT, libc::SIGSEGV, libc::SIGBUS, libc::SIGFPE, libc::SIGILL] {
                    libc::signal(signal, libc::SIG_DFL);
                }
            }
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read)).unwrap_or_else(|_| Err(Error::format(path, None, format!("reading it with the {library} library panicked"))));
            let bytes = encode(&result);
            let mut out = unsafe { std::fs::File::from_raw_fd(writer) };
            let status = if out.write_all(&bytes).is_ok() { 0 } else { 1 };
            drop(out);
            unsafe { libc::_exit(status) }
        }
        child => {
            unsafe { libc::close(writer) };
            let mut bytes = Vec::new();
            let read_ok = unsafe { std::fs::File::from_raw_fd(reader) }.read_to_end(&mut bytes).is_ok();
            let mut status = 0;
            unsafe { libc::waitpid(child, &mut status, 0) };
            if libc::WIFSIGNALED(status) {
                let signal = libc::WTERMSIG(status);
                return Err(Error::format(path, None, format!("the {library} library crashed reading this file (signal {signal}{}): it is malformed or not one the library can read", if signal == libc::SIGABRT { ", an assertion" } else { "" })));
            }
            if !read_ok || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
                return Err(Error::format(path, None, format!("the process reading it with the {library} library failed")));
            }
            decode(path, &bytes)
        }
    }
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend(v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend(b);
    }
    fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    fn f64s(&mut self, v: impl ExactSizeIterator<Item = f64>) {
        self.u64(v.len() as u64);
        v.for_each(|x| self.0.extend(x.to_le_bytes()));
    }
    fn u64s(&mut self, v: impl ExactSizeIterator<Item = u64>) {
        self.u64(v.len() as u64);
        v.for_each(|x| self.u64(x));
    }
}

fn association_code(a: Association) -> u8 {
    match a {
        Association::Point => 0,
        Association::Cell => 1,
    }
}

fn encode(result: &Result<RawMesh>) -> Vec<u8> {
    let mut w = Writer(Vec::new());
    let raw = match result {
        Err(Error::Usage(m)) => {
            w.0.push(1);
            w.str(m);
            return w.0;
        }
        Err(Error::Format { message, .. }) | Err(Error::Mesh { message, .. }) => {
            w.0.push(2);
            w.str(message);
            return w.0;
        }
        Err(e) => {
            w.0.push(2);
            w.str(&e.to_string());
            return w.0;
        }
        Ok(raw) => raw,
    };
    w.0.push(0);
    w.f64s(raw.points.iter().flatten().copied().collect::<Vec<_>>().into_iter());
    w.bytes(&raw.cell_types);
    w.u64s(raw.cell_offsets.iter().map(|&o| o as u64));
    w.u64s(raw.connectivity.iter().copied());
    w.u64(raw.fields.len() as u64);
    for f in &raw.fields {
        w.str(&f.name);
        w.0.push(association_code(f.association));
        w.u64(f.components as u64);
        w.f64s(f.values.iter().map(|&v| v as f64));
    }
    w.u64(raw.available_fields.len() as u64);
    for (n, a) in &raw.available_fields {
        w.str(n);
        w.0.push(association_code(*a));
    }
    w.u64(raw.warnings.len() as u64);
    raw.warnings.iter().for_each(|s| w.str(s));
    w.u64(raw.metadata.len() as u64);
    for (n, v) in &raw.metadata {
        w.str(n);
        w.f64s(v.iter().copied());
    }
    w.u64(raw.welded_points as u64);
    w.u64(raw.exact.len() as u64);
    for (n, a, v) in &raw.exact {
        w.str(n);
        w.0.push(association_code(*a));
        w.f64s(v.iter().copied());
    }
    w.0
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len())?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8).map(|b| u64::from_le_bytes(b.try_into().unwrap()))
    }
    fn len(&mut self, size: usize) -> Option<usize> {
        let n = self.u64()? as usize;
        (n <= (self.data.len() - self.pos) / size.max(1)).then_some(n)
    }
    fn bytes(&mut self) -> Option<Vec<u8>> {
        let n = self.len(1)?;
        self.take(n).map(<[u8]>::to_vec)
    }
    fn str(&mut self) -> Option<String> {
        self.bytes().map(|b| String::from_utf8_lossy(&b).into_owned())
    }
    fn f64s(&mut self) -> Option<Vec<f64>> {
        let n = self.len(8)?;
        Some(self.take(n * 8)?.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
    }
    fn u64s(&mut self) -> Option<Vec<u64>> {
        let n = self.len(8)?;
        Some(self.take(n * 8)?.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect())
    }
    fn association(&mut self) -> Option<Association> {
        Some(if self.u8()? == 0 { Association::Point } else { Association::Cell })
    }
}

fn decode(path: &Path, data: &[u8]) -> Result<RawMesh> {
    let broken = || Error::format(path, None, "the process reading it sent back a broken result");
    let mut r = Reader { data, pos: 0 };
    match r.u8().ok_or_else(broken)? {
        1 => return Err(Error::Usage(r.str().ok_or_else(broken)?)),
        2 => return Err(Error::format(path, None, r.str().ok_or_else(broken)?)),
        _ => {}
    }
    let mut raw = || -> Option<RawMesh> {
        let points = r.f64s()?.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let cell_types = r.bytes()?;
        let cell_offsets = r.u64s()?.into_iter().map(|o| o as usize).collect();
        let connectivity = r.u64s()?;
        let mut fields = Vec::new();
        for _ in 0..r.len(1)? {
            let (name, association, components) = (r.str()?, r.association()?, r.u64()? as usize);
            fields.push(RawField { name, association, components, values: r.f64s()?.into_iter().map(|v| v as f32).collect() });
        }
        let mut available_fields = Vec::new();
        for _ in 0..r.len(1)? {
            available_fields.push((r.str()?, r.association()?));
        }
        let warnings = (0..r.len(1)?).map(|_| r.str()).collect::<Option<_>>()?;
        let mut metadata = Vec::new();
        for _ in 0..r.len(1)? {
            metadata.push((r.str()?, r.f64s()?));
        }
        let welded_points = r.u64()? as usize;
        let mut exact = Vec::new();
        for _ in 0..r.len(1)? {
            exact.push((r.str()?, r.association()?, r.f64s()?));
        }
        Some(RawMesh { points, cell_types, cell_offsets, connectivity, fields, available_fields, warnings, metadata, welded_points, exact })
    };
    raw().ok_or_else(broken)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_soup_comes_back_whole_and_a_crash_is_an_error() {
        let mut raw = RawMesh { points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], welded_points: 2, ..Default::default() };
        raw.push_cell(10, [0, 1, 2, 3]);
        raw.fields.push(RawField { name: "p".into(), association: Association::Point, components: 1, values: vec![1.0, 2.0, 3.0, 4.0] });
        raw.available_fields.push(("p".into(), Association::Point));
        raw.warnings.push("a note".into());
        raw.metadata.push(("TimeValue".into(), vec![0.5]));
        let back = in_child(Path::new("x.cgns"), "test", || Ok(raw.clone())).unwrap();
        assert_eq!((back.points, back.connectivity, back.cell_offsets, back.cell_types), (raw.points, raw.connectivity, raw.cell_offsets, raw.cell_types));
        assert_eq!((back.fields[0].values.clone(), back.warnings, back.metadata, back.welded_points), (raw.fields[0].values.clone(), raw.warnings, raw.metadata, 2));
        let e = in_child(Path::new("x.cgns"), "test", || Err(Error::Usage("no base named 'B'".into()))).unwrap_err();
        assert!(matches!(e, Error::Usage(m) if m == "no base named 'B'"));
        let e = in_child(Path::new("x.cgns"), "test", || std::process::abort()).unwrap_err().to_string();
        assert!(e.starts_with("x.cgns: the test library crashed") && e.contains("assertion"), "{e}");
    }
}
