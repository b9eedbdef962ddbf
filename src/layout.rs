//! The byte layouts both backends read, in one place: each is `#[repr(C)]` and `bytemuck::Pod`, and
//! `shaders/common/layout.wgsl` declares the same structs field for field (sizes checked below at
//! compile time, offsets by the test that parses the shader), so a change on one side is a compile
//! error or a failing test on the other, never a silent mismatch.
//!
//! The CPU reads `BvhNode` and `TableHeader` itself; the rest is what the GPU walk is given instead of
//! the CPU's richer structures:
//! * `WalkVertex`: position (f32, relative to the mesh's f64 origin, as `TetMesh` stores it) and the
//!   point field's value, 16 bytes per point;
//! * `WalkCell`: a tet as the XOR of its four vertex indices and its four neighbours ordered by the rank
//!   of the vertex opposite each face, 20 bytes per tet. A walk always knows three of the four vertices
//!   (the face it entered by), so the XOR gives the fourth, and ranking the four indices gives the slot
//!   of the face it leaves by: no vertex list and no face index is stored (Aman et al. 2022 store 16-20
//!   bytes per tet the same way);
//! * `BoundaryFace`: a boundary face's vertices in outward order and its tet, in BVH leaf order;
//! * `WalkCamera`, `WalkParams`, `IsoLayerLayout`: the per-frame uniforms;
//! * `WalkCounters`: lost rays, stuck rays and tet steps (64-bit, as two words), atomics on the GPU.

use crate::camera::{Camera, Projection};
use glam::DVec3;

/// A node of the boundary BVH (`raycast::bvh`), 32 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    pub min: [f32; 3],
    /// Leaf: first index into the face list; inner node: index of the right child (the left is next).
    pub first_or_right: u32,
    pub max: [f32; 3],
    /// Leaf: number of faces; 0 for an inner node.
    pub count: u32,
}

/// The pre-integration table's shape and ranges (`optics::preintegration`), 48 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TableHeader {
    pub s_min: f32,
    pub s_max: f32,
    pub max_length: f32,
    pub n_scalar: u32,
    pub n_length: u32,
    /// The scalar axis's grid cells per scalar unit (`optics::scalar_axis`) and (n_length - 1) /
    /// max_length, computed once by the CPU so both backends index the table with the same bits
    /// (GPU division is not correctly rounded).
    pub grid_scale: f32,
    pub length_scale: f32,
    /// The scalar axis's grid cells.
    pub n_grid: u32,
    /// The length axis's spacing: 0 for uniform, else k with entries evenly spaced in ln(1 + k L)
    /// (`LengthAxis::ByDepth`); `length_scale` is then (n_length - 1) / ln(1 + k max_length).
    pub length_warp: f32,
    /// 1 / max_length: an entry's depth is that of the whole range, scaled by the segment's length.
    pub depth_scale: f32,
    /// Where the light weights (`PreintegrationTable::light`) start in the GPU's table buffer, in
    /// entries; 0 where there are none.
    pub light_offset: u32,
    pub _pad: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkVertex {
    pub position: [f32; 3],
    /// The point field's value (0 for a cell field, whose values are per tet).
    pub value: f32,
}

/// Marks a boundary face in `WalkCell::next`: an entry at or above it is no tet (no binding holds 2^32 - 8
/// cells), and its low three bits are the face's feature-edge mask (`FeatureEdges::face_mask`) for
/// `--context outline`, so the outline costs the walk no byte more per tet.
pub const NO_NEIGHBOR: u32 = 0xffff_fff8;
/// Marks a face a distributed mesh's piece shares with another rank's (`PieceBoundary`): the walk
/// leaves the piece there as at the boundary (an entry at or above it is no tet), but draws no
/// context layer on it, which is not the mesh's boundary.
pub const INTERFACE_FACE: u32 = 0xffff_fff0;

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkCell {
    /// v0 ^ v1 ^ v2 ^ v3.
    pub xor_ids: u32,
    /// `next[r]`: the tet across the face opposite the vertex of rank r (0: the smallest index), or
    /// `NO_NEIGHBOR` (or `INTERFACE_FACE`).
    pub next: [u32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BoundaryFace {
    /// The face's vertices in `TET_FACES` (outward) order.
    pub ids: [u32; 3],
    pub tet: u32,
}

pub const PERSPECTIVE: u32 = 0;
pub const ORTHOGRAPHIC: u32 = 1;
/// `WalkCamera::start_tet` when the eye is not inside the mesh.
pub const NO_START: u32 = u32::MAX;

/// `Camera::ray`'s inputs in f32, relative to the mesh origin, and the tet the eye is in.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkCamera {
    pub eye: [f32; 3],
    /// `PERSPECTIVE` or `ORTHOGRAPHIC`.
    pub projection: u32,
    pub forward: [f32; 3],
    /// tan(fov_y / 2) for perspective, the half height for orthographic.
    pub scale: f32,
    pub right: [f32; 3],
    pub aspect: f32,
    pub up: [f32; 3],
    pub width: u32,
    pub height: u32,
    /// The tet a perspective eye is inside, or `NO_START`.
    pub start_tet: u32,
    /// 1 / width and 1 / height: the shader multiplies, so pixel centres are exact where the CPU's are.
    pub inv_size: [f32; 2],
    /// The start tet's vertices (its `TetMesh` order) and the eye's barycentric weights in it.
    pub start_ids: [u32; 4],
    pub start_weights: [f32; 4],
}

impl WalkCamera {
    /// `camera` relative to `origin`; `start`: the tet the eye is in, its vertices and weights.
    pub fn new(camera: &Camera, origin: DVec3, start: Option<(u32, [u32; 4], [f64; 4])>) -> WalkCamera {
        let (forward, right, up) = camera.basis();
        let f = |v: DVec3| v.as_vec3().to_array();
        let (projection, scale) = match camera.projection {
            Projection::Perspective { fov_y_deg } => (PERSPECTIVE, (fov_y_deg.to_radians() * 0.5).tan()),
            Projection::Orthographic { half_height } => (ORTHOGRAPHIC, half_height),
        };
        let (start_tet, start_ids, weights) = start.unwrap_or((NO_START, [0; 4], [0.0; 4]));
        WalkCamera {
            eye: f(camera.eye - origin),
            projection,
            forward: f(forward),
            scale: scale as f32,
            right: f(right),
            aspect: (camera.width as f64 / camera.height as f64) as f32,
            up: f(up),
            width: camera.width,
            height: camera.height,
            start_tet,
            inv_size: [1.0 / camera.width as f32, 1.0 / camera.height as f32],
            start_ids,
            start_weights: weights.map(|w| w as f32),
        }
    }
}

/// An isosurface as the walk reads it: linear RGB, the isovalue and the opacity.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct IsoLayerLayout {
    pub color: [f32; 3],
    pub value: f32,
    pub opacity: f32,
    pub _pad: [f32; 3],
}

/// `WalkParams::flags` bits.
pub const FLAG_CONVEX: u32 = 1;
pub const FLAG_CELL_FIELD: u32 = 2;
/// Draw the boundary as context (`optics::context`; the shader has its constants): its surface, or the
/// feature edges the cells' boundary masks name.
pub const FLAG_CONTEXT_SURFACE: u32 = 4;
pub const FLAG_CONTEXT_OUTLINE: u32 = 8;
/// Shade the volume by the field's gradient with `WalkParams::light`.
pub const FLAG_SHADE: u32 = 16;
/// Light each segment by the vertex light (`--shadows`), linear in each tet.
pub const FLAG_SHADOWS: u32 = 32;
/// Shade isosurfaces by the vertex gradients (`optics::iso_normals`, bound at 19) instead of per tet.
pub const FLAG_SMOOTH_ISOS: u32 = 64;
/// Keep each stretch of a ray inside the mesh apart as a run (`render::deep`, bound at 20 to 22):
/// the `raycast_runs` entry point, a distributed render's share.
pub const FLAG_RUNS: u32 = 128;

/// One run of the GPU walk (`raycast::Run` in f32): where the stretch entered and left the mesh
/// (depth along the ray) and what it integrated there, premultiplied RGBA; 32 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkRun {
    pub t_in: f32,
    pub t_out: f32,
    pub _pad: [f32; 2],
    pub rgba: [f32; 4],
}

/// Everything else the walk reads per frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkParams {
    pub table: TableHeader,
    pub early_termination: f32,
    pub max_steps: u32,
    /// How far before a boundary exit the re-entry search starts (non-convex meshes).
    pub reentry_slack: f32,
    pub flags: u32,
    pub iso_count: u32,
    pub node_count: u32,
    pub _pad: [u32; 2],
    /// Read where `flags` has `FLAG_SHADE`.
    pub light: LightLayout,
    pub isos: [IsoLayerLayout; crate::optics::MAX_ISO_LAYERS],
}

/// `optics::shading::Shading` in f32: toward the light (the mesh's frame, unit length) and the
/// coefficients, 32 bytes; zero where unlit.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightLayout {
    pub direction: [f32; 3],
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
    pub full_gradient: f32,
}

impl LightLayout {
    pub fn of(shading: Option<&crate::optics::shading::Shading>) -> LightLayout {
        let Some(s) = shading else {
            return bytemuck::Zeroable::zeroed();
        };
        LightLayout {
            direction: s.light.as_vec3().to_array(),
            ambient: s.ambient as f32,
            diffuse: s.diffuse as f32,
            specular: s.specular as f32,
            shininess: s.shininess as f32,
            // The least positive f32 where the f64 one underflows (a flat range: full shading).
            full_gradient: (s.full_gradient as f32).max(f32::MIN_POSITIVE),
        }
    }
}

/// `shaders/raycast.wgsl`'s vertex light and occlusion passes: the vertices, the light's
/// directions (toward it, `vertex_light::SOFT_LIGHT_DIRECTIONS` at most) or the occlusion's
/// (`occlusion::hemisphere`, around +z), how far outside the bounds a shadow ray starts, the
/// occlusion's radius, and the mesh's bounds relative to its origin.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightPassParams {
    pub count: u32,
    pub directions: u32,
    pub margin: f32,
    pub radius: f32,
    pub lo: [f32; 4],
    pub hi: [f32; 4],
    pub dirs: [[f32; 4]; crate::raycast::vertex_light::SOFT_LIGHT_DIRECTIONS],
}

impl IsoLayerLayout {
    /// An isosurface as the shaders read it.
    pub fn of(iso: &crate::optics::IsoLayer) -> IsoLayerLayout {
        IsoLayerLayout { color: iso.color.map(|c| c as f32), value: iso.value as f32, opacity: iso.opacity as f32, _pad: [0.0; 3] }
    }
}

/// `shaders/raycast.wgsl`'s occlusion pass: where one vertex's rays start (`OcclusionStart`), the
/// tet's corners (the GPU's cells keep only their XOR) and the point's weights at them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OcclusionStartLayout {
    pub point: [f32; 3],
    pub tet: u32,
    pub normal: [f32; 3],
    pub _pad: u32,
    pub ids: [u32; 4],
    pub weights: [f32; 4],
}

/// What the walk counts, summed over all rays.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WalkCounters {
    pub lost_rays: u32,
    pub stuck_rays: u32,
    pub steps_lo: u32,
    pub steps_hi: u32,
}

impl WalkCounters {
    pub fn tet_steps(&self) -> u64 {
        (self.steps_hi as u64) << 32 | self.steps_lo as u64
    }
}

// The WGSL structs have these sizes (vec3 members align to 16 bytes there, hence the explicit padding).
const _: () = {
    use std::mem::size_of;
    assert!(size_of::<BvhNode>() == 32);
    assert!(size_of::<TableHeader>() == 48);
    assert!(size_of::<WalkVertex>() == 16);
    assert!(size_of::<WalkCell>() == 20);
    assert!(size_of::<BoundaryFace>() == 16);
    assert!(size_of::<WalkCamera>() == 112);
    assert!(size_of::<IsoLayerLayout>() == 32);
    assert!(size_of::<WalkParams>() == 112 + 32 * crate::optics::MAX_ISO_LAYERS);
    assert!(size_of::<LightLayout>() == 32);
    assert!(size_of::<LightPassParams>() == 48 + 16 * crate::raycast::vertex_light::SOFT_LIGHT_DIRECTIONS);
    assert!(size_of::<OcclusionStartLayout>() == 64);
    assert!(size_of::<ProjectFrame>() == 176 + 32 * crate::optics::MAX_ISO_LAYERS);
    assert!(size_of::<WalkCounters>() == 16);
};

/// `shaders/project.wgsl`'s frame: `ScreenTransform`'s view in f32, relative to the mesh origin, and
/// what drawing reads.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ProjectFrame {
    pub table: TableHeader,
    pub eye: [f32; 3],
    /// 1 for a perspective view.
    pub perspective: u32,
    pub forward: [f32; 3],
    /// tan(fov / 2), or the orthographic half height.
    pub scale: f32,
    pub right: [f32; 3],
    pub aspect: f32,
    pub up: [f32; 3],
    pub early_termination: f32,
    pub width: u32,
    pub height: u32,
    /// Tiles per image row (`PROJECT_TILE` pixels square).
    pub tiles_x: u32,
    /// `PROJECT_CELL_FIELD`, `PROJECT_PERSPECTIVE_CORRECT`, `PROJECT_SHADE`.
    pub flags: u32,
    /// Read where `flags` has `PROJECT_SHADE`.
    pub light: LightLayout,
    /// The isosurfaces drawn in the volume (a point field's).
    pub iso_count: u32,
    pub _pad: [u32; 3],
    pub isos: [IsoLayerLayout; crate::optics::MAX_ISO_LAYERS],
}

/// `ProjectFrame::flags` bits: the field is per tet; depth and scalars are interpolated
/// perspective-correctly (`Interpolation::Perspective` in a perspective view).
pub const PROJECT_CELL_FIELD: u32 = 1;
/// Marks a tet of the uploaded MPVO order (and of the tile lists binned from it) that lies in a
/// visibility cycle: `shaders/project.wgsl` sorts a run of such entries' fragments per pixel.
pub const PROJECT_CYCLE_CELL: u32 = 1 << 30;
/// The most cells in a run of adjacent cycles of the order that the GPU sorts per pixel (it pays
/// the square of a run's length at each pixel); longer runs are drawn in their order, counted as
/// cycle breaks.
pub const PROJECT_MAX_CYCLE_RUN: usize = 32;
pub const PROJECT_PERSPECTIVE_CORRECT: u32 = 2;
/// Shade the volume by the field's gradient with `ProjectFrame::light`.
pub const PROJECT_SHADE: u32 = 4;
/// Light each fragment by the vertex light (`--shadows`), linear in each tet.
pub const PROJECT_SHADOWS: u32 = 8;
/// Draw the boundary as context (`optics::context`): its surface, or the feature edges that
/// `project_boundary`'s masks name.
pub const PROJECT_CONTEXT_SURFACE: u32 = 16;
pub const PROJECT_CONTEXT_OUTLINE: u32 = 32;
/// Shade isosurfaces by the vertex gradients (`optics::iso_normals`, bound at 19) instead of per tet.
pub const PROJECT_SMOOTH_ISOS: u32 = 64;
/// Pixels per side of the GPU projector's tiles (one workgroup each).
pub const PROJECT_TILE: u32 = 16;
/// Tets of a tile's list one dispatch draws (`shaders/project.wgsl`'s `pass_slice.y` says why):
/// on a hardware adapter, and on a software one (lavapipe), whose loop limit the drawing's body
/// (isosurfaces, the lit path's lookups, the context faces) reaches beyond 256 tets.
pub const PROJECT_PASS_ENTRIES: u32 = 2048;
pub const PROJECT_PASS_ENTRIES_SOFTWARE: u32 = 256;

/// What the GPU projector counts, as `ProjectStats` does: tets drawn as 3 or 4 triangles, degenerate
/// and flat ones (each in its first tile), and fragments (a 64-bit count in two words).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ProjectCounters {
    pub three: u32,
    pub four: u32,
    pub degenerate: u32,
    pub flat: u32,
    pub fragments_low: u32,
    pub fragments_high: u32,
    pub _pad: [u32; 2],
}

/// `shaders/project_bin.wgsl`'s parameters: how many ordered tets it bins, the tile rows, and how many
/// entries `clipped` holds.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BinParams {
    pub n: u32,
    pub tiles_y: u32,
    pub clipped_count: u32,
    /// 1 where the hidden tets' bits (project_bin.wgsl's `hidden`) leave tets out.
    pub skips_hidden: u32,
}

/// A tet with a clipped vertex, placed on the CPU (exactly, in f64: `Projector::place`) because f32 cannot
/// bound what a near plane at 1e-9 of the view distance cuts off: sorted by `tet`, which project_bin.wgsl
/// finds by binary search. `kind` is `BIN_CULLED`, `BIN_EMPTY` or `BIN_DRAWN`; `lo`/`hi` pack the pixel
/// bounds as `x | y << 16`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ClippedPlacement {
    pub tet: u32,
    pub kind: u32,
    pub lo: u32,
    pub hi: u32,
}

pub const BIN_CULLED: u32 = 0;
pub const BIN_EMPTY: u32 = 1;
pub const BIN_DRAWN: u32 = 2;

/// What project_bin.wgsl counts as `Projector::bin` does, and the longest tile list (the drawing's
/// slices).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BinCounters {
    pub culled: u32,
    pub empty: u32,
    pub clipped: u32,
    pub longest: u32,
}

/// `shaders/sort_radix.wgsl`'s parameters for one pass: pairs, the digit's shift, blocks of
/// `SORT_BLOCK` pairs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SortParams {
    pub n: u32,
    pub shift: u32,
    pub blocks: u32,
    pub _pad: u32,
}

/// Pairs one `sort_radix.wgsl` workgroup sorts, and the bits of its digit.
pub const SORT_BLOCK: u32 = 2048;
pub const SORT_DIGIT_BITS: u32 = 4;

/// `shaders/scan.wgsl`'s parameters: how many counts it scans (in blocks of `SCAN_BLOCK`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ScanParams {
    pub n: u32,
    pub _pad: [u32; 3],
}

pub const SCAN_BLOCK: u32 = 1024;

/// `shaders/sort_gather.wgsl`'s parameters: items, and where each item's key word sits in its record.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GatherParams {
    pub n: u32,
    pub stride: u32,
    pub offset: u32,
    pub _pad: u32,
}

/// Isovalues one GPU extraction takes (they travel in `IsoParams`).
pub const MAX_GPU_ISOVALUES: usize = 256;

/// `shaders/iso_scan.wgsl` and `iso_surface.wgsl`'s parameters.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct IsoParams {
    pub tets: u32,
    pub isovalue_count: u32,
    /// Mesh vertices: also the lo key of a surface vertex at a mesh vertex (the CPU's AT_VERTEX).
    pub points: u32,
    /// Triangle corners (3 per triangle), once counted.
    pub corners: u32,
    /// Surface vertices, once numbered.
    pub vertex_count: u32,
    /// `ISO_COLOUR`: a second field is interpolated at the vertices.
    pub flags: u32,
    pub _pad: [u32; 2],
    /// The isovalues, four per vec4.
    pub isovalues: [[f32; 4]; MAX_GPU_ISOVALUES / 4],
}

pub const ISO_COLOUR: u32 = 1;

/// One surface vertex as `iso_surface.wgsl` writes it.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct IsoVertex {
    pub position: [f32; 3],
    pub colour: f32,
    pub normal: [f32; 3],
    pub _pad: f32,
}

const _: () = {
    assert!(size_of::<GatherParams>() == 16);
    assert!(size_of::<IsoParams>() == 32 + 4 * MAX_GPU_ISOVALUES);
    assert!(size_of::<IsoVertex>() == 32);
    assert!(size_of::<BinParams>() == 16);
    assert!(size_of::<ClippedPlacement>() == 16);
    assert!(size_of::<BinCounters>() == 16);
    assert!(size_of::<SortParams>() == 16);
    assert!(size_of::<ScanParams>() == 16);
    assert!(size_of::<ProjectCounters>() == 32);
};

/// The GPU stages' vertices: positions relative to the mesh origin and the point field's values (0 for
/// a cell field, whose values go in `cell_values`).
pub fn walk_vertices(mesh: &crate::TetMesh, field: &crate::Field) -> Vec<WalkVertex> {
    let point_field = field.association == crate::Association::Point;
    mesh.positions().iter().enumerate().map(|(i, &position)| WalkVertex { position, value: if point_field { field.values[i] } else { 0.0 } }).collect()
}

/// A cell field's values, per tet, for the GPU stages (none for a point field).
pub fn cell_values(field: &crate::Field) -> &[f32] {
    if field.association == crate::Association::Cell { &field.values } else { &[] }
}

/// The walk cells of a mesh: for each tet the XOR of its vertices and its neighbours (`FaceAdjacency`
/// entries `4 * tet + face`, face `f` opposite vertex `f`) reordered by the rank of the opposite vertex;
/// boundary faces carry their feature-edge masks when `features` is given.
pub fn walk_cells(tets: &[[u32; 4]], neighbors: &[u32], features: Option<&crate::mesh::FeatureEdges>, piece: Option<&crate::mesh::piece_boundary::PieceBoundary>) -> Vec<WalkCell> {
    use rayon::prelude::*;
    tets.par_iter()
        .zip(neighbors.par_chunks_exact(4))
        .map(|(t, n)| {
            let mut next = [NO_NEIGHBOR; 4];
            for f in 0..4 {
                let rank = t.iter().filter(|&&v| v < t[f]).count();
                next[rank] = if n[f] == crate::mesh::adjacency::BOUNDARY {
                    let face = crate::mesh::split::TET_FACES[f].map(|k| t[k]);
                    if piece.is_some_and(|p| p.is_interface(face)) {
                        INTERFACE_FACE
                    } else {
                        NO_NEIGHBOR | features.map_or(0, |e| e.face_mask(face))
                    }
                } else {
                    n[f] / 4
                };
            }
            WalkCell { xor_ids: t[0] ^ t[1] ^ t[2] ^ t[3], next }
        })
        .collect()
}

/// What GPU projection reads of a tet's boundary to draw the context (`project::context`), one word a
/// tet: bit f where face f (`TET_FACES` order) is on the boundary, and at bits 4 + 3f its feature-edge
/// mask (`FeatureEdges::face_mask`, by the rank of the vertex opposite each edge). Uploaded only with
/// `--context`: 4 bytes a tet.
pub fn project_boundary(tets: &[[u32; 4]], neighbors: &[u32], features: Option<&crate::mesh::FeatureEdges>) -> Vec<u32> {
    use rayon::prelude::*;
    tets.par_iter()
        .zip(neighbors.par_chunks_exact(4))
        .map(|(t, n)| {
            (0..4).filter(|&f| n[f] == crate::mesh::adjacency::BOUNDARY).fold(0, |word, f| {
                let face = crate::mesh::split::TET_FACES[f].map(|k| t[k]);
                word | 1 << f | features.map_or(0, |e| e.face_mask(face)) << (4 + 3 * f)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_walk_cell_gives_back_the_fourth_vertex_and_the_neighbour_across_each_face() {
        let mesh = crate::mesh::generate::structured_grid([3, 2, 2], crate::mesh::generate::GridSplit::Five, |_| 0.0);
        let adjacency = crate::mesh::FaceAdjacency::build(&mesh).unwrap();
        let features = crate::mesh::FeatureEdges::build(&mesh, &adjacency, crate::mesh::feature_edges::FEATURE_ANGLE_DEG);
        let cells = walk_cells(mesh.tets(), adjacency.neighbors(), Some(&features), None);
        for (t, ids) in mesh.tets().iter().enumerate() {
            for f in 0..4 {
                // Knowing the three vertices of face f, the XOR names the fourth, and the rank of the
                // vertex the face is opposite picks the neighbour the adjacency has there.
                let others: Vec<u32> = (0..4).filter(|&k| k != f).map(|k| ids[k]).collect();
                assert_eq!(cells[t].xor_ids ^ others[0] ^ others[1] ^ others[2], ids[f]);
                let rank = ids.iter().filter(|&&v| v < ids[f]).count();
                let n = adjacency.neighbor(t, f);
                let face = crate::mesh::split::TET_FACES[f].map(|k| ids[k]);
                let expected = if n == crate::mesh::adjacency::BOUNDARY { NO_NEIGHBOR | features.face_mask(face) } else { n / 4 };
                assert_eq!(cells[t].next[rank], expected, "tet {t} face {f}");
            }
        }
    }

    #[test]
    fn a_projected_tets_boundary_word_names_its_boundary_faces_and_their_feature_edges() {
        let mesh = crate::mesh::generate::structured_grid([3, 2, 2], crate::mesh::generate::GridSplit::Five, |_| 0.0);
        let adjacency = crate::mesh::FaceAdjacency::build(&mesh).unwrap();
        let features = crate::mesh::FeatureEdges::build(&mesh, &adjacency, crate::mesh::feature_edges::FEATURE_ANGLE_DEG);
        let words = project_boundary(mesh.tets(), adjacency.neighbors(), Some(&features));
        let mut masks = 0;
        for (t, ids) in mesh.tets().iter().enumerate() {
            for f in 0..4 {
                let on_boundary = adjacency.neighbor(t, f) == crate::mesh::adjacency::BOUNDARY;
                assert_eq!(words[t] >> f & 1 == 1, on_boundary, "tet {t} face {f}");
                let mask = if on_boundary { features.face_mask(crate::mesh::split::TET_FACES[f].map(|k| ids[k])) } else { 0 };
                assert_eq!(words[t] >> (4 + 3 * f) & 7, mask, "tet {t} face {f}");
                masks += (mask != 0) as u32;
            }
        }
        // The block's twelve edges lie on boundary faces: some masks are set.
        assert!(masks > 0);
        assert!(project_boundary(mesh.tets(), adjacency.neighbors(), None).iter().all(|w| w >> 4 == 0));
    }
}
