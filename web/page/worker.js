// The page's Web Worker: tetvr's WebAssembly reads the file, builds the face adjacency, the scene and
// its table, and renders here, so the page never freezes. Messages in: open (files' bytes),
// open-url, camera (moves, applied at once), render (only the latest waiting one is drawn). Messages
// out: ready (with the WebGPU adapter, or why none), progress, opened, frame, error (fatal when the
// module died and a new worker is needed).
import init, { Viewer, formats, open_gpu } from "./tetvr_web.js";

const ready = init();
let viewer = null;
let waiting = null;
let drawing = false;

const post = (message, transfer = []) => postMessage(message, transfer);
const progress = (stage) => post({ type: "progress", stage });

function fail(e) {
  // A panic traps the module (a RuntimeError): nothing in it can run again.
  const fatal = e instanceof WebAssembly.RuntimeError;
  post({ type: "error", message: fatal ? `tetvr stopped on an internal error (${e.message}); the page restarts it: open the file again` : String(e.message ?? e), fatal });
}

// WebAssembly's memory is at most 4 GiB, and a mesh takes several times its file's bytes (the file,
// its arrays, the mesh, the adjacency, the walk's cells): past this a file is refused by name.
const MAX_FILE_BYTES = 1 << 30;

// `files`: [{name, bytes}], one file or a TetGen .node and .ele.
async function open(files) {
  await ready;
  const total = files.reduce((sum, f) => sum + f.bytes.byteLength, 0);
  const name = files.map((f) => f.name).join(" + ");
  if (total > MAX_FILE_BYTES) {
    throw new Error(`${name}: ${(total / 2 ** 30).toFixed(1)} GiB is more than the page reads (${MAX_FILE_BYTES / 2 ** 30} GiB: WebAssembly's memory holds at most 4 GiB, and the mesh takes several times the file); render it with tetvr render`);
  }
  viewer?.free();
  viewer = null;
  progress(`reading ${name} (${(total / 1e6).toFixed(1)} MB)`);
  const start = performance.now();
  viewer = new Viewer(files.map((f) => f.name), files.map((f) => new Uint8Array(f.bytes)));
  post({ type: "opened", name, info: JSON.parse(viewer.info()), ms: performance.now() - start });
}

async function openUrl(url) {
  progress(`downloading ${url}`);
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: the server answered ${response.status} ${response.statusText}`);
  const name = decodeURIComponent(new URL(url, self.location.href).pathname.split("/").pop());
  await open([{ name, bytes: await response.arrayBuffer() }]);
}

async function render({ view, id }) {
  if (!viewer) return;
  const json = JSON.stringify(view);
  if (!viewer.is_prepared(json)) {
    progress("building the face adjacency, the scene, its pre-integration table and the renderer");
    viewer.prepare(json);
  }
  const frame = await viewer.render(json);
  const pixels = frame.take_pixels();
  post({ type: "frame", id, width: frame.width, height: frame.height, pixels: pixels.buffer, stats: JSON.parse(frame.stats) }, [pixels.buffer]);
  frame.free();
}

// One frame at a time (a GPU frame is awaited): the newest request waiting is drawn next.
async function drain() {
  if (drawing) return;
  drawing = true;
  while (waiting) {
    const request = waiting;
    waiting = null;
    try {
      await render(request);
    } catch (e) {
      fail(e);
    }
  }
  drawing = false;
}

function camera({ reset, rotate, pan, dolly }) {
  if (!viewer) return;
  if (reset) viewer.reset_camera();
  if (rotate) viewer.rotate(rotate[0], rotate[1]);
  if (pan) viewer.pan(pan[0], pan[1], pan[2]);
  if (dolly) viewer.dolly(dolly);
}

self.onmessage = async ({ data }) => {
  try {
    switch (data.type) {
      case "open":
        await open(data.files);
        break;
      case "open-url":
        await openUrl(data.url);
        break;
      case "camera":
        camera(data);
        break;
      case "render":
        waiting = data;
        setTimeout(drain, 0);
        break;
    }
  } catch (e) {
    fail(e);
  }
};

// WebGPU where the browser has it; the CPU walk otherwise, and the page says why.
async function start() {
  await ready;
  let gpu = null;
  let why = null;
  if (!self.navigator.gpu) why = "this browser has no WebGPU";
  else {
    try {
      gpu = JSON.parse(await open_gpu());
    } catch (e) {
      why = String(e.message ?? e);
    }
  }
  post({ type: "ready", formats: formats(), gpu, why });
}
start().catch(fail);
