// Twin of ScalarAxis::coordinate (src/optics/scalar_axis.rs): the table's scalar nodes and the map
// from a scalar to (interval, position in it). `axis_word(h, i)` (table_buffer.wgsl or
// table_texture.wgsl) reads ScalarAxis::device_words: the n_scalar nodes, the n_scalar - 1 inverse
// widths, then the n_grid grid cells' intervals (as f32).

fn scalar_coordinate(h: TableHeader, s: f32) -> vec2<f32> {
    let g = table_coordinate((s - axis_word(h, 0u)) * h.grid_scale, f32(h.n_grid - 1u));
    let widths = h.n_scalar;
    let grid = 2u * h.n_scalar - 1u;
    var k = u32(axis_word(h, grid + u32(g)));
    let last = h.n_scalar - 2u;
    while (k > 0u && s < axis_word(h, k)) {
        k -= 1u;
    }
    while (k < last && s >= axis_word(h, k + 1u)) {
        k += 1u;
    }
    let t = (s - axis_word(h, k)) * axis_word(h, widths + k);
    return vec2<f32>(f32(k), table_coordinate(t, 1.0));
}
