// Twin of src/optics/context.rs: the mesh's boundary drawn as context where a ray enters or leaves it,
// composited in depth order with the volume: a faint grey surface, or the feature edges as dark lines
// anti-aliased by the ray's distance to the edge in pixels at the crossing. A shader that includes it
// says what it draws and how wide a pixel is: context_drawn() (ContextKind: CONTEXT_KIND_NONE,
// CONTEXT_KIND_SURFACE or CONTEXT_KIND_OUTLINE) and pixel_footprint(t) (PixelFootprint::at: one
// pixel's width in world units at distance t along the ray).

const CONTEXT_KIND_NONE: u32 = 0u;
const CONTEXT_KIND_SURFACE: u32 = 1u;
const CONTEXT_KIND_OUTLINE: u32 = 2u;

const CONTEXT_SURFACE = IsoLayerLayout(vec3<f32>(0.55, 0.55, 0.55), 0.0, 0.12, 0.0, 0.0, 0.0);
const OUTLINE_COLOR = vec3<f32>(0.04, 0.04, 0.04);
const OUTLINE_OPACITY: f32 = 0.8;
const OUTLINE_CORE_PX: f32 = 0.5;

// |cos| between the ray (+z in the ray frame) and the normal of the triangle a, b, c (1 if degenerate).
fn face_cos(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let n = cross(b - a, c - a);
    let len = length(n);
    if (!(len > 0.0)) {
        return 1.0;
    }
    return abs(n.z) / len;
}

fn surface_layer(cos: f32) -> vec4<f32> {
    return shade(CONTEXT_SURFACE, cos);
}

// Distance between the ray (the frame's z axis) and the line through a and b (their cross-ray
// coordinates).
fn edge_distance(a: vec2<f32>, b: vec2<f32>) -> f32 {
    let len = length(b - a);
    if (!(len > 0.0)) {
        return length(a);
    }
    return abs(a.x * b.y - a.y * b.x) / len;
}

// The outline layer `distance_px` pixels from the nearest feature edge (all zero where it covers
// nothing, which composites as nothing).
fn outline_layer(distance_px: f32) -> vec4<f32> {
    let a = OUTLINE_OPACITY * clamp(1.0 + OUTLINE_CORE_PX - distance_px, 0.0, 1.0);
    return vec4<f32>(OUTLINE_COLOR * a, a);
}

// feature_edges::vertex_rank: the rank of v among the face's three vertices.
fn face_rank(ids: vec3<u32>, v: u32) -> u32 {
    return u32(ids.x < v) + u32(ids.y < v) + u32(ids.z < v);
}

// ContextLayer::at_crossing: the layer where the ray crosses the boundary face with vertices `ids`
// (p0, p1, p2 in the ray frame) at distance t; `mask` is the face's feature-edge mask.
fn context_layer(ids: vec3<u32>, p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>, t: f32, mask: u32) -> vec4<f32> {
    if (context_drawn() == CONTEXT_KIND_SURFACE) {
        return surface_layer(face_cos(p0, p1, p2));
    }
    if (context_drawn() != CONTEXT_KIND_OUTLINE || mask == 0u) {
        return vec4<f32>(0.0);
    }
    var nearest = 3.0e38;
    if ((mask & (1u << face_rank(ids, ids.x))) != 0u) {
        nearest = min(nearest, edge_distance(p1.xy, p2.xy));
    }
    if ((mask & (1u << face_rank(ids, ids.y))) != 0u) {
        nearest = min(nearest, edge_distance(p2.xy, p0.xy));
    }
    if ((mask & (1u << face_rank(ids, ids.z))) != 0u) {
        nearest = min(nearest, edge_distance(p0.xy, p1.xy));
    }
    return outline_layer(nearest / pixel_footprint(t));
}
