// Twin of src/optics/shading.rs: gradient shading of the volume. The field's gradient is constant in
// a tet, so one Blinn-Phong factor (scale, add) holds for a whole segment: premultiplied colour times
// scale, plus add times the opacity (the white highlight); two-sided (|n.l|, |n.h|), faded out where
// the field is flat.

// One ray's light in the frame its gradients are in: toward the light, and the half vector.
struct RayLight {
    light: vec3<f32>,
    half: vec3<f32>,
}

// Shading::for_ray.
fn ray_light(light: vec3<f32>, direction: vec3<f32>) -> RayLight {
    let view = -direction;
    let h = light + view;
    var half = view;
    if (dot(h, h) > 0.0) {
        half = normalize(h);
    }
    return RayLight(light, half);
}

// Shading::factor: (scale, add) for a tet with field gradient g.
fn shade_factor(l: LightLayout, ray: RayLight, g: vec3<f32>) -> vec2<f32> {
    let t = shade_terms(l, ray, g);
    return vec2<f32>(t.x + t.y, t.z);
}

// Shading::terms: (ambient, direct, highlight) for a tet with field gradient g; shade_factor is
// (ambient + direct, highlight).
fn shade_terms(l: LightLayout, ray: RayLight, g: vec3<f32>) -> vec3<f32> {
    return terms_faded(l, ray, g, true);
}

// Shading::surface_terms: an isosurface's light, in full however flat the field is.
fn surface_terms(l: LightLayout, ray: RayLight, g: vec3<f32>) -> vec3<f32> {
    return terms_faded(l, ray, g, false);
}

fn terms_faded(l: LightLayout, ray: RayLight, g: vec3<f32>, fade: bool) -> vec3<f32> {
    let magnitude = length(g);
    if (!(magnitude > 0.0 && magnitude <= 3.4e38)) {
        return vec3<f32>(l.ambient, 1.0 - l.ambient, 0.0);
    }
    let w = select(1.0, min(magnitude / l.full_gradient, 1.0), fade);
    let n = g / magnitude;
    let diffuse = abs(dot(n, ray.light));
    let highlight = abs(dot(n, ray.half));
    var specular = 0.0;
    if (diffuse > 0.0 && highlight > 0.0) {
        specular = pow(highlight, l.shininess);
    }
    return vec3<f32>(l.ambient, (1.0 - w) * (1.0 - l.ambient) + w * l.diffuse * diffuse, w * l.specular * specular);
}

// LightTerms::apply_varying: a segment whose light runs from l0 at its front to l1 at its back (x:
// the light's transmittance, y: the ambient light's visibility).
fn lit(terms: vec3<f32>, s: LitSegment, l0: vec2<f32>, l1: vec2<f32>) -> vec4<f32> {
    let dl = l1 - l0;
    let highlight = terms.z * (l0.x * s.seg.w + dl.x * s.far.w);
    let rgb = terms.x * (l0.y * s.seg.xyz + dl.y * s.far.xyz) + terms.y * (l0.x * s.seg.xyz + dl.x * s.far.xyz) + vec3<f32>(highlight);
    return vec4<f32>(rgb, s.seg.w);
}

// ShadeFactor::apply.
fn shaded(rgba: vec4<f32>, f: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(rgba.xyz * f.x + vec3<f32>(f.y * rgba.w), rgba.w);
}

// shading::gradient: the linear field with values s at corners p0..p3; zero for a flat tet.
fn field_gradient(p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>, p3: vec3<f32>, s: vec4<f32>) -> vec3<f32> {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let e3 = p3 - p0;
    let n1 = cross(e2, e3);
    let det = dot(e1, n1);
    if (det == 0.0) {
        return vec3<f32>(0.0);
    }
    return (n1 * (s.y - s.x) + cross(e3, e1) * (s.z - s.x) + cross(e1, e2) * (s.w - s.x)) / det;
}
