// Twin of src/optics/iso_layer.rs: isosurfaces drawn inside the volume. Where the linear field crosses
// an isovalue within a segment, the ray meets a surface shaded with a headlight (Blinn-Phong on the
// tet's field gradient, or smoothly by the vertex gradients: optics::iso_normals), composited in depth
// order with the volume on either side of it. The walk and projection both draw them; each defines what
// this reads of its own frame: iso_count(), iso_layer(i), table_header(), stop_alpha() (the early
// termination) and light_layout().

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
    // With shading: the light in the frame of the segment's gradients (an isosurface's terms are
    // surface_terms of its gradient at the crossing), lit_surface set.
    ray: RayLight,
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

// iso_normals::SurfaceFrame: what an isosurface crossing of one segment is shaded by. The tet's
// corners and their vertex gradients in the frame of the ray `origin + direction t`, and where along it
// the field takes a value: t = t0 + (value - s0) dt_ds (the field is linear along the ray). Flat:
// `facet` everywhere.
struct SurfaceFrame {
    corners: array<vec3<f32>, 4>,
    gradients: array<vec3<f32>, 4>,
    facet: vec3<f32>,
    origin: vec3<f32>,
    direction: vec3<f32>,
    t0: f32,
    s0: f32,
    dt_ds: f32,
    interpolated: bool,
}

// SurfaceFrame::flat: one normal, `g`, for every crossing.
fn flat_surface(g: vec3<f32>, direction: vec3<f32>) -> SurfaceFrame {
    let zero = array<vec3<f32>, 4>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    return SurfaceFrame(zero, zero, g, vec3<f32>(0.0), direction, 0.0, 0.0, 0.0, false);
}

// SurfaceFrame::on_ray: a tet's frame for the ray `origin + direction t`: corners `c` with vertex
// gradients `vg`, the field linear with gradient `g` and `value0` at corner 0.
fn surface_on_ray(c: array<vec3<f32>, 4>, vg: array<vec3<f32>, 4>, g: vec3<f32>, value0: f32, origin: vec3<f32>, direction: vec3<f32>) -> SurfaceFrame {
    let s0 = value0 + dot(g, origin - c[0]);
    return SurfaceFrame(c, vg, g, origin, direction, 0.0, s0, 1.0 / dot(g, direction), true);
}

// iso_normals::barycentric: the coordinates of q in the tet with corners c, clamped to the tet; equal
// weights for a flat tet.
fn barycentric(c: array<vec3<f32>, 4>, q: vec3<f32>) -> vec4<f32> {
    let raw = vec4<f32>(signed_volume(q, c[1], c[2], c[3]), signed_volume(c[0], q, c[2], c[3]), signed_volume(c[0], c[1], q, c[3]), signed_volume(c[0], c[1], c[2], q));
    let w = max(raw / signed_volume(c[0], c[1], c[2], c[3]), vec4<f32>(0.0));
    let sum = w.x + w.y + w.z + w.w;
    if (!(sum > 0.0 && sum <= 3.4e38)) {
        return vec4<f32>(0.25);
    }
    return w / sum;
}

fn signed_volume(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, d: vec3<f32>) -> f32 {
    return dot(cross(b - a, c - a), d - a);
}

// SurfaceFrame::gradient: the gradient where the ray crosses `value`.
fn surface_gradient(f: SurfaceFrame, value: f32) -> vec3<f32> {
    if (!f.interpolated) {
        return f.facet;
    }
    let w = barycentric(f.corners, f.origin + f.direction * (f.t0 + (value - f.s0) * f.dt_ds));
    return f.gradients[0] * w.x + f.gradients[1] * w.y + f.gradients[2] * w.z + f.gradients[3] * w.w;
}

// SurfaceFrame::headlight_cos: |cos| between the gradient at the crossing of `value` and the ray.
fn surface_headlight_cos(f: SurfaceFrame, value: f32) -> f32 {
    let g = surface_gradient(f, value);
    let len = length(g) * length(f.direction);
    if (!(len > 0.0 && len <= 3.4e38)) {
        return 1.0;
    }
    return abs(dot(g, f.direction)) / len;
}

// Composite the segment s_in -> s_out (`length` long) with the isosurfaces it crosses, the volume's
// pieces lit by `light`, each crossing shaded by `surface` (the caller builds it only when `crosses`).
fn composite_segment(acc_in: vec4<f32>, s_in: f32, s_out: f32, length: f32, light: SegmentLight, surface: SurfaceFrame) -> Composited {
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
        var lit: vec4<f32>;
        if (light.lit_surface) {
            let terms = surface_terms(light_layout(), light.ray, surface_gradient(surface, iso.value));
            lit = lit_layer(iso, terms, light.l_in + (light.l_out - light.l_in) * u_cut[k]);
        } else {
            lit = shade(iso, surface_headlight_cos(surface, iso.value));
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
