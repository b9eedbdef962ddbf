//! Triangle surfaces for meshing: STL (stl_io), OBJ (tobj), PLY (ply-rs-bw), OFF (a few lines, by hand:
//! no maintained crate reads it). Polygons are fanned into triangles; STL's unshared corners are welded.

use crate::error::{Error, Result};
use std::path::Path;

#[derive(Debug, Clone, Default)]
pub struct Surface {
    pub points: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

pub const SURFACE_FORMATS: &str = ".stl (ascii or binary), .obj, .ply (ascii or binary), .off";

pub fn read_surface(path: &Path) -> Result<Surface> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_surface(path, &data)
}

/// A surface from the bytes of a file (its extension picks the format; the path names it in errors):
/// every triangle's corners are points of the surface and every coordinate is finite.
pub fn parse_surface(path: &Path, data: &[u8]) -> Result<Surface> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let fail = |m: String| Error::format(path, None, m);
    let surface = match ext.as_str() {
        "stl" => {
            let m = stl_io::read_stl(&mut std::io::Cursor::new(data)).map_err(|e| fail(format!("not a readable STL file: {e}")))?;
            Surface {
                points: m.vertices.iter().map(|v| [v[0] as f64, v[1] as f64, v[2] as f64]).collect(),
                triangles: m.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect(),
            }
        }
        "obj" => {
            let opts = tobj::LoadOptions { triangulate: true, ignore_points: true, ignore_lines: true, ..Default::default() };
            // Materials are not read: a surface for meshing needs none.
            let (models, _) = tobj::load_obj_buf(&mut std::io::BufReader::new(data), &opts, |_| Err(tobj::LoadError::OpenFileFailed))
                .map_err(|e| fail(format!("not a readable OBJ file: {e}")))?;
            let mut s = Surface::default();
            for m in models {
                let base = s.points.len() as u32;
                s.points.extend(m.mesh.positions.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
                s.triangles.extend(m.mesh.indices.chunks_exact(3).map(|t| [t[0].saturating_add(base), t[1].saturating_add(base), t[2].saturating_add(base)]));
            }
            s
        }
        "ply" => read_ply(path, data)?,
        "off" => read_off(path, data)?,
        _ => return Err(fail(format!("unknown surface type '.{ext}': tetvr meshes {SURFACE_FORMATS}"))),
    };
    if surface.triangles.is_empty() {
        return Err(fail("the surface has no triangles".into()));
    }
    if let Some((i, t)) = surface.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v as usize >= surface.points.len())) {
        return Err(fail(format!("triangle {i} uses point {} but the surface has {} points", t.iter().max().unwrap(), surface.points.len())));
    }
    if let Some(i) = surface.points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(fail(format!("point {i} has a non-finite coordinate {:?}", surface.points[i])));
    }
    Ok(surface)
}

fn fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[k], polygon[k + 1]]);
    }
}

/// Every `element NAME COUNT` of a PLY header whose COUNT the bytes after the header cannot hold (each
/// element takes at least one byte), refused before the parser reserves room for it.
fn check_ply_counts(path: &Path, data: &[u8]) -> Result<()> {
    let Some(end) = data.windows(10).position(|w| w == b"end_header") else { return Ok(()) };
    let body = data.len() - end;
    for line in String::from_utf8_lossy(&data[..end]).lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if let ["element", name, count] = words[..] {
            if count.parse::<u64>().is_ok_and(|n| n > body as u64) {
                return Err(Error::format(path, None, format!("element '{}' claims {count} entries, more than the {body} bytes after the header can hold", super::cursor::clip(name))));
            }
        }
    }
    Ok(())
}

fn read_ply(path: &Path, data: &[u8]) -> Result<Surface> {
    use ply_rs_bw::ply::Property;
    let fail = |m: String| Error::format(path, None, m);
    check_ply_counts(path, data)?;
    let ply = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new()
        .read_ply(&mut std::io::Cursor::new(data))
        .map_err(|e| fail(format!("not a readable PLY file: {e}")))?;
    let scalar = |p: Option<&Property>| -> Option<f64> {
        Some(match p? {
            Property::Float(v) => *v as f64,
            Property::Double(v) => *v,
            Property::Int(v) => *v as f64,
            Property::UInt(v) => *v as f64,
            Property::Short(v) => *v as f64,
            Property::UShort(v) => *v as f64,
            Property::Char(v) => *v as f64,
            Property::UChar(v) => *v as f64,
            _ => return None,
        })
    };
    let mut s = Surface::default();
    let vertices = ply.payload.get("vertex").ok_or_else(|| fail("no 'vertex' element".into()))?;
    for (i, v) in vertices.iter().enumerate() {
        let c = |k: &str| scalar(v.get(k)).ok_or_else(|| fail(format!("vertex {i} has no numeric '{k}'")));
        s.points.push([c("x")?, c("y")?, c("z")?]);
    }
    let faces = ply.payload.get("face").ok_or_else(|| fail("no 'face' element".into()))?;
    for (i, face) in faces.iter().enumerate() {
        let list = face.get("vertex_indices").or_else(|| face.get("vertex_index"));
        let ids: Vec<u32> = match list {
            Some(Property::ListInt(v)) => v.iter().map(|&x| x as u32).collect(),
            Some(Property::ListUInt(v)) => v.clone(),
            Some(Property::ListShort(v)) => v.iter().map(|&x| x as u32).collect(),
            Some(Property::ListUShort(v)) => v.iter().map(|&x| x as u32).collect(),
            Some(Property::ListChar(v)) => v.iter().map(|&x| x as u32).collect(),
            Some(Property::ListUChar(v)) => v.iter().map(|&x| x as u32).collect(),
            _ => return Err(fail(format!("face {i} has no integer 'vertex_indices' list"))),
        };
        fan(&ids, &mut s.triangles);
    }
    Ok(s)
}

fn read_off(path: &Path, data: &[u8]) -> Result<Surface> {
    let mut c = super::cursor::Cursor::new(path, data).with_comments(b'#');
    let head = c.token("OFF")?;
    if !head.ends_with("OFF") {
        return Err(c.error(format!("expected the OFF header, found '{}'", super::cursor::clip(head))));
    }
    let nv: usize = c.parse("the vertex count")?;
    let nf: usize = c.parse("the face count")?;
    c.parse::<usize>("the edge count")?;
    let mut s = Surface::default();
    for _ in 0..nv {
        s.points.push([c.parse("x")?, c.parse("y")?, c.parse("z")?]);
    }
    let mut ids = Vec::new();
    for _ in 0..nf {
        let n: usize = c.parse("a face's vertex count")?;
        ids.clear();
        for _ in 0..n {
            ids.push(c.parse::<u32>("a vertex index")?);
        }
        fan(&ids, &mut s.triangles);
        // Optional per-face colour values run to the end of the line.
        c.line();
    }
    Ok(s)
}
