#!/usr/bin/env python3
"""The web page in a real browser, against the command line.

`tetvr serve` serves the built page (web/dist) and a directory holding a fixture, post.vtk and a
malformed file; headless Chromium, driven over the DevTools protocol (a pipe, no extra package),
opens each mesh, waits for the page to finish drawing, and reads the canvas back as PNG. Each
picture is compared with `tetvr render` of the command the page prints for it, at the same size:
RMSE <= 1e-3 on the 8-bit values, and no lost rays on either side. Then a drag on the canvas turns
the view and the comparison is made again; a malformed file must show one line naming it, and the
page must then open the next file. A screenshot of the page is kept.

    python3 web/check.py [TETVR_BINARY] [SCREENSHOT_PNG]

CHROMIUM names another browser binary; TETVR_DATA the directory holding post.vtk (../shared/data).
"""

import base64
import json
import os
import shlex
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZE = (160, 120)
RMSE_BOUND = 1e-3


def png_rgb(data):
    """An 8-bit, non-interlaced PNG (RGB or RGBA) as rows of (r, g, b) floats in 0..1."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, chunks, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            chunks.append(body)
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0, f"unsupported PNG {header}"
    channels = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(b"".join(chunks)), width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = previous[i], previous[i - channels] if i >= channels else 0
            predictor = {0: 0, 1: a, 2: b, 3: (a + b) // 2}.get(kind)
            if kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                predictor = a if pa <= pb and pa <= pc else b if pb <= pc else c
            line[i] = (line[i] + predictor) & 0xFF
        rows.append([tuple(line[x * channels + k] / 255 for k in range(3)) for x in range(width)])
        previous = line
    return rows


def rmse(a, b):
    assert (len(a), len(a[0])) == (len(b), len(b[0])), f"sizes differ: {len(a[0])}x{len(a)} and {len(b[0])}x{len(b)}"
    total = sum((p - q) ** 2 for ra, rb in zip(a, b) for pa, pb in zip(ra, rb) for p, q in zip(pa, pb))
    return (total / (len(a) * len(a[0]) * 3)) ** 0.5


class Browser:
    """Headless Chromium over `--remote-debugging-pipe`: JSON messages, each ended by a NUL byte, on
    file descriptors 3 (to the browser) and 4 (from it)."""

    def __init__(self, log_path, webgpu):
        binary = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
        if not binary:
            sys.exit("no Chromium: apt-get install chromium (or set CHROMIUM)")
        self.profile = tempfile.mkdtemp(prefix="tetvr-chromium-")
        to_browser, self.to_browser = os.pipe()
        self.from_browser, from_side = os.pipe()
        args = [binary, "--headless", "--no-sandbox", "--disable-dev-shm-usage", "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--remote-debugging-pipe", f"--user-data-dir={self.profile}",
                # WebGPU on SwiftShader, or none: the page's CPU fallback.
                "--enable-unsafe-webgpu" if webgpu else "--disable-features=WebGPU", "about:blank"]
        actions = [(os.POSIX_SPAWN_DUP2, to_browser, 3), (os.POSIX_SPAWN_DUP2, from_side, 4),
                   (os.POSIX_SPAWN_OPEN, 1, log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), (os.POSIX_SPAWN_DUP2, 1, 2)]
        self.pid = os.posix_spawn(binary, args, os.environ, file_actions=actions)
        os.close(to_browser)
        os.close(from_side)
        self.next_id, self.replies, self.events, self.lock = 0, {}, [], threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Runtime", "Page"):
            self.call(f"{domain}.enable", session=True)

    def _read(self):
        buffer = b""
        while chunk := os.read(self.from_browser, 1 << 16):
            buffer += chunk
            *messages, buffer = buffer.split(b"\0")
            with self.lock:
                for m in map(json.loads, messages):
                    (self.replies.__setitem__(m["id"], m) if "id" in m else self.events.append(m))
                self.lock.notify_all()

    def call(self, method, session=False, timeout=120, **params):
        with self.lock:
            self.next_id += 1
            key = self.next_id
        message = {"id": key, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        os.write(self.to_browser, json.dumps(message).encode() + b"\0")
        with self.lock:
            if not self.lock.wait_for(lambda: key in self.replies, timeout):
                raise TimeoutError(f"{method}: no answer from Chromium in {timeout} s")
            reply = self.replies.pop(key)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error']}")
        return reply["result"]

    def evaluate(self, expression, timeout=120):
        result = self.call("Runtime.evaluate", session=True, timeout=timeout, expression=expression, awaitPromise=True, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression[:80]}: {result['exceptionDetails'].get('exception', {}).get('description', result['exceptionDetails'])}")
        return result["result"].get("value")

    def console(self):
        """What the page wrote to the console, and the exceptions it threw."""
        with self.lock:
            lines = []
            for e in self.events:
                if e.get("method") == "Runtime.consoleAPICalled":
                    lines.append(e["params"]["type"] + ": " + " ".join(str(a.get("value", a.get("description", ""))) for a in e["params"]["args"]))
                elif e.get("method") == "Runtime.exceptionThrown":
                    lines.append("exception: " + e["params"]["exceptionDetails"].get("exception", {}).get("description", "?"))
            return lines

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except (TimeoutError, RuntimeError, OSError):
            pass
        for _ in range(100):
            if os.waitpid(self.pid, os.WNOHANG)[0]:
                break
            time.sleep(0.1)
        else:
            os.kill(self.pid, 9)
            os.waitpid(self.pid, 0)
        shutil.rmtree(self.profile, ignore_errors=True)


# Resolves once the page has drawn a frame (or failed) more than `before` times and is idle.
WAIT = """new Promise((done) => { const t = setInterval(() => { const p = window.tetvrPage;
  if (p && (p.frames > %d || p.errors.length > %d)) { clearInterval(t); p.idle().then(() => done({frames: p.frames, errors: p.errors, stats: p.stats, error_line: document.getElementById('error').textContent})); } }, 25); })"""


def wait(browser, frames, errors, timeout=240):
    return browser.evaluate(WAIT % (frames, errors), timeout=timeout)


def canvas_png(browser):
    url = browser.evaluate("document.getElementById('view').toDataURL('image/png')")
    return base64.b64decode(url.split(",", 1)[1])


def compare(tetvr, browser, state, data_dir, work, label):
    """The canvas against `tetvr render` of the page's own command; the RMSE."""
    stats = state["stats"]
    words = shlex.split(stats["command"])
    assert words[:2] == ["tetvr", "render"], stats["command"]
    page_png, reference = os.path.join(work, f"{label}-page.png"), os.path.join(work, f"{label}-cli.png")
    with open(page_png, "wb") as f:
        f.write(canvas_png(browser))
    run = subprocess.run([tetvr, *words[1:], "-o", reference, "--stats", reference + ".json"], cwd=data_dir, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"FAIL {label}: `{stats['command']}` failed: {run.stderr.strip()}")
    with open(page_png, "rb") as f:
        page = png_rgb(f.read())
    with open(reference, "rb") as f:
        cli = png_rgb(f.read())
    with open(reference + ".json") as f:
        cli_lost = json.load(f).get("lost_rays")
    error = rmse(page, cli)
    print(f"{label}: {stats['stats']['method']} {len(page[0])}x{len(page)}, page {stats['ms']:.0f} ms, lost rays page {stats['lost_rays']} cli {cli_lost}, "
          f"RMSE {error:.2e} against `{stats['command']}`")
    failures = []
    if error > RMSE_BOUND:
        failures.append(f"{label}: RMSE {error:.2e} > {RMSE_BOUND}")
    if stats["lost_rays"] not in (0, None) or cli_lost not in (0, None):
        failures.append(f"{label}: lost rays (page {stats['lost_rays']}, cli {cli_lost})")
    return failures


def session(browser, tetvr, address, meshes, work, webgpu, shot):
    """One browser: with WebGPU, both methods (ray casting on the GPU, projection on the CPU), a drag,
    a malformed file and the screenshot; without, the CPU fallback by both methods."""
    failures, (w, h) = [], SIZE
    want = "gpu" if webgpu else "cpu"
    # SwiftShader is a software adapter: the page draws on the CPU unless asked for the GPU.
    force = "&backend=gpu" if webgpu else ""
    cases = [("holed_block.vtu", f"&iso=0.5:orange&context=outline{force}", want), ("post.vtk", f"&range=p2:p98{force}", want), ("post.vtk", "&range=p2:p98&method=project", "cpu")]
    frames = 0
    for name, extra, backend in cases:
        start = time.time()
        browser.call("Page.navigate", session=True, url=f"{address}?url=meshes/{name}&width={w}&height={h}{extra}")
        state = wait(browser, 0, 0)
        if state["errors"]:
            failures.append(f"{name}: the page said {state['errors']}")
            continue
        label = f"{name} ({'WebGPU' if webgpu else 'no WebGPU'}, {state['stats']['stats']['method']} on the {state['stats']['backend']})"
        print(f"{label}: first picture {time.time() - start:.2f} s after opening the page; {browser.evaluate('window.tetvrPage.engine')}")
        if state["stats"]["backend"] != backend:
            failures.append(f"{label}: drawn on the {state['stats']['backend']}, not the {backend} ({state['stats']['note']})")
        failures += compare(tetvr, browser, state, meshes, work, label)
        frames = state["frames"]
    if not webgpu:
        # A TetGen pair chosen together in the file picker: it has no field, so its cells' quality shows.
        node = browser.call("DOM.querySelector", session=True, nodeId=browser.call("DOM.getDocument", session=True)["root"]["nodeId"], selector="#file")["nodeId"]
        browser.call("DOM.setFileInputFiles", session=True, nodeId=node, files=[os.path.join(meshes, n) for n in ("sphere.node", "sphere.ele")])
        state = wait(browser, frames, 0)
        if state["errors"]:
            return failures + [f"the TetGen pair: the page said {state['errors']}"]
        return failures + compare(tetvr, browser, state, meshes, work, "sphere.node + sphere.ele (picked together)")
    # Turn the last view by dragging on the canvas; the page's new command must match its picture.
    box = browser.evaluate("(() => { const r = document.getElementById('view').getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; })()")
    x, y = box[0] + box[2] / 2, box[1] + box[3] / 2
    browser.call("Input.dispatchMouseEvent", session=True, type="mousePressed", x=x, y=y, button="left", clickCount=1)
    for step in range(1, 6):
        browser.call("Input.dispatchMouseEvent", session=True, type="mouseMoved", x=x + 8 * step, y=y + 3 * step, button="left", buttons=1)
    browser.call("Input.dispatchMouseEvent", session=True, type="mouseReleased", x=x + 40, y=y + 15, button="left", clickCount=1)
    state = wait(browser, frames, 0)
    if "--position" not in state["stats"]["command"]:
        failures.append("the drag did not move the camera: " + state["stats"]["command"])
    failures += compare(tetvr, browser, state, meshes, work, "post.vtk turned")
    frames, errors = state["frames"], len(state["errors"])
    # A malformed file: one line naming it; then the page opens the next file.
    browser.evaluate("window.tetvrPage.openUrl('meshes/truncated.vtu')")
    state = wait(browser, 10**9, errors)
    line = state["error_line"]
    print(f"truncated.vtu: the page says: {line}")
    if "truncated.vtu" not in line or "\n" in line:
        failures.append(f"a malformed file's message is not one line naming it: {line!r}")
    errors = len(state["errors"])
    browser.evaluate("window.tetvrPage.openUrl('meshes/holed_block.vtu')")
    state = wait(browser, frames, errors)
    if len(state["errors"]) > errors or state["frames"] <= frames:
        failures.append(f"after a malformed file the page did not open the next one: {state['errors']}")
    os.makedirs(os.path.dirname(shot), exist_ok=True)
    browser.call("Emulation.setDeviceMetricsOverride", session=True, width=1100, height=700, deviceScaleFactor=1, mobile=False)
    browser.call("Page.navigate", session=True, url=f"{address}?url=meshes/post.vtk&width=720&height=540&range=p2:p98")
    wait(browser, 0, 0)
    with open(shot, "wb") as f:
        f.write(base64.b64decode(browser.call("Page.captureScreenshot", session=True, format="png")["data"]))
    print(f"screenshot {shot}")
    return failures


def serve(tetvr, page_dir, meshes):
    server = subprocess.Popen([tetvr, "serve", meshes, "--port", "0", "--page", page_dir], stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline()
    address = line.split(" on ")[-1].split(" ")[0] if " on http://" in line else None
    if not address:
        server.kill()
        sys.exit(f"tetvr serve did not start: {line.strip()}")
    return server, address


def main():
    tetvr = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target/release/tetvr"))
    shot = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "target/web-page.png"))
    page_dir = os.path.join(ROOT, "web/dist")
    data = os.environ.get("TETVR_DATA", os.path.join(ROOT, "../shared/data"))
    if not os.path.isfile(os.path.join(page_dir, "index.html")):
        sys.exit("web/dist holds no built page: run web/build.sh first")
    if not os.path.isfile(os.path.join(data, "post.vtk")):
        sys.exit(f"{data} has no post.vtk: set TETVR_DATA to the shared data directory")
    work = tempfile.mkdtemp(prefix="tetvr-web-check-")
    meshes = os.path.join(work, "meshes")
    os.makedirs(meshes)
    shutil.copy(os.path.join(ROOT, "fixtures/holed_block.vtu"), meshes)
    shutil.copy(os.path.join(data, "post.vtk"), meshes)
    for name in ("sphere.node", "sphere.ele"):
        shutil.copy(os.path.join(ROOT, "fixtures/formats", name), meshes)
    with open(os.path.join(meshes, "truncated.vtu"), "wb") as f, open(os.path.join(ROOT, "fixtures/sphere.vtu"), "rb") as g:
        f.write(g.read()[:3000])
    server, address = serve(tetvr, page_dir, meshes)
    failures, console = [], []
    try:
        for webgpu in (True, False):
            browser = Browser(os.path.join(work, f"chromium-{'webgpu' if webgpu else 'cpu'}.log"), webgpu)
            try:
                failures += session(browser, tetvr, address, meshes, work, webgpu, shot)
            finally:
                console += browser.console()
                browser.close()
    finally:
        server.kill()
    for line in console:
        if line.startswith(("error", "exception")) and "truncated.vtu" not in line:
            failures.append(f"the page's console: {line}")
    for f in failures:
        print("FAIL", f)
    if failures:
        sys.exit(1)
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
