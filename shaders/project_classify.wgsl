// Twin of src/project/classify.rs, with the same names: the first pass of GPU projection. One
// invocation per tet classifies it once from its screen vertices and writes a SplatRecord: the thick
// vertex and the ring of silhouette corners its 3 or 4 triangles fan around (project.wgsl rebuilds the
// triangles from it and the screen vertices, instead of every pixel classifying every tet again).

// classify::THICK: the key of a class-4 thick vertex.
const THICK: u32 = 0xffffffffu;

// classify::Corner.
struct Corner {
    x: f32,
    y: f32,
    key: u32,
    z_front: f32,
    z_back: f32,
    s_front: f32,
    s_back: f32,
}


// classify::orient: twice the signed area of (a, b, c).
fn orient(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>) -> f32 {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

fn perspective_view() -> bool {
    return frame.perspective != 0u;
}

// classify::silhouette.
fn silhouette(v: ScreenVertex, key: u32, s: f32) -> Corner {
    return Corner(v.x, v.y, key, v.z, v.z, s, s);
}

// classify::on_plane for three corners: depth and scalar under screen-space weights w.
fn on_plane3(w: vec3<f32>, z: vec3<f32>, s: vec3<f32>) -> vec2<f32> {
    if (perspective_view()) {
        let inv = dot(w, 1.0 / z);
        return vec2<f32>(1.0 / inv, dot(w, s / z) / inv);
    }
    return vec2<f32>(dot(w, z), dot(w, s));
}

fn on_plane2(u: f32, z: vec2<f32>, s: vec2<f32>) -> vec2<f32> {
    let w = vec2<f32>(1.0 - u, u);
    if (perspective_view()) {
        let inv = dot(w, 1.0 / z);
        return vec2<f32>(1.0 / inv, dot(w, s / z) / inv);
    }
    return vec2<f32>(dot(w, z), dot(w, s));
}

// classify::thick: the thick vertex at (x, y) from two (depth, scalar) points on its ray.
fn thick(x: f32, y: f32, key: u32, a: vec2<f32>, b: vec2<f32>) -> Corner {
    if (a.x <= b.x) {
        return Corner(x, y, key, a.x, b.x, a.y, b.y);
    }
    return Corner(x, y, key, b.x, a.x, b.y, a.y);
}

// split::TET_FACES.
const TET_FACES = array<vec3<u32>, 4>(vec3<u32>(1u, 2u, 3u), vec3<u32>(0u, 3u, 2u), vec3<u32>(0u, 1u, 3u), vec3<u32>(0u, 2u, 1u));

// classify::classify: a tet's 3 or 4 Shirley-Tuchman triangles around its thick vertex.
fn classify(v: array<ScreenVertex, 4>, ids: vec4<u32>, s: vec4<f32>) -> SplatRecord {
    var out: SplatRecord;
    var p: array<vec2<f32>, 4>;
    for (var k = 0u; k < 4u; k++) {
        p[k] = vec2<f32>(v[k].x, v[k].y);
    }
    var area: array<f32, 4>;
    var positive = 0u;
    var negative = 0u;
    var degenerate = false;
    for (var f = 0u; f < 4u; f++) {
        let face = TET_FACES[f];
        area[f] = orient(p[face.x], p[face.y], p[face.z]);
        positive += u32(area[f] > 0.0);
        negative += u32(area[f] < 0.0);
        degenerate = degenerate || area[f] == 0.0;
    }
    if (positive == 0u) {
        // Flat: covers nothing (count 0).
        out.code = u32(degenerate) << 12u;
        return out;
    }
    let idv = array<u32, 4>(ids.x, ids.y, ids.z, ids.w);
    let sv = array<f32, 4>(s.x, s.y, s.z, s.w);
    var hull_sign: f32;
    var t: Corner;
    var code: u32;
    if (positive == 1u || negative == 1u) {
        // The lone face's opposite vertex i projects inside (or on the border of) face (j, k, l).
        let lone_positive = positive == 1u;
        var i = 0u;
        for (var f = 0u; f < 4u; f++) {
            if ((lone_positive && area[f] > 0.0) || (!lone_positive && area[f] < 0.0)) {
                i = f;
                break;
            }
        }
        let face = TET_FACES[i];
        let j = face.x;
        let k = face.y;
        let l = face.z;
        let a = area[i];
        let w = clamp(vec3<f32>(orient(p[i], p[k], p[l]) / a, orient(p[j], p[i], p[l]) / a, orient(p[j], p[k], p[i]) / a), vec3<f32>(0.0), vec3<f32>(1.0));
        let opposite = on_plane3(w / (w.x + w.y + w.z), vec3<f32>(v[j].z, v[k].z, v[l].z), vec3<f32>(sv[j], sv[k], sv[l]));
        t = thick(v[i].x, v[i].y, idv[i], vec2<f32>(v[i].z, sv[i]), opposite);
        code = j | (k << 2u) | (l << 4u) | (3u << 8u);
        hull_sign = a;
    } else {
        // 2:2. The positive faces c, d (the faces opposite those vertices) share the edge (a, b).
        var c = 4u;
        var d = 4u;
        for (var f = 0u; f < 4u; f++) {
            if (area[f] > 0.0) {
                if (c == 4u) {
                    c = f;
                } else if (d == 4u) {
                    d = f;
                }
            }
        }
        var a = 4u;
        var b = 4u;
        for (var k = 0u; k < 4u; k++) {
            if (k != c && k != d) {
                if (a == 4u) {
                    a = k;
                } else {
                    b = k;
                }
            }
        }
        let da = orient(p[c], p[d], p[a]);
        let db = orient(p[c], p[d], p[b]);
        let dc = orient(p[a], p[b], p[c]);
        let dd = orient(p[a], p[b], p[d]);
        let u = clamp(da / (da - db), 0.0, 1.0);
        let tt = clamp(dc / (dc - dd), 0.0, 1.0);
        let x = p[a].x + u * (p[b].x - p[a].x);
        let y = p[a].y + u * (p[b].y - p[a].y);
        let on_ab = on_plane2(u, vec2<f32>(v[a].z, v[b].z), vec2<f32>(sv[a], sv[b]));
        let on_cd = on_plane2(tt, vec2<f32>(v[c].z, v[d].z), vec2<f32>(sv[c], sv[d]));
        t = thick(x, y, THICK, on_ab, on_cd);
        code = a | (c << 2u) | (b << 4u) | (d << 6u) | (4u << 8u) | (1u << 11u);
        hull_sign = orient(p[a], p[c], p[b]);
    }
    code |= (u32(degenerate) << 12u) | (u32(hull_sign < 0.0) << 13u);
    return SplatRecord(vec2<f32>(t.x, t.y), vec2<f32>(t.z_front, t.z_back), vec2<f32>(t.s_front, t.s_back), t.key, code);
}


// A classified tet: the thick vertex and the ring of local vertex indices its triangles fan around
// (triangle n is thick, ring[n], ring[n + 1], wrapping; 3:1 gives j, k, l and 2:2 gives a, c, b, d).
// code: bits 0-7 the ring (2 bits each), bits 8-10 the count, bit 11 a 2:2 tet, bit 12 degenerate,
// bit 13 corners 1 and 2 swapped (the hull was negatively oriented).
struct SplatRecord {
    thick_xy: vec2<f32>,
    thick_z: vec2<f32>,
    thick_s: vec2<f32>,
    thick_key: u32,
    code: u32,
}

@group(0) @binding(12) var<storage, read_write> splats: array<SplatRecord>;

@compute @workgroup_size(64)
fn classify_tets(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    // Workgroups numbered over rows (dispatch.wgsl: more than 65535 of them past 4M tets).
    let t = item_of(id, groups, lid);
    if (t >= arrayLength(&tets)) {
        return;
    }
    let ids = tets[t];
    let v = array<ScreenVertex, 4>(screen[ids.x], screen[ids.y], screen[ids.z], screen[ids.w]);
    if ((v[0].clipped | v[1].clipped | v[2].clipped | v[3].clipped) != 0u) {
        // Drawn by the exact per-pixel path: no record.
        return;
    }
    splats[t] = classify(v, ids, scalars(t, ids));
}
