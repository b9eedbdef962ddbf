// Twin of PreintegrationTable::lookup (src/optics/preintegration.rs): a segment's premultiplied colour
// and opacity from the (s_front, s_back, length) table. `lookup_in_range` comes from one of
// table_buffer.wgsl (the CPU's arithmetic on the CPU's f32 entries, the default) or
// table_texture.wgsl (the sampler's trilinear filter on a 3D texture); either gives an entry
// (chromaticity, the optical depth over the table's whole length range) that `decode` turns into
// premultiplied RGBA for the segment's length.

// preintegration::opacity_of_depth: 1 - exp(-d), four Taylor terms below 1/16.
fn opacity_of_depth(d: f32) -> f32 {
    if (d < 0.0625) {
        return d * (1.0 - d * (0.5 - d * (1.0 / 6.0 - d * (1.0 / 24.0))));
    }
    return 1.0 - exp(-d);
}

// preintegration::decode: the depth scales with the segment's length.
fn decode(h: TableHeader, entry: vec4<f32>, length: f32) -> vec4<f32> {
    let alpha = opacity_of_depth(entry.w * (length * h.depth_scale));
    return vec4<f32>(entry.xyz * alpha, alpha);
}

// PreintegrationTable::length_coordinate: uniform in the length, or in ln(1 + k length).
fn length_coordinate(h: TableHeader, length: f32) -> f32 {
    let u = select(length, log(1.0 + h.length_warp * length), h.length_warp > 0.0);
    return table_coordinate(u * h.length_scale, f32(h.n_length - 1u));
}

// Clamped to [0, last]; NaN goes to 0, as the CPU's max(0.0) sends it.
fn table_coordinate(v: f32, last: f32) -> f32 {
    return select(0.0, min(v, last), v > 0.0);
}

// Zero, negative and NaN lengths contribute nothing; segments longer than the table's range are split
// into equal pieces along the linear scalar and composited front to back.
fn lookup(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    return lookup_lit(h, s_front, s_back, length, false).seg;
}

// Pieces a split may take: segments inside a tet are at most a rounding longer than the table's
// range, so more than this means a broken input, which must not hang the device.
const MAX_PIECES: f32 = 4096.0;

// PreintegrationTable::lookup_lit: the segment and, with `far`, its far end's part (C_u, A_u).
// `lookup` is this without `far`: one loop for both, as lavapipe counts every loop's iterations
// toward a limit per invocation, those of a loop no lane takes included (project.wgsl's slices).
struct LitSegment {
    seg: vec4<f32>,
    far: vec4<f32>,
}

fn lookup_lit(h: TableHeader, s_front: f32, s_back: f32, length: f32, far: bool) -> LitSegment {
    if (!(length > 0.0)) {
        return LitSegment(vec4<f32>(0.0), vec4<f32>(0.0));
    }
    if (length <= h.max_length) {
        let seg = decode(h, lookup_in_range(h, s_front, s_back, length), length);
        var far_part = vec4<f32>(0.0);
        if (far) {
            far_part = seg * light_shares(h, s_front, s_back, length);
        }
        return LitSegment(seg, far_part);
    }
    // PreintegrationTable::lookup_split (and lookup_lit_split: piece k's far part is k/n of it plus
    // 1/n of its own).
    let n = min(ceil(length / h.max_length), MAX_PIECES);
    let piece = length / n;
    var acc = vec4<f32>(0.0);
    var far_part = vec4<f32>(0.0);
    for (var k = 0u; k < u32(n); k++) {
        let a = f32(k) / n;
        let b = f32(k + 1u) / n;
        let sa = s_front + (s_back - s_front) * a;
        let sb = s_front + (s_back - s_front) * b;
        let seg = decode(h, lookup_in_range(h, sa, sb, piece), piece);
        let t = 1.0 - acc.w;
        if (far) {
            far_part += t * (a * seg + seg * light_shares(h, sa, sb, piece) / n);
        }
        acc += t * seg;
    }
    return LitSegment(acc, far_part);
}

// Front-to-back compositing of a premultiplied segment (src/optics/segment.rs `composite`).
fn composite(acc: vec4<f32>, seg: vec4<f32>) -> vec4<f32> {
    return acc + (1.0 - acc.w) * seg;
}
