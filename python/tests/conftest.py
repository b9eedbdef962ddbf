"""Shared fixtures: the repository, the real meshes in ../shared/data, and the `tetvr` CLI the
pictures are compared against (CI builds it; set TETVR_BIN to point at another)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "data"


def _cli():
    named = os.environ.get("TETVR_BIN")
    candidates = [pathlib.Path(named)] if named else [ROOT / "target" / p / "tetvr" for p in ("release", "test-release", "debug")]
    return next((c for c in candidates if c.is_file()), None)


@pytest.fixture(scope="session")
def cli():
    """Run the tetvr command line: cli("render", "--size", "64x64", ...) -> CompletedProcess."""
    binary = _cli()
    if binary is None:
        message = "no tetvr binary: run `cargo build --release` (or set TETVR_BIN)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)

    def run(*args, check=True):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"tetvr {' '.join(map(str, args))} failed: {done.stderr}")
        return done

    return run


def shared(name):
    """A real mesh from ../shared/data, or a skip saying it is not here (a fail in CI)."""
    path = SHARED / name
    if not path.exists():
        message = f"{path} is not here"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture
def post():
    return shared("post.vtk")


@pytest.fixture
def kiefer():
    return shared("kiefer/dataset.vtu")


def gpu_or_skip():
    """Whether a GPU adapter opens; without one a skip, or a fail where TETVR_REQUIRE_GPU=1."""
    import tetvr

    try:
        tetvr.default_scene().render(size=(8, 8), backend="gpu", iso=[100.0], context="none")
    except tetvr.Error as e:
        if os.environ.get("TETVR_REQUIRE_GPU") == "1":
            pytest.fail(f"TETVR_REQUIRE_GPU=1 but no GPU: {e}")
        pytest.skip(f"no GPU: {e}")


def need(module):
    """Import an optional module (pyvista, meshio), or skip without it: a fail in CI, which installs them."""
    if os.environ.get("CI"):
        return __import__(module)
    return pytest.importorskip(module)
