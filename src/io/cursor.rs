//! A byte cursor for the line-oriented formats (legacy VTK, Gmsh, TetGen): whitespace-separated tokens
//! with line numbers for errors, and raw binary runs for the formats that mix the two.

use crate::error::{Error, Location, Result};
use std::path::Path;
use std::str::FromStr;

pub struct Cursor<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    line: usize,
    /// Characters that start a comment running to the end of the line (TetGen's '#').
    comment: Option<u8>,
}

impl<'a> Cursor<'a> {
    pub fn new(path: &'a Path, data: &'a [u8]) -> Self {
        Cursor { path, data, pos: 0, line: 1, comment: None }
    }

    pub fn with_comments(mut self, c: u8) -> Self {
        self.comment = Some(c);
        self
    }

    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::format(self.path, Some(Location::Line(self.line)), message)
    }

    /// A count read from the file, refused where the bytes left cannot hold that many items of at least
    /// `min_bytes` each: nothing is allocated on a lying header's word.
    pub fn plausible(&self, count: usize, min_bytes: usize, what: &str) -> Result<usize> {
        let left = self.data.len().saturating_sub(self.pos);
        if count > left / min_bytes.max(1) {
            return Err(self.error(format!("{what} is {count}, more than the {left} bytes left in the file can hold")));
        }
        Ok(count)
    }

    pub fn error_at_byte(&self, message: impl Into<String>) -> Error {
        Error::format(self.path, Some(Location::Byte(self.pos)), message)
    }

    fn skip_space(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            if Some(b) == self.comment {
                while self.pos < self.data.len() && self.data[self.pos] != b'\n' {
                    self.pos += 1;
                }
            } else if b.is_ascii_whitespace() {
                if b == b'\n' {
                    self.line += 1;
                }
                self.pos += 1;
            } else {
                break;
            }
        }
    }

    /// The next token, or None at the end of the file.
    pub fn try_token(&mut self) -> Option<&'a str> {
        self.skip_space();
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return None;
        }
        // Non-UTF-8 bytes where a token belongs mean binary data where text was expected.
        Some(std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("<binary data>"))
    }

    pub fn token(&mut self, expected: &str) -> Result<&'a str> {
        self.try_token().ok_or_else(|| self.error(format!("unexpected end of file, expected {expected}")))
    }

    pub fn parse<T: FromStr>(&mut self, expected: &str) -> Result<T> {
        let t = self.token(expected)?;
        t.parse().map_err(|_| self.error(format!("expected {expected}, found '{}'", clip(t))))
    }

    pub fn expect(&mut self, keyword: &str) -> Result<()> {
        let t = self.token(keyword)?;
        if t.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            Err(self.error(format!("expected '{keyword}', found '{}'", clip(t))))
        }
    }

    /// The rest of the current line (without its newline), consuming the newline.
    pub fn line(&mut self) -> &'a str {
        let start = self.pos;
        while self.pos < self.data.len() && self.data[self.pos] != b'\n' {
            self.pos += 1;
        }
        let text = std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("");
        if self.pos < self.data.len() {
            self.pos += 1;
            self.line += 1;
        }
        text.trim_end_matches('\r')
    }

    /// `n` raw bytes, starting right after the current line's newline when `after_line` is set
    /// (binary blocks follow their header line).
    pub fn bytes(&mut self, n: usize, after_line: bool, what: &str) -> Result<&'a [u8]> {
        if after_line {
            self.line();
        }
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or_else(|| {
            self.error_at_byte(format!("file ends inside {what}: needs {n} bytes, {} left", self.data.len() - self.pos))
        })?;
        let b = &self.data[self.pos..end];
        self.pos = end;
        Ok(b)
    }

    /// Skip to just after the next occurrence of `marker` (used to skip sections tetvr does not read).
    pub fn skip_past(&mut self, marker: &[u8]) -> Result<()> {
        let rest = &self.data[self.pos..];
        match rest.windows(marker.len()).position(|w| w == marker) {
            Some(i) => {
                self.line += rest[..i + marker.len()].iter().filter(|&&b| b == b'\n').count();
                self.pos += i + marker.len();
                Ok(())
            }
            None => Err(self.error(format!("missing '{}'", String::from_utf8_lossy(marker)))),
        }
    }
}

/// Shorten a token for an error message.
pub fn clip(t: &str) -> String {
    if t.len() > 40 {
        format!("{}...", &t[..t.char_indices().nth(40).map(|c| c.0).unwrap_or(t.len())])
    } else {
        t.to_string()
    }
}
