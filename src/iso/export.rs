//! Isosurface export: PLY (binary little-endian, with normals and an optional per-vertex scalar), OBJ
//! (with normals) and STL (binary, via stl_io). Positions are written in world coordinates.

use super::IsoSurface;
use crate::{Error, Result};
use glam::{DVec3, Vec3};
use std::io::Write;
use std::path::Path;

pub const ISO_FORMATS: &str = ".ply (binary, normals, optional scalar), .obj, .stl (binary)";

fn world(s: &IsoSurface, origin: DVec3, i: usize) -> [f64; 3] {
    (Vec3::from_array(s.positions[i]).as_dvec3() + origin).to_array()
}

pub fn write_surface(path: &Path, s: &IsoSurface, origin: DVec3, scalar_name: Option<&str>) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let io = |e: std::io::Error| Error::io(path, e);
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    match ext.as_str() {
        "ply" => {
            let scalar = s.colour_values.as_ref().zip(scalar_name);
            let mut header = format!(
                "ply\nformat binary_little_endian 1.0\ncomment tetvr isosurface\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\n",
                s.positions.len()
            );
            if let Some((_, name)) = scalar {
                header += &format!("property float {}\n", name.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_"));
            }
            header += &format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", s.triangles.len());
            w.write_all(header.as_bytes()).map_err(io)?;
            for i in 0..s.positions.len() {
                for c in world(s, origin, i) {
                    w.write_all(&c.to_le_bytes()).map_err(io)?;
                }
                for c in s.normals[i] {
                    w.write_all(&c.to_le_bytes()).map_err(io)?;
                }
                if let Some((values, _)) = scalar {
                    w.write_all(&values[i].to_le_bytes()).map_err(io)?;
                }
            }
            for t in &s.triangles {
                w.write_all(&[3u8]).map_err(io)?;
                for &v in t {
                    w.write_all(&(v as i32).to_le_bytes()).map_err(io)?;
                }
            }
        }
        "obj" => {
            writeln!(w, "# tetvr isosurface: {} vertices, {} triangles", s.positions.len(), s.triangles.len()).map_err(io)?;
            for i in 0..s.positions.len() {
                let p = world(s, origin, i);
                writeln!(w, "v {} {} {}", p[0], p[1], p[2]).map_err(io)?;
            }
            for n in &s.normals {
                writeln!(w, "vn {} {} {}", n[0], n[1], n[2]).map_err(io)?;
            }
            for t in &s.triangles {
                writeln!(w, "f {0}//{0} {1}//{1} {2}//{2}", t[0] + 1, t[1] + 1, t[2] + 1).map_err(io)?;
            }
        }
        "stl" => {
            let tris: Vec<stl_io::Triangle> = s
                .triangles
                .iter()
                .map(|t| {
                    let p = t.map(|i| world(s, origin, i as usize));
                    let v = p.map(|q| stl_io::Vertex::new([q[0] as f32, q[1] as f32, q[2] as f32]));
                    let n = (DVec3::from_array(p[1]) - DVec3::from_array(p[0])).cross(DVec3::from_array(p[2]) - DVec3::from_array(p[0])).normalize_or_zero();
                    stl_io::Triangle { normal: stl_io::Normal::new([n.x as f32, n.y as f32, n.z as f32]), vertices: v }
                })
                .collect();
            stl_io::write_stl(&mut w, tris.iter()).map_err(io)?;
        }
        other => return Err(Error::Usage(format!("{}: unknown surface type '.{other}': tetvr writes {ISO_FORMATS}", path.display()))),
    }
    w.flush().map_err(io)
}
