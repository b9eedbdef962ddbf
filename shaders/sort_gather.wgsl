// The next key of a sort by several keys (least significant first): keys_out[i] = the key word of the
// item now at position i, read from records of `stride` words at `offset` (iso_surface.wgsl's corner
// keys). The CPU sorts whole (key, id) tuples at once; a u32 radix sort takes one word per sort.

@group(0) @binding(0) var<uniform> params: GatherParams;
@group(0) @binding(1) var<storage, read> source: array<u32>;
@group(0) @binding(2) var<storage, read> ids: array<u32>;
@group(0) @binding(3) var<storage, read_write> keys_out: array<u32>;

@compute @workgroup_size(64)
fn sort_gather(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i < params.n) {
        keys_out[i] = source[ids[i] * params.stride + params.offset];
    }
}
