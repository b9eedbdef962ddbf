//! OpenFOAM's file format: a `FoamFile` header dictionary, then entries (`key value;`, `key { ... }`)
//! or, for mesh files, one list. Lists are `N ( ... )` (ASCII elements, or in a binary file N elements'
//! raw little-endian bytes), `N { value }` (uniform) or a bare `( ... )`. Labels are 32 or 64 bits and
//! scalars 32 or 64 bits as the header's `arch` says ("LSB;label=32;scalar=64", the default).
//!
//! Every count is checked against the bytes left before anything is allocated.

use crate::error::{Error, Location, Result};
use std::path::Path;

/// What the `FoamFile` header says.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    pub binary: bool,
    pub class: String,
    pub label_bytes: usize,
    pub scalar_bytes: usize,
}

/// Numbers read from a list: `width` per element (1 for labels and scalars, 3 for vectors), or ragged
/// (a `faceList`'s `4(a b c d)` elements) with `offsets` (len + 1) into `values`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Numbers {
    pub values: Vec<f64>,
    pub width: usize,
    pub offsets: Option<Vec<usize>>,
}

impl Numbers {
    pub fn len(&self) -> usize {
        match &self.offsets {
            Some(o) => o.len() - 1,
            None => self.values.len() / self.width.max(1),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An entry's value, as far as the reader needs it: its words and numbers in order, its list (a
/// `nonuniform` field or any sized list) and its sub-dictionary.
#[derive(Debug, Clone, Default)]
pub struct Value {
    pub words: Vec<String>,
    pub numbers: Vec<f64>,
    pub list: Option<Numbers>,
    pub dict: Option<Vec<(String, Value)>>,
}

impl Value {
    pub fn word(&self, k: usize) -> Option<&str> {
        self.words.get(k).map(String::as_str)
    }
}

pub fn find<'a>(entries: &'a [(String, Value)], key: &str) -> Option<&'a Value> {
    entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
}

/// The element of a list: its size in bytes in a binary file and its components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Element {
    Label,
    Scalars(usize),
}

/// The largest label tetvr takes: one below u32's largest, which `RawMesh` keeps for "out of range".
pub const MAX_LABEL: u32 = u32::MAX - 1;

pub struct Parser<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    pub header: Header,
}

impl<'a> Parser<'a> {
    /// Parse the header; the parser then stands at the body.
    pub fn new(path: &'a Path, data: &'a [u8]) -> Result<Parser<'a>> {
        let mut p = Parser { path, data, pos: 0, header: Header { binary: false, class: String::new(), label_bytes: 4, scalar_bytes: 8 } };
        p.skip_space();
        if p.token()? != "FoamFile" {
            return Err(p.error("no FoamFile header: not an OpenFOAM file"));
        }
        let Value { dict: Some(header), .. } = p.value()? else {
            return Err(p.error("FoamFile is not a dictionary"));
        };
        let word = |k: &str| find(&header, k).and_then(|v| v.word(0)).map(|w| w.trim_matches('"').to_string());
        p.header.binary = match word("format").as_deref() {
            Some("binary") => true,
            Some("ascii") | None => false,
            Some(f) => return Err(p.error(format!("format '{f}': OpenFOAM files are ascii or binary"))),
        };
        p.header.class = word("class").unwrap_or_default();
        if let Some(arch) = word("arch") {
            for part in arch.split(';') {
                let bits = |key: &str| part.strip_prefix(key).and_then(|b| b.parse::<usize>().ok());
                if let Some(b) = bits("label=") {
                    p.header.label_bytes = b / 8;
                }
                if let Some(b) = bits("scalar=") {
                    p.header.scalar_bytes = b / 8;
                }
            }
            if !matches!(p.header.label_bytes, 4 | 8) || !matches!(p.header.scalar_bytes, 4 | 8) {
                return Err(p.error(format!("arch '{arch}': tetvr reads 32- and 64-bit labels and scalars")));
            }
            if arch.contains("MSB") {
                return Err(p.error(format!("arch '{arch}': big-endian binary files are not supported")));
            }
        }
        Ok(p)
    }

    pub fn error(&self, message: impl Into<String>) -> Error {
        let line = 1 + self.data[..self.pos.min(self.data.len())].iter().filter(|&&b| b == b'\n').count();
        Error::format(self.path, Some(Location::Line(line)), message)
    }

    fn skip_space(&mut self) {
        loop {
            while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            let rest = &self.data[self.pos..];
            if rest.starts_with(b"//") {
                self.pos += rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            } else if rest.starts_with(b"/*") {
                self.pos += rest.windows(2).position(|w| w == b"*/").map_or(rest.len(), |k| k + 2);
            } else {
                return;
            }
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.data.get(self.pos).copied()
    }

    fn expect(&mut self, c: u8) -> Result<()> {
        match self.peek() {
            Some(b) if b == c => {
                self.pos += 1;
                Ok(())
            }
            Some(b) => Err(self.error(format!("expected '{}', found '{}'", c as char, b as char))),
            None => Err(self.error(format!("expected '{}', found the end of the file", c as char))),
        }
    }

    /// A word, number or quoted string (quotes kept).
    fn token(&mut self) -> Result<String> {
        self.skip_space();
        let start = self.pos;
        if self.data.get(start) == Some(&b'"') {
            let end = self.data[start + 1..].iter().position(|&b| b == b'"').ok_or_else(|| self.error("a string is not closed"))?;
            self.pos = start + end + 2;
        } else {
            while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() && !b"(){};[]\"".contains(&self.data[self.pos]) {
                self.pos += 1;
            }
        }
        if self.pos == start {
            return Err(self.error(match self.data.get(start) {
                Some(&b) => format!("unexpected '{}'", b as char),
                None => "unexpected end of the file".into(),
            }));
        }
        Ok(String::from_utf8_lossy(&self.data[start..self.pos]).into_owned())
    }

    /// Entries up to the end of the file or a closing '}'.
    pub fn entries(&mut self) -> Result<Vec<(String, Value)>> {
        let mut out = Vec::new();
        while let Some(c) = self.peek() {
            if c == b'}' {
                break;
            }
            let key = self.token()?;
            let value = self.value()?;
            out.push((key, value));
        }
        Ok(out)
    }

    /// The body of a `polyBoundaryMesh`: `N ( name { ... } ... )`.
    pub fn entries_in_list(&mut self) -> Result<Vec<(String, Value)>> {
        if self.peek() != Some(b'(') {
            self.number()?;
        }
        self.expect(b'(')?;
        let mut out = Vec::new();
        while self.peek().is_some_and(|c| c != b')') {
            let key = self.token()?;
            out.push((key, self.value()?));
        }
        self.expect(b')')?;
        Ok(out)
    }

    /// A value: up to ';' or a whole '{ ... }' dictionary.
    fn value(&mut self) -> Result<Value> {
        let mut v = Value::default();
        let mut list_element = None;
        loop {
            match self.peek() {
                None => return Err(self.error("an entry is not ended by ';'")),
                Some(b';') => {
                    self.pos += 1;
                    return Ok(v);
                }
                Some(b'{') => {
                    self.pos += 1;
                    v.dict = Some(self.entries()?);
                    self.expect(b'}')?;
                    return Ok(v);
                }
                Some(b'[') => {
                    // Dimensions: [0 2 -2 0 0 0 0].
                    let end = self.data[self.pos..].iter().position(|&b| b == b']').ok_or_else(|| self.error("'[' is not closed"))?;
                    self.pos += end + 1;
                }
                Some(b'(') if self.words_follow() => self.skip_group()?,
                Some(b'(') => {
                    let element = list_element.take().unwrap_or(Element::Scalars(1));
                    v.list = Some(self.bare_list(element)?);
                }
                Some(_) => {
                    let t = self.token()?;
                    if let Ok(n) = t.parse::<f64>() {
                        if matches!(self.peek(), Some(b'(') | Some(b'{')) && n.fract() == 0.0 && n >= 0.0 {
                            // A list of words (`inGroups 1(wall)`) is skipped; only a `List<T>` may be binary.
                            match list_element.take() {
                                None if self.words_follow() => self.skip_group()?,
                                None => v.list = Some(self.ascii(|p| p.sized_list(n as usize, Element::Scalars(1)))?),
                                Some(element) => v.list = Some(self.sized_list(n as usize, element)?),
                            }
                            continue;
                        }
                        v.numbers.push(n);
                    } else {
                        list_element = match t.as_str() {
                            "List<scalar>" => Some(Element::Scalars(1)),
                            "List<vector>" => Some(Element::Scalars(3)),
                            "List<symmTensor>" => Some(Element::Scalars(6)),
                            "List<tensor>" => Some(Element::Scalars(9)),
                            "List<label>" => Some(Element::Label),
                            _ => list_element,
                        };
                        v.words.push(t);
                    }
                }
            }
        }
    }

    /// Whether the '(' here opens a list of words rather than numbers.
    fn words_follow(&mut self) -> bool {
        let save = self.pos;
        self.pos += 1;
        let next = self.peek();
        self.pos = save;
        next.is_some_and(|c| c.is_ascii_alphabetic() || c == b'"')
    }

    /// Skip a balanced `( ... )` of ASCII tokens.
    fn skip_group(&mut self) -> Result<()> {
        let mut depth = 0usize;
        loop {
            match self.peek() {
                None => return Err(self.error("a '(' is not closed")),
                Some(b'(') => depth += 1,
                Some(b')') => depth -= 1,
                Some(_) => {
                    self.token()?;
                    continue;
                }
            }
            self.pos += 1;
            if depth == 0 {
                return Ok(());
            }
        }
    }

    /// Run `f` reading ASCII, whatever the file's format.
    fn ascii<T>(&mut self, f: impl FnOnce(&mut Self) -> Result<T>) -> Result<T> {
        let binary = std::mem::replace(&mut self.header.binary, false);
        let out = f(self);
        self.header.binary = binary;
        out
    }

    /// A list of labels (a mesh file's body, or the next list in it) as integers: a binary one decoded
    /// straight from its bytes. Labels count points, faces and cells, all of which tetvr numbers in
    /// u32: negative labels and labels past `MAX_LABEL` are refused.
    pub fn labels(&mut self) -> Result<Vec<u32>> {
        let n = match self.peek() {
            Some(b'(') => None,
            _ => {
                let t = self.token()?;
                Some(t.parse::<usize>().map_err(|_| self.error(format!("expected a list's length, found '{t}'")))?)
            }
        };
        let (Some(n), true) = (n, self.header.binary) else {
            let list = match n {
                Some(n) => self.sized_list(n, Element::Label)?,
                None => self.bare_list(Element::Label)?,
            };
            return list.values.iter().map(|&v| if v >= 0.0 && v.fract() == 0.0 && v <= MAX_LABEL as f64 { Ok(v as u32) } else { Err(self.refused_label(v)) }).collect();
        };
        if self.peek() == Some(b'{') {
            return self.sized_list(n, Element::Label)?.values.iter().map(|&v| if v >= 0.0 && v <= MAX_LABEL as f64 { Ok(v as u32) } else { Err(self.refused_label(v)) }).collect();
        }
        self.expect(b'(')?;
        let size = self.header.label_bytes;
        let bytes = n.checked_mul(size).filter(|&b| b <= self.data.len() - self.pos).ok_or_else(|| self.error(format!("a binary list of {n} labels runs past the end of the file")))?;
        let raw = &self.data[self.pos..self.pos + bytes];
        let out: Vec<u32> = raw
            .chunks_exact(size)
            .map(|c| if size == 4 { i32::from_le_bytes(c.try_into().unwrap()) as i64 } else { i64::from_le_bytes(c.try_into().unwrap()) })
            .map(|v| u32::try_from(v).ok().filter(|&v| v <= MAX_LABEL).ok_or(v))
            .collect::<std::result::Result<_, i64>>()
            .map_err(|v| self.refused_label(v as f64))?;
        self.pos += bytes;
        self.expect(b')')?;
        Ok(out)
    }

    fn refused_label(&self, v: f64) -> Error {
        self.error(format!("label {v} is not a whole number from 0 to {MAX_LABEL} (tetvr's limit)"))
    }

    /// The body of a mesh file: one list of `element`s.
    pub fn list(&mut self, element: Element) -> Result<Numbers> {
        match self.peek() {
            Some(b'(') => self.bare_list(element),
            _ => {
                let t = self.token()?;
                let n = t.parse::<usize>().map_err(|_| self.error(format!("expected a list's length, found '{t}'")))?;
                self.sized_list(n, element)
            }
        }
    }

    fn width(element: Element) -> usize {
        match element {
            Element::Label => 1,
            Element::Scalars(k) => k,
        }
    }

    fn sized_list(&mut self, n: usize, element: Element) -> Result<Numbers> {
        let width = Self::width(element);
        if self.peek() == Some(b'{') {
            // Uniform: N{value}.
            self.pos += 1;
            let one = self.elements(1, width)?;
            self.expect(b'}')?;
            // Bounded as every reader's heap is (`io::inputs`): 64 MiB plus 256 bytes per input byte.
            if n.saturating_mul(width) > (8 << 20) + self.data.len().saturating_mul(32) {
                return Err(self.error(format!("a uniform list of {n} elements is too long for this file")));
            }
            return Ok(Numbers { values: one.values.iter().copied().cycle().take(n * width).collect(), width, offsets: None });
        }
        self.expect(b'(')?;
        let numbers = if self.header.binary && n > 0 {
            let size = match element {
                Element::Label => self.header.label_bytes,
                Element::Scalars(k) => k * self.header.scalar_bytes,
            };
            let bytes = n.checked_mul(size).filter(|&b| b <= self.data.len() - self.pos).ok_or_else(|| self.error(format!("a binary list of {n} elements runs past the end of the file")))?;
            let raw = &self.data[self.pos..self.pos + bytes];
            self.pos += bytes;
            let one = if element == Element::Label { self.header.label_bytes } else { self.header.scalar_bytes };
            let values = raw
                .chunks_exact(one)
                .map(|c| match (element == Element::Label, one) {
                    (true, 4) => i32::from_le_bytes(c.try_into().unwrap()) as f64,
                    (true, _) => i64::from_le_bytes(c.try_into().unwrap()) as f64,
                    (false, 4) => f32::from_le_bytes(c.try_into().unwrap()) as f64,
                    (false, _) => f64::from_le_bytes(c.try_into().unwrap()),
                })
                .collect();
            Numbers { values, width, offsets: None }
        } else {
            let left = self.data.len() - self.pos;
            if n > left / 2 {
                return Err(self.error(format!("a list of {n} elements is more than the {left} bytes left can hold")));
            }
            self.elements(n, width)?
        };
        self.expect(b')')?;
        Ok(numbers)
    }

    /// `( ... )` without a length: ASCII elements up to the ')'.
    fn bare_list(&mut self, element: Element) -> Result<Numbers> {
        self.expect(b'(')?;
        let numbers = self.elements(usize::MAX, Self::width(element))?;
        self.expect(b')')?;
        Ok(numbers)
    }

    /// Up to `n` ASCII elements (stopping at ')'): numbers, `(a b c)` tuples or `k(a b ...)` sized
    /// sub-lists (faces).
    fn elements(&mut self, n: usize, width: usize) -> Result<Numbers> {
        let mut out = Numbers { values: Vec::new(), width, offsets: None };
        let mut count = 0;
        while count < n {
            match self.peek() {
                Some(b')') | None => break,
                Some(b'(') => {
                    self.pos += 1;
                    while self.peek() != Some(b')') {
                        out.values.push(self.number()?);
                    }
                    self.pos += 1;
                }
                Some(_) => {
                    let v = self.number()?;
                    if self.peek() == Some(b'(') && v.fract() == 0.0 && v >= 0.0 {
                        // A face: k(a b c ...).
                        self.pos += 1;
                        let offsets = out.offsets.get_or_insert_with(|| vec![0]);
                        let start = out.values.len();
                        while self.peek() != Some(b')') {
                            out.values.push(self.number()?);
                        }
                        self.pos += 1;
                        if out.values.len() - start != v as usize {
                            return Err(self.error(format!("a face of {v} points lists {}", out.values.len() - start)));
                        }
                        offsets.push(out.values.len());
                    } else {
                        out.values.push(v);
                    }
                }
            }
            count += 1;
        }
        if n != usize::MAX && count != n {
            return Err(self.error(format!("a list of {n} elements holds {count}")));
        }
        if out.offsets.is_none() && out.values.len() != count * width && count > 0 {
            return Err(self.error(format!("{count} elements of {width} components hold {} numbers", out.values.len())));
        }
        Ok(out)
    }

    fn number(&mut self) -> Result<f64> {
        let t = self.token()?;
        t.parse::<f64>().map_err(|_| self.error(format!("expected a number, found '{t}'")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "FoamFile\n{\n version 2.0;\n format ascii;\n class volScalarField;\n object p;\n}\n";

    #[test]
    fn fields_uniform_and_nonuniform_with_boundary_patches() {
        let text = format!("{HEADER}// comment\ndimensions [0 2 -2 0 0 0 0];\ninternalField nonuniform List<scalar> 3(1 2.5 -3e2);\n/* block */ boundaryField\n{{\n wall {{ type fixedValue; value uniform 7; }}\n out {{ type zeroGradient; }}\n}}\n");
        let mut p = Parser::new(Path::new("p"), text.as_bytes()).unwrap();
        assert_eq!(p.header.class, "volScalarField");
        let e = p.entries().unwrap();
        assert_eq!(find(&e, "internalField").unwrap().list.as_ref().unwrap().values, vec![1.0, 2.5, -300.0]);
        let patches = find(&e, "boundaryField").unwrap().dict.as_ref().unwrap();
        let wall = find(patches, "wall").unwrap().dict.as_ref().unwrap();
        assert_eq!(find(wall, "value").unwrap().numbers, vec![7.0]);
    }

    #[test]
    fn vectors_faces_and_binary_lists() {
        let text = format!("{HEADER}internalField nonuniform List<vector> 2((1 2 3) (4 5 6));\nfaces 2(4(0 1 2 3) 3(4 5 6));\n");
        let mut p = Parser::new(Path::new("U"), text.as_bytes()).unwrap();
        let e = p.entries().unwrap();
        let u = find(&e, "internalField").unwrap().list.clone().unwrap();
        assert_eq!((u.width, u.len()), (3, 2));
        let f = find(&e, "faces").unwrap().list.clone().unwrap();
        assert_eq!((f.len(), f.offsets.clone().unwrap()), (2, vec![0, 4, 7]));
        let mut binary = b"FoamFile { format binary; class labelList; arch \"LSB;label=64;scalar=32\"; }\n2\n(".to_vec();
        binary.extend(7i64.to_le_bytes());
        binary.extend((-1i64).to_le_bytes());
        binary.extend(b")\n");
        let mut p = Parser::new(Path::new("owner"), &binary).unwrap();
        assert_eq!(p.header.label_bytes, 8);
        assert_eq!(p.list(Element::Label).unwrap().values, vec![7.0, -1.0]);
    }

    #[test]
    fn lying_counts_and_broken_files_are_errors_with_a_line() {
        let mut p = Parser::new(Path::new("owner"), b"FoamFile { format binary; class labelList; }\n999999999\n(abc)").unwrap();
        let e = p.list(Element::Label).unwrap_err().to_string();
        assert!(e.contains("past the end"), "{e}");
        let e = Parser::new(Path::new("x"), b"points 3(1 2 3);").err().unwrap().to_string();
        assert!(e.contains("FoamFile"), "{e}");
        let text = format!("{HEADER}internalField nonuniform List<scalar> 3(1 2);\n");
        let e = Parser::new(Path::new("p"), text.as_bytes()).unwrap().entries().unwrap_err().to_string();
        assert!(e.contains("3 elements holds 2") && e.contains("line"), "{e}");
    }
}
