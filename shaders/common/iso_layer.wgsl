// Twin of src/optics/iso_layer.rs: isosurfaces drawn inside the volume. Where the linear field crosses
// an isovalue within a segment, the ray meets a surface shaded with a headlight (Blinn-Phong on the
// tet's field gradient), composited in depth order with the volume on either side of it.

struct Composited {
    acc: vec4<f32>,
    // Opaque enough to stop.
    done: bool,
}

// Composite the segment s_in -> s_out (`length` long) with the isosurfaces it crosses, the volume's
// pieces shaded by `volume_shade` (shading.wgsl); `cos` is |cos| of the angle between the tet's gradient and
// the ray (the caller computes it only when `crosses`).
fn composite_segment(acc_in: vec4<f32>, s_in: f32, s_out: f32, length: f32, volume_shade: vec2<f32>, cos: f32) -> Composited {
    var acc = acc_in;
    var u_cut: array<f32, 16>;
    var layer: array<u32, 16>;
    var n = 0u;
    for (var i = 0u; i < walk.iso_count; i++) {
        let value = walk.isos[i].value;
        // The marching-tets rule: inside is f >= value; a crossing changes sides.
        if ((s_in >= value) != (s_out >= value)) {
            // Insertion into depth order (few layers).
            let u = (value - s_in) / (s_out - s_in);
            var k = n;
            while (k > 0u && u_cut[k - 1u] > u) {
                u_cut[k] = u_cut[k - 1u];
                layer[k] = layer[k - 1u];
                k--;
            }
            u_cut[k] = u;
            layer[k] = i;
            n++;
        }
    }
    var s_prev = s_in;
    var u_prev = 0.0;
    for (var k = 0u; k < n; k++) {
        let iso = walk.isos[layer[k]];
        acc = composite(acc, shaded(lookup(walk.table, s_prev, iso.value, (u_cut[k] - u_prev) * length), volume_shade));
        acc = composite(acc, shade(iso, cos));
        if (acc.w >= walk.early_termination) {
            return Composited(acc, true);
        }
        s_prev = iso.value;
        u_prev = u_cut[k];
    }
    acc = composite(acc, shaded(lookup(walk.table, s_prev, s_out, (1.0 - u_prev) * length), volume_shade));
    return Composited(acc, acc.w >= walk.early_termination);
}

// Whether any isosurface lies between s_in and s_out (so the gradient is needed).
fn crosses(s_in: f32, s_out: f32) -> bool {
    for (var i = 0u; i < walk.iso_count; i++) {
        if ((s_in >= walk.isos[i].value) != (s_out >= walk.isos[i].value)) {
            return true;
        }
    }
    return false;
}

// Headlight Blinn-Phong: the light looks along the ray.
fn shade(iso: IsoLayerLayout, cos: f32) -> vec4<f32> {
    let light = 0.25 + 0.65 * cos;
    // cos^32 by squaring (pow is undefined at 0 in WGSL).
    let c2 = cos * cos;
    let c8 = c2 * c2 * c2 * c2;
    let c32 = c8 * c8 * c8 * c8;
    let specular = 0.3 * c32;
    let a = iso.opacity;
    return vec4<f32>((iso.color * light + specular) * a, a);
}
