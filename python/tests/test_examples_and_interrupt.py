"""The examples run; Ctrl-C stops a long render and the interpreter stays usable."""

import pathlib
import subprocess
import sys
import textwrap

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.stem for e in EXAMPLES])
def test_example_runs(tmp_path, example):
    done = subprocess.run([sys.executable, str(example)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert any(tmp_path.iterdir()), f"{example.name} wrote nothing"


def test_ctrl_c_stops_a_long_render_and_the_interpreter_goes_on():
    script = textwrap.dedent(
        """
        import os, signal, threading, time
        import tetvr
        mesh = tetvr.default_scene()
        # the f64 reference at 2048 x 2048: tens of seconds on 2 cores
        threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        start = time.time()
        try:
            mesh.render(size=(2048, 2048), reference=True)
            print("finished", time.time() - start)
        except KeyboardInterrupt:
            print("interrupted", time.time() - start)
        image = mesh.render(size=(32, 32))
        print("after", image.array.shape, image.stats["lost_rays"])
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.split("\n")
    word, seconds = lines[0].split()
    assert word == "interrupted", done.stdout
    assert float(seconds) < 6.0, f"stopped only after {seconds} s"
    assert lines[1] == "after (32, 32, 4) 0"
