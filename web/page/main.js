// The page: controls, mouse, drag and drop, and the canvas. Every mesh operation runs in the worker
// (worker.js, tetvr's WebAssembly); this side only keeps the view's options, sends camera moves and
// draws the frames that come back. `window.tetvrPage` lets a test drive and read the page.

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const canvas = $("view");
const context2d = canvas.getContext("2d");

// The size of the picture: ?width=&height=, else the stage's.
function viewSize() {
  const stage = $("stage").getBoundingClientRect();
  const width = Number(params.get("width")) || Math.max(64, Math.floor(stage.width - 16));
  const height = Number(params.get("height")) || Math.max(64, Math.floor(stage.height - 16));
  return [width, height];
}

let worker = null;
let mesh = null; // what "opened" said of the file
let inFlight = false;
let dirty = false;
let interactive = false; // a drag is under way: frames at half size
let requestId = 0;
let backend = "cpu"; // gpu once the worker has opened a WebGPU device (and ?backend=cpu does not say otherwise)
const idleWaiters = [];
const page = (window.tetvrPage = { frames: 0, stats: null, errors: [], mesh: null, idle, openUrl, engine: "" });

function setError(message) {
  $("error").textContent = message ? message.split("\n")[0] : "";
  if (message) page.errors.push(message);
}

function startWorker() {
  worker?.terminate();
  worker = new Worker("worker.js", { type: "module" });
  worker.onmessage = ({ data }) => received[data.type](data);
  worker.onerror = (e) => {
    setError(`the worker failed to start: ${e.message || "see the console"}`);
    settle();
  };
  inFlight = false;
}

const received = {
  ready({ formats, gpu, why }) {
    $("formats").textContent = `Reads ${formats}. Other formats: the tetvr command line.`;
    // As `--backend auto`: a software adapter (SwiftShader) is slower than the CPU walk.
    const wanted = params.get("backend") || (gpu && !gpu.software ? "gpu" : "cpu");
    backend = gpu && wanted === "gpu" ? "gpu" : "cpu";
    const cpuWhy = !gpu ? why : gpu.software && wanted !== "gpu" ? `WebGPU's ${gpu.adapter} is a software driver, slower than this; ?backend=gpu uses it` : "";
    page.engine = backend === "gpu" ? `WebGPU: ${gpu.adapter}` : `CPU walk in WebAssembly, one thread${cpuWhy ? ` (${cpuWhy})` : ""}`;
    page.gpu = gpu;
    $("engine").textContent = page.engine;
    const url = params.get("url");
    if (url) openUrl(url);
  },
  progress({ stage }) {
    $("progress").textContent = stage + "…";
  },
  opened({ name, info }) {
    mesh = page.mesh = info;
    setError("");
    fillFields(info);
    $("status").textContent = `${name}: ${info.tets.toLocaleString()} tets, ${info.points.toLocaleString()} points`;
    worker.postMessage({ type: "camera", reset: true });
    inFlight = false;
    requestRender();
  },
  frame({ id, width, height, pixels, stats }) {
    const image = new ImageData(new Uint8ClampedArray(pixels), width, height);
    const [w, h] = viewSize();
    if (canvas.width !== w || canvas.height !== h) [canvas.width, canvas.height] = [w, h];
    if (width === canvas.width && height === canvas.height) {
      context2d.putImageData(image, 0, 0);
    } else {
      createImageBitmap(image).then((bitmap) => context2d.drawImage(bitmap, 0, 0, canvas.width, canvas.height));
    }
    $("progress").textContent = "";
    if (!interactive) {
      page.frames += 1;
      // Milliseconds from opening the page to its first picture (`web/bench.py` reads it).
      if (page.frames === 1) page.firstFrameMs = performance.now();
      page.stats = stats;
      $("command").textContent = stats.command;
      const lost = stats.lost_rays == null ? "" : `, ${stats.lost_rays} lost rays`;
      const where = stats.backend === "gpu" ? page.engine : `CPU${stats.note ? ` (${stats.note})` : ""}`;
      $("status").textContent = `${mesh.label}: ${mesh.tets.toLocaleString()} tets, ${stats.stats.method} in ${stats.ms.toFixed(0)} ms${lost} · ${where}`;
    }
    inFlight = false;
    if (dirty) requestRender();
    else settle();
  },
  error({ message, fatal }) {
    setError(message);
    $("progress").textContent = "";
    if (fatal) startWorker();
    inFlight = false;
    if (dirty && mesh) requestRender();
    else settle();
  },
};

// The waiters of `idle` go once nothing is being drawn or waits to be.
function settle() {
  if (inFlight || dirty) return;
  while (idleWaiters.length) idleWaiters.shift()();
}

/** A promise that resolves once the page has drawn everything asked of it. */
function idle() {
  return new Promise((done) => {
    idleWaiters.push(done);
    settle();
  });
}

function openUrl(url) {
  inFlight = true;
  worker.postMessage({ type: "open-url", url: new URL(url, location.href).href });
}

// One file, or a TetGen .node and .ele chosen or dropped together.
function openFiles(list) {
  const files = [...list];
  if (!files.length) return;
  inFlight = true;
  Promise.all(files.map((f) => f.arrayBuffer())).then((buffers) => {
    worker.postMessage({ type: "open", files: files.map((f, k) => ({ name: f.name, bytes: buffers[k] })) }, buffers);
  });
}

function fillFields(info) {
  const select = $("field");
  const wanted = params.get("field") || select.value;
  // The file's fields, then its cells' quality (as the window offers them).
  select.replaceChildren(...info.fields.map((f) => new Option(`${f.name} (${f.association})`, f.name)), ...info.quality.map((q) => new Option(`${q} (cell)`, q)));
  if (info.fields.some((f) => f.name === wanted)) select.value = wanted;
}

/** The view as the worker takes it (tetvr-web's `View`). */
function view() {
  const [width, height] = viewSize();
  const scale = interactive ? 0.5 : 1;
  const [lo, hi] = [$("range_min").value.trim(), $("range_max").value.trim()];
  const iso = $("iso").value.split(",").map((s) => s.trim()).filter(Boolean);
  return {
    field: $("field").value || null,
    colour_map: $("colour_map").value,
    range: lo && hi ? `${lo}:${hi}` : null,
    log: $("log").checked,
    opacity: Number($("opacity").value),
    isosurfaces: iso,
    context: $("context").value,
    method: $("method").value,
    backend,
    width: Math.max(8, Math.round(width * scale)),
    height: Math.max(8, Math.round(height * scale)),
    legend: !interactive,
  };
}

function requestRender() {
  if (!mesh) return;
  if (inFlight) {
    dirty = true;
    return;
  }
  dirty = false;
  inFlight = true;
  worker.postMessage({ type: "render", view: view(), id: ++requestId });
}

// Controls from the URL, then their changes.
function fromParams() {
  for (const id of ["colour_map", "context", "method", "iso", "opacity"]) {
    if (params.has(id)) $(id).value = params.get(id);
  }
  if (params.has("range")) [$("range_min").value, $("range_max").value] = params.get("range").split(":");
  $("log").checked = params.get("log") === "1" || params.get("log") === "true";
  $("opacity_value").textContent = $("opacity").value;
}

for (const id of ["field", "colour_map", "log", "context", "method", "iso", "range_min", "range_max"]) $(id).addEventListener("change", requestRender);
$("opacity").addEventListener("input", () => {
  $("opacity_value").textContent = $("opacity").value;
  requestRender();
});
$("range_full").onclick = () => {
  [$("range_min").value, $("range_max").value] = ["", ""];
  requestRender();
};
$("range_p").onclick = () => {
  [$("range_min").value, $("range_max").value] = ["p2", "p98"];
  requestRender();
};
$("reset").onclick = () => {
  worker.postMessage({ type: "camera", reset: true });
  requestRender();
};
$("file").addEventListener("change", (e) => openFiles(e.target.files));
$("served").addEventListener("change", (e) => {
  if (!e.target.value) return;
  history.replaceState(null, "", `?url=${encodeURIComponent(e.target.value)}`);
  openUrl(e.target.value);
});

// Drag and drop anywhere on the page.
addEventListener("dragover", (e) => {
  e.preventDefault();
  $("drop").classList.add("shown");
});
addEventListener("dragleave", () => $("drop").classList.remove("shown"));
addEventListener("drop", (e) => {
  e.preventDefault();
  $("drop").classList.remove("shown");
  openFiles(e.dataTransfer.files);
});

// The window's mouse: drag turns, shift- or right-drag pans, the wheel dollies.
let drag = null;
canvas.addEventListener("contextmenu", (e) => e.preventDefault());
canvas.addEventListener("pointerdown", (e) => {
  drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
  canvas.setPointerCapture(e.pointerId);
  canvas.classList.add("dragging");
});
canvas.addEventListener("pointermove", (e) => {
  if (!drag || !mesh) return;
  const [dx, dy] = [e.clientX - drag.x, e.clientY - drag.y];
  [drag.x, drag.y] = [e.clientX, e.clientY];
  interactive = true;
  if (drag.pan) worker.postMessage({ type: "camera", pan: [dx, dy, canvas.clientHeight] });
  else worker.postMessage({ type: "camera", rotate: [-dx * 0.4, dy * 0.4] });
  requestRender();
});
const endDrag = () => {
  if (!drag) return;
  drag = null;
  canvas.classList.remove("dragging");
  interactive = false;
  requestRender();
};
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  if (!mesh) return;
  worker.postMessage({ type: "camera", dolly: Math.pow(1.1, e.deltaY / 100) });
  requestRender();
}, { passive: false });
addEventListener("resize", () => requestRender());

// The meshes served beside the page (`tetvr serve` lists them at /meshes/).
fetch("meshes/").then((r) => (r.ok ? r.json() : [])).then((files) => {
  for (const f of files) $("served").append(new Option(f.name, `meshes/${encodeURIComponent(f.name)}`));
}, () => {});

$("engine").textContent = "starting…";
fromParams();
startWorker();
