// Twin of src/raycast/plucker.rs, in f32: which side of an edge a ray passes, in a ray-centred frame,
// with an exact, consistent tie-break.
//
// As on the CPU, every vertex is projected once per ray onto (e1, e2, direction), and the Plücker
// product of the ray with edge a -> b is the 2D cross product a.x b.y - a.y b.x. It is always evaluated
// from the lower to the higher global vertex index and then negated if needed: GPU compilers may fuse
// a multiply and a subtract, which breaks the exact antisymmetry the CPU relies on, so the canonical
// order is what makes two tets sharing an edge get the same bits and the same sign.
//
// Where the CPU calls robust::orient2d (a product within its error bound of zero), the GPU takes the
// exact sign of the same f32 determinant from integer arithmetic on the floats' bits
// (`exact_cross_sign`): exact on every device, fused or not. Exact zeros go to the same symbolic
// perturbation as the CPU (`tie_break`). So within one ray all signs are those of one exact planar
// picture of the f32 projections: consistent in every tet.

struct RayFrame {
    origin: vec3<f32>,
    direction: vec3<f32>,
    e1: vec3<f32>,
    e2: vec3<f32>,
}

struct Side {
    value: f32,
    positive: bool,
}

// Generic perturbation directions in the ray's cross plane (the CPU's, rounded to f32).
const U = vec2<f32>(0.7548776662466927, 0.5698402909980532);
const V = vec2<f32>(-0.3819660112501051, 0.6180339887498948);
const W = vec2<f32>(0.2679491924311227, -0.414213562373095);

// Where a rounded a.x b.y - a.y b.x may have the wrong sign: Shewchuk's (3 + 16u) u for f32 (u = 2^-24),
// taken twice over so that a fused multiply-subtract stays inside it.
const ORIENT_BOUND: f32 = 4.0e-7;

fn cross2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

// glam's any_orthonormal_pair (Duff et al. 2017), which the CPU's RayFrame::new uses.
fn ray_frame(origin: vec3<f32>, direction: vec3<f32>) -> RayFrame {
    let sign = select(1.0, -1.0, (bitcast<u32>(direction.z) >> 31u) == 1u);
    let a = -1.0 / (sign + direction.z);
    let b = direction.x * direction.y * a;
    let e1 = vec3<f32>(1.0 + sign * direction.x * direction.x * a, sign * b, -sign * direction.x);
    let e2 = vec3<f32>(b, sign + direction.y * direction.y * a, -direction.y);
    return RayFrame(origin, direction, e1, e2);
}

fn project(ray: RayFrame, p: vec3<f32>) -> vec3<f32> {
    let q = p - ray.origin;
    return vec3<f32>(dot(q, ray.e1), dot(q, ray.e2), dot(q, ray.direction));
}

fn rounded_sign_holds(p: f32, q: f32) -> bool {
    return abs(p - q) > ORIENT_BOUND * (abs(p) + abs(q));
}

// The side of the edge from vertex `ia` to vertex `ib` (global indices) given their projections.
fn side(ia: u32, a: vec3<f32>, ib: u32, b: vec3<f32>) -> Side {
    let low_first = ia < ib;
    let lo = select(b, a, low_first);
    let hi = select(a, b, low_first);
    let p = lo.x * hi.y;
    let q = lo.y * hi.x;
    let canonical = p - q;
    let value = select(-canonical, canonical, low_first);
    if (rounded_sign_holds(p, q)) {
        return Side(value, (canonical > 0.0) == low_first);
    }
    let exact = exact_cross_sign(lo.xy, hi.xy);
    if (exact != 0) {
        return Side(value, (exact > 0) == low_first);
    }
    return Side(value, (tie_break(lo, hi) > 0.0) == low_first);
}

// The first non-zero term of the perturbed product of edge a -> b (a the lower index).
fn tie_break(a: vec3<f32>, b: vec3<f32>) -> f32 {
    let e = b.xy - a.xy;
    var terms = array<f32, 4>(cross2(e, U), cross2(e, V), a.z * cross2(b.xy, W) - b.z * cross2(a.xy, W), (b.z - a.z) * cross2(U, W));
    for (var k = 0u; k < 4u; k++) {
        if (terms[k] != 0.0) {
            return terms[k];
        }
    }
    return 1.0;
}

// A finite f32 as its sign and |x| = m 2^(e - 150), m a 24-bit integer (subnormals included).
struct Unpacked {
    negative: bool,
    e: i32,
    m: u32,
}

fn unpack(x: f32) -> Unpacked {
    let bits = bitcast<u32>(x);
    let biased = (bits >> 23u) & 0xffu;
    var m = bits & 0x7fffffu;
    var e = 1;
    if (biased != 0u) {
        m |= 0x800000u;
        e = i32(biased);
    }
    return Unpacked((bits >> 31u) == 1u, e, m);
}

// The exact product of two f32 as a sign (-1, 0, 1), an exponent and a 48-bit mantissa (hi:lo) with
// its leading bit at bit 47, so that two products compare by (e, hi, lo).
struct ExactProduct {
    sign: i32,
    e: i32,
    hi: u32,
    lo: u32,
}

fn exact_product(a: f32, b: f32) -> ExactProduct {
    let x = unpack(a);
    let y = unpack(b);
    if (x.m == 0u || y.m == 0u) {
        return ExactProduct(0, 0, 0u, 0u);
    }
    // 24 x 24 bits through 16-bit halves: every partial product fits 32 bits.
    let x0 = x.m & 0xffffu;
    let x1 = x.m >> 16u;
    let y0 = y.m & 0xffffu;
    let y1 = y.m >> 16u;
    let low = x0 * y0;
    let mid = x0 * y1 + x1 * y0;
    var lo = low + (mid << 16u);
    var hi = x1 * y1 + (mid >> 16u) + select(0u, 1u, lo < low);
    var shift: u32;
    if (hi != 0u) {
        shift = 15u - firstLeadingBit(hi);
    } else {
        shift = 47u - firstLeadingBit(lo);
    }
    if (shift >= 32u) {
        hi = lo << (shift - 32u);
        lo = 0u;
    } else if (shift > 0u) {
        hi = (hi << shift) | (lo >> (32u - shift));
        lo = lo << shift;
    }
    return ExactProduct(select(1, -1, x.negative != y.negative), x.e + y.e - i32(shift), hi, lo);
}

// -1, 0 or 1 as |p| is below, equal to or above |q| (both non-zero).
fn compare_magnitudes(p: ExactProduct, q: ExactProduct) -> i32 {
    if (p.e != q.e) {
        return select(-1, 1, p.e > q.e);
    }
    if (p.hi != q.hi) {
        return select(-1, 1, p.hi > q.hi);
    }
    if (p.lo != q.lo) {
        return select(-1, 1, p.lo > q.lo);
    }
    return 0;
}

// The exact sign of a.x b.y - a.y b.x for the real numbers these f32 hold.
fn exact_cross_sign(a: vec2<f32>, b: vec2<f32>) -> i32 {
    let p = exact_product(a.x, b.y);
    let q = exact_product(a.y, b.x);
    if (p.sign != q.sign) {
        return sign(p.sign - q.sign);
    }
    if (p.sign == 0) {
        return 0;
    }
    return p.sign * compare_magnitudes(p, q);
}
