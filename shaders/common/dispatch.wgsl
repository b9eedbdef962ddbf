// The workgroup numbering of common::dispatch_linear (src/gpu/common.rs): past the device's limit per
// dimension (65535 on most) the workgroups go on in further rows, so a stage numbers them
// id.y * num_workgroups.x + id.x and skips numbers past its work.
fn workgroup_number(id: vec3<u32>, groups: vec3<u32>) -> u32 {
    return id.y * groups.x + id.x;
}

// The item of an invocation of a stage of 64 invocations per workgroup, one item each.
fn item_of(id: vec3<u32>, groups: vec3<u32>, lid: u32) -> u32 {
    return workgroup_number(id, groups) * 64u + lid;
}
