//! The boundary's context layer (`optics::context`) in cell projection, composited where the ray caster
//! composites it: a tet's boundary faces toward the eye before its volume, those facing away after it.
//! With the tets in visibility order every pixel meets the layers in depth order, and the faces are
//! covered by the rasterizer's rule, so each boundary crossing is drawn once. Each covered pixel measures
//! its own ray against the face (depth, angle, distance to the feature edges) as the walk does.

use super::raster::{covered_pixels, ClippedTet, Tile};
use super::screen::{ScreenTransform, ScreenVertex};
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::split::TET_FACES;
use crate::mesh::{FaceAdjacency, TetMesh};
use crate::optics::context::{across, ContextLayer};
use crate::optics::segment::composite;
use glam::DVec3;

/// Which of a tet's boundary faces to draw: those the eye sees the outside of (drawn before the tet's
/// volume) or the inside of (after).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Facing {
    Front,
    Back,
}

/// What drawing a tet's context faces reads.
pub struct FaceContext<'a> {
    pub layer: ContextLayer<'a>,
    pub mesh: &'a TetMesh,
    pub adjacency: &'a FaceAdjacency,
    pub view: &'a ScreenTransform,
    pub max_alpha: f64,
}

impl FaceContext<'_> {
    /// Whether tet `t` has a boundary face (only those tets draw context).
    pub fn on_boundary(&self, t: usize) -> bool {
        (0..4).any(|f| self.adjacency.neighbor(t, f) == BOUNDARY)
    }

    /// Composite the layers of tet `t`'s boundary faces that face `facing` into the tile (all its
    /// vertices on screen).
    pub fn draw_faces(&self, t: usize, screen: &[ScreenVertex], tile: &mut Tile, facing: Facing) {
        let ids = self.mesh.tets()[t];
        let p = self.mesh.corners(t);
        for (f, k) in TET_FACES.iter().enumerate() {
            if self.adjacency.neighbor(t, f) != BOUNDARY {
                continue;
            }
            let face = Face::new(k.map(|i| ids[i]), k.map(|i| p[i]));
            if face.facing(self.view) != Some(facing) {
                continue;
            }
            let tri = face.ids.map(|v| {
                let s = screen[v as usize];
                super::classify::Corner { x: s.x, y: s.y, key: v, ..Default::default() }
            });
            covered_pixels(&tri, (tile.x0, tile.y0, tile.width, tile.height), |x, y| self.composite(&face, tile, x, y));
        }
    }

    /// The same for a tet with a vertex off screen: each pixel's ray finds the faces it crosses.
    pub fn draw_clipped_faces(&self, t: usize, clipped: &ClippedTet, tile: &mut Tile, facing: Facing) {
        let Some((x0, y0, x1, y1)) = clipped.pixels else { return };
        let ids = self.mesh.tets()[t];
        let p = self.mesh.corners(t);
        for y in y0.max(tile.y0)..=y1.min(tile.y0 + tile.height - 1) {
            for x in x0.max(tile.x0)..=x1.min(tile.x0 + tile.width - 1) {
                let (o, d) = self.view.ray(x, y);
                let Some(c) = clipped.crossing(o, d) else { continue };
                let f = match facing {
                    Facing::Front => match c.entry {
                        Some(f) => f,
                        None => continue,
                    },
                    Facing::Back => c.exit,
                };
                if self.adjacency.neighbor(t, f) == BOUNDARY {
                    self.composite(&Face::new(TET_FACES[f].map(|i| ids[i]), TET_FACES[f].map(|i| p[i])), tile, x, y);
                }
            }
        }
    }

    /// Composite the layer where pixel (x, y)'s ray crosses `face`.
    fn composite(&self, face: &Face, tile: &mut Tile, x: u32, y: u32) {
        let index = ((y - tile.y0) * tile.width + (x - tile.x0)) as usize;
        if tile.pixels[index][3] as f64 >= self.max_alpha {
            return;
        }
        let (o, d) = self.view.ray(x, y);
        let d = d.normalize();
        let nd = face.normal.dot(d);
        if nd == 0.0 {
            return;
        }
        let t = face.normal.dot(face.corners[0] - o) / nd;
        let cross_ray = face.corners.map(|c| across(d, c - o));
        let Some(layer) = self.layer.at_crossing(face.ids, cross_ray, t, || (nd / face.normal.length()).abs()) else { return };
        let mut acc = tile.pixels[index].map(f64::from);
        composite(&mut acc, layer);
        tile.pixels[index] = acc.map(|v| v as f32);
    }
}

/// A boundary face: vertex ids and mesh-relative corners in outward order, and its outward normal.
struct Face {
    ids: [u32; 3],
    corners: [DVec3; 3],
    normal: DVec3,
}

impl Face {
    fn new(ids: [u32; 3], corners: [DVec3; 3]) -> Face {
        Face { ids, corners, normal: (corners[1] - corners[0]).cross(corners[2] - corners[0]) }
    }

    /// Front when the eye sees its outside; None seen edge-on.
    fn facing(&self, view: &ScreenTransform) -> Option<Facing> {
        let toward = if view.perspective { self.corners[0] - view.eye } else { view.forward };
        let s = self.normal.dot(toward);
        if s < 0.0 {
            Some(Facing::Front)
        } else if s > 0.0 {
            Some(Facing::Back)
        } else {
            None
        }
    }
}
