// The table as a 3D texture (x: length, y: s_back, z: s_front), interpolated by the sampler's
// trilinear filter: one fetch instead of eight loads, at the filter's precision (f16 entries, or
// f32 where the device can filter them; hardware filters weigh texels with a few bits, 8 on
// NVIDIA). `tetvr bench --backend gpu` measures what that costs against the f64 reference.

@group(0) @binding(7) var table_texture: texture_3d<f32>;
@group(0) @binding(10) var table_sampler: sampler;

fn lookup_in_range(h: TableHeader, s_front: f32, s_back: f32, length: f32) -> vec4<f32> {
    let x = table_coordinate((s_front - h.s_min) * h.scalar_scale, f32(h.n_scalar - 1u));
    let y = table_coordinate((s_back - h.s_min) * h.scalar_scale, f32(h.n_scalar - 1u));
    let z = table_coordinate(length * h.length_scale, f32(h.n_length - 1u));
    // Texel i's centre is at (i + 0.5) / n.
    let n = vec3<f32>(f32(h.n_length), f32(h.n_scalar), f32(h.n_scalar));
    return textureSampleLevel(table_texture, table_sampler, (vec3<f32>(z, y, x) + 0.5) / n, 0.0);
}
