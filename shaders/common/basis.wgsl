// Twin of raycast::occlusion::basis: two unit vectors completing unit `n` to an orthonormal frame
// (Duff et al. 2017). The occlusion pass turns its hemisphere by it; projection's context layers
// measure a pixel's ray against a face in it (any frame across the ray gives them the same layer).
fn basis(n: vec3<f32>) -> array<vec3<f32>, 2> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return array<vec3<f32>, 2>(vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), vec3<f32>(b, sign + n.y * n.y * a, -n.y));
}
