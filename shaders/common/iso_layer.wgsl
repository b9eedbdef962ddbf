// Twin of src/optics/iso_layer.rs: isosurfaces drawn inside the volume. Where the linear field crosses
// an isovalue within a segment, the ray meets a surface shaded with a headlight (Blinn-Phong on the
// tet's field gradient), composited in depth order with the volume on either side of it. The walk and
// projection both draw them; each defines what this reads of its own frame: iso_count(),
// iso_layer(i), table_header() and stop_alpha() (the early termination).

struct Composited {
    acc: vec4<f32>,
    // Opaque enough to stop.
    done: bool,
}

// How the volume between crossings is lit (shading.wgsl): by one factor, or with a vertex light by
// its terms and the light at the segment's ends (the light's transmittance, the ambient light's
// visibility).
struct SegmentLight {
    shade: vec2<f32>,
    terms: vec3<f32>,
    // With shading: an isosurface's terms (surface_terms), lit_surface set.
    surface: vec3<f32>,
    l_in: vec2<f32>,
    l_out: vec2<f32>,
    shadows: bool,
    lit_surface: bool,
}

// LightTerms::layer: the layer lit by `terms`, with the light `light` at the crossing (the light's
// transmittance, the ambient light's visibility).
fn lit_layer(iso: IsoLayerLayout, terms: vec3<f32>, light: vec2<f32>) -> vec4<f32> {
    let k = terms.x * light.y + terms.y * light.x;
    let add = terms.z * light.x;
    let a = iso.opacity;
    return vec4<f32>((iso.color * k + vec3<f32>(add)) * a, a);
}

// The volume from s_a to s_b over the stretch u_a..u_b of a segment `length` long (composite_segment's
// `piece` on the CPU).
fn volume_piece(s_a: f32, s_b: f32, u_a: f32, u_b: f32, length: f32, light: SegmentLight) -> vec4<f32> {
    let s = lookup_lit(table_header(), s_a, s_b, (u_b - u_a) * length, light.shadows);
    if (light.shadows) {
        let dl = light.l_out - light.l_in;
        return lit(light.terms, s, light.l_in + dl * u_a, light.l_in + dl * u_b);
    }
    return shaded(s.seg, light.shade);
}

// Composite the segment s_in -> s_out (`length` long) with the isosurfaces it crosses, the volume's
// pieces lit by `light`; `cos` is |cos| of the angle between the tet's gradient and the ray (the
// caller computes it only when `crosses`).
fn composite_segment(acc_in: vec4<f32>, s_in: f32, s_out: f32, length: f32, light: SegmentLight, cos: f32) -> Composited {
    var acc = acc_in;
    var u_cut: array<f32, 16>;
    var layer: array<u32, 16>;
    var n = 0u;
    for (var i = 0u; i < iso_count(); i++) {
        let value = iso_layer(i).value;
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
        let iso = iso_layer(layer[k]);
        acc = composite(acc, volume_piece(s_prev, iso.value, u_prev, u_cut[k], length, light));
        var lit = shade(iso, cos);
        if (light.lit_surface) {
            lit = lit_layer(iso, light.surface, light.l_in + (light.l_out - light.l_in) * u_cut[k]);
        }
        acc = composite(acc, lit);
        if (acc.w >= stop_alpha()) {
            return Composited(acc, true);
        }
        s_prev = iso.value;
        u_prev = u_cut[k];
    }
    acc = composite(acc, volume_piece(s_prev, s_out, u_prev, 1.0, length, light));
    return Composited(acc, acc.w >= stop_alpha());
}

// Whether any isosurface lies between s_in and s_out (so the gradient is needed).
fn crosses(s_in: f32, s_out: f32) -> bool {
    for (var i = 0u; i < iso_count(); i++) {
        if ((s_in >= iso_layer(i).value) != (s_out >= iso_layer(i).value)) {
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
