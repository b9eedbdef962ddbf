// Twin of the CPU projector's drawing: Projector::draw of src/project/mod.rs and the rasterizer of
// src/project/raster.rs, with the same names. The CPU prepares the frame as it does for itself (screen
// vertices, the MPVO or centroid order, tets binned into 16 x 16 tiles in that order); the first pass
// (project_classify.wgsl) classifies every tet once; here one workgroup draws one tile, one invocation
// per pixel, walking the tile's tets front to back. What differs, and why:
// * each invocation tests its own pixel against a tet's 3 or 4 triangles instead of filling spans
//   row by row (the same edge crossings and ownership rule, in f32 where the CPU uses f64: pixel
//   centres within rounding of an edge may go to the other side, still exactly once);
// * attributes are evaluated from the triangle's first corner rather than from the origin, which
//   keeps f32 precise far from it;
// * a segment composites as soon as it is found (the CPU queues one tet's fragments to overlap its
//   table lookups; a GPU hides latency with other pixels).
// * the cells of a visibility cycle (marked CYCLE by the host) are drawn as the CPU's clipped tets
//   are, by their pixel ray's crossing, and a run of them composites in the order the ray meets
//   them, found by selection (`draw_cycle`) where the CPU sorts its queued fragments.
// * a tet's boundary faces (project::context, with --context) are tested at the pixel by the same
//   ownership rule rather than filled as the CPU's covered_pixels fills them.

@group(0) @binding(0) var<uniform> frame: ProjectFrame;
@group(0) @binding(1) var<storage, read> screen: array<ScreenVertex>;
@group(0) @binding(2) var<storage, read> vertices: array<WalkVertex>;
@group(0) @binding(3) var<storage, read> tets: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> cell_values: array<f32>;
// tiles + 1 offsets into the entries that follow them: tile k's tets, in drawing order, are
// bins[bins[k] .. bins[k + 1]], with CLIPPED set for a tet drawn by the exact per-pixel path.
@group(0) @binding(5) var<storage, read> bins: array<u32>;
// With a context layer, each tet's boundary faces and their feature edges (layout::project_boundary).
@group(0) @binding(6) var<storage, read> boundary: array<u32>;
// binding 7 (and 10): the table, from table_buffer.wgsl or table_texture.wgsl
@group(0) @binding(8) var<storage, read_write> image: array<vec4<f32>>;
// tets of 3 and 4 triangles, degenerate and flat tets, fragments (low and high word)
@group(0) @binding(9) var<storage, read_write> counters: array<atomic<u32>, 8>;
// x: which slice of every tile's list this dispatch draws, y: its length in entries. Lavapipe stops
// a loop after 65535 iterations of the loops inside it, every loop of the body counting at least
// once per tet even where no lane takes it (more than 128 per tet with a soft light's shadows and the
// context faces: the stability suite's light-through-ring shows it, fewer than 256): a long list is
// drawn in slices (256 entries on a software adapter, 2048 on hardware:
// layout::PROJECT_PASS_ENTRIES), each dispatch going on from the image the last one left (the host
// orders them), so the picture never depends on that limit.
@group(0) @binding(11) var<uniform> pass_slice: vec4<u32>;
// With PROJECT_SHADOWS: the light at each vertex (vertex_light::VertexLight: the light's
// transmittance, the ambient light's visibility).
@group(0) @binding(14) var<storage, read> vertex_light: array<vec2<f32>>;
// With PROJECT_SMOOTH_ISOS: the field's gradient at each vertex (optics::iso_normals), x, y, z.
@group(0) @binding(19) var<storage, read> vertex_gradients: array<f32>;

var<workgroup> group_fragments: atomic<u32>;

// What iso_layer.wgsl reads of the frame (a cell field draws no isosurfaces: its count is 0).
fn iso_count() -> u32 {
    return frame.iso_count;
}
fn iso_layer(i: u32) -> IsoLayerLayout {
    return frame.isos[i];
}
fn table_header() -> TableHeader {
    return frame.table;
}
fn stop_alpha() -> f32 {
    return frame.early_termination;
}
fn light_layout() -> LightLayout {
    return frame.light;
}

// What context.wgsl reads: the layer drawn, and PixelFootprint::at for the frame's camera.
fn context_drawn() -> u32 {
    if ((frame.flags & PROJECT_CONTEXT_SURFACE) != 0u) {
        return CONTEXT_KIND_SURFACE;
    }
    if ((frame.flags & PROJECT_CONTEXT_OUTLINE) != 0u) {
        return CONTEXT_KIND_OUTLINE;
    }
    return CONTEXT_KIND_NONE;
}
fn pixel_footprint(t: f32) -> f32 {
    let pixel = 2.0 * frame.scale / f32(frame.height);
    if (perspective_view()) {
        return pixel * t;
    }
    return pixel;
}

const CLIPPED: u32 = 0x80000000u;
// layout::PROJECT_CYCLE_CELL.
const CYCLE: u32 = 0x40000000u;
const TET: u32 = 0x3fffffffu;
// raster::Edge::new and Edge::limit at one pixel centre: whether (px, py) is on the triangle's side
// of the edge a -> b, by the crossing computed from the edge's lower-keyed end (so the triangle on
// the other side computes the same crossing) and the ownership rule for centres exactly on it.
fn inside_edge(a: Corner, b: Corner, px: f32, py: f32) -> bool {
    var lo = a;
    var hi = b;
    var sign = 1.0;
    if (a.key > b.key) {
        lo = b;
        hi = a;
        sign = -1.0;
    }
    let dx = hi.x - lo.x;
    let dy = hi.y - lo.y;
    let canonical_owns = dy < 0.0 || (dy == 0.0 && dx > 0.0);
    let owns = canonical_owns == (sign > 0.0);
    if (dy == 0.0) {
        let e = sign * dx * (py - lo.y);
        return e > 0.0 || (e == 0.0 && owns);
    }
    let x = lo.x + (dx / dy) * (py - lo.y);
    if (sign * dy < 0.0) {
        return px > x || (px == x && owns);
    }
    return px < x || (px == x && owns);
}

// The attribute with values v at the triangle's corners p, at q: the plane through them, evaluated
// from the first corner (raster::Plane::through, in f32).
fn plane_at(p: array<vec2<f32>, 3>, v: vec3<f32>, inv_area: f32, q: vec2<f32>) -> f32 {
    let d1 = p[1] - p[0];
    let d2 = p[2] - p[0];
    let v1 = v.y - v.x;
    let v2 = v.z - v.x;
    let gx = (v1 * d2.y - v2 * d1.y) * inv_area;
    let gy = (v2 * d1.x - v1 * d2.x) * inv_area;
    return v.x + gx * (q.x - p[0].x) + gy * (q.y - p[0].y);
}

// The segment (s_front, s_back, length) of pixel q inside the triangle (raster::draw_triangle's
// per-fragment arithmetic); `factor` is the pixel's ray length per unit depth.
fn fragment(tri: array<Corner, 3>, q: vec2<f32>, factor: f32) -> vec3<f32> {
    let p = array<vec2<f32>, 3>(vec2<f32>(tri[0].x, tri[0].y), vec2<f32>(tri[1].x, tri[1].y), vec2<f32>(tri[2].x, tri[2].y));
    let inv_area = 1.0 / orient(p[0], p[1], p[2]);
    var values: array<vec4<f32>, 3>;
    let perspective = (frame.flags & PROJECT_PERSPECTIVE_CORRECT) != 0u;
    for (var k = 0u; k < 3u; k++) {
        let c = tri[k];
        if (perspective) {
            values[k] = vec4<f32>(1.0 / c.z_front, c.s_front / c.z_front, 1.0 / c.z_back, c.s_back / c.z_back);
        } else {
            values[k] = vec4<f32>(c.z_back - c.z_front, c.s_front, c.s_back, 0.0);
        }
    }
    var a: vec4<f32>;
    for (var m = 0u; m < 4u; m++) {
        let v = vec3<f32>(values[0][m], values[1][m], values[2][m]);
        // Within the corners' range (a rounding guard, as on the CPU).
        a[m] = clamp(plane_at(p, v, inv_area, q), min(v.x, min(v.y, v.z)), max(v.x, max(v.y, v.z)));
    }
    if (perspective) {
        let zf = 1.0 / a.x;
        let zb = 1.0 / a.z;
        return vec3<f32>(a.y * zf, a.w * zb, max(zb - zf, 0.0) * factor);
    }
    return vec3<f32>(a.y, a.z, max(a.x, 0.0) * factor);
}

// ScreenTransform::ray: the ray through pixel (x, y), with direction . forward = 1.
struct PixelRay {
    origin: vec3<f32>,
    direction: vec3<f32>,
}

fn pixel_ray(x: u32, y: u32) -> PixelRay {
    let px = (2.0 * (f32(x) + 0.5) / f32(frame.width) - 1.0) * frame.aspect;
    let py = 1.0 - 2.0 * (f32(y) + 0.5) / f32(frame.height);
    if (perspective_view()) {
        return PixelRay(frame.eye, frame.forward + frame.right * (px * frame.scale) + frame.up * (py * frame.scale));
    }
    return PixelRay(frame.eye + frame.right * (px * frame.scale) + frame.up * (py * frame.scale), frame.forward);
}

// ClippedTet::crossing: where the pixel's ray is inside tet `ids` (positions relative to the mesh
// origin): the segment (a zero length where the ray misses it) and, in w, the middle of its stretch
// of the ray (Tile::flush_sorted's depth); the faces it enters by (NO_FACE where it starts inside,
// at the eye) and leaves by.
struct Crossing {
    seg: vec4<f32>,
    entry: u32,
    exit: u32,
}

const NO_FACE: u32 = 4u;

fn crossing(ids: vec4<u32>, s: vec4<f32>, ray: PixelRay) -> Crossing {
    var p: array<vec3<f32>, 4>;
    p[0] = vertices[ids.x].position;
    p[1] = vertices[ids.y].position;
    p[2] = vertices[ids.z].position;
    p[3] = vertices[ids.w].position;
    var t0 = 0.0;
    var t1 = 3.0e38;
    var out = Crossing(vec4<f32>(0.0), NO_FACE, NO_FACE);
    for (var f = 0u; f < 4u; f++) {
        let face = TET_FACES[f];
        let n = cross(p[face.y] - p[face.x], p[face.z] - p[face.x]);
        let start = dot(n, ray.origin) - dot(n, p[face.x]);
        let slope = dot(n, ray.direction);
        if (slope > 0.0) {
            if (-start / slope < t1) {
                t1 = -start / slope;
                out.exit = f;
            }
        } else if (slope < 0.0) {
            if (-start / slope > t0) {
                t0 = -start / slope;
                out.entry = f;
            }
        } else if (start > 0.0) {
            return Crossing(vec4<f32>(0.0), NO_FACE, NO_FACE);
        }
    }
    if (!(t0 < t1)) {
        return Crossing(vec4<f32>(0.0), NO_FACE, NO_FACE);
    }
    // The linear field: s0 + g . (x - p0) (iso::marching_tets::tet_gradient).
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let e3 = p[3] - p[0];
    let det = dot(e1, cross(e2, e3));
    var g = vec3<f32>(0.0);
    if (det != 0.0) {
        g = (cross(e2, e3) * (s.y - s.x) + cross(e3, e1) * (s.z - s.x) + cross(e1, e2) * (s.w - s.x)) / det;
    }
    let a = ray.origin + ray.direction * t0 - p[0];
    let b = ray.origin + ray.direction * t1 - p[0];
    out.seg = vec4<f32>(s.x + dot(g, a), s.x + dot(g, b), (t1 - t0) * length(ray.direction), 0.5 * (t0 + t1));
    return out;
}

// Tile::composite_with_isos: how the fragment of tet `ids` (scalars `s`) is lit for the pixel's
// light, and with a vertex light by the light where the pixel's ray enters and leaves the tet.
fn fragment_light(light: RayLight, ids: vec4<u32>, s: vec4<f32>, ray: PixelRay) -> SegmentLight {
    let shadows = (frame.flags & PROJECT_SHADOWS) != 0u;
    let shade = (frame.flags & PROJECT_SHADE) != 0u;
    var out = SegmentLight(vec2<f32>(1.0, 0.0), vec3<f32>(0.0), light, vec2<f32>(1.0), vec2<f32>(1.0), shadows, shade);
    if (!shade) {
        return out;
    }
    let g = field_gradient(vertices[ids.x].position, vertices[ids.y].position, vertices[ids.z].position, vertices[ids.w].position, s);
    out.terms = shade_terms(frame.light, light, g);
    out.shade = vec2<f32>(out.terms.x + out.terms.y, out.terms.z);
    if (shadows) {
        let l = array<vec2<f32>, 4>(vertex_light[ids.x], vertex_light[ids.y], vertex_light[ids.z], vertex_light[ids.w]);
        let direct = light_along(ids, vec4<f32>(l[0].x, l[1].x, l[2].x, l[3].x), ray);
        let ambient = light_along(ids, vec4<f32>(l[0].y, l[1].y, l[2].y, l[3].y), ray);
        out.l_in = vec2<f32>(direct.x, ambient.x);
        out.l_out = vec2<f32>(direct.y, ambient.y);
    }
    return out;
}

// Tile::composite / composite_with_isos: the segment `seg` of tet `ids` (scalars `s`) composited
// over `acc`, lit (fragment_light), with the isosurfaces it crosses (a point field's); an unlit
// isosurface takes the headlight, |cos| between the tet's gradient and the pixel's ray.
fn draw_fragment(acc: vec4<f32>, light: RayLight, ids: vec4<u32>, s: vec4<f32>, seg: vec3<f32>, ray: PixelRay) -> vec4<f32> {
    let l = fragment_light(light, ids, s, ray);
    if (iso_count() == 0u || !crosses(seg.x, seg.y)) {
        return composite(acc, volume_piece(seg.x, seg.y, 0.0, 1.0, seg.z, l));
    }
    return composite_segment(acc, seg.x, seg.y, seg.z, l, fragment_surface(ids, s, ray)).acc;
}

// Tile::composite_with_isos' frame: how an isosurface crossing the fragment of tet `ids` (scalars
// `s`) is shaded: by the tet's gradient, or with PROJECT_SMOOTH_ISOS by the vertex gradients where
// the pixel's ray meets the isovalue.
fn fragment_surface(ids: vec4<u32>, s: vec4<f32>, ray: PixelRay) -> SurfaceFrame {
    let c = array<vec3<f32>, 4>(vertices[ids.x].position, vertices[ids.y].position, vertices[ids.z].position, vertices[ids.w].position);
    let g = field_gradient(c[0], c[1], c[2], c[3], s);
    if ((frame.flags & PROJECT_SMOOTH_ISOS) == 0u) {
        return flat_surface(g, ray.direction);
    }
    let vg = array<vec3<f32>, 4>(vertex_gradient(ids.x), vertex_gradient(ids.y), vertex_gradient(ids.z), vertex_gradient(ids.w));
    return surface_on_ray(c, vg, g, s.x, ray.origin, ray.direction);
}

fn vertex_gradient(v: u32) -> vec3<f32> {
    return vec3<f32>(vertex_gradients[3u * v], vertex_gradients[3u * v + 1u], vertex_gradients[3u * v + 2u]);
}

// ClippedTet::along: the light `corner_light` (at the tet's corners, linear in it) where the pixel's
// ray enters and leaves tet `ids`, at the tet's centre where rounding puts the ray just outside.
fn light_along(ids: vec4<u32>, corner_light: vec4<f32>, ray: PixelRay) -> vec2<f32> {
    let c = crossing(ids, corner_light, ray).seg;
    var ends = c.xy;
    if (!(c.z > 0.0)) {
        let p = (vertices[ids.x].position + vertices[ids.y].position + vertices[ids.z].position + vertices[ids.w].position) * 0.25;
        let centre = corner_light.x + dot(field_gradient(vertices[ids.x].position, vertices[ids.y].position, vertices[ids.z].position, vertices[ids.w].position, corner_light), p - vertices[ids.x].position);
        ends = vec2<f32>(centre);
    }
    // Within the corners' range, as a linear field in the tet is (a sliver's f32 gradient is not).
    let lo = min(min(corner_light.x, corner_light.y), min(corner_light.z, corner_light.w));
    let hi = max(max(corner_light.x, corner_light.y), max(corner_light.z, corner_light.w));
    return clamp(ends, vec2<f32>(lo), vec2<f32>(hi));
}

// project::context::Facing: a tet's boundary faces the eye sees the outside of (drawn before its
// volume) or the inside of (after).
const FACING_FRONT: u32 = 0u;
const FACING_BACK: u32 = 1u;

// FaceContext::on_boundary's word: tet t's boundary faces and feature edges (0 without a context
// layer, or off the boundary).
fn boundary_word(t: u32) -> u32 {
    if ((frame.flags & (PROJECT_CONTEXT_SURFACE | PROJECT_CONTEXT_OUTLINE)) == 0u) {
        return 0u;
    }
    return boundary[t];
}

// Project::draw's context faces of a tet (vertices `ids`, boundary word `word`) that face `facing`,
// composited at pixel q: for a clipped tet the face its crossing `c` enters or leaves by
// (FaceContext::draw_clipped_faces), otherwise each face whose screen triangle covers q
// (FaceContext::draw_faces), unrolled (a loop here would count against lavapipe's limit for every tet).
fn draw_context(acc: vec4<f32>, word: u32, clipped: bool, c: Crossing, ids: vec4<u32>, facing: u32, q: vec2<f32>, ray: PixelRay) -> vec4<f32> {
    if (clipped) {
        var f = c.exit;
        if (facing == FACING_FRONT) {
            f = c.entry;
        }
        if (f == NO_FACE || ((word >> f) & 1u) == 0u) {
            return acc;
        }
        return composite_face(acc, word, f, ids, ray);
    }
    var out = context_face(acc, word, 0u, ids, facing, q, ray);
    out = context_face(out, word, 1u, ids, facing, q, ray);
    out = context_face(out, word, 2u, ids, facing, q, ray);
    return context_face(out, word, 3u, ids, facing, q, ray);
}

// The vertex ids of tet `ids`' face f in outward order (split::TET_FACES).
fn face_ids(ids: vec4<u32>, f: u32) -> vec3<u32> {
    let k = TET_FACES[f];
    let v = array<u32, 4>(ids.x, ids.y, ids.z, ids.w);
    return vec3<u32>(v[k.x], v[k.y], v[k.z]);
}

// Face f composited at q where it is a boundary face facing `facing` and its screen triangle covers q
// by the rasterizer's rule (raster::covered_pixels, keyed by vertex id as the tets' triangles are).
fn context_face(acc: vec4<f32>, word: u32, f: u32, ids: vec4<u32>, facing: u32, q: vec2<f32>, ray: PixelRay) -> vec4<f32> {
    if (((word >> f) & 1u) == 0u) {
        return acc;
    }
    let v = face_ids(ids, f);
    let p0 = vertices[v.x].position;
    // Face::facing: the eye sees the outside where the outward normal points toward it.
    var toward = frame.forward;
    if (perspective_view()) {
        toward = p0 - frame.eye;
    }
    let side = dot(cross(vertices[v.y].position - p0, vertices[v.z].position - p0), toward);
    if (!((facing == FACING_FRONT && side < 0.0) || (facing == FACING_BACK && side > 0.0))) {
        return acc;
    }
    let a = screen_corner(v.x);
    var b = screen_corner(v.y);
    var c = screen_corner(v.z);
    var area = orient(vec2<f32>(a.x, a.y), vec2<f32>(b.x, b.y), vec2<f32>(c.x, c.y));
    if (area < 0.0) {
        let swap = b;
        b = c;
        c = swap;
        area = -area;
    }
    // Zero or NaN area covers nothing.
    if (!(area > 0.0) || !(inside_edge(b, c, q.x, q.y) && inside_edge(c, a, q.x, q.y) && inside_edge(a, b, q.x, q.y))) {
        return acc;
    }
    return composite_face(acc, word, f, ids, ray);
}

fn screen_corner(v: u32) -> Corner {
    return Corner(screen[v].x, screen[v].y, v, 0.0, 0.0, 0.0, 0.0);
}

// FaceContext::composite: the context layer where the pixel's ray crosses tet `ids`' face f,
// measured in the ray's frame (the walk's, up to a turn about the ray, which no layer depends on).
fn composite_face(acc: vec4<f32>, word: u32, f: u32, ids: vec4<u32>, ray: PixelRay) -> vec4<f32> {
    if (acc.w >= frame.early_termination) {
        return acc;
    }
    let v = face_ids(ids, f);
    let p = array<vec3<f32>, 3>(vertices[v.x].position - ray.origin, vertices[v.y].position - ray.origin, vertices[v.z].position - ray.origin);
    let d = normalize(ray.direction);
    let n = cross(p[1] - p[0], p[2] - p[0]);
    let nd = dot(n, d);
    if (nd == 0.0) {
        return acc;
    }
    let t = dot(n, p[0]) / nd;
    let e = basis(d);
    let frame0 = vec3<f32>(dot(p[0], e[0]), dot(p[0], e[1]), dot(p[0], d));
    let frame1 = vec3<f32>(dot(p[1], e[0]), dot(p[1], e[1]), dot(p[1], d));
    let frame2 = vec3<f32>(dot(p[2], e[0]), dot(p[2], e[1]), dot(p[2], d));
    return composite(acc, context_layer(v, frame0, frame1, frame2, t, (word >> (4u + 3u * f)) & 7u));
}

struct CycleDrawn {
    acc: vec4<f32>,
    fragments: u32,
}

// Tile::flush_sorted: the crossings of the pixel's ray with the run of cycle cells
// bins[first .. last], composited nearest first (the cells are disjoint, so the middles of their
// stretches order them); by selection, each pass finding the nearest beyond the last composited.
fn draw_cycle(first: u32, last: u32, ray: PixelRay, light: RayLight, start: vec4<f32>) -> CycleDrawn {
    var acc = start;
    var fragments = 0u;
    var after = -3.0e38;
    for (var n = first; n < last; n++) {
        var best = 3.0e38;
        var seg = vec3<f32>(0.0);
        var nearest = 0u;
        for (var k = first; k < last; k++) {
            let t = bins[k] & TET;
            let ids = tets[t];
            let c = crossing(ids, scalars(t, ids), ray).seg;
            if (c.z > 0.0 && c.w > after && c.w < best) {
                best = c.w;
                seg = c.xyz;
                nearest = t;
            }
        }
        if (best == 3.0e38) {
            break;
        }
        after = best;
        if (acc.w < frame.early_termination) {
            let ids = tets[nearest];
            acc = draw_fragment(acc, light, ids, scalars(nearest, ids), seg, ray);
            fragments++;
        }
    }
    return CycleDrawn(acc, fragments);
}

// Three-, four-triangle, degenerate and flat tets, each counted once (in its first tile).
fn count_class(t: u32, ids: vec4<u32>, tile: u32) {
    let v = array<ScreenVertex, 4>(screen[ids.x], screen[ids.y], screen[ids.z], screen[ids.w]);
    if (first_tile(v) != tile) {
        return;
    }
    let rec = splats[t];
    let count = (rec.code >> 8u) & 7u;
    if (count == 0u) {
        atomicAdd(&counters[3], 1u);
    } else {
        atomicAdd(&counters[select(0u, 1u, (rec.code & (1u << 11u)) != 0u)], 1u);
    }
    if ((rec.code & (1u << 12u)) != 0u) {
        atomicAdd(&counters[2], 1u);
    }
}

// Projector::scalars.
fn scalars(t: u32, ids: vec4<u32>) -> vec4<f32> {
    if ((frame.flags & PROJECT_CELL_FIELD) != 0u) {
        return vec4<f32>(cell_values[t]);
    }
    return vec4<f32>(vertices[ids.x].value, vertices[ids.y].value, vertices[ids.z].value, vertices[ids.w].value);
}

// pixel_bounds' first pixel (raster::centre_span): the tile a tet is counted in.
fn first_tile(v: array<ScreenVertex, 4>) -> u32 {
    let lo = vec2<f32>(min(min(v[0].x, v[1].x), min(v[2].x, v[3].x)), min(min(v[0].y, v[1].y), min(v[2].y, v[3].y)));
    let first = vec2<u32>(max(ceil(lo - 0.5), vec2<f32>(0.0)));
    return (first.y / PROJECT_TILE) * frame.tiles_x + first.x / PROJECT_TILE;
}

@compute @workgroup_size(16, 16)
fn project(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_id) local: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let tile = group.y * frame.tiles_x + group.x;
    let x = group.x * PROJECT_TILE + local.x;
    let y = group.y * PROJECT_TILE + local.y;
    let on_image = x < frame.width && y < frame.height;
    let q = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    let ray = pixel_ray(x, y);
    // ScreenTransform::length_factors: the ray's length per unit of view depth.
    let factor = length(ray.direction);
    // The pixel's light (Tile::shade), where the volume is shaded.
    var light = RayLight(vec3<f32>(0.0), vec3<f32>(0.0));
    if ((frame.flags & PROJECT_SHADE) != 0u) {
        light = ray_light(frame.light.direction, normalize(ray.direction));
    }
    let begin = bins[tile] + pass_slice.x * pass_slice.y;
    let end = min(bins[tile + 1u], begin + pass_slice.y);
    var acc = vec4<f32>(0.0);
    if (pass_slice.x > 0u && on_image) {
        acc = image[y * frame.width + x];
    }
    var fragments = 0u;
    let tile_end = bins[tile + 1u];
    var k = begin;
    // A run of cycle cells begun in the last slice was drawn there, whole.
    if (pass_slice.x > 0u) {
        while (k < tile_end && (bins[k] & CYCLE) != 0u && (bins[k - 1u] & CYCLE) != 0u) {
            k++;
        }
    }
    while (k < end) {
        let entry = bins[k];
        if ((entry & CYCLE) != 0u) {
            var last = k + 1u;
            while (last < tile_end && (bins[last] & CYCLE) != 0u) {
                last++;
            }
            for (var c = k; c < last; c++) {
                let t = bins[c] & TET;
                if (lid == 0u && (bins[c] & CLIPPED) == 0u) {
                    count_class(t, tets[t], tile);
                }
                // Project::draw: a cycle cell's context faces are drawn as it comes, its volume with
                // the run's.
                let word = boundary_word(t);
                if (word != 0u && on_image) {
                    let clipped = (bins[c] & CLIPPED) != 0u;
                    var crossed = Crossing(vec4<f32>(0.0), NO_FACE, NO_FACE);
                    if (clipped) {
                        crossed = crossing(tets[t], vec4<f32>(0.0), ray);
                    }
                    acc = draw_context(acc, word, clipped, crossed, tets[t], FACING_FRONT, q, ray);
                    acc = draw_context(acc, word, clipped, crossed, tets[t], FACING_BACK, q, ray);
                }
            }
            if (on_image) {
                let drawn = draw_cycle(k, last, ray, light, acc);
                acc = drawn.acc;
                fragments += drawn.fragments;
            }
            k = last;
            continue;
        }
        k++;
        let t = entry & TET;
        let ids = tets[t];
        let s = scalars(t, ids);
        var seg = vec3<f32>(0.0);
        var covered = false;
        let clipped = (entry & CLIPPED) != 0u;
        var crossed = Crossing(vec4<f32>(0.0), NO_FACE, NO_FACE);
        let word = boundary_word(t);
        if (clipped) {
            crossed = crossing(ids, s, ray);
            seg = crossed.seg.xyz;
            covered = seg.z > 0.0;
        } else {
            let v = array<ScreenVertex, 4>(screen[ids.x], screen[ids.y], screen[ids.z], screen[ids.w]);
            let rec = splats[t];
            let count = (rec.code >> 8u) & 7u;
            if (lid == 0u) {
                count_class(t, ids, tile);
            }
            let idv = array<u32, 4>(ids.x, ids.y, ids.z, ids.w);
            let sv = array<f32, 4>(s.x, s.y, s.z, s.w);
            let apex = Corner(rec.thick_xy.x, rec.thick_xy.y, rec.thick_key, rec.thick_z.x, rec.thick_z.y, rec.thick_s.x, rec.thick_s.y);
            let swapped = (rec.code & (1u << 13u)) != 0u;
            for (var n = 0u; n < count; n++) {
                let i = (rec.code >> (2u * n)) & 3u;
                let j = (rec.code >> (2u * ((n + 1u) % count))) & 3u;
                let ci = silhouette(v[i], idv[i], sv[i]);
                let cj = silhouette(v[j], idv[j], sv[j]);
                var tri = array<Corner, 3>(apex, ci, cj);
                if (swapped) {
                    tri = array<Corner, 3>(apex, cj, ci);
                }
                let area = orient(vec2<f32>(tri[0].x, tri[0].y), vec2<f32>(tri[1].x, tri[1].y), vec2<f32>(tri[2].x, tri[2].y));
                // Zero, negative or NaN area covers nothing.
                if (!(area > 0.0)) {
                    continue;
                }
                if (inside_edge(tri[1], tri[2], q.x, q.y) && inside_edge(tri[2], tri[0], q.x, q.y) && inside_edge(tri[0], tri[1], q.x, q.y)) {
                    seg = fragment(tri, q, factor);
                    covered = true;
                    break;
                }
            }
        }
        if (word != 0u && on_image) {
            acc = draw_context(acc, word, clipped, crossed, ids, FACING_FRONT, q, ray);
        }
        if (covered && on_image && acc.w < frame.early_termination) {
            acc = draw_fragment(acc, light, ids, s, seg, ray);
            fragments++;
        }
        if (word != 0u && on_image) {
            acc = draw_context(acc, word, clipped, crossed, ids, FACING_BACK, q, ray);
        }
    }
    if (on_image) {
        image[y * frame.width + x] = acc;
    }
    // One global add of the tile's fragments, carried into the high word when the low one wraps.
    atomicAdd(&group_fragments, fragments);
    workgroupBarrier();
    if (lid == 0u) {
        let n = atomicLoad(&group_fragments);
        let old = atomicAdd(&counters[4], n);
        if (old + n < old) {
            atomicAdd(&counters[5], 1u);
        }
    }
}
