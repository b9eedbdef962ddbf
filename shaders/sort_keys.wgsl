// Twin of order::centroid_order's keys (src/project/order.rs): each tet's centroid depth as a u32 that
// sorts as the f32 does (negative depths first), paired with the tet's index for sort_radix.wgsl, whose
// stable sort then orders equal depths by index as the CPU's sort of (key << 32 | tet) does.

@group(0) @binding(0) var<uniform> frame: ProjectFrame;
@group(0) @binding(2) var<storage, read> vertices: array<WalkVertex>;
@group(0) @binding(3) var<storage, read> tets: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read_write> keys: array<u32>;
@group(0) @binding(5) var<storage, read_write> values: array<u32>;

// order::depth_key.
fn depth_key(depth: f32) -> u32 {
    let bits = bitcast<u32>(depth);
    if ((bits >> 31u) == 1u) {
        return ~bits;
    }
    return bits | 0x80000000u;
}

@compute @workgroup_size(64)
fn centroid_keys(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = item_of(id, groups, lid);
    if (t >= arrayLength(&tets)) {
        return;
    }
    let ids = tets[t];
    let c = (((vertices[ids.x].position + vertices[ids.y].position) + vertices[ids.z].position) + vertices[ids.w].position) * 0.25;
    keys[t] = depth_key(dot(c - frame.eye, frame.forward));
    values[t] = t;
}
