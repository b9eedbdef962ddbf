// The table as a storage buffer laid out as the CPU's `data` ((front * n + back) * n_length + length),
// interpolated with PreintegrationTable::lookup_in_range's arithmetic in the same order, followed by
// the scalar axis's words, four to an element (one storage buffer: the walk is at WebGPU's eight).

@group(0) @binding(7) var<storage, read> table: array<vec4<f32>>;

fn axis_word(h: TableHeader, i: u32) -> f32 {
    let base = h.n_scalar * h.n_scalar * h.n_length;
    return table[base + i / 4u][i % 4u];
}

fn lookup_in_range(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    return trilinear(h, 0u, s_front, s_back, length);
}

// PreintegrationTable::lookup_lit's light weights: the far end's shares, interpolated as the entries.
fn light_shares(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    return trilinear(h, h.light_offset, s_front, s_back, length);
}

// PreintegrationTable::trilinear: the entries from element `offset` on.
fn trilinear(h: TableHeader, offset: u32, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    let ns = h.n_scalar;
    let nl = h.n_length;
    let x = scalar_coordinate(h, s_front);
    let y = scalar_coordinate(h, s_back);
    let z = length_coordinate(h, length);
    let i = u32(x.x);
    let j = u32(y.x);
    let l = min(u32(z), nl - 2u);
    let fi = x.y;
    let fj = y.y;
    let fl = z - f32(l);
    let next_front = ns * nl;
    let base = offset + i * next_front + j * nl + l;
    let front = blend(base, fl) * (1.0 - fj) + blend(base + nl, fl) * fj;
    let back = blend(base + next_front, fl) * (1.0 - fj) + blend(base + next_front + nl, fl) * fj;
    return front * (1.0 - fi) + back * fi;
}

// The two length neighbours of one (front, back) pair, interpolated.
fn blend(r: u32, fl: f32) -> vec4<f32> {
    let a = table[r];
    return a + (table[r + 1u] - a) * fl;
}

