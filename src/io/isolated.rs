//! A C library's reader run in a child process, so a file that makes it abort or crash (libcgns asserts
//! on a malformed ADF header, fuzzing found) is one error naming the file rather than the end of tetvr.
//! The child reads, writes the cell soup (or its error) down a pipe as its arrays' bytes, and exits;
//! the parent reads it as it comes, or reports how the child died.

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
            let status = match encode(&result, unsafe { std::fs::File::from_raw_fd(writer) }) {
                Ok(()) => 0,
                Err(_) => 1,
            };
            unsafe { libc::_exit(status) }
        }
        child => {
            unsafe { libc::close(writer) };
            let mut pipe = std::io::BufReader::with_capacity(1 << 20, unsafe { std::fs::File::from_raw_fd(reader) });
            let decoded = decode(&mut pipe);
            drop(pipe);
            let mut status = 0;
            unsafe { libc::waitpid(child, &mut status, 0) };
            if libc::WIFSIGNALED(status) {
                let signal = libc::WTERMSIG(status);
                return Err(Error::format(path, None, format!("the {library} library crashed reading this file (signal {signal}{}): it is malformed or not one the library can read", if signal == libc::SIGABRT { ", an assertion" } else { "" })));
            }
            if !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
                return Err(Error::format(path, None, format!("the process reading it with the {library} library failed")));
            }
            match decoded {
                Ok(Ok(raw)) => Ok(raw),
                Ok(Err(Sent::Usage(m))) => Err(Error::Usage(m)),
                Ok(Err(Sent::Format(m))) => Err(Error::format(path, None, m)),
                Err(_) => Err(Error::format(path, None, "the process reading it sent back a broken result")),
            }
        }
    }
}

/// The soup goes down the pipe as its arrays' own bytes (parent and child are one program, so one
/// byte order and layout), each after its length: no per-value encoding, no copy of the whole result.
struct Writer<W: Write>(W);

impl<W: Write> Writer<W> {
    fn u8(&mut self, v: u8) -> std::io::Result<()> {
        self.0.write_all(&[v])
    }
    fn len(&mut self, n: usize) -> std::io::Result<()> {
        self.0.write_all(&(n as u64).to_ne_bytes())
    }
    fn slice<T: bytemuck::Pod>(&mut self, v: &[T]) -> std::io::Result<()> {
        self.len(v.len())?;
        self.0.write_all(bytemuck::cast_slice(v))
    }
    fn str(&mut self, s: &str) -> std::io::Result<()> {
        self.slice(s.as_bytes())
    }
    fn association(&mut self, a: Association) -> std::io::Result<()> {
        self.u8(match a {
            Association::Point => 0,
            Association::Cell => 1,
        })
    }
}

fn encode(result: &Result<RawMesh>, out: impl Write) -> std::io::Result<()> {
    let mut w = Writer(std::io::BufWriter::with_capacity(1 << 20, out));
    let raw = match result {
        Err(Error::Usage(m)) => {
            w.u8(1)?;
            w.str(m)?;
            return w.0.flush();
        }
        Err(Error::Format { message, .. }) | Err(Error::Mesh { message, .. }) => {
            w.u8(2)?;
            w.str(message)?;
            return w.0.flush();
        }
        Err(e) => {
            w.u8(2)?;
            w.str(&e.to_string())?;
            return w.0.flush();
        }
        Ok(raw) => raw,
    };
    w.u8(0)?;
    w.slice(&raw.points)?;
    w.slice(&raw.cell_types)?;
    w.slice(&raw.cell_offsets)?;
    w.slice(&raw.connectivity)?;
    w.len(raw.fields.len())?;
    for f in &raw.fields {
        w.str(&f.name)?;
        w.association(f.association)?;
        w.len(f.components)?;
        w.slice(&f.values)?;
    }
    w.len(raw.available_fields.len())?;
    for (n, a) in &raw.available_fields {
        w.str(n)?;
        w.association(*a)?;
    }
    w.len(raw.warnings.len())?;
    for s in &raw.warnings {
        w.str(s)?;
    }
    w.len(raw.metadata.len())?;
    for (n, v) in &raw.metadata {
        w.str(n)?;
        w.slice(v)?;
    }
    w.len(raw.welded_points)?;
    w.len(raw.exact.len())?;
    for (n, a, v) in &raw.exact {
        w.str(n)?;
        w.association(*a)?;
        w.slice(v)?;
    }
    w.0.flush()
}

/// An error the child sent instead of a soup.
enum Sent {
    Usage(String),
    Format(String),
}

struct Reader<R: Read>(R);

impl<R: Read> Reader<R> {
    fn u8(&mut self) -> std::io::Result<u8> {
        let mut b = [0u8];
        self.0.read_exact(&mut b)?;
        Ok(b[0])
    }
    fn len(&mut self) -> std::io::Result<usize> {
        let mut b = [0u8; 8];
        self.0.read_exact(&mut b)?;
        Ok(u64::from_ne_bytes(b) as usize)
    }
    /// An array, grown a chunk at a time: a stream cut short (the child died writing) costs no more
    /// memory than what it sent.
    fn vec<T: bytemuck::Pod>(&mut self) -> std::io::Result<Vec<T>> {
        const CHUNK: usize = 1 << 20;
        let n = self.len()?;
        let mut out: Vec<T> = Vec::new();
        while out.len() < n {
            let take = (n - out.len()).min(CHUNK);
            let from = out.len();
            out.resize(from + take, T::zeroed());
            self.0.read_exact(bytemuck::cast_slice_mut(&mut out[from..]))?;
        }
        Ok(out)
    }
    fn str(&mut self) -> std::io::Result<String> {
        self.vec::<u8>().map(|b| String::from_utf8_lossy(&b).into_owned())
    }
    fn association(&mut self) -> std::io::Result<Association> {
        Ok(if self.u8()? == 0 { Association::Point } else { Association::Cell })
    }
}

fn decode(pipe: impl Read) -> std::io::Result<std::result::Result<RawMesh, Sent>> {
    let mut r = Reader(pipe);
    match r.u8()? {
        1 => return Ok(Err(Sent::Usage(r.str()?))),
        2 => return Ok(Err(Sent::Format(r.str()?))),
        _ => {}
    }
    let points = r.vec()?;
    let cell_types = r.vec()?;
    let cell_offsets = r.vec()?;
    let connectivity = r.vec()?;
    let mut fields = Vec::new();
    for _ in 0..r.len()? {
        let (name, association, components) = (r.str()?, r.association()?, r.len()?);
        fields.push(RawField { name, association, components, values: r.vec()? });
    }
    let mut available_fields = Vec::new();
    for _ in 0..r.len()? {
        available_fields.push((r.str()?, r.association()?));
    }
    let warnings = (0..r.len()?).map(|_| r.str()).collect::<std::io::Result<_>>()?;
    let mut metadata = Vec::new();
    for _ in 0..r.len()? {
        metadata.push((r.str()?, r.vec()?));
    }
    let welded_points = r.len()?;
    let mut exact = Vec::new();
    for _ in 0..r.len()? {
        exact.push((r.str()?, r.association()?, r.vec()?));
    }
    Ok(Ok(RawMesh { points, cell_types, cell_offsets, connectivity, fields, available_fields, warnings, metadata, welded_points, exact }))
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
