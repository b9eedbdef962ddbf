// Twin of marching_tets::scan and tet_triangles (src/iso/marching_tets.rs), with the same names and
// rules: a corner is inside when f >= iso; a crossing edge's surface vertex is keyed by its two vertex
// indices (lower first), or by the mesh vertex where f = iso exactly there; triangles with two equal
// keys are dropped; orientation comes from the tet's orientation and the case (POSITIVE_FLIPS); a quad
// is split on its shorter diagonal. One invocation per (isovalue, tet): `iso_count` counts its
// triangles, the host scans the counts (scan.wgsl) into each one's first triangle, and `iso_emit`
// writes them: three corner keys (hi, lo, isovalue) per corner for the sort that numbers the
// vertices (iso_surface.wgsl), and the tet's volume-weighted gradient per triangle for the normals.
// What differs: crossing points and the diagonal lengths are f32 here where the CPU uses f64; lengths
// within DIAGONAL_TIE of each other are decided by the keys on both, so rounding does not change the
// split unless two lengths differ by almost exactly that fraction.

@group(0) @binding(0) var<uniform> params: IsoParams;
@group(0) @binding(1) var<storage, read> vertices: array<WalkVertex>;
@group(0) @binding(2) var<storage, read> tets: array<vec4<u32>>;
// 2 bits per tet, 16 tets per word: 1 positive, 2 negative, 0 flat (marching_tets::tet_orientation)
@group(0) @binding(3) var<storage, read> orientation: array<u32>;
@group(0) @binding(4) var<storage, read_write> counts: array<u32>;
// per corner (3 per triangle): the key's hi word, lo word and isovalue index
@group(0) @binding(5) var<storage, read_write> corner_keys: array<u32>;
@group(0) @binding(6) var<storage, read_write> corner_ids: array<u32>;
@group(0) @binding(7) var<storage, read_write> gradients: array<f32>;

const POSITIVE_FLIPS: u32 = 0x32dau;

// Up to two triangles of one tet: corner keys (hi, lo) and the tet's weighted gradient.
struct TetPieces {
    count: u32,
    hi: array<vec3<u32>, 2>,
    lo: array<vec3<u32>, 2>,
    gradient: vec3<f32>,
}

fn orientation_code(t: u32) -> u32 {
    return (orientation[t / 16u] >> ((t % 16u) * 2u)) & 3u;
}

// marching_tets::flips, for an orientation code.
fn flips(mask: u32, code: u32) -> bool {
    let positive = ((POSITIVE_FLIPS >> mask) & 1u) == 1u;
    if (code == 1u) {
        return positive;
    }
    return code == 2u && !positive;
}

fn iso_value(k: u32) -> f32 {
    return params.isovalues[k / 4u][k % 4u];
}

const DIAGONAL_TIE: f32 = 1e-3;

// Whether key a (hi, lo) sorts before key b, as the CPU's u64 keys do.
fn key_less(a: vec2<u32>, b: vec2<u32>) -> bool {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

fn key_min(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    return select(b, a, key_less(a, b));
}

// marching_tets::splits_on_02.
fn splits_on_02(hi: array<u32, 4>, lo: array<u32, 4>, d02: f32, d13: f32) -> bool {
    if (abs(d02 - d13) <= DIAGONAL_TIE * (d02 + d13)) {
        let k = array<vec2<u32>, 4>(vec2<u32>(hi[0], lo[0]), vec2<u32>(hi[1], lo[1]), vec2<u32>(hi[2], lo[2]), vec2<u32>(hi[3], lo[3]));
        return key_less(key_min(k[0], k[2]), key_min(k[1], k[3]));
    }
    return d02 < d13;
}

// marching_tets::tet_triangles.
fn tet_triangles(t: u32, iso: f32) -> TetPieces {
    var out: TetPieces;
    out.count = 0u;
    let ids = tets[t];
    let id = array<u32, 4>(ids.x, ids.y, ids.z, ids.w);
    var f: array<f32, 4>;
    var p: array<vec3<f32>, 4>;
    for (var c = 0u; c < 4u; c++) {
        f[c] = vertices[id[c]].value;
        p[c] = vertices[id[c]].position;
    }
    // The min/max test of `scan`.
    let lo = min(min(f[0], f[1]), min(f[2], f[3]));
    let hi = max(max(f[0], f[1]), max(f[2], f[3]));
    if (!(hi >= iso && lo < iso)) {
        return out;
    }
    var ins: array<u32, 4>;
    var outs: array<u32, 4>;
    var ni = 0u;
    var no = 0u;
    var mask = 0u;
    for (var c = 0u; c < 4u; c++) {
        if (f[c] >= iso) {
            ins[ni] = c;
            ni++;
            mask |= 1u << c;
        } else {
            outs[no] = c;
            no++;
        }
    }
    // The crossing edges (inside corner, outside corner) in cyclic order around the piece.
    var ei: array<u32, 4>;
    var ej: array<u32, 4>;
    var n = 3u;
    if (ni == 1u) {
        ei = array<u32, 4>(ins[0], ins[0], ins[0], 0u);
        ej = array<u32, 4>(outs[0], outs[1], outs[2], 0u);
    } else if (ni == 3u) {
        ei = array<u32, 4>(ins[0], ins[1], ins[2], 0u);
        ej = array<u32, 4>(outs[0], outs[0], outs[0], 0u);
    } else {
        ei = array<u32, 4>(ins[0], ins[0], ins[1], ins[1]);
        ej = array<u32, 4>(outs[0], outs[1], outs[1], outs[0]);
        n = 4u;
    }
    var key_hi: array<u32, 4>;
    var key_lo: array<u32, 4>;
    var q: array<vec3<f32>, 4>;
    for (var e = 0u; e < n; e++) {
        let i = ei[e];
        let j = ej[e];
        // Only the inside end can equal the isovalue; `points` stands for the CPU's AT_VERTEX.
        if (f[i] == iso) {
            key_hi[e] = id[i];
            key_lo[e] = params.points;
        } else {
            key_hi[e] = min(id[i], id[j]);
            key_lo[e] = max(id[i], id[j]);
        }
        q[e] = p[i] + (p[j] - p[i]) * ((iso - f[i]) / (f[j] - f[i]));
    }
    // marching_tets::gradient_times_det, weighted by the tet's volume with its sign removed.
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let e3 = p[3] - p[0];
    let n1 = cross(e2, e3);
    let scaled = n1 * (f[1] - f[0]) + cross(e3, e1) * (f[2] - f[0]) + cross(e1, e2) * (f[3] - f[0]);
    // The sign of the det is the CPU's (from the orientation codes), so a sliver's gradient is too.
    let code = orientation_code(t);
    let signum = select(select(0.0, -1.0, code == 2u), 1.0, code == 1u);
    out.gradient = scaled * (signum / 6.0);
    let flip = flips(mask, code);
    var tris = array<vec3<u32>, 2>(vec3<u32>(0u, 1u, 2u), vec3<u32>(0u, 0u, 0u));
    var candidates = 1u;
    if (n == 4u) {
        candidates = 2u;
        let e02 = q[0] - q[2];
        let e13 = q[1] - q[3];
        if (splits_on_02(key_hi, key_lo, dot(e02, e02), dot(e13, e13))) {
            tris = array<vec3<u32>, 2>(vec3<u32>(0u, 1u, 2u), vec3<u32>(0u, 2u, 3u));
        } else {
            tris = array<vec3<u32>, 2>(vec3<u32>(0u, 1u, 3u), vec3<u32>(1u, 2u, 3u));
        }
    }
    for (var m = 0u; m < candidates; m++) {
        var a = tris[m].x;
        var b = tris[m].y;
        var c = tris[m].z;
        let same_ab = key_hi[a] == key_hi[b] && key_lo[a] == key_lo[b];
        let same_bc = key_hi[b] == key_hi[c] && key_lo[b] == key_lo[c];
        let same_ac = key_hi[a] == key_hi[c] && key_lo[a] == key_lo[c];
        if (same_ab || same_bc || same_ac) {
            continue;
        }
        if (flip) {
            let swap = b;
            b = c;
            c = swap;
        }
        out.hi[out.count] = vec3<u32>(key_hi[a], key_hi[b], key_hi[c]);
        out.lo[out.count] = vec3<u32>(key_lo[a], key_lo[b], key_lo[c]);
        out.count++;
    }
    return out;
}

// The work item (isovalue k, tet t) of invocation i: isovalue-major, as the CPU appends surfaces.
@compute @workgroup_size(64)
fn iso_count(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i >= params.tets * params.isovalue_count) {
        return;
    }
    counts[i] = tet_triangles(i % params.tets, iso_value(i / params.tets)).count;
}

@compute @workgroup_size(64)
fn iso_emit(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i >= params.tets * params.isovalue_count) {
        return;
    }
    let k = i / params.tets;
    let pieces = tet_triangles(i % params.tets, iso_value(k));
    let first = counts[i];
    for (var m = 0u; m < pieces.count; m++) {
        let tri = first + m;
        for (var c = 0u; c < 3u; c++) {
            let corner = 3u * tri + c;
            corner_keys[3u * corner] = pieces.hi[m][c];
            corner_keys[3u * corner + 1u] = pieces.lo[m][c];
            corner_keys[3u * corner + 2u] = k;
            corner_ids[corner] = corner;
        }
        gradients[3u * tri] = pieces.gradient.x;
        gradients[3u * tri + 1u] = pieces.gradient.y;
        gradients[3u * tri + 2u] = pieces.gradient.z;
    }
}
