// The structs of src/layout.rs, field for field (the Rust side documents each field). Each has the
// size its Rust twin asserts; src/gpu/raycast.rs checks the offsets by parsing this file.

struct BvhNode {
    min: vec3<f32>,
    first_or_right: u32,
    max: vec3<f32>,
    count: u32,
}

struct TableHeader {
    s_min: f32,
    s_max: f32,
    max_length: f32,
    n_scalar: u32,
    n_length: u32,
    grid_scale: f32,
    length_scale: f32,
    n_grid: u32,
    length_warp: f32,
    depth_scale: f32,
    light_offset: u32,
    _pad: u32,
}

struct WalkVertex {
    position: vec3<f32>,
    value: f32,
}

struct WalkCell {
    xor_ids: u32,
    next: array<u32, 4>,
}

struct BoundaryFace {
    ids: vec3<u32>,
    tet: u32,
}

struct WalkCamera {
    eye: vec3<f32>,
    projection: u32,
    forward: vec3<f32>,
    scale: f32,
    right: vec3<f32>,
    aspect: f32,
    up: vec3<f32>,
    width: u32,
    height: u32,
    start_tet: u32,
    inv_size: vec2<f32>,
    start_ids: vec4<u32>,
    start_weights: vec4<f32>,
}

struct IsoLayerLayout {
    color: vec3<f32>,
    value: f32,
    opacity: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

const MAX_ISO_LAYERS: u32 = 16u;

struct LightLayout {
    direction: vec3<f32>,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    full_gradient: f32,
}

struct WalkParams {
    table: TableHeader,
    early_termination: f32,
    max_steps: u32,
    reentry_slack: f32,
    flags: u32,
    iso_count: u32,
    node_count: u32,
    _pad: vec2<u32>,
    light: LightLayout,
    isos: array<IsoLayerLayout, 16>,
}

struct LightPassParams {
    count: u32,
    directions: u32,
    margin: f32,
    radius: f32,
    lo: vec4<f32>,
    hi: vec4<f32>,
    dirs: array<vec4<f32>, 16>,
}

struct OcclusionStartLayout {
    point: vec3<f32>,
    tet: u32,
    normal: vec3<f32>,
    _pad: u32,
    ids: vec4<u32>,
    weights: vec4<f32>,
}

const NO_NEIGHBOR: u32 = 0xfffffff8u;
const INTERFACE_FACE: u32 = 0xfffffff0u;
const NO_START: u32 = 0xffffffffu;
const PERSPECTIVE: u32 = 0u;
const FLAG_CONVEX: u32 = 1u;
const FLAG_CELL_FIELD: u32 = 2u;
const FLAG_CONTEXT_SURFACE: u32 = 4u;
const FLAG_CONTEXT_OUTLINE: u32 = 8u;
const FLAG_SHADE: u32 = 16u;
const FLAG_SHADOWS: u32 = 32u;
const FLAG_SMOOTH_ISOS: u32 = 64u;
const FLAG_RUNS: u32 = 128u;

struct WalkRun {
    t_in: f32,
    t_out: f32,
    _pad: vec2<f32>,
    rgba: vec4<f32>,
}

struct ProjectFrame {
    table: TableHeader,
    eye: vec3<f32>,
    perspective: u32,
    forward: vec3<f32>,
    scale: f32,
    right: vec3<f32>,
    aspect: f32,
    up: vec3<f32>,
    early_termination: f32,
    width: u32,
    height: u32,
    tiles_x: u32,
    flags: u32,
    light: LightLayout,
    iso_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    isos: array<IsoLayerLayout, 16>,
}

struct ScreenVertex {
    x: f32,
    y: f32,
    z: f32,
    clipped: u32,
}

const PROJECT_CELL_FIELD: u32 = 1u;
const PROJECT_PERSPECTIVE_CORRECT: u32 = 2u;
const PROJECT_SHADE: u32 = 4u;
const PROJECT_SHADOWS: u32 = 8u;
const PROJECT_CONTEXT_SURFACE: u32 = 16u;
const PROJECT_CONTEXT_OUTLINE: u32 = 32u;
const PROJECT_SMOOTH_ISOS: u32 = 64u;
const PROJECT_TILE: u32 = 16u;

struct BinParams {
    n: u32,
    tiles_y: u32,
    clipped_count: u32,
    skips_hidden: u32,
}

struct ClippedPlacement {
    tet: u32,
    kind: u32,
    lo: u32,
    hi: u32,
}

const BIN_CULLED: u32 = 0u;
const BIN_EMPTY: u32 = 1u;
const BIN_DRAWN: u32 = 2u;

struct BinCounters {
    culled: u32,
    empty: u32,
    clipped: u32,
    longest: u32,
}

struct SortParams {
    n: u32,
    shift: u32,
    blocks: u32,
    _pad: u32,
}

struct ScanParams {
    n: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct GatherParams {
    n: u32,
    stride: u32,
    offset: u32,
    _pad: u32,
}

struct IsoParams {
    tets: u32,
    isovalue_count: u32,
    points: u32,
    corners: u32,
    vertex_count: u32,
    flags: u32,
    _pad0: u32,
    _pad1: u32,
    isovalues: array<vec4<f32>, 64>,
}

const ISO_COLOUR: u32 = 1u;

struct IsoVertex {
    position: vec3<f32>,
    colour: f32,
    normal: vec3<f32>,
    _pad: f32,
}
