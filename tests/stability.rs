//! Every case of the stability suite (`tetvr::stability::cases`) as a test: each row must pass its bound
//! or be a known limit, never a NaN pixel or a stuck ray. GPU rows run where a device opens (CI makes
//! it mandatory with TETVR_REQUIRE_GPU).

use tetvr::stability::{cases, run_case, Env, Gpu, Verdict};

#[cfg(feature = "gpu")]
fn gpu() -> Option<&'static tetvr::gpu::GpuContext> {
    static GPU: std::sync::OnceLock<Option<tetvr::gpu::GpuContext>> = std::sync::OnceLock::new();
    GPU.get_or_init(tetvr::gpu::GpuContext::for_tests).as_ref()
}

fn env() -> Env<'static> {
    #[cfg(feature = "gpu")]
    let gpu = gpu().map_or(Gpu::Off("no GPU adapter opened".into()), Gpu::On);
    #[cfg(not(feature = "gpu"))]
    let gpu = Gpu::Off("built without the gpu feature".into());
    Env::from_source_tree(gpu)
}

fn check(name: &str) {
    let all = cases::all();
    let case = all.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no case {name}"));
    let rows = run_case(case, &env());
    assert_eq!(rows.len(), case.rows.len());
    for r in &rows {
        eprintln!("{} / {}: {:?} rmse {:?} max {:?}", r.case, r.method, r.verdict, r.rmse, r.max_abs);
        match &r.verdict {
            Verdict::Fail(why) => panic!("{} / {}: {why}", r.case, r.method),
            Verdict::Skipped(why) if r.method == "raycast-gpu" && std::env::var_os("TETVR_REQUIRE_GPU").is_some() => panic!("{} / raycast-gpu skipped: {why}", r.case),
            _ => {}
        }
    }
}

macro_rules! stability_cases {
    ($($test:ident => $name:literal),* $(,)?) => {
        $(#[test] fn $test() { check($name); })*

        #[test]
        fn every_case_has_a_test() {
            let tested = [$($name),*];
            for c in cases::all() {
                assert!(tested.contains(&c.name), "case {} has no test in tests/stability.rs", c.name);
            }
        }
    };
}

stability_cases! {
    grid5_axis_rays => "grid5-axis-rays",
    grid6_axis_rays => "grid6-axis-rays",
    constant_field => "constant-field",
    cell_field => "cell-field",
    kiefer => "kiefer",
    slivers => "slivers",
    boundary_layer => "boundary-layer",
    post_vtk => "post-vtk",
    flat_tets => "flat-tets",
    torus => "torus",
    nested_shells => "nested-shells",
    holed_block => "holed-block",
    cyclic_sticks => "cyclic-sticks",
    camera_inside => "camera-inside",
    tf_spikes => "tf-spikes",
    tf_spikes_narrow => "tf-spikes-narrow",
    tf_step => "tf-step",
    tf_spikes_ten => "tf-spikes-ten",
    tf_two_level_step => "tf-two-level-step",
    long_edge_1000 => "long-edge-1000",
    tolerance_1e_4 => "tolerance-1e-4",
    opacity_deep => "opacity-deep",
    opacity_thin => "opacity-thin",
    long_segments => "long-segments",
    translated_1e7 => "translated-1e7",
    scaled_1e_6 => "scaled-1e-6",
    shadow_slab => "shadow-slab",
    shadow_ball_plate => "shadow-ball-plate",
    shadow_edge_on_faces => "shadow-edge-on-faces",
    light_grazing_sphere => "light-grazing-sphere",
    light_through_ring => "light-through-ring",
    occlusion_uniform_cube => "occlusion-uniform-cube",
    occlusion_through_ring => "occlusion-through-ring",
    iso_at_vertex_values => "iso-at-vertex-values",
    nan_field => "nan-field",
    infinite_field => "infinite-field",
}
