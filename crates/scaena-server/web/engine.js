// SCAENA Lab engine: the scaena library (WebAssembly) in Web Workers, one
// per core (at most two), so the page's main thread only handles input and
// drawing. The same code runs in the served page (worker and module fetched
// from the server) and in the offline file written by `scaena export-lab`
// (worker from a Blob URL of its inlined text, module from inlined bytes;
// no network at all).
//
// A render goes to whichever worker is free, whole: each worker renders
// every layer of its scenes itself and keeps them, so that its next render
// re-renders only the layers whose light, occluders or surface changed (a
// drag of one light: that light only) and composites in source order with
// the library's composite — the same numbers as one render of the whole
// scene, and as `scaena render`. During a drag the two workers take turns:
// while one renders a pointer move, the other renders the next.

const offline = typeof window !== "undefined" ? window.SCAENA_OFFLINE || null : null;

/** Bytes of the module: inlined (offline file) or fetched from the server. */
async function moduleBytes() {
  if (offline) {
    const b64 = offline.files["scaena.wasm"];
    if (typeof Uint8Array.fromBase64 === "function") return Uint8Array.fromBase64(b64);
    const bin = atob(b64);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  const r = await fetch("scaena.wasm");
  if (!r.ok) throw new Error(`scaena.wasm: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

/**
 * The worker's script. Served: worker.js as a module worker (it imports
 * view.js and palettes.js). Offline: one classic script of the three files
 * joined, their import and export words removed (a Blob URL cannot import
 * the other Blob URLs from inside a worker of a file:// page).
 */
function workerScript() {
  if (!offline) return { url: "worker.js", options: { type: "module" } };
  const strip = (t) => t.replace(/^import\s[^;]*;\s*$/gm, "").replace(/^export\s+/gm, "");
  const text = ["palettes.js", "view.js", "worker.js"].map((f) => strip(offline.files[f])).join("\n;\n");
  return { url: URL.createObjectURL(new Blob([text], { type: "text/javascript" })), options: {} };
}

/** Split a binary answer: u32 LE header length, JSON header, padding, block. */
export function splitAnswer(buf) {
  const n = new DataView(buf).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const start = Math.ceil((4 + n) / 4) * 4;
  return { header, buf, start };
}

/**
 * The surfaces of a whole render, with typed views of the answers' blocks
 * (no copy): RGB and RGBA from the joined answer, the layers from the
 * shares' answers, in source order.
 */
export function surfacesOf({ whole, parts }) {
  const { header, buf, start } = whole;
  return header.surfaces.map((s, k) => {
    const n = s.nx * s.ny;
    const layers = [];
    for (const p of parts) {
      for (const l of p.header.surfaces[k].layers) {
        const f32 = (off) => new Float32Array(p.buf, p.start + off, n);
        layers.push({ source: l.source, label: l.label, colour: l.colour_linear_rgb, unoccluded: f32(l.unoccluded_f32), visibility: f32(l.visibility_f32) });
      }
    }
    layers.sort((a, b) => a.source - b.source);
    return {
      index: s.index, label: s.label, nx: s.nx, ny: s.ny, width_m: s.width_m, height_m: s.height_m,
      centre_m: s.centre_m, normal: s.normal, u: s.u, v: s.v,
      // a drag frame (`image_only`) carries neither: only the view the worker computed
      rgb: s.rgb_f32 == null ? null : new Float32Array(buf, start + s.rgb_f32, 3 * n),
      rgba: s.rgba_u8 == null ? null : new Uint8ClampedArray(buf, start + s.rgba_u8, 4 * n),
      layers,
    };
  });
}

/** An error answer of the module (the server's error JSON) as an Error. */
function failure(out) {
  const j = JSON.parse(new TextDecoder().decode(new Uint8Array(out)));
  const e = new Error(j.error);
  e.body = j;
  e.status = j.status;
  return e;
}

export class Engine {
  constructor(workers) {
    this.workers = workers;
    this.nextId = 1;
    this.calls = new Map();
    this.renders = new Map();
    this.offline = !!offline;
    /** Messages each worker has not answered yet (a render or a call). */
    this.load = workers.map(() => 0);
    /** The newest render answered, and the worker that keeps it (for `analyse`). */
    this.last = { v: -Infinity, worker: 0 };
    /** Called when a worker becomes free (the page sends its newest scene then). */
    this.onIdle = null;
    workers.forEach((w, i) => w.addEventListener("message", (e) => this.onMessage(e.data, i)));
  }

  /** A worker with nothing to do (worker 0 first), or -1 when both are busy. */
  freeWorker() { return this.load.indexOf(0); }

  done(i) {
    this.load[i] = Math.max(0, this.load[i] - 1);
    if (this.load[i] === 0 && this.onIdle) this.onIdle();
  }

  /** Start the workers (one per core, at most two) and load the module in each. */
  static async start() {
    const bytes = await moduleBytes();
    const module = await WebAssembly.compile(bytes);
    const n = Math.max(1, Math.min(2, navigator.hardwareConcurrency || 2));
    const { url, options } = workerScript();
    const workers = [];
    for (let i = 0; i < n; i++) workers.push(new Worker(url, { ...options, name: `scaena-engine-${i}` }));
    await Promise.all(workers.map((w, i) => new Promise((resolve, reject) => {
      const on = (e) => {
        if (e.data.type === "ready") { w.removeEventListener("message", on); resolve(); }
        else if (e.data.type === "crash") reject(new Error(e.data.message));
      };
      w.addEventListener("message", on);
      w.addEventListener("error", (e) => reject(new Error(e.message || "the engine worker failed to start")));
      w.postMessage({ type: "init", module, index: i });
    })));
    if (offline && url.startsWith("blob:")) URL.revokeObjectURL(url);
    return new Engine(workers);
  }

  onMessage(m, from) {
    if (m.type === "answer" || (m.type === "crash" && m.id)) {
      const c = this.calls.get(m.id);
      if (!c) return;
      this.calls.delete(m.id);
      if (m.type === "crash") c.reject(new Error(m.message));
      else if (m.code === 0) c.resolve(c.withVersion ? { out: m.out, v: m.v } : m.out);
      else c.reject(failure(m.out));
      this.done(from);
    } else if (m.type === "image" || m.type === "crash") {
      const r = this.renders.get(m.v);
      if (!r) return;
      this.renders.delete(m.v);
      if (m.type === "crash") r.reject(new Error(m.message));
      else if (m.code !== 0) r.reject(failure(m.out));
      else {
        if (m.v > this.last.v) this.last = { v: m.v, worker: from };
        const whole = splitAnswer(m.out);
        // times (ms since 1970, one time line for all threads): the worker's steps, and when the page got the image
        r.resolve({ answer: { whole, parts: [whole] }, renderMs: m.renderMs, joinMs: 0, helperMs: NaN, view: m.view || null, mirrored: !!m.mirrored, worker: from, times: { ...m.times, arrived: performance.timeOrigin + performance.now() } });
      }
      this.done(from);
    }
  }

  /** One operation on a worker (by default the one that is free, else the last). */
  call(op, input, worker = null, withVersion = false) {
    const id = this.nextId++;
    if (worker == null) { const f = this.freeWorker(); worker = f >= 0 ? f : this.workers.length - 1; }
    this.load[worker]++;
    return new Promise((resolve, reject) => {
      this.calls.set(id, { resolve, reject, withVersion });
      this.workers[worker].postMessage({ type: "call", id, op, input });
    });
  }

  async json(op, input, worker) {
    const out = await this.call(op, input, worker);
    return JSON.parse(new TextDecoder().decode(new Uint8Array(out)));
  }

  /** Version, limits, presets, gels and colours of the library. */
  meta() { return this.json("meta", ""); }
  /** A scene file's text (TOML or JSON) → { format, scene, missing_files }. */
  importText(text, format = null) { return this.json("import", JSON.stringify({ text, format })); }
  /** A scene (JSON text) → TOML text. */
  async toml(sceneText) { return new TextDecoder().decode(new Uint8Array(await this.call("toml", sceneText))); }
  /** The display PNG of one surface, as `scaena render` writes it. */
  async png(sceneText, surface) { return new Blob([await this.call("png", `{"scene":${sceneText},"surface":${surface}}`)], { type: "image/png" }); }
  /** The results JSON of a scene (render and analysis). */
  results(sceneText) { return this.json("results", sceneText); }
  /** The scene's figure (`svg`, as `scaena render` writes it) or report (`md`, `html`), as text: the library's own code, no server. */
  async figure(sceneText, format = "svg") {
    return new TextDecoder().decode(new Uint8Array(await this.call("figure", `{"scene":${sceneText},"format":${JSON.stringify(format)}}`)));
  }
  /** Runs [from, to) of a one-field sweep ({ scene, vary, measure }) on worker `worker`: the library's sweep, measures and predictions. */
  sweep(req, from, to, worker = null) { return this.json("sweep", JSON.stringify({ ...req, runs: [from, to] }), worker); }
  /** The CSV, SVG plot and Markdown of a whole sweep from its runs, as `scaena sweep` writes them. */
  sweepFiles(req, runs) { return this.json("sweepFiles", JSON.stringify({ ...req, runs })); }
  /** The results JSON of the newest image rendered (the worker that rendered it keeps it), and its version: { v, results }. */
  async analyse() {
    const { out, v } = await this.call("analyse", "", this.last.worker, true);
    return { v, results: JSON.parse(new TextDecoder().decode(new Uint8Array(out))) };
  }

  /**
   * Render version `v` of the scene (JSON text) on a free worker (or the
   * least busy): resolves to the whole image's answer; rejects with the
   * library's message for a bad scene. The page sends a render only to a
   * free worker ([`freeWorker`]), so two can be in flight, one a worker.
   * `view`: the options of the view the page shows (view.js), which the
   * worker computes with the image; the image comes mirrored then (as the
   * page shows a surface, from its lit side). `lite` (a drag frame): the
   * answer is only the view's image when the view needs no light layers
   * (the header says `without_layers` and `image_only`; the surfaces list
   * no layers and no RGB).
   */
  render(v, sceneText, scene, view = null, lite = false) {
    // a whole frame (not a drag frame: the drag's end, an edit) goes to the worker of the newest image when it is free:
    // it keeps that image's layers, so it renders none again (and the analysis then runs there too)
    let w = !lite && this.load[this.last.worker] === 0 ? this.last.worker : this.freeWorker();
    if (w < 0) w = this.load.indexOf(Math.min(...this.load));
    this.load[w]++;
    const p = new Promise((resolve, reject) => this.renders.set(v, { resolve, reject }));
    this.workers[w].postMessage({ type: "render", v, scene: sceneText, view, lite });
    return p;
  }
}
