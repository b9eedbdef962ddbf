// Twin of marching_tets::append_surface (src/iso/marching_tets.rs): the distinct corner keys become
// the surface's vertices, numbered in ascending (isovalue, hi, lo) order as the CPU numbers them, and
// each vertex's normal sums its corners' weighted gradients in triangle order, as the CPU's runs do.
// The host has sorted the corners by key (sort_radix.wgsl, stable, three keys from least
// significant: lo, hi, isovalue), so equal keys form runs:
// * `iso_heads` marks each run's first corner; the host scans the marks into vertex numbers;
// * `iso_number` gives every corner its vertex (the triangles) and each vertex its run's start;
// * `iso_vertices` writes each vertex's position (the crossing on edge (hi, lo), or mesh vertex hi),
//   colour value and normal.

@group(0) @binding(0) var<uniform> params: IsoParams;
@group(0) @binding(1) var<storage, read> vertices: array<WalkVertex>;
@group(0) @binding(2) var<storage, read> colour_field: array<f32>;
@group(0) @binding(5) var<storage, read> corner_keys: array<u32>;
@group(0) @binding(6) var<storage, read> sorted_ids: array<u32>;
@group(0) @binding(7) var<storage, read> gradients: array<f32>;
@group(0) @binding(8) var<storage, read_write> heads: array<u32>;
@group(0) @binding(9) var<storage, read_write> triangles: array<u32>;
@group(0) @binding(10) var<storage, read_write> run_starts: array<u32>;
@group(0) @binding(11) var<storage, read_write> surface_vertices: array<IsoVertex>;

fn key_of(corner: u32) -> vec3<u32> {
    return vec3<u32>(corner_keys[3u * corner], corner_keys[3u * corner + 1u], corner_keys[3u * corner + 2u]);
}

fn is_head(i: u32) -> bool {
    return i == 0u || any(key_of(sorted_ids[i]) != key_of(sorted_ids[i - 1u]));
}

@compute @workgroup_size(64)
fn iso_heads(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i < params.corners) {
        heads[i] = u32(is_head(i));
    }
}

// After the scan, heads[i] counts the runs before sorted corner i.
@compute @workgroup_size(64)
fn iso_number(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i > params.corners) {
        return;
    }
    if (i == params.corners) {
        run_starts[heads[i]] = i;
        return;
    }
    let head = is_head(i);
    let vertex = heads[i] + u32(head) - 1u;
    triangles[sorted_ids[i]] = vertex;
    if (head) {
        run_starts[vertex] = i;
    }
}

@compute @workgroup_size(64)
fn iso_vertices(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let v = item_of(id, groups, lid);
    if (v >= params.vertex_count) {
        return;
    }
    let first = run_starts[v];
    let key = key_of(sorted_ids[first]);
    let a = key.x;
    let iso = params.isovalues[key.z / 4u][key.z % 4u];
    var out: IsoVertex;
    if (key.y == params.points) {
        out.position = vertices[a].position;
        out.colour = colour_field[min(a, arrayLength(&colour_field) - 1u)];
    } else {
        let b = key.y;
        let s = (iso - vertices[a].value) / (vertices[b].value - vertices[a].value);
        out.position = vertices[a].position + (vertices[b].position - vertices[a].position) * s;
        if ((params.flags & ISO_COLOUR) != 0u) {
            let ca = colour_field[a];
            out.colour = ca + (colour_field[b] - ca) * s;
        }
    }
    var sum = vec3<f32>(0.0);
    for (var j = first; j < run_starts[v + 1u]; j++) {
        let tri = sorted_ids[j] / 3u;
        sum += vec3<f32>(gradients[3u * tri], gradients[3u * tri + 1u], gradients[3u * tri + 2u]);
    }
    // glam's normalize_or_zero.
    let norm = sqrt(dot(sum, sum));
    out.normal = vec3<f32>(0.0);
    if (norm > 0.0 && norm < 3.4e38) {
        out.normal = sum / norm;
    }
    if ((params.flags & ISO_COLOUR) == 0u) {
        out.colour = 0.0;
    }
    surface_vertices[v] = out;
}
