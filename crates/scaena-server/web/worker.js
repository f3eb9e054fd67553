// SCAENA Lab engine worker: the scaena library, compiled to WebAssembly,
// in a Web Worker (one per core). A module worker in the served page; in
// the offline file engine.js starts it from a Blob URL of palettes.js,
// view.js and this file joined (their import and export words removed), so
// it must import nothing but those two.
//
// Messages from the page (engine.js):
//   { type: "init", module, index }              a compiled WebAssembly.Module
//   { type: "call", id, op, input }              one operation → { id, code, out }
//   { type: "render", v, scene, view, lite }     a whole image (see below)
// A render is whole: the module renders the layers that changed since this
// worker's previous image (it keeps the others), composites them in source
// order and tonemaps (lib.rs, `whole`); with `view` (the page's options)
// the image comes mirrored (the page shows each surface from its lit side)
// and the worker computes the view the page shows (false colour, contours,
// saturation: view.js), so the page's main thread only draws. With `lite`
// (a drag frame in a view that needs no single light) the answer leaves
// the light layers out and only the view's pixels leave the worker
// (`imageOnly`).

import { computeView, viewKey } from "./view.js";

"use strict";

const OPS = { meta: 1, import: 2, toml: 3, render: 4, finish: 5, analyse: 6, png: 7, results: 8, figure: 9, sweep: 10, sweepFiles: 11 };
let wasm = null;
let index = 0;
/** The version of this worker's last whole render (the one `analyse` reads). */
let finished = -1;

const enc = new TextEncoder();

/**
 * Run one operation of the module: { code, out } with out a fresh
 * ArrayBuffer. `times`, if given, gets when the module was done
 * (`rendered`) and when its answer was copied out (`copied`), on `clock`'s
 * time line.
 */
function call(op, input, times = null) {
  const r = run(op, input, times);
  const out = new Uint8Array(wasm.memory.buffer, r.ptr, r.len).slice().buffer;
  if (times) times.copied = clock();
  return { code: r.code, out };
}

/** Run one operation; its answer stays in the module's memory: { code, ptr, len } (valid until the next call). */
function run(op, input, times = null) {
  const bytes = typeof input === "string" ? enc.encode(input) : input instanceof Uint8Array ? input : new Uint8Array(input || 0);
  const p = wasm.scaena_input(bytes.length);
  new Uint8Array(wasm.memory.buffer, p, bytes.length).set(bytes);
  const code = wasm.scaena_call(OPS[op]);
  if (times) times.rendered = clock();
  return { code, ptr: wasm.scaena_output_ptr(), len: wasm.scaena_output_len() };
}

/**
 * A drag frame's answer: only the image the page shows. The view (colour
 * or false colour, contours, saturation) is computed straight from the
 * module's memory, so nothing of the module's answer is copied out; the
 * page gets the view's pixels and a header whose surfaces carry no arrays
 * (`image_only`). What the page draws during a drag needs nothing else; it
 * asks for the whole answer again once the drag ends. Null when the answer
 * cannot be read in place (not aligned for float views): the whole one is
 * sent then.
 */
function imageOnly(r, o) {
  const mem = wasm.memory.buffer;
  if (r.ptr % 4 !== 0) return null;
  const t0 = performance.now();
  const n = new DataView(mem, r.ptr, 4).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(mem, r.ptr + 4, n)));
  const from = r.ptr + Math.ceil((4 + n) / 4) * 4;
  const s = header.surfaces[o.surface];
  if (!s || s.rgb_f32 == null || s.rgba_u8 == null) return null;
  const px = s.nx * s.ny;
  const surf = { nx: s.nx, ny: s.ny, rgb: new Float32Array(mem, from + s.rgb_f32, 3 * px), rgba: new Uint8ClampedArray(mem, from + s.rgba_u8, 4 * px), layers: [] };
  // the module mirrored the rows already; computeView writes a fresh array (nothing kept pointing into the module)
  const v = computeView(surf, o, false);
  for (const x of header.surfaces) { x.layers = []; x.rgb_f32 = null; x.rgba_u8 = null; }
  header.without_layers = true;
  header.image_only = true;
  const text = enc.encode(JSON.stringify(header));
  const out = new ArrayBuffer(Math.ceil((4 + text.length) / 4) * 4);
  new DataView(out).setUint32(0, text.length, true);
  new Uint8Array(out).set(text, 4);
  return { out, view: { key: viewKey(o), rgba: v.rgba, info: v.info, ms: performance.now() - t0 } };
}

/** A binary answer: its JSON header and where its block starts. */
function split(buf) {
  const n = new DataView(buf).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  return { header, buf, start: Math.ceil((4 + n) / 4) * 4 };
}

/**
 * The view of surface `o.surface` the page shows, from a whole answer
 * (typed views of its block, no copy): { key, rgba, info, ms }.
 */
function viewOf(buf, o) {
  const t0 = performance.now();
  const w = split(buf);
  const k = o.surface, s = w.header.surfaces[k];
  if (!s) return null;
  const n = s.nx * s.ny;
  const f32 = (off, len) => new Float32Array(buf, w.start + off, len);
  const layers = s.layers.map((l) => ({ source: l.source, colour: l.colour_linear_rgb, unoccluded: f32(l.unoccluded_f32, n), visibility: f32(l.visibility_f32, n) }));
  const surf = { nx: s.nx, ny: s.ny, rgb: f32(s.rgb_f32, 3 * n), rgba: new Uint8ClampedArray(buf, w.start + s.rgba_u8, 4 * n), layers };
  // the module mirrored the rows already: the page shows each surface from its lit side
  const v = computeView(surf, o, false);
  return { key: viewKey(o), rgba: v.rgba, info: v.info, ms: performance.now() - t0 };
}

/** This thread's clock on a time line all threads share (ms since 1970; each thread's performance.now() has its own origin). */
const clock = () => performance.timeOrigin + performance.now();

/**
 * One whole image: rendered (only the layers that changed), composited,
 * tonemapped, mirrored for the page when it asks for a view, and the view
 * computed; posted with every buffer transferred, not copied. `times` (on
 * the shared time line, see `clock`): when the message arrived, when the
 * module was done, when its answer was copied out, when the view was done.
 */
function onRender(m) {
  const times = { received: clock() };
  const lite = !!(m.lite && m.view);
  const input = `{"scene":${m.scene},"whole":true,"mirror":${!!m.view},"layers":${!lite}}`;
  let r, view = null;
  if (lite) {
    // a drag frame: the module leaves the layers out of its answer (it keeps them for the next frame and the analysis),
    // and only the view's pixels leave the worker
    const raw = run("render", input, times);
    times.copied = clock(); // nothing is copied out: the view is read in place
    let only = null;
    if (raw.code === 0) { try { only = imageOnly(raw, m.view); } catch (e) { only = null; } }
    if (only) { r = { code: 0, out: only.out }; view = only.view; }
    else {
      r = { code: raw.code, out: new Uint8Array(wasm.memory.buffer, raw.ptr, raw.len).slice().buffer };
      times.copied = clock();
    }
  } else {
    r = call("render", input, times);
  }
  const renderMs = times.rendered - times.received;
  if (r.code !== 0) {
    postMessage({ type: "image", v: m.v, code: r.code, out: r.out, renderMs }, [r.out]);
    return;
  }
  finished = m.v;
  if (m.view && !view) { try { view = viewOf(r.out, m.view); } catch (e) { view = null; } }
  times.viewed = clock();
  const transfer = [r.out];
  if (view) transfer.push(view.rgba.buffer);
  times.posted = clock();
  postMessage({ type: "image", v: m.v, code: 0, out: r.out, renderMs, view, mirrored: !!m.view, times }, transfer);
}

// ---------------------------------------------------------------- audience view
// { type: "view", id, op, input } → { type: "viewAnswer", id, code, out }:
// the module's view export (crates/scaena-wasm/src/view.rs) for the
// audience panel and the time slider (audience.js): op "image", "at" or
// "carry". Ids are strings ("view-N"), so the engine's own calls never
// take these answers.
const VIEW_OPS = { image: 1, at: 2, carry: 3 };
function viewMessage(m) {
  const bytes = enc.encode(m.input);
  const p = wasm.scaena_input(bytes.length);
  new Uint8Array(wasm.memory.buffer, p, bytes.length).set(bytes);
  const code = wasm.scaena_view_call(VIEW_OPS[m.op]);
  const ptr = wasm.scaena_output_ptr(), len = wasm.scaena_output_len();
  const out = new Uint8Array(wasm.memory.buffer, ptr, len).slice().buffer;
  postMessage({ type: "viewAnswer", id: m.id, code, out }, [out]);
}
// ---------------------------------------------------------------- end audience view

onmessage = (e) => {
  const m = e.data;
  try {
    if (m.type === "init") {
      index = m.index;
      const inst = new WebAssembly.Instance(m.module, {});
      wasm = inst.exports;
      postMessage({ type: "ready", index });
    } else if (m.type === "render") {
      onRender(m);
    } else if (m.type === "view") {
      viewMessage(m); // the audience panel and the time slider (audience.js)
    } else if (m.type === "call") {
      const r = call(m.op, m.input);
      postMessage({ type: "answer", id: m.id, code: r.code, out: r.out, v: finished }, [r.out]);
    }
  } catch (err) {
    postMessage({ type: "crash", id: m.id, v: m.v, message: String(err && err.message ? err.message : err) });
  }
};
