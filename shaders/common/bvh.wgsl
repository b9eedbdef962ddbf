// Twin of BoundaryBvh::first_entry and entering_hit (src/raycast/bvh.rs): where a ray enters the mesh,
// through a BVH over the boundary faces visited nearest box first, each face tested with the walk's
// own Plücker signs, so the boundary is as watertight as the walk.

struct Entry {
    found: bool,
    // Position of the face in `boundary` (the search's tie order, as the CPU's tet_face).
    face: u32,
    tet: u32,
    t: f32,
    // The face's vertices (outward order), their projections, and the edge products opposite each
    // (resolved non-negative): the walk goes on from these.
    ids: vec3<u32>,
    p0: vec3<f32>,
    p1: vec3<f32>,
    p2: vec3<f32>,
    products: vec3<f32>,
    weights: vec3<f32>,
}

fn no_entry() -> Entry {
    var e: Entry;
    e.found = false;
    return e;
}

// The ray's entry through boundary face `i` (all edge signs negative: against the outward normal).
fn entering_hit(ray: RayFrame, i: u32) -> Entry {
    let f = boundary[i];
    let q0 = project(ray, vertices[f.ids.x].position);
    let q1 = project(ray, vertices[f.ids.y].position);
    let q2 = project(ray, vertices[f.ids.z].position);
    let s0 = side(f.ids.y, q1, f.ids.z, q2);
    let s1 = side(f.ids.z, q2, f.ids.x, q0);
    let s2 = side(f.ids.x, q0, f.ids.y, q1);
    if (s0.positive || s1.positive || s2.positive) {
        return no_entry();
    }
    let products = max(-vec3<f32>(s0.value, s1.value, s2.value), vec3<f32>(0.0));
    let sum = products.x + products.y + products.z;
    var weights = vec3<f32>(1.0 / 3.0);
    if (sum > 0.0) {
        weights = products / sum;
    }
    let t = q0.z * weights.x + q1.z * weights.y + q2.z * weights.z;
    return Entry(true, i, f.tet, t, f.ids, q0, q1, q2, products, weights);
}

// Boxes are f32: pad comparisons by their rounding so an entry exactly on a box face is not missed.
fn box_pad(a: f32, b: f32) -> f32 {
    return 1e-6 * (1.0 + max(abs(a), abs(b)));
}

const FAR: f32 = 3.0e38;
const MISS: f32 = -3.0e38;

// Where the ray enters node `n`'s box within [t_min, t_max], or MISS.
fn box_entry(n: u32, ray: RayFrame, t_min: f32, t_max: f32) -> f32 {
    let node = nodes[n];
    var enter = t_min;
    var exit = t_max;
    for (var k = 0u; k < 3u; k++) {
        let d = ray.direction[k];
        let o = ray.origin[k];
        if (d == 0.0) {
            // Parallel to this slab: inside it (boundary included) or a miss.
            if (o < node.min[k] || o > node.max[k]) {
                return MISS;
            }
            continue;
        }
        let a = (node.min[k] - o) / d;
        let b = (node.max[k] - o) / d;
        enter = max(enter, min(a, b));
        exit = min(exit, max(a, b));
    }
    if (enter <= exit + box_pad(enter, exit)) {
        return enter;
    }
    return MISS;
}

const STACK: u32 = 64u;

// The nearest boundary face the ray enters through at t >= t_min that comes after (after_t, after_face)
// in (t, face) order, so successive entries strictly progress. `unique` (a convex mesh): the first found.
fn first_entry(ray: RayFrame, t_min: f32, after_t: f32, after_face: u32, unique: bool) -> Entry {
    var best = no_entry();
    if (walk.node_count == 0u) {
        return best;
    }
    let root = box_entry(0u, ray, t_min, FAR);
    if (root == MISS) {
        return best;
    }
    var stack_node: array<u32, 64>;
    var stack_enter: array<f32, 64>;
    stack_node[0] = 0u;
    stack_enter[0] = root;
    var top = 1u;
    while (top > 0u) {
        top--;
        let index = stack_node[top];
        let enter = stack_enter[top];
        if (best.found && enter > best.t + box_pad(enter, best.t)) {
            continue;
        }
        let node = nodes[index];
        if (node.count > 0u) {
            for (var i = node.first_or_right; i < node.first_or_right + node.count; i++) {
                let e = entering_hit(ray, i);
                if (!e.found) {
                    continue;
                }
                let later = e.t > after_t || (e.t == after_t && i > after_face);
                let nearer = !best.found || e.t < best.t || (e.t == best.t && i < best.face);
                if (e.t >= t_min && later && nearer) {
                    if (unique) {
                        return e;
                    }
                    best = e;
                }
            }
            continue;
        }
        // The left child directly follows its parent. Push the farther child first.
        var t_far = FAR;
        if (best.found) {
            t_far = best.t;
        }
        var a = index + 1u;
        var b = node.first_or_right;
        var ta = box_entry(a, ray, t_min, t_far);
        var tb = box_entry(b, ray, t_min, t_far);
        if (ta != MISS && tb != MISS && tb > ta) {
            let n = a;
            a = b;
            b = n;
            let t = ta;
            ta = tb;
            tb = t;
        }
        if (ta != MISS && top < STACK) {
            stack_node[top] = a;
            stack_enter[top] = ta;
            top++;
        }
        if (tb != MISS && top < STACK) {
            stack_node[top] = b;
            stack_enter[top] = tb;
            top++;
        }
    }
    return best;
}
