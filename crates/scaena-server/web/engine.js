// SCAENA Lab engine: the scaena library (WebAssembly) in Web Workers, one
// per core (at most two), so the page's main thread only handles input and
// drawing. The same code runs in the served page (worker and module fetched
// from the server) and in the offline file written by `scaena export-lab`
// (worker from a Blob URL of its inlined text, module from inlined bytes;
// no network at all).
//
// A render is split by sources: each layer (one light on one surface)
// depends only on its light, the occluders and the surface, so worker 1
// renders its share of the lights, worker 0 the rest and joins both in
// source order with the library's composite — the same numbers as one
// render of the whole scene, and as `scaena render`.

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
      rgb: new Float32Array(buf, start + s.rgb_f32, 3 * n),
      rgba: new Uint8ClampedArray(buf, start + s.rgba_u8, 4 * n),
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

/** How much work a light is, roughly: its sub-sources. */
function weight(s) {
  if (s.enabled === false) return 0;
  const n = s.type === "point" || s.type === "spot" || s.type === "ies" || s.type == null ? 1 : Number(s.subsources) || 16;
  return Math.max(1, n);
}

/** Enabled lights split into two shares of about equal work (largest first). */
export function shares(scene) {
  const list = (scene.source || []).map((s, k) => [k, weight(s)]).filter(([, w]) => w > 0).sort((a, b) => b[1] - a[1] || a[0] - b[0]);
  const out = [[], []], load = [0, 0];
  for (const [k, w] of list) {
    const j = load[0] <= load[1] ? 0 : 1;
    out[j].push(k);
    load[j] += w;
  }
  return out.map((a) => a.sort((x, y) => x - y));
}

export class Engine {
  constructor(workers) {
    this.workers = workers;
    this.nextId = 1;
    this.calls = new Map();
    this.renders = new Map();
    this.offline = !!offline;
    for (const w of workers) w.addEventListener("message", (e) => this.onMessage(e.data));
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
    if (n > 1) {
      const ch = new MessageChannel();
      workers[0].postMessage({ type: "port", port: ch.port1 }, [ch.port1]);
      workers[1].postMessage({ type: "port", port: ch.port2 }, [ch.port2]);
    }
    if (offline && url.startsWith("blob:")) URL.revokeObjectURL(url);
    return new Engine(workers);
  }

  onMessage(m) {
    if (m.type === "answer" || (m.type === "crash" && m.id)) {
      const c = this.calls.get(m.id);
      if (!c) return;
      this.calls.delete(m.id);
      if (m.type === "crash") c.reject(new Error(m.message));
      else if (m.code === 0) c.resolve(c.withVersion ? { out: m.out, v: m.v } : m.out);
      else c.reject(failure(m.out));
    } else if (m.type === "image" || m.type === "crash") {
      const r = this.renders.get(m.v);
      if (!r) return;
      this.renders.delete(m.v);
      if (m.type === "crash") r.reject(new Error(m.message));
      else if (m.code !== 0) r.reject(failure(m.out));
      else r.resolve({ answer: { whole: splitAnswer(m.out), parts: m.parts.map(splitAnswer) }, renderMs: m.renderMs, joinMs: m.joinMs, helperMs: m.helperMs, view: m.view || null, mirrored: !!m.mirrored });
    }
  }

  /** One operation on a worker (the last one: worker 0 keeps the render). */
  call(op, input, worker = this.workers.length - 1, withVersion = false) {
    const id = this.nextId++;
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
  sweep(req, from, to, worker = this.workers.length - 1) { return this.json("sweep", JSON.stringify({ ...req, runs: [from, to] }), worker); }
  /** The CSV, SVG plot and Markdown of a whole sweep from its runs, as `scaena sweep` writes them. */
  sweepFiles(req, runs) { return this.json("sweepFiles", JSON.stringify({ ...req, runs })); }
  /** The results JSON of the last image rendered (worker 0 keeps it), and its version: { v, results }. */
  async analyse() {
    const { out, v } = await this.call("analyse", "", 0, true);
    return { v, results: JSON.parse(new TextDecoder().decode(new Uint8Array(out))) };
  }

  /**
   * Render version `v` of the scene (JSON text): resolves to the whole
   * image's answer; rejects with the library's message for a bad scene.
   * One render at a time: the caller waits for it before the next.
   * `view`: the options of the view the page shows (view.js), which
   * worker 0 computes with the image.
   */
  render(v, sceneText, scene, view = null) {
    const [a, b] = this.workers.length > 1 ? shares(scene) : [null, null];
    const helper = this.workers.length > 1 && b.length > 0;
    const p = new Promise((resolve, reject) => this.renders.set(v, { resolve, reject }));
    this.workers[0].postMessage({ type: "render", v, scene: sceneText, sources: helper ? a : null, helper, view });
    if (helper) this.workers[1].postMessage({ type: "render", v, scene: sceneText, sources: b });
    return p;
  }
}
