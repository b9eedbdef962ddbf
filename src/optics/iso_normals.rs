//! Smooth isosurfaces in the volume. A tet's field is linear, so its isosurface is one flat facet with
//! the tet's gradient as its normal, and every facet shows. Giving each vertex a gradient, the
//! volume-weighted mean of its tets' gradients, and interpolating it linearly inside each tet at the
//! crossing shades the surface smoothly, as ParaView's contours are shaded from point normals. Built
//! only where isosurfaces are drawn (12 bytes a vertex); `--flat-shading` keeps one normal per tet.
//!
//! Every method and backend finds the crossing its own way, then asks the same question: the
//! gradient at a point of a tet, from its corners and their vertex gradients (`SurfaceFrame`,
//! twinned in `shaders/common/iso_layer.wgsl`).

use crate::{Association, Field, TetMesh};
use glam::DVec3;
use std::sync::Arc;

/// How isosurfaces drawn in the volume are shaded.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum IsoNormals {
    /// One normal per tet: the gradient of its linear field.
    #[default]
    Flat,
    /// The field's gradient at each vertex (`vertex_gradients`), linear in each tet.
    Smooth(Arc<Vec<[f32; 3]>>),
}

impl IsoNormals {
    pub fn memory_bytes(&self) -> usize {
        self.vertex_gradients().map_or(0, std::mem::size_of_val)
    }

    /// The vertex gradients of a smooth shading.
    pub fn vertex_gradients(&self) -> Option<&[[f32; 3]]> {
        match self {
            IsoNormals::Flat => None,
            IsoNormals::Smooth(g) => Some(g),
        }
    }
}

/// Normals for `mesh`: one gradient per vertex.
pub fn check(normals: &IsoNormals, mesh: &TetMesh) -> crate::Result<()> {
    match normals.vertex_gradients() {
        Some(g) if g.len() != mesh.point_count() => Err(crate::Error::Usage(format!("{} vertex gradients for a mesh of {} points: build them from this mesh (iso_normals::smooth)", g.len(), mesh.point_count()))),
        _ => Ok(()),
    }
}

/// For each vertex, the sums `vertex_gradients` divides: of its tets' six-fold volumes times their
/// field gradients (x, y, z), and of the six-fold volumes. A distributed mesh adds them over the
/// ranks sharing the vertex first. Degenerate tets add nothing.
pub fn gradient_sums(mesh: &TetMesh, values: &[f32]) -> Vec<[f64; 4]> {
    let mut sums = vec![[0.0f64; 4]; mesh.point_count()];
    for (t, &tet) in mesh.tets().iter().enumerate() {
        let p = mesh.corners(t);
        let volume = (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]).abs();
        let g = crate::iso::marching_tets::tet_gradient(p, tet.map(|v| values[v as usize])) * volume;
        // A flat tet (zero volume, or NaN from NaN coordinates) has no gradient to give.
        if volume.is_nan() || volume == 0.0 || !g.is_finite() {
            continue;
        }
        for v in tet {
            let s = &mut sums[v as usize];
            *s = [s[0] + g.x, s[1] + g.y, s[2] + g.z, s[3] + volume];
        }
    }
    sums
}

/// Each vertex's gradient from its sums (zero for a vertex of degenerate tets only).
pub fn vertex_gradients(sums: &[[f64; 4]]) -> Vec<[f32; 3]> {
    sums.iter().map(|s| if s[3] > 0.0 { [(s[0] / s[3]) as f32, (s[1] / s[3]) as f32, (s[2] / s[3]) as f32] } else { [0.0; 3] }).collect()
}

/// The smooth normals of a point field on one mesh (a cell field has no isosurfaces).
pub fn smooth(mesh: &TetMesh, field: &Field) -> IsoNormals {
    match field.association {
        Association::Point => IsoNormals::Smooth(Arc::new(vertex_gradients(&gradient_sums(mesh, &field.values)))),
        Association::Cell => IsoNormals::Flat,
    }
}

/// Barycentric coordinates of `q` in the tet with corners `p`, clamped to the tet (a crossing rounded
/// just outside it takes its nearest corners'); equal weights for a flat tet.
pub fn barycentric(p: [DVec3; 4], q: DVec3) -> [f64; 4] {
    let volume = |a: DVec3, b: DVec3, c: DVec3, d: DVec3| (b - a).cross(c - a).dot(d - a);
    let raw = [volume(q, p[1], p[2], p[3]), volume(p[0], q, p[2], p[3]), volume(p[0], p[1], q, p[3]), volume(p[0], p[1], p[2], q)];
    let total = volume(p[0], p[1], p[2], p[3]);
    let w = raw.map(|r| (r / total).max(0.0));
    let sum = w[0] + w[1] + w[2] + w[3];
    if sum > 0.0 && sum.is_finite() { w.map(|x| x / sum) } else { [0.25; 4] }
}

/// What an isosurface crossing of one segment is shaded by: the tet's corners and their vertex
/// gradients in the frame of the ray `origin + direction t`, and where along it the field takes a
/// value: t = t0 + (value - s0) dt_ds (the field is linear along the ray). Flat: `facet` everywhere.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceFrame {
    pub corners: [DVec3; 4],
    pub gradients: [DVec3; 4],
    pub facet: DVec3,
    pub origin: DVec3,
    pub direction: DVec3,
    pub t0: f64,
    pub s0: f64,
    pub dt_ds: f64,
    pub interpolated: bool,
}

impl SurfaceFrame {
    /// One normal, `g`, for every crossing.
    pub fn flat(g: DVec3, direction: DVec3) -> SurfaceFrame {
        SurfaceFrame { corners: [DVec3::ZERO; 4], gradients: [DVec3::ZERO; 4], facet: g, origin: DVec3::ZERO, direction, t0: 0.0, s0: 0.0, dt_ds: 0.0, interpolated: false }
    }

    /// A tet's frame for the ray `origin + direction t` (in the tet's frame): corners `corners` with
    /// vertex gradients `gradients`, the field linear with gradient `g` and `value0` at corner 0, so the
    /// ray meets `value` where its plane crosses it.
    pub fn on_ray(corners: [DVec3; 4], gradients: [DVec3; 4], g: DVec3, value0: f64, origin: DVec3, direction: DVec3) -> SurfaceFrame {
        let s0 = value0 + g.dot(origin - corners[0]);
        SurfaceFrame { corners, gradients, facet: g, origin, direction, t0: 0.0, s0, dt_ds: 1.0 / g.dot(direction), interpolated: true }
    }

    /// The gradient where the ray crosses `value`.
    pub fn gradient(&self, value: f64) -> DVec3 {
        if !self.interpolated {
            return self.facet;
        }
        let q = self.origin + self.direction * (self.t0 + (value - self.s0) * self.dt_ds);
        let w = barycentric(self.corners, q);
        self.gradients[0] * w[0] + self.gradients[1] * w[1] + self.gradients[2] * w[2] + self.gradients[3] * w[3]
    }

    /// |cos| between the gradient at the crossing of `value` and the ray: the headlight's.
    pub fn headlight_cos(&self, value: f64) -> f64 {
        let g = self.gradient(value);
        let len = g.length() * self.direction.length();
        if len > 0.0 && len.is_finite() { (g.dot(self.direction) / len).abs() } else { 1.0 }
    }
}

/// Vertex `v`'s gradient.
pub fn at(gradients: &[[f32; 3]], v: u32) -> DVec3 {
    glam::Vec3::from_array(gradients[v as usize]).as_dvec3()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn a_linear_field_has_its_gradient_at_every_vertex() {
        let mesh = structured_grid([3, 3, 3], GridSplit::Five, |p| (2.0 * p.x - p.y + 0.5 * p.z) as f32);
        let field = mesh.fields()[0].clone();
        let IsoNormals::Smooth(g) = smooth(&mesh, &field) else { panic!("a point field is smooth") };
        for v in g.iter() {
            assert!((DVec3::from_array(v.map(f64::from)) - DVec3::new(2.0, -1.0, 0.5)).length() < 1e-5, "{v:?}");
        }
    }

    #[test]
    fn barycentric_coordinates_rebuild_the_point_and_clamp_outside() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let q = DVec3::new(0.2, 0.3, 0.1);
        let w = barycentric(p, q);
        let back = p[0] * w[0] + p[1] * w[1] + p[2] * w[2] + p[3] * w[3];
        assert!((back - q).length() < 1e-12 && (w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let outside = barycentric(p, DVec3::new(2.0, 0.0, 0.0));
        assert_eq!(outside, [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(barycentric([DVec3::ZERO; 4], q), [0.25; 4]);
    }

    #[test]
    fn the_frame_interpolates_along_the_ray() {
        // A ray along x through a unit tet; the field is x, so value v is crossed at x = v.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let g = [DVec3::X, DVec3::Y, DVec3::Z, DVec3::Z];
        let frame = SurfaceFrame { corners: p, gradients: g, facet: DVec3::X, origin: DVec3::new(-1.0, 0.0, 0.0), direction: DVec3::X, t0: 1.0, s0: 0.0, dt_ds: 1.0, interpolated: true };
        let at_half = frame.gradient(0.5);
        assert!((at_half - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-12, "{at_half}");
        assert!((frame.headlight_cos(0.5) - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(SurfaceFrame::flat(DVec3::Y, DVec3::X).gradient(0.5), DVec3::Y);
    }
}
