// The table as a storage buffer laid out as the CPU's `data` ((front * n + back) * n_length + length),
// interpolated with PreintegrationTable::lookup_in_range's arithmetic in the same order.

@group(0) @binding(7) var<storage, read> table: array<vec4<f32>>;

fn lookup_in_range(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    let ns = h.n_scalar;
    let nl = h.n_length;
    let x = table_coordinate((s_front - h.s_min) * h.scalar_scale, f32(ns - 1u));
    let y = table_coordinate((s_back - h.s_min) * h.scalar_scale, f32(ns - 1u));
    let z = table_coordinate(length * h.length_scale, f32(nl - 1u));
    let i = min(u32(x), ns - 2u);
    let j = min(u32(y), ns - 2u);
    let l = min(u32(z), nl - 2u);
    let fi = x - f32(i);
    let fj = y - f32(j);
    let fl = z - f32(l);
    let next_front = ns * nl;
    let base = i * next_front + j * nl + l;
    let front = blend(base, fl) * (1.0 - fj) + blend(base + nl, fl) * fj;
    let back = blend(base + next_front, fl) * (1.0 - fj) + blend(base + next_front + nl, fl) * fj;
    return front * (1.0 - fi) + back * fi;
}

// The two length neighbours of one (front, back) pair, interpolated.
fn blend(r: u32, fl: f32) -> vec4<f32> {
    let a = table[r];
    return a + (table[r + 1u] - a) * fl;
}

