// The table as a 3D texture (x: length, y: s_back, z: s_front), interpolated by the sampler's
// trilinear filter: one fetch instead of eight loads, at the filter's precision (f16 entries, or
// f32 where the device can filter them; hardware filters weigh texels with a few bits, 8 on
// NVIDIA). `tetvr bench --backend gpu` measures what that costs against the f64 reference.

@group(0) @binding(7) var table_texture: texture_3d<f32>;
@group(0) @binding(10) var table_sampler: sampler;
// The scalar axis (ScalarAxis::device_words).
@group(0) @binding(13) var<storage, read> table_axis: array<f32>;

fn axis_word(h: TableHeader, i: u32) -> f32 {
    return table_axis[i];
}

// The host refuses shadows with a texture (their light weights live in the buffer's table).
fn light_shares(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    return vec4<f32>(0.5);
}

fn lookup_in_range(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    let front = scalar_coordinate(h, s_front);
    let back = scalar_coordinate(h, s_back);
    let x = front.x + front.y;
    let y = back.x + back.y;
    let z = length_coordinate(h, length);
    // Texel i's centre is at (i + 0.5) / n.
    let n = vec3<f32>(f32(h.n_length), f32(h.n_scalar), f32(h.n_scalar));
    return textureSampleLevel(table_texture, table_sampler, (vec3<f32>(z, y, x) + 0.5) / n, 0.0);
}
