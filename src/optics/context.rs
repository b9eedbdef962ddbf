//! The mesh's boundary drawn as context (`--context`), the same way by every method and backend: where a
//! ray enters or leaves the mesh it meets a layer composited in depth order with the volume, so the
//! part's shape shows where the field is transparent.
//!
//! - `surface`: a faint grey, headlight-shaded layer on every boundary face;
//! - `outline`: the boundary's feature edges (`mesh::feature_edges`) as dark lines about two pixels
//!   wide, anti-aliased by the ray's distance to the edge in pixels at the crossing. A silhouette edge
//!   is drawn only on its inner side (rays beside it miss the mesh), so it shows half as wide.

use super::iso_layer::{shade, IsoLayer};
use super::segment::Rgba;
use crate::camera::{Camera, Projection};
use crate::mesh::feature_edges::{vertex_rank, FeatureEdges};
use glam::DVec3;

/// What `--context` draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContextKind {
    /// The volume alone.
    #[default]
    None,
    /// The boundary as a faint grey shaded surface.
    Surface,
    /// The boundary's feature edges (faces turning by more than 30 degrees) as dark lines.
    Outline,
}

/// The boundary surface's layer: grey, 12% opaque.
pub const CONTEXT_SURFACE: IsoLayer = IsoLayer { value: 0.0, color: [0.55, 0.55, 0.55], opacity: 0.12 };

/// An outline's colour (linear RGB) and its opacity at full coverage.
pub const OUTLINE_COLOR: [f64; 3] = [0.04, 0.04, 0.04];
pub const OUTLINE_OPACITY: f64 = 0.8;

/// Pixels from an edge a line is fully drawn; it fades to nothing one pixel further out.
pub const OUTLINE_CORE_PX: f64 = 0.5;

/// What a renderer draws where a ray crosses the boundary, for one view.
#[derive(Debug, Clone, Copy)]
pub enum ContextLayer<'a> {
    None,
    Surface,
    /// The feature edges, as lines `footprint` measures in pixels.
    Outline { edges: &'a FeatureEdges, footprint: PixelFootprint },
}

impl ContextLayer<'_> {
    /// The layer where the ray crosses the boundary face with vertices `ids` at distance `t`: `across`
    /// holds the corners' cross-ray coordinates (in `ids`' order), `cos` gives |cos| between the ray
    /// and the face (asked only for a surface). None where nothing is drawn.
    pub fn at_crossing(&self, ids: [u32; 3], across: [[f64; 2]; 3], t: f64, cos: impl FnOnce() -> f64) -> Option<Rgba> {
        match *self {
            ContextLayer::None => None,
            ContextLayer::Surface => Some(surface_layer(cos())),
            ContextLayer::Outline { edges, footprint } => {
                let mask = edges.face_mask(ids);
                let nearest = (0..3)
                    .filter(|&i| mask & (1 << vertex_rank(ids, ids[i])) != 0)
                    .map(|i| edge_distance(across[(i + 1) % 3], across[(i + 2) % 3]))
                    .fold(f64::INFINITY, f64::min);
                outline_layer(nearest / footprint.at(t))
            }
        }
    }
}

/// The width of one pixel in world units at distance `t` along a ray: `at_origin + per_distance * t`
/// (orthographic: constant; perspective: growing with distance from the eye).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFootprint {
    pub at_origin: f64,
    pub per_distance: f64,
}

impl PixelFootprint {
    /// From the camera's image height and view: 2 tan(fov/2) / height per unit distance, or the
    /// orthographic view's height / image height.
    pub fn of(camera: &Camera) -> PixelFootprint {
        let pixels = camera.height as f64;
        match camera.projection {
            Projection::Perspective { fov_y_deg } => PixelFootprint { at_origin: 0.0, per_distance: 2.0 * (fov_y_deg.to_radians() * 0.5).tan() / pixels },
            Projection::Orthographic { half_height } => PixelFootprint { at_origin: 2.0 * half_height / pixels, per_distance: 0.0 },
        }
    }

    pub fn at(&self, t: f64) -> f64 {
        self.at_origin + self.per_distance * t
    }
}

/// |cos| between the ray (+z in the ray frame) and the normal of the triangle with these corners in the
/// ray frame (1 for a degenerate triangle).
pub fn face_cos(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let n = (DVec3::from_array(b) - DVec3::from_array(a)).cross(DVec3::from_array(c) - DVec3::from_array(a));
    if n.length_squared() > 0.0 {
        (n.z / n.length()).abs()
    } else {
        1.0
    }
}

/// The surface layer at a crossing where the ray meets the face at |cos| `cos`.
pub fn surface_layer(cos: f64) -> Rgba {
    shade(&CONTEXT_SURFACE, cos)
}

/// Distance between the ray (the z axis of the ray frame) and the line through a and b, from their
/// cross-ray coordinates: the 3D distance between the two lines.
pub fn edge_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length = dx.hypot(dy);
    if length > 0.0 {
        (a[0] * b[1] - a[1] * b[0]).abs() / length
    } else {
        a[0].hypot(a[1])
    }
}

/// The outline layer of a crossing `distance_px` pixels from the nearest feature edge of the face, or
/// None where it covers nothing.
pub fn outline_layer(distance_px: f64) -> Option<Rgba> {
    let coverage = (1.0 + OUTLINE_CORE_PX - distance_px).clamp(0.0, 1.0);
    (coverage > 0.0).then(|| {
        let a = OUTLINE_OPACITY * coverage;
        [OUTLINE_COLOR[0] * a, OUTLINE_COLOR[1] * a, OUTLINE_COLOR[2] * a, a]
    })
}

/// The ray frame of `direction` applied to a point relative to the ray origin: (across, across, along).
/// Projection uses it to measure a pixel's ray against an edge as the walk does.
pub fn across(direction: DVec3, p: DVec3) -> [f64; 2] {
    let (e1, e2) = direction.any_orthonormal_pair();
    [p.dot(e1), p.dot(e2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_distance_is_the_distance_between_the_ray_and_the_edge_line() {
        // The line x = 3 (parallel to y) is 3 from the z axis; a point edge is its own distance.
        assert_eq!(edge_distance([3.0, -1.0], [3.0, 5.0]), 3.0);
        assert_eq!(edge_distance([3.0, 4.0], [3.0, 4.0]), 5.0);
        // Any frame across the ray gives the lines' distance |a . (d x u)| / |d x u|.
        let (d, a, u) = (DVec3::new(1.0, 2.0, 2.0).normalize(), DVec3::new(3.0, -1.0, 0.5), DVec3::new(0.2, 1.0, -0.7));
        let expected = a.dot(d.cross(u)).abs() / d.cross(u).length();
        assert!((edge_distance(across(d, a), across(d, a + u)) - expected).abs() < 1e-12);
    }

    #[test]
    fn an_outline_is_opaque_at_its_core_and_fades_over_one_pixel() {
        assert_eq!(outline_layer(0.2).map(|l| l[3]), Some(OUTLINE_OPACITY));
        assert!((outline_layer(1.0).unwrap()[3] - 0.5 * OUTLINE_OPACITY).abs() < 1e-12);
        assert_eq!(outline_layer(1.5), None);
    }
}
