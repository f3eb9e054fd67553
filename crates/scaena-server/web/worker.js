// SCAENA Lab engine worker: the scaena library, compiled to WebAssembly,
// in a Web Worker (one per core). A module worker in the served page; in
// the offline file engine.js starts it from a Blob URL of palettes.js,
// view.js and this file joined (their import and export words removed), so
// it must import nothing but those two.
//
// Messages from the page (engine.js):
//   { type: "init", module, index }              a compiled WebAssembly.Module
//   { type: "call", id, op, input }              one operation → { id, code, out }
//   { type: "render", v, scene, sources, helper, view } a share of a render (see below)
//   { type: "port", port }                       worker 0 ↔ worker 1 channel
// Worker 1 (the helper) renders its share of the sources and hands the
// layers to worker 0 over the channel; worker 0 renders its own, joins both
// (the library's composite, in source order), computes the view the page
// shows (false colour, contours, saturation: view.js, `view` the page's
// options) and posts the whole image with it: the page's main thread only
// draws.

import { computeView, viewKey } from "./view.js";

"use strict";

const OPS = { meta: 1, import: 2, toml: 3, render: 4, finish: 5, analyse: 6, png: 7, results: 8, figure: 9, sweep: 10, sweepFiles: 11 };
let wasm = null;
let index = 0;
let peer = null;
/** Worker 0: the helper's layers by version, and the render waiting for them. */
const fromHelper = new Map();
let waiting = null;
/** Worker 0: the version of the last whole render (the one `analyse` reads). */
let finished = -1;

const enc = new TextEncoder();

/** Run one operation of the module: { code, out } with out a fresh ArrayBuffer. */
function call(op, input) {
  const bytes = typeof input === "string" ? enc.encode(input) : input instanceof Uint8Array ? input : new Uint8Array(input || 0);
  const p = wasm.scaena_input(bytes.length);
  new Uint8Array(wasm.memory.buffer, p, bytes.length).set(bytes);
  const code = wasm.scaena_call(OPS[op]);
  const ptr = wasm.scaena_output_ptr(), len = wasm.scaena_output_len();
  const out = new Uint8Array(wasm.memory.buffer, ptr, len).slice().buffer;
  return { code, out };
}

/** A binary answer: its JSON header and where its block starts. */
function split(buf) {
  const n = new DataView(buf).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  return { header, buf, start: Math.ceil((4 + n) / 4) * 4 };
}

/** Reverse each row of `a` (rows of `nx` items of `k` numbers) in place. */
function flipRows(a, nx, ny, k) {
  if (k === 1) { for (let r = 0; r < ny; r++) a.subarray(r * nx, (r + 1) * nx).reverse(); return; }
  for (let r = 0; r < ny; r++) {
    for (let c = 0, d = nx - 1; c < d; c++, d--) {
      const i = (r * nx + c) * k, j = (r * nx + d) * k;
      for (let q = 0; q < k; q++) { const t = a[i + q]; a[i + q] = a[j + q]; a[j + q] = t; }
    }
  }
}

/**
 * Mirror every surface of the answers in place, as the page shows them
 * (from the lit side: stage.js mirrorSurface does the same to an answer
 * that comes unmirrored), so the page's main thread copies nothing.
 */
function mirrorAll(whole, parts) {
  const w = split(whole);
  w.header.surfaces.forEach((s) => {
    const n = s.nx * s.ny;
    flipRows(new Float32Array(whole, w.start + s.rgb_f32, 3 * n), s.nx, s.ny, 3);
    flipRows(new Uint32Array(whole, w.start + s.rgba_u8, n), s.nx, s.ny, 1);
  });
  for (const buf of parts) {
    const p = split(buf);
    p.header.surfaces.forEach((s, k) => {
      const t = w.header.surfaces[k], n = t.nx * t.ny;
      for (const l of s.layers) {
        flipRows(new Float32Array(buf, p.start + l.unoccluded_f32, n), t.nx, t.ny, 1);
        flipRows(new Float32Array(buf, p.start + l.visibility_f32, n), t.nx, t.ny, 1);
      }
    });
  }
}

/**
 * The view of surface `o.surface` the page shows, from the whole answer
 * and the shares' layers (typed views, no copy): { key, rgba, info, ms }.
 */
function viewOf(whole, parts, o) {
  const t0 = performance.now();
  const w = split(whole);
  const k = o.surface, s = w.header.surfaces[k];
  if (!s) return null;
  const n = s.nx * s.ny;
  const layers = [];
  for (const buf of parts) {
    const p = split(buf);
    for (const l of p.header.surfaces[k].layers) {
      layers.push({ source: l.source, colour: l.colour_linear_rgb, unoccluded: new Float32Array(buf, p.start + l.unoccluded_f32, n), visibility: new Float32Array(buf, p.start + l.visibility_f32, n) });
    }
  }
  const surf = { nx: s.nx, ny: s.ny, rgb: new Float32Array(whole, w.start + s.rgb_f32, 3 * n), rgba: new Uint8ClampedArray(whole, w.start + s.rgba_u8, 4 * n), layers };
  // the surfaces are mirrored already (mirrorAll): the page shows each from its lit side
  const v = computeView(surf, o, false);
  return { key: viewKey(o), rgba: v.rgba, info: v.info, ms: performance.now() - t0 };
}

/**
 * Join the helper's layers (an empty buffer: no helper share) with worker
 * 0's, and post the image: the whole surfaces' RGB and RGBA, the two
 * shares' layers as they came, and the view of the shown surface (all
 * buffers transferred, not copied).
 */
function finishRender(job, helperOut) {
  const t0 = performance.now();
  const r = call("finish", new Uint8Array(helperOut));
  const ms = performance.now() - t0;
  if (r.code === 0) finished = job.v;
  const parts = helperOut.byteLength ? [job.out, helperOut] : [job.out];
  // For the page's image (a view asked for): mirrored here, and its view computed here.
  let view = null, mirrored = false;
  if (r.code === 0 && job.view) {
    try { mirrorAll(r.out, parts); mirrored = true; view = viewOf(r.out, parts, job.view); } catch (e) { view = null; }
  }
  const transfer = [r.out, ...parts];
  if (view) transfer.push(view.rgba.buffer);
  postMessage({ type: "image", v: job.v, code: r.code, out: r.out, parts, renderMs: job.renderMs, joinMs: ms, helperMs: job.helperMs, view, mirrored }, transfer);
}

function onRender(m) {
  const t0 = performance.now();
  const req = `{"scene":${m.scene},"sources":${JSON.stringify(m.sources)},"keep":${index === 0}}`;
  const r = call("render", req);
  const renderMs = performance.now() - t0;
  if (index !== 0) {
    // the helper: its layers go to worker 0 (also when the scene is refused: worker 0 must not wait)
    peer.postMessage({ v: m.v, code: r.code, out: r.out, ms: renderMs }, [r.out]);
    return;
  }
  if (r.code !== 0) {
    postMessage({ type: "image", v: m.v, code: r.code, out: r.out, renderMs }, [r.out]);
    return;
  }
  const job = { v: m.v, renderMs, out: r.out, view: m.view || null };
  if (!m.helper) { finishRender(job, new ArrayBuffer(0)); return; }
  const h = fromHelper.get(m.v);
  if (h) { fromHelper.delete(m.v); job.helperMs = h.ms; finishRender(job, h.out); }
  else waiting = job;
}

function onHelperLayers(h) {
  if (h.code !== 0) return; // worker 0 reports the error itself
  if (waiting && waiting.v === h.v) {
    const job = waiting;
    waiting = null;
    job.helperMs = h.ms;
    finishRender(job, h.out);
    return;
  }
  if (waiting && h.v < waiting.v) return; // stale
  for (const k of fromHelper.keys()) if (k < h.v) fromHelper.delete(k);
  fromHelper.set(h.v, h);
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
    } else if (m.type === "port") {
      peer = m.port;
      peer.onmessage = (ev) => onHelperLayers(ev.data);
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
