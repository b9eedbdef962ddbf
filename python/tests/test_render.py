"""mesh.render(...).save() writes the PNG `tetvr render` writes with the same options, byte for byte."""

import json
import threading

import numpy as np
import pytest

import tetvr
from conftest import gpu_or_skip, need

# (what, the CLI's flags, the same options in Python); sizes are small: the CPU renders them in well
# under a second each.
CASES = [
    ("default scene", [], {}),
    ("default scene, turned", ["--size", "96x80", "--azimuth", "75", "--elevation", "-10", "--tf", "cool-warm", "--range", "p5:p95"], dict(size=(96, 80), azimuth=75, elevation=-10, tf="cool-warm", range="p5:p95")),
    ("default scene, flat-shaded isosurfaces", ["--size", "96x80", "--flat-shading"], dict(size=(96, 80), flat_shading=True)),
]


def render_both(cli, tmp_path, file, flags, options):
    """The CLI's PNG and Python's for the same flags; both as bytes."""
    args = ["render"] + ([file] if file else []) + flags + ["-o", tmp_path / "cli.png", "--stats", tmp_path / "cli.json"]
    cli(*args)
    mesh = tetvr.load(file) if file else tetvr.default_scene()
    image = mesh.render(**options)
    image.save(tmp_path / "py.png")
    return (tmp_path / "cli.png").read_bytes(), (tmp_path / "py.png").read_bytes(), json.loads((tmp_path / "cli.json").read_text()), image


@pytest.mark.parametrize("what,flags,options", CASES, ids=[c[0] for c in CASES])
def test_the_default_scene_is_the_clis_picture(cli, tmp_path, what, flags, options):
    options = dict(size=(128, 128), **options) if "size" not in options else options
    flags = (["--size", "128x128"] if "--size" not in flags else []) + flags
    ours, theirs, stats, image = render_both(cli, tmp_path, None, flags, options)
    assert ours == theirs, what
    assert set(image.stats) == set(stats)
    assert image.stats["lost_rays"] == 0 and image.stats["tets"] == 163840


def test_post_vtk_projected_with_an_isosurface_is_the_clis_picture(cli, tmp_path, post):
    flags = ["--size", "120x90", "--method", "project", "--sort", "centroid", "--range", "p2:p98", "--iso", "0.2:#3366ff:0.5", "--context", "outline", "--azimuth", "60", "--background", "0.1,0.1,0.1"]
    options = dict(size=(120, 90), method="project", sort="centroid", range=("p2", "p98"), iso=[(0.2, "#3366ff", 0.5)], context="outline", azimuth=60, background=(0.1, 0.1, 0.1))
    ours, theirs, stats, image = render_both(cli, tmp_path, post, flags, options)
    assert ours == theirs
    assert image.stats["method"] == "project" and image.stats["fragments"] == stats["fragments"]


def test_kiefer_cell_to_point_log_scale_and_a_vtk_camera_is_the_clis_picture(cli, tmp_path, kiefer):
    camera = tetvr.Camera(position=(-150.0, -300.0, 200.0), focal_point=(0.0, 10.0, 40.0), view_up=(0.0, 0.0, 1.0), view_angle=25.0)
    flags = ["--size", "100x100", "--cell-to-point", "--scale", "log", "--iso", "30", "--tf", "grayscale", "--compositing", "display", "--opacity-model", "vtk",
             "--position", "-150,-300,200", "--focal-point", "0,10,40", "--view-up", "0,0,1", "--view-angle", "25", "--max-opacity", "0.8"]
    options = dict(size=(100, 100), cell_to_point=True, scale="log", iso=[30.0], tf="grayscale", compositing="display", opacity_model="vtk", camera=camera, opacity=0.8)
    ours, theirs, stats, image = render_both(cli, tmp_path, kiefer, flags, options)
    assert ours == theirs
    assert image.stats["camera"] == stats["camera"]


def test_the_reference_and_sampling_are_the_clis_exr(cli, tmp_path, post):
    for flags, options in [(["--reference"], dict(reference=True)), (["--samples", "3"], dict(samples=3))]:
        cli("render", post, "--size", "48x48", *flags, "-o", tmp_path / "cli.exr")
        image = tetvr.load(post).render(size=(48, 48), **options)
        np.testing.assert_array_equal(image.array, tetvr._tetvr.read_image(str(tmp_path / "cli.exr")))
        assert tetvr.diff(image, tmp_path / "cli.exr")["rmse"] == 0.0


def test_the_gpu_gives_the_clis_gpu_picture(cli, tmp_path, post):
    gpu_or_skip()
    ours, theirs, _, image = render_both(cli, tmp_path, post, ["--size", "64x64", "--backend", "gpu"], dict(size=(64, 64), backend="gpu"))
    assert ours == theirs and image.stats["backend"] == "gpu"
    cpu = tetvr.load(post).render(size=(64, 64))
    assert tetvr.diff(image, cpu)["rmse"] < 1e-4


def test_no_isosurfaces_on_the_default_scene_is_its_no_iso_picture():
    # the CLI has no flag for "no isosurfaces"; the default scene at an isovalue outside its range is it
    image = tetvr.default_scene().render(size=(64, 64), iso=[], context="none")
    outside = tetvr.default_scene().render(size=(64, 64), iso=[1e9], context="none")
    assert tetvr.diff(image, outside)["max_abs"] == 0.0
    assert tetvr.diff(image, tetvr.default_scene().render(size=(64, 64), context="none"))["max_abs"] > 0.01


def test_renders_of_one_scene_share_its_table_and_other_scenes_do_not(post):
    mesh = tetvr.load(post)
    first = mesh.render(size=(24, 24), azimuth=10)
    again = mesh.render(size=(24, 24), azimuth=80, method="project")  # the same scene, another view
    assert again.stats["table_ms"] == first.stats["table_ms"]
    other = mesh.render(size=(24, 24), tf="cool-warm")
    assert tetvr.diff(other, first)["max_abs"] > 0.01
    assert tetvr.diff(mesh.render(size=(24, 24), azimuth=10), first)["max_abs"] == 0.0


def test_auto_picks_a_backend_once_and_says_why_it_is_the_cpu(post):
    import warnings

    gpu_or_skip()
    mesh = tetvr.load(post)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first, again = (mesh.render(size=(16, 16), backend="auto") for _ in range(2))
    assert (again.stats["backend"], again.note) == (first.stats["backend"], first.note)
    if first.stats["backend"] == "cpu":  # a software driver (lavapipe): the CPU is faster, and it says so
        assert "software driver" in first.note and any("backend cpu" in str(w.message) for w in caught)
    else:
        assert first.stats["backend"] == "gpu" and not caught


def test_image_arrays_and_notebook_png(post):
    image = tetvr.load(post).render(size=(40, 30))
    assert image.array.shape == (30, 40, 4) and image.array.dtype == np.float32 and not image.array.flags.writeable
    rgba = image.to_uint8()
    assert rgba.shape == (30, 40, 4) and rgba.dtype == np.uint8 and (rgba[..., 3] == 255).all()
    assert image._repr_png_().startswith(b"\x89PNG")


def test_two_threads_render_side_by_side_and_give_the_same_images(post):
    mesh = tetvr.load(post)
    alone = [mesh.render(size=(96, 96), azimuth=a).array.copy() for a in (10, 200)]
    together = [None, None]

    def work(i, azimuth):
        together[i] = mesh.render(size=(96, 96), azimuth=azimuth).array.copy()

    threads = [threading.Thread(target=work, args=(i, a)) for i, a in enumerate((10, 200))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)


def test_camera_from_framing_and_its_turns(post):
    mesh = tetvr.load(post)
    framed = tetvr.Camera.framing(mesh, azimuth=40, elevation=15, size=(64, 64))
    by_angles = mesh.render(size=(64, 64), azimuth=40, elevation=15)
    by_camera = mesh.render(size=(64, 64), camera=framed)
    assert tetvr.diff(by_angles, by_camera)["max_abs"] < 1e-6
    # a full turn comes back to the start
    turned = framed.azimuth(120).azimuth(120).azimuth(120)
    np.testing.assert_allclose(turned.position, framed.position, atol=1e-9)
    assert tetvr.diff(mesh.render(size=(64, 64), camera=framed.elevation(30)), by_camera)["max_abs"] > 0.01


def test_pyvista_camera(post):
    pv = need("pyvista")
    plotter = pv.Plotter(off_screen=True)
    plotter.camera.position, plotter.camera.focal_point, plotter.camera.up = (0.1, -0.3, 0.1), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    camera = tetvr.Camera.from_pyvista(plotter.camera)
    assert camera.position == (0.1, -0.3, 0.1) and camera.view_angle == plotter.camera.view_angle
    plotter.close()


def test_a_log_scale_of_a_field_with_non_positive_values_is_refused():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    mesh = tetvr.Mesh(points, [[0, 1, 2, 3]], point_data={"p": [-1.0, 0.0, 1.0, 2.0]})
    with pytest.raises(tetvr.Error, match="log"):
        mesh.render(size=(8, 8), scale="log")


@pytest.mark.parametrize(
    "options,message",
    [
        (dict(method="splat"), "method"),
        (dict(backend="tpu"), "backend"),
        (dict(field="nope"), "nope"),
        (dict(range="p2:p200"), "percentile"),
        (dict(range=(5, 1)), "minimum"),
        (dict(iso=[(1.0, "mauve")]), "mauve"),
        (dict(iso=[(1.0, "red", 2.0)]), "opacity"),
        (dict(context="halo"), "halo"),
        (dict(size=(0, 10)), "size"),
        (dict(size=(20000, 10)), "size"),
        (dict(early_termination=1.5), "early termination"),
        (dict(tolerance=0.0), "tolerance"),
        (dict(opacity_unit=-1.0), "opacity unit"),
        (dict(preint=(64, 32, 16)), "scalar axes"),
        (dict(reference=True, samples=2), "not both"),
        (dict(scale="logarithmic"), "scale"),
        (dict(background=(2, 0, 0)), "background"),
        (dict(tf="nothing.json"), "nothing.json"),
    ],
)
def test_bad_options_raise_tetvr_error_naming_them(post, options, message):
    with pytest.raises(tetvr.Error, match=message):
        tetvr.load(post).render(size=options.pop("size", (16, 16)), **options)


def test_a_tolerance_is_kept_and_said_and_an_override_says_why_not(cli, tmp_path):
    """The tolerance's flag and option give the same picture; the stats say what was kept."""
    ours, theirs, stats, image = render_both(cli, tmp_path, None, ["--size", "64x64", "--tolerance", "1e-4"], dict(size=(64, 64), tolerance=1e-4))
    assert ours == theirs
    accuracy = image.stats["accuracy"]
    assert accuracy["guaranteed"] and accuracy["tolerance"] == 1e-4 and accuracy["estimated_bound"] <= 1e-4
    coarse = tetvr.default_scene().render(size=(64, 64)).stats
    assert image.stats["table"]["shape"][0] > coarse["table"]["shape"][0]
    fixed = tetvr.default_scene().render(size=(64, 64), preint=(128, 128, 64), early_termination=0.99).stats["accuracy"]
    assert not fixed["guaranteed"] and len(fixed["not_guaranteed"]) == 2


def test_shading_is_the_clis_picture_and_lights_the_volume(cli, tmp_path, post):
    """--shade and its coefficients by the same names; the stats say the light; bad ones are named."""
    flags = ["--size", "96x80", "--shade", "--light", "40,20", "--specular", "0.5", "--shininess", "8"]
    options = dict(size=(96, 80), shade=True, light=(40, 20), specular=0.5, shininess=8)
    ours, theirs, stats, image = render_both(cli, tmp_path, post, flags, options)
    assert ours == theirs
    assert stats["shade"]["light"] == [40.0, 20.0] and image.stats["shade"]["specular"] == 0.5
    unlit = tetvr.load(post).render(size=(96, 80)).to_uint8()
    assert np.abs(image.to_uint8().astype(float) - unlit.astype(float)).max() > 10
    with pytest.raises(tetvr.Error, match="--diffuse"):
        tetvr.load(post).render(size=(16, 16), shade=True, diffuse=2.0)


def test_shadows_are_the_clis_picture_and_need_shade(cli, tmp_path, post):
    """--shadows and --light-size by the same names; the light pass is in the stats."""
    flags = ["--size", "64x48", "--shade", "--shadows", "--light-size", "10", "--light", "60,30"]
    options = dict(size=(64, 48), shade=True, shadows=True, light_size=10, light=(60, 30))
    ours, theirs, stats, image = render_both(cli, tmp_path, post, flags, options)
    assert ours == theirs
    assert image.stats["light"]["light_rays"] == 16 * 2288 and stats["light"]["light_lost_rays"] == 0
    with pytest.raises(tetvr.Error, match="shade=True"):
        tetvr.load(post).render(size=(16, 16), shadows=True)


def test_ambient_occlusion_is_the_clis_picture_and_darkens_the_ambient_light(cli, tmp_path, post):
    """--ambient-occlusion by the same name; the occlusion pass is in the stats; bad radii are named."""
    flags = ["--size", "64x48", "--shade", "--ambient", "0.5", "--ambient-occlusion", "1.5"]
    options = dict(size=(64, 48), shade=True, ambient=0.5, ambient_occlusion=1.5)
    ours, theirs, stats, image = render_both(cli, tmp_path, post, flags, options)
    assert ours == theirs
    assert image.stats["occlusion"]["light_rays"] == 16 * 2288 and stats["occlusion"]["light_lost_rays"] == 0
    assert "light" not in stats
    open_light = tetvr.load(post).render(size=(64, 48), shade=True, ambient=0.5).array
    occluded = image.array
    assert (occluded[..., :3] <= open_light[..., :3] + 1e-6).all() and (occluded[..., :3] < open_light[..., :3] - 1e-3).any()
    assert np.array_equal(occluded[..., 3], open_light[..., 3]), "occlusion darkens the light, not the opacity"
    with pytest.raises(tetvr.Error, match="--ambient-occlusion"):
        tetvr.load(post).render(size=(16, 16), shade=True, ambient_occlusion=-1.0)
    with pytest.raises(tetvr.Error, match="shade=True"):
        tetvr.load(post).render(size=(16, 16), ambient_occlusion=1.0)


def test_empty_space_skipping_is_the_clis_and_gives_the_picture_of_every_tet(cli, tmp_path, post):
    """A range whose lower part is transparent: skipping (the default) walks fewer tets, keeps the
    picture, and is the CLI's; a bad mode is refused by name."""
    flags = ["--size", "96x80", "--range", "p60:p100", "--empty-space", "on"]
    options = dict(size=(96, 80), range=("p60", "p100"), empty_space="on")
    ours, theirs, stats, image = render_both(cli, tmp_path, post, flags, options)
    assert ours == theirs and stats["empty_space"]["hidden_tets"] > 0
    every = tetvr.load(post).render(size=(96, 80), range=("p60", "p100"), empty_space="off")
    assert every.stats["empty_space"] is None and every.stats["tet_steps"] > image.stats["tet_steps"]
    assert np.abs(every.array - image.array).max() <= 1e-6
    with pytest.raises(tetvr.Error, match="empty_space .sometimes."):
        tetvr.load(post).render(size=(8, 8), empty_space="sometimes")
