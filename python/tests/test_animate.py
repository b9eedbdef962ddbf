"""Mesh.animate and tetvr.animate_series: the movies `tetvr animate` writes, from the same library
pipeline, frame for frame."""

import pytest

import tetvr

FIXTURES = __import__("conftest").ROOT / "fixtures"


def frames_of(pattern_dir, prefix, count):
    return [(pattern_dir / f"{prefix}{k:02d}.png").read_bytes() for k in range(count)]


def test_an_orbit_is_the_clis_frame_for_frame(cli, tmp_path):
    mesh = tetvr.default_scene()
    stats = mesh.animate(tmp_path / "py%02d.png", orbit=90, frames=3, size=(48, 40), context="surface")
    cli("animate", "--orbit", "90", "--frames", "3", "--size", "48x40", "--context", "surface", "-o", tmp_path / "cli%02d.png")
    ours, theirs = frames_of(tmp_path, "py", 3), frames_of(tmp_path, "cli", 3)
    assert ours == theirs
    assert len(set(ours)) == 3, "the camera turns"
    assert (stats["frames"], stats["width"], stats["height"], stats["fps"]) == (3, 48, 40, 24.0)
    assert 0 < stats["render_ms"] <= stats["wall_ms"]


def test_an_isovalue_sweep_writes_an_animated_png(cli, tmp_path):
    mesh = tetvr.default_scene()
    mesh.animate(tmp_path / "py.png", iso_sweep=(100, 250), frames=2, size=(40, 32), fps=4)
    cli("animate", "--iso-sweep", "100:250", "--frames", "2", "--size", "40x32", "--fps", "4", "-o", tmp_path / "cli.png")
    data = (tmp_path / "py.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and b"acTL" in data[:200]
    assert data == (tmp_path / "cli.png").read_bytes()


def test_a_series_keeps_one_range_as_the_cli_does(cli, tmp_path):
    series = FIXTURES / "real_world" / "series.pvd"
    stats = tetvr.animate_series(series, tmp_path / "py%02d.png", size=(40, 32))
    cli("animate", series, "--series", "--size", "40x32", "-o", tmp_path / "cli%02d.png")
    count = stats["frames"]
    assert count >= 2
    assert frames_of(tmp_path, "py", count) == frames_of(tmp_path, "cli", count)


def test_a_movie_needs_one_motion_and_render_keywords_by_name(tmp_path):
    mesh = tetvr.default_scene()
    with pytest.raises(tetvr.Error, match="one motion"):
        mesh.animate(tmp_path / "x.png", frames=2, size=(16, 16))
    with pytest.raises(tetvr.Error, match="one motion"):
        mesh.animate(tmp_path / "x.png", orbit=90, iso_sweep=(0, 1), frames=2, size=(16, 16))
    with pytest.raises(TypeError, match="colour_map"):
        mesh.animate(tmp_path / "x.png", orbit=90, frames=2, colour_map="viridis")
    with pytest.raises(tetvr.Error, match="frames per second"):
        mesh.animate(tmp_path / "x.png", orbit=90, frames=2, size=(16, 16), fps=0)
    assert not (tmp_path / "x.png").exists()
