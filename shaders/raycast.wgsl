// Twin of the CPU ray caster: the per-pixel loop of src/raycast/mod.rs and Walker::cast of
// src/raycast/traverse.rs, step for step and with the same names. One invocation per pixel, 8 x 8
// pixel tiles per workgroup. What differs, and why:
// * f32 throughout (the CPU walks in f64 on the same f32 positions); exact signs come from integer
//   arithmetic where the CPU calls orient2d (shaders/common/plucker.wgsl);
// * the walk reads `WalkCell`s (src/layout.rs): the fourth vertex of a tet is the XOR of its four
//   indices with the three of the entry face, and the exit face's neighbour is found by the rank of
//   the dropped vertex, 20 bytes per tet instead of the CPU's 32;
// * segments composite as they come (the CPU's short lookup queue hides latency a GPU hides by
//   running other rays), the same segments, stopped at the same one;
// * a convex mesh's entry is the BVH's first hit (the CPU first tries the face its previous ray in
//   the tile entered by: rays here run side by side, not one after another).

@group(0) @binding(0) var<uniform> camera: WalkCamera;
@group(0) @binding(1) var<uniform> walk: WalkParams;
@group(0) @binding(2) var<storage, read> vertices: array<WalkVertex>;
@group(0) @binding(3) var<storage, read> cells: array<WalkCell>;
@group(0) @binding(4) var<storage, read> cell_values: array<f32>;
@group(0) @binding(5) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(6) var<storage, read> boundary: array<BoundaryFace>;
// binding 7 (and 10): the table, from table_buffer.wgsl or table_texture.wgsl
@group(0) @binding(8) var<storage, read_write> image: array<vec4<f32>>;
// lost rays, stuck rays, tet steps (low and high word)
@group(0) @binding(9) var<storage, read_write> counters: array<atomic<u32>, 4>;
// With FLAG_SHADOWS: the light at each vertex (vertex_light::VertexLight: the light's
// transmittance, the ambient light's visibility).
@group(0) @binding(14) var<storage, read> vertex_light: array<vec2<f32>>;
// With FLAG_SMOOTH_ISOS: the field's gradient at each vertex (optics::iso_normals), x, y, z.
@group(0) @binding(19) var<storage, read> vertex_gradients: array<f32>;
// With FLAG_RUNS (raycast_runs, Walker::cast_runs): pixel p's runs go to
// runs[run_offsets[p]..run_offsets[p + 1]], front to back, and their count to run_counts[p], those
// past the room included (the host then walks again with room for every one).
@group(0) @binding(20) var<storage, read_write> runs: array<WalkRun>;
@group(0) @binding(21) var<storage, read_write> run_counts: array<u32>;
@group(0) @binding(22) var<storage, read> run_offsets: array<u32>;

// RunSink: the stretch being walked (open, where it began, the depth walked to) and the pixel's runs
// so far.
var<private> run_open: bool = false;
var<private> run_t_in: f32 = 0.0;
var<private> run_t_last: f32 = 0.0;
var<private> run_pixel: u32 = 0u;
var<private> run_count: u32 = 0u;

fn keeps_runs() -> bool {
    return (walk.flags & FLAG_RUNS) != 0u;
}

// RunSink::close: the current stretch ends at t_out with what it gathered, `rgba`. The pixel's count
// is written with each run (the buffer starts zeroed: a pixel without runs has 0).
fn close_run(rgba: vec4<f32>, t_out: f32) {
    if (run_open) {
        let at = run_offsets[run_pixel] + run_count;
        if (at < run_offsets[run_pixel + 1u]) {
            runs[at] = WalkRun(run_t_in, t_out, vec2<f32>(0.0), rgba);
        }
        run_count++;
        run_counts[run_pixel] = run_count;
    }
    run_open = false;
}

var<workgroup> group_steps: atomic<u32>;

// What iso_layer.wgsl reads of the walk's frame.
fn iso_count() -> u32 {
    return walk.iso_count;
}
fn iso_layer(i: u32) -> IsoLayerLayout {
    return walk.isos[i];
}
fn table_header() -> TableHeader {
    return walk.table;
}
fn stop_alpha() -> f32 {
    return walk.early_termination;
}
fn light_layout() -> LightLayout {
    return walk.light;
}

// What context.wgsl reads: the layer drawn, and PixelFootprint::at for the walk's camera.
fn context_drawn() -> u32 {
    if ((walk.flags & FLAG_CONTEXT_SURFACE) != 0u) {
        return CONTEXT_KIND_SURFACE;
    }
    if ((walk.flags & FLAG_CONTEXT_OUTLINE) != 0u) {
        return CONTEXT_KIND_OUTLINE;
    }
    return CONTEXT_KIND_NONE;
}
fn pixel_footprint(t: f32) -> f32 {
    let pixel = 2.0 * camera.scale * camera.inv_size.y;
    if (camera.projection == PERSPECTIVE) {
        return pixel * t;
    }
    return pixel;
}

// The face the ray entered the current tet through, one corner per slot, counter-clockwise as the
// ray sees it; `weight` is the product of the edge opposite the corner, clamped at 0.
struct Corner {
    id: u32,
    proj: vec3<f32>,
    value: f32,
    weight: f32,
}

struct RayResult {
    rgba: vec4<f32>,
    steps: u32,
    lost: bool,
    stuck: bool,
}

// traverse.rs's DROP: the slot a step replaces, from the signs of cross(d, a), cross(d, b),
// cross(d, c) as bits 0, 1, 2; 3: all signs equal, which consistent signs never give. The table
// [3, 2, 0, 0, 1, 2, 1, 3] packed two bits an entry.
const DROP_PACKED: u32 = 0xd90bu;

fn drop_slot(signs: u32) -> u32 {
    return (DROP_PACKED >> (2u * signs)) & 3u;
}

// The slot whose exit condition fails by the least when all three signs agree: with all positive,
// slot m's condition fails by |q[PRED[m]]|, with all negative by |q[SUCC[m]]| (SUCC = [1, 2, 0],
// PRED = [2, 0, 1]); the first on ties, as the CPU's min_by.
fn least_violated(signs: u32, q0: f32, q1: f32, q2: f32) -> u32 {
    let all_positive = signs == 7u;
    let v = vec3<f32>(abs(select(q1, q2, all_positive)), abs(select(q2, q0, all_positive)), abs(select(q0, q1, all_positive)));
    if (v.x <= v.y && v.x <= v.z) {
        return 0u;
    }
    return select(2u, 1u, v.y <= v.z);
}

// A slot after the step: the new vertex where `is_dropped`, the same corner otherwise; either way
// with its new weight.
fn replaced(c: Corner, is_dropped: bool, d: u32, d_proj: vec3<f32>, d_value: f32, weight: f32) -> Corner {
    if (is_dropped) {
        return Corner(d, d_proj, d_value, weight);
    }
    return Corner(c.id, c.proj, c.value, weight);
}
// split::TET_FACES: the outward vertex order of the face opposite each vertex.
const TET_FACES = array<vec3<u32>, 4>(vec3<u32>(1u, 2u, 3u), vec3<u32>(0u, 3u, 2u), vec3<u32>(0u, 1u, 3u), vec3<u32>(0u, 2u, 1u));

fn cell_field() -> bool {
    return (walk.flags & FLAG_CELL_FIELD) != 0u;
}

// The field at mesh vertex `v` (a cell field has none: its value is the tet's).
fn value_at(v: u32) -> f32 {
    if (cell_field()) {
        return 0.0;
    }
    return vertices[v].value;
}

// Camera::ray: the ray through the centre of pixel (x, y) (y down), relative to the mesh origin.
fn pixel_ray(x: u32, y: u32) -> RayFrame {
    let px = (2.0 * (f32(x) + 0.5) * camera.inv_size.x - 1.0) * camera.aspect;
    let py = 1.0 - 2.0 * (f32(y) + 0.5) * camera.inv_size.y;
    if (camera.projection == PERSPECTIVE) {
        let k = camera.scale;
        return ray_frame(camera.eye, normalize(camera.forward + camera.right * (px * k) + camera.up * (py * k)));
    }
    let h = camera.scale;
    return ray_frame(camera.eye + camera.right * (px * h) + camera.up * (py * h), camera.forward);
}

// The cell a boundary entry leads into: the face's corners counter-clockwise (the reverse of its
// outward order, which the ray crosses against).
fn entered(e: Entry) -> array<Corner, 3> {
    return array<Corner, 3>(
        Corner(e.ids.x, e.p0, value_at(e.ids.x), e.products.x),
        Corner(e.ids.z, e.p2, value_at(e.ids.z), e.products.z),
        Corner(e.ids.y, e.p1, value_at(e.ids.y), e.products.y),
    );
}

struct Started {
    corners: array<Corner, 3>,
    lost: bool,
}

// Where a ray starts (traverse::Start): inside tet `tet` (its corners `ids`, the origin's weights
// `weights` at them), or outside the mesh (tet NO_START).
struct WalkStart {
    tet: u32,
    ids: vec4<u32>,
    weights: vec4<f32>,
}

// The cell of a ray that starts inside the tet with corners `ids`: entered, behind the origin, through
// the face whose edge signs are all negative in outward order (the least violated one if none is).
fn started_in(ray: RayFrame, ids: vec4<u32>) -> Started {
    var proj: array<vec3<f32>, 4>;
    for (var k = 0u; k < 4u; k++) {
        proj[k] = project(ray, vertices[ids[k]].position);
    }
    var best = Started(array<Corner, 3>(), true);
    var best_worst = -FAR;
    for (var face = 0u; face < 4u; face++) {
        let f = TET_FACES[face];
        // Counter-clockwise as the ray sees it: (x, z, y), each with the product of its opposite edge.
        let order = array<vec3<u32>, 3>(vec3<u32>(f.x, f.y, f.z), vec3<u32>(f.z, f.x, f.y), vec3<u32>(f.y, f.z, f.x));
        var c: array<Corner, 3>;
        var all_ok = true;
        var worst = FAR;
        for (var s = 0u; s < 3u; s++) {
            let k = order[s].x;
            let i = order[s].y;
            let j = order[s].z;
            let sd = side(ids[i], proj[i], ids[j], proj[j]);
            c[s] = Corner(ids[k], proj[k], value_at(ids[k]), max(-sd.value, 0.0));
            if (sd.positive) {
                all_ok = false;
                worst = min(worst, -sd.value);
            }
        }
        if (all_ok) {
            return Started(c, false);
        }
        if (worst > best_worst) {
            best_worst = worst;
            best = Started(c, true);
        }
    }
    return best;
}

// The shading of the tet the walk is in, from its field gradient in the ray frame (the entry face's
// corners and the fourth vertex).
fn tet_gradient(c: array<Corner, 3>, d: vec3<f32>, d_value: f32) -> vec3<f32> {
    return field_gradient(c[0].proj, c[1].proj, c[2].proj, d, vec4<f32>(c[0].value, c[1].value, c[2].value, d_value));
}

// Walker::surface_frame: how an isosurface crossing the segment t_in..t_in + length (s_in..s_out) of
// the tet with entry face `c` and fourth vertex `d` is shaded: by the tet's gradient in the ray frame,
// or with FLAG_SMOOTH_ISOS by the vertex gradients at the crossing (t on the ray frame's +z axis).
fn surface_frame(ray: RayFrame, c: array<Corner, 3>, d: u32, d_proj: vec3<f32>, d_value: f32, t_in: f32, s_in: f32, length: f32, s_out: f32) -> SurfaceFrame {
    let facet = tet_gradient(c, d_proj, d_value);
    let z = vec3<f32>(0.0, 0.0, 1.0);
    if ((walk.flags & FLAG_SMOOTH_ISOS) == 0u) {
        return flat_surface(facet, z);
    }
    let corners = array<vec3<f32>, 4>(c[0].proj, c[1].proj, c[2].proj, d_proj);
    let gradients = array<vec3<f32>, 4>(ray_frame_gradient(ray, c[0].id), ray_frame_gradient(ray, c[1].id), ray_frame_gradient(ray, c[2].id), ray_frame_gradient(ray, d));
    return SurfaceFrame(corners, gradients, facet, vec3<f32>(0.0), z, t_in, s_in, length / (s_out - s_in), true);
}

// Vertex v's gradient in the ray frame (RayFrame::rotate).
fn ray_frame_gradient(ray: RayFrame, v: u32) -> vec3<f32> {
    let g = vec3<f32>(vertex_gradients[3u * v], vertex_gradients[3u * v + 1u], vertex_gradients[3u * v + 2u]);
    return vec3<f32>(dot(g, ray.e1), dot(g, ray.e2), dot(g, ray.direction));
}

// Walk one ray: enter, leave each tet through the face its signs pick, composite the segment, go on
// in the neighbour; after a boundary face, look for the next entry (non-convex meshes).
//
// Each step projects the tet's one new vertex d and takes the three products cross(d, a),
// cross(d, b), cross(d, c) with the entry face's corners; their signs pick the exit face (DROP), which
// keeps d in place of one corner. The exit face's three weights are two of the new products and the
// dropped corner's old one, so every edge product is computed once per ray.
// Walker::cast (`cast` is reserved in WGSL), and Walker::cast_to for a ray that ends at depth
// `t_stop` (a shadow ray from outside the mesh, an occlusion ray from inside out).
fn cast_ray(ray: RayFrame, t_stop: f32, start: WalkStart) -> RayResult {
    var r = RayResult(vec4<f32>(0.0), 0u, false, false);
    let convex = (walk.flags & FLAG_CONVEX) != 0u;
    var tet = 0u;
    var corners: array<Corner, 3>;
    var t_in = 0.0;
    var s_in = 0.0;
    var l_in = vec2<f32>(1.0);
    let shadows = (walk.flags & FLAG_SHADOWS) != 0u;
    var in_cell = false;
    if (start.tet != NO_START) {
        let started = started_in(ray, start.ids);
        r.lost = started.lost;
        tet = start.tet;
        corners = started.corners;
        let ids = start.ids;
        let w = start.weights;
        if (cell_field()) {
            s_in = cell_values[tet];
        } else {
            s_in = w.x * value_at(ids.x) + w.y * value_at(ids.y) + w.z * value_at(ids.z) + w.w * value_at(ids.w);
        }
        if (shadows) {
            l_in = w.x * vertex_light[ids.x] + w.y * vertex_light[ids.y] + w.z * vertex_light[ids.z] + w.w * vertex_light[ids.w];
        }
        if (keeps_runs()) {
            run_open = true;
            run_t_in = 0.0;
        }
        in_cell = true;
    }
    // The light in the ray's frame, where the walk's gradients are (the ray is +z there).
    let shade_volume = (walk.flags & FLAG_SHADE) != 0u;
    var light = RayLight(vec3<f32>(0.0), vec3<f32>(0.0));
    if (shade_volume) {
        let l = walk.light.direction;
        light = ray_light(vec3<f32>(dot(l, ray.e1), dot(l, ray.e2), dot(l, ray.direction)), vec3<f32>(0.0, 0.0, 1.0));
    }
    var t_min = 0.0;
    var after_t = -FAR;
    var after_face = 0u;
    loop {
        if (!in_cell) {
            let e = first_entry(ray, t_min, after_t, after_face, convex);
            if (!e.found || e.t >= t_stop) {
                return r;
            }
            after_t = e.t;
            after_face = e.face;
            if (keeps_runs()) {
                run_open = true;
                run_t_in = e.t;
                run_t_last = e.t;
            }
            if (context_drawn() != CONTEXT_KIND_NONE) {
                // The entry face's mask is in its cell, at the rank of the vertex it is opposite (a
                // piece's interface with another rank's is no boundary: no layer).
                let cell = cells[e.tet];
                let opposite = cell.xor_ids ^ e.ids.x ^ e.ids.y ^ e.ids.z;
                let next = cell.next[face_rank(e.ids, opposite)];
                if (next >= NO_NEIGHBOR) {
                    r.rgba = composite(r.rgba, context_layer(e.ids, e.p0, e.p1, e.p2, e.t, next & 7u));
                    if (r.rgba.w >= walk.early_termination) {
                        return r;
                    }
                }
            }
            tet = e.tet;
            corners = entered(e);
            if (cell_field()) {
                s_in = cell_values[tet];
            } else {
                s_in = e.weights.x * value_at(e.ids.x) + e.weights.y * value_at(e.ids.y) + e.weights.z * value_at(e.ids.z);
            }
            if (shadows) {
                l_in = e.weights.x * vertex_light[e.ids.x] + e.weights.y * vertex_light[e.ids.y] + e.weights.z * vertex_light[e.ids.z];
            }
            t_in = e.t;
            in_cell = true;
        }
        loop {
            if (r.steps >= walk.max_steps) {
                r.stuck = true;
                return r;
            }
            r.steps++;
            let cell = cells[tet];
            let d = cell.xor_ids ^ corners[0].id ^ corners[1].id ^ corners[2].id;
            let d_proj = project(ray, vertices[d].position);
            let d_value = value_at(d);
            let q0 = side(d, d_proj, corners[0].id, corners[0].proj);
            let q1 = side(d, d_proj, corners[1].id, corners[1].proj);
            let q2 = side(d, d_proj, corners[2].id, corners[2].proj);
            let signs = u32(q0.positive) | (u32(q1.positive) << 1u) | (u32(q2.positive) << 2u);
            var m = drop_slot(signs);
            if (m == 3u) {
                // All three signs equal (cannot happen with exact signs; kept as the CPU has it): drop
                // the slot whose condition fails by the least.
                r.lost = true;
                m = least_violated(signs, q0.value, q1.value, q2.value);
            }
            // The exit face keeps d in slot m: slot m keeps its weight, the other two take new ones
            // (slot SUCC[m] gets -q[PRED[m]], slot PRED[m] gets q[SUCC[m]]). Written per slot with
            // selects, so the cell stays in registers (a dynamically indexed array would not).
            let raw0 = select(select(max(q2.value, 0.0), max(-q1.value, 0.0), m == 2u), corners[0].weight, m == 0u);
            let raw1 = select(select(max(q0.value, 0.0), max(-q2.value, 0.0), m == 0u), corners[1].weight, m == 1u);
            let raw2 = select(select(max(q1.value, 0.0), max(-q0.value, 0.0), m == 1u), corners[2].weight, m == 2u);
            let z = vec3<f32>(select(corners[0].proj.z, d_proj.z, m == 0u), select(corners[1].proj.z, d_proj.z, m == 1u), select(corners[2].proj.z, d_proj.z, m == 2u));
            let v = vec3<f32>(select(corners[0].value, d_value, m == 0u), select(corners[1].value, d_value, m == 1u), select(corners[2].value, d_value, m == 2u));
            // Weighted means of the exit corners: one division for depth and scalar.
            let sum = raw0 + raw1 + raw2;
            var w = vec3<f32>(raw0, raw1, raw2);
            var inv = 1.0 / sum;
            if (!(sum > 0.0)) {
                w = vec3<f32>(1.0);
                inv = 1.0 / 3.0;
            }
            var t_out = max(dot(w, z) * inv, t_in);
            var s_out = dot(w, v) * inv;
            if (cell_field()) {
                s_out = cell_values[tet];
            }
            // A ray that ends in this tet (cast_to): its last segment is cut where it ends.
            let ends = t_out >= t_stop;
            if (ends) {
                let u = select(1.0, clamp((t_stop - t_in) / (t_out - t_in), 0.0, 1.0), t_out > t_in);
                s_out = s_in + (s_out - s_in) * u;
                t_out = max(t_stop, t_in);
            }
            run_t_last = t_out;
            var segment_light = SegmentLight(vec2<f32>(1.0, 0.0), vec3<f32>(0.0), light, vec2<f32>(1.0), vec2<f32>(1.0), shadows, shade_volume);
            if (shade_volume) {
                // tet_terms on the CPU: the volume's light.
                let g = tet_gradient(corners, d_proj, d_value);
                segment_light.terms = shade_terms(walk.light, light, g);
                segment_light.shade = vec2<f32>(segment_light.terms.x + segment_light.terms.y, segment_light.terms.z);
            }
            var l_out = vec2<f32>(1.0);
            if (shadows) {
                let i0 = select(corners[0].id, d, m == 0u);
                let i1 = select(corners[1].id, d, m == 1u);
                let i2 = select(corners[2].id, d, m == 2u);
                l_out = (w.x * vertex_light[i0] + w.y * vertex_light[i1] + w.z * vertex_light[i2]) * inv;
                segment_light.l_in = l_in;
                segment_light.l_out = l_out;
            }
            if (walk.iso_count == 0u || cell_field()) {
                r.rgba = composite(r.rgba, volume_piece(s_in, s_out, 0.0, 1.0, t_out - t_in, segment_light));
                if (r.rgba.w >= walk.early_termination) {
                    return r;
                }
            } else {
                var surface = flat_surface(vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0));
                if (crosses(s_in, s_out)) {
                    surface = surface_frame(ray, corners, d, d_proj, d_value, t_in, s_in, t_out - t_in, s_out);
                }
                let c = composite_segment(r.rgba, s_in, s_out, t_out - t_in, segment_light, surface);
                r.rgba = c.acc;
                if (c.done) {
                    return r;
                }
            }
            if (ends) {
                return r;
            }
            // The exit face is the one opposite the dropped corner: its slot is that vertex's rank.
            let dropped = select(select(corners[2].id, corners[1].id, m == 1u), corners[0].id, m == 0u);
            let rank = u32(corners[0].id < dropped) + u32(corners[1].id < dropped) + u32(corners[2].id < dropped) + u32(d < dropped);
            let next = cell.next[rank];
            if (next >= INTERFACE_FACE) {
                if (context_drawn() != CONTEXT_KIND_NONE && next >= NO_NEIGHBOR) {
                    // The exit face: d in slot m, the two other slots kept.
                    let a = select(corners[0].proj, d_proj, m == 0u);
                    let b = select(corners[1].proj, d_proj, m == 1u);
                    let c = select(corners[2].proj, d_proj, m == 2u);
                    let ids = vec3<u32>(select(corners[0].id, d, m == 0u), select(corners[1].id, d, m == 1u), select(corners[2].id, d, m == 2u));
                    r.rgba = composite(r.rgba, context_layer(ids, a, b, c, t_out, next & 7u));
                    if (r.rgba.w >= walk.early_termination) {
                        return r;
                    }
                }
                if (keeps_runs()) {
                    close_run(r.rgba, t_out);
                    r.rgba = vec4<f32>(0.0);
                }
                if (convex) {
                    return r;
                }
                t_min = t_out - walk.reentry_slack;
                in_cell = false;
                break;
            }
            // Into the neighbour: d replaces slot m, every slot takes its new weight.
            corners[0] = replaced(corners[0], m == 0u, d, d_proj, d_value, raw0);
            corners[1] = replaced(corners[1], m == 1u, d, d_proj, d_value, raw1);
            corners[2] = replaced(corners[2], m == 2u, d, d_proj, d_value, raw2);
            tet = next;
            t_in = t_out;
            // A cell field is constant in each tet: the neighbour's value at both ends.
            s_in = s_out;
            l_in = l_out;
            if (cell_field()) {
                s_in = cell_values[tet];
            }
        }
    }
    return r;
}

// Count a finished ray's lost and stuck rays.
fn count_ray(r: RayResult) {
    if (r.lost) {
        atomicAdd(&counters[0], 1u);
    }
    if (r.stuck) {
        atomicAdd(&counters[1], 1u);
    }
}

// One global add of a workgroup's tet steps, carried into the high word when the low one wraps
// (every invocation calls it, in uniform control flow).
fn add_group_steps(steps: u32, lid: u32) {
    atomicAdd(&group_steps, steps);
    workgroupBarrier();
    if (lid == 0u) {
        let n = atomicLoad(&group_steps);
        let old = atomicAdd(&counters[2], n);
        if (old + n < old) {
            atomicAdd(&counters[3], 1u);
        }
    }
}

// Outside the mesh: a pixel ray's start when the eye is not in a tet, a shadow ray's always.
fn outside() -> WalkStart {
    return WalkStart(NO_START, vec4<u32>(0u), vec4<f32>(0.0));
}

@compute @workgroup_size(8, 8)
fn raycast(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    var steps = 0u;
    if (gid.x < camera.width && gid.y < camera.height) {
        let r = cast_ray(pixel_ray(gid.x, gid.y), FAR, WalkStart(camera.start_tet, camera.start_ids, camera.start_weights));
        image[gid.y * camera.width + gid.x] = r.rgba;
        steps = r.steps;
        count_ray(r);
    }
    add_group_steps(steps, lid);
}

// Raycaster::render_runs's per-pixel loop: the walk without early termination (the host sets it past
// any opacity), each stretch inside the mesh kept as a run.
@compute @workgroup_size(8, 8)
fn raycast_runs(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    var steps = 0u;
    if (gid.x < camera.width && gid.y < camera.height) {
        run_pixel = gid.y * camera.width + gid.x;
        let r = cast_ray(pixel_ray(gid.x, gid.y), FAR, WalkStart(camera.start_tet, camera.start_ids, camera.start_weights));
        // A walk that stopped inside (stuck) ends its stretch there.
        close_run(r.rgba, run_t_last);
        steps = r.steps;
        count_ray(r);
    }
    add_group_steps(steps, lid);
}

// The vertex light pass (Raycaster::vertex_light): one invocation per vertex, one shadow ray per
// light direction from outside the mesh's bounds to the point just inside a tet around the vertex
// (`light_points`, made on the CPU), the mean transmittance written to `light_out`.
@group(0) @binding(15) var<uniform> light_pass: LightPassParams;
@group(0) @binding(16) var<storage, read> light_points: array<vec4<f32>>;
@group(0) @binding(17) var<storage, read_write> light_out: array<f32>;

// vertex_light::transmittance_to: how far along `l` the point `p` is from leaving the bounds.
fn exit_distance(p: vec3<f32>, l: vec3<f32>) -> f32 {
    var exit = FAR;
    for (var k = 0u; k < 3u; k++) {
        if (l[k] > 0.0) {
            exit = min(exit, (light_pass.hi[k] - p[k]) / l[k]);
        } else if (l[k] < 0.0) {
            exit = min(exit, (light_pass.lo[k] - p[k]) / l[k]);
        }
    }
    return max(exit, 0.0);
}

@compute @workgroup_size(64)
fn vertex_light_pass(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let v = item_of(group, groups, lid);
    var steps = 0u;
    if (v < light_pass.count) {
        let p = light_points[v].xyz;
        var sum = 0.0;
        for (var k = 0u; k < light_pass.directions; k++) {
            let l = light_pass.dirs[k].xyz;
            let distance = exit_distance(p, l) + light_pass.margin;
            let r = cast_ray(ray_frame(p + l * distance, -l), distance, outside());
            sum += 1.0 - r.rgba.w;
            steps += r.steps;
            count_ray(r);
        }
        light_out[v] = sum / f32(light_pass.directions);
    }
    add_group_steps(steps, lid);
}

// The occlusion pass (Raycaster::vertex_occlusion): one invocation per vertex, one ray per direction
// of the hemisphere around its outward normal, from just inside a tet around the vertex out to the
// radius (`occlusion_starts`, made on the CPU), the mean transmittance written to `light_out`.
@group(0) @binding(18) var<storage, read> occlusion_starts: array<OcclusionStartLayout>;

// occlusion::direction: direction k (`local`, around +z) around the outward normal `n`; with no
// normal (zero) the sphere around +z, odd directions turned down.
fn occlusion_direction(k: u32, local: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    if (all(n == vec3<f32>(0.0))) {
        return vec3<f32>(local.xy, select(local.z, -local.z, (k & 1u) == 1u));
    }
    let tb = basis(n);
    return tb[0] * local.x + tb[1] * local.y + n * local.z;
}

@compute @workgroup_size(64)
fn vertex_occlusion_pass(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let v = item_of(group, groups, lid);
    var steps = 0u;
    if (v < light_pass.count) {
        let start = occlusion_starts[v];
        var sum = 0.0;
        if (start.tet == NO_START) {
            sum = f32(light_pass.directions);
        } else {
            for (var k = 0u; k < light_pass.directions; k++) {
                let d = occlusion_direction(k, light_pass.dirs[k].xyz, start.normal);
                let r = cast_ray(ray_frame(start.point, d), light_pass.radius, WalkStart(start.tet, start.ids, start.weights));
                sum += 1.0 - r.rgba.w;
                steps += r.steps;
                count_ray(r);
            }
        }
        light_out[v] = sum / f32(light_pass.directions);
    }
    add_group_steps(steps, lid);
}
