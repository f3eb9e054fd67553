// SCAENA Lab: the page's state, the render loop and the controls.
//
// The scene lives in `lab.scene` as a scene file (the JSON of the SceneFile
// schema, exactly what the command line reads), and in the URL hash. Every
// change bumps `lab.version` and is sent at once to a free worker of the
// engine (the scaena library as WebAssembly in Web Workers, engine.js; at
// most one render a worker, so two in flight): when a worker answers, the
// latest scene is sent next, so intermediate states during a drag are
// skipped, never queued. Images are drawn on the wall as they arrive (an
// image older than the one drawn is dropped: a stale state is never drawn),
// and the next frame shows the newest; the page counts the images drawn and
// the frames that showed a new one (`stats`). The analysis runs in the
// engine once the scene settles (the drag's end), for the final state.

import { StageView, moveOccluder, round, esc, mirrorSurface, seenFrom } from "./stage.js";
import { WallView, lum, fmt } from "./wall.js";
import { setAimHandle } from "./scene.js";
import { Engine, surfacesOf } from "./engine.js";
import {
  lookups, sourceCard, syncSourceCard, syncSourceResult, editSource, setIesProfile, hexOf, guessColour,
  occluderCard, syncOccluderCard, editOccluder, newOccluder, surfaceCard, syncSurfaceCard, editSurface,
  addStageFloor, hasFloor, setUnits, intensityUnit,
  itemListHtml, showFieldMessage, clearFieldMessages, sceneWarnings,
} from "./cards.js";
import { History, askDiscard } from "./history.js";
import { physicalReasons, noteReasons, verdictHtml, HELP, TRY, helpMark, srcLabel, srcLabels, geometryText } from "./explain.js";
import { wireExports } from "./export.js";
import { ExperimentPanel } from "./experiment.js";
// the audience panel and the time slider (audience.js)
import { attachAudience, sceneChanged as audienceSceneChanged, dragEnded as audienceDragEnded } from "./audience.js";

const $ = (id) => document.getElementById(id);
/** Keep the statistics' lists bounded: past 2000 entries, the oldest 1000 go. */
const trim = (a) => { if (a.length > 2000) a.splice(0, 1000); };
/** Append `x` to a statistics list, bounded (`trim`). */
const record = (a, x) => { a.push(x); trim(a); };
/** Set an element's text only when it changes: the same text written again still has it laid out and painted again (per pointer move, per image). */
const setText = (el, text) => { if (el.textContent !== text) el.textContent = text; };

/** The page's state; tests and curious people can read it in the console. */
const lab = {
  scene: null,
  baseScene: null,
  version: 0,
  renderedVersion: -1,
  errorVersion: -1,
  /** Renders sent and not answered yet (at most one a worker). */
  inFlight: 0,
  /** The newest version sent to the engine. */
  sentVersion: -1,
  lastResults: null,
  lastResponse: null,
  lastError: null,
  presets: [],
  limits: null,
  selected: null,
  view: { mode: "colour", source: 0, surface: 0, lockScale: false, contours: true, markSaturation: true, range: "max", rangeMax: null },
  snap: false,
  dragging: false,
  cursor: null,
  stats: {
    requests: 0, updates: 0, errors: 0, lastRoundTripMs: 0, lastServerMs: 0, lastApplyMs: 0, updateTimes: [], timings: [],
    // images drawn on the wall (once per frame at most, the newest), their
    // times, and per image [latency from the pointer move, render ms in the
    // engine, join ms, drawing ms]
    images: 0, imageTimes: [], imageTimings: [], analyses: 0, analysisTimes: [], rate: 0, renderMs: 0, latencyMs: 0,
    // pointer moves the page received (and their time stamps; with the moves the browser coalesced into them)
    pointerMoves: 0, pointerMoveTimes: [], pointerMovesCoalesced: 0, pointerRawUpdates: 0,
    // drag frames that came without their light layers (liteFrame)
    imagesWithoutLayers: 0,
    // the page's frames while images stream, and the images they showed (an image drawn over before a frame is never shown)
    frames: 0, frameTimes: [], imagesShown: 0, shownTimes: [], shownRate: 0, shownLatencyMs: NaN,
  },
  analysedVersion: -1,
  engine: null,
  ready: false,
};
window.scaenaLab = lab;
/** Undo and redo: snapshots of lab.scene (history.js). */
const hist = new History(200);
lab.history = hist;
window.scaena = { lab, stats: lab.stats };
lab.surfacesOf = surfacesOf;
// Script errors, for the tests (and for curious people in the console).
lab.jsErrors = [];
window.addEventListener("error", (e) => lab.jsErrors.push(String(e.message)));
window.addEventListener("unhandledrejection", (e) => lab.jsErrors.push(String(e.reason && e.reason.message ? e.reason.message : e.reason)));

/** Resolves when the latest scene has been rendered (or refused). */
lab.whenIdle = function whenIdle(timeoutMs = 20000) {
  const t0 = performance.now();
  return new Promise((resolve) => {
    const check = () => {
      const done = !lab.inFlight && !analysisTimer && !analysisInFlight && !pendingImage && !held &&
        ((lab.renderedVersion === lab.version && lab.analysedVersion === lab.version) || lab.errorVersion === lab.version);
      if (done || performance.now() - t0 > timeoutMs) resolve(done);
      else setTimeout(check, 15);
    };
    check();
  });
};

const clone = (x) => JSON.parse(JSON.stringify(x));

/**
 * The Lab's resolution: presets and the starting scene open 400 pixels
 * across their first surface (the others at the same pitch), where the
 * note's 100 × 50 is blocky; the engine draws 60 such images a second
 * during a drag (docs/PERFORMANCE.md). Links and imported files keep their
 * own; the resolution stays adjustable on the surface's card.
 */
const LAB_COLUMNS = 400;
function atLabResolution(scene) {
  const s = clone(scene);
  const r0 = s.surface && s.surface[0] && s.surface[0].resolution;
  if (!r0 || !(r0[0] < LAB_COLUMNS)) return s;
  const k = LAB_COLUMNS / r0[0];
  for (const f of s.surface) if (Array.isArray(f.resolution)) f.resolution = f.resolution.map((n) => Math.max(1, Math.round(n * k)));
  return s;
}

// ---------------------------------------------------------------- status

let statusTimer = null;
/** A message over the page (it never moves the layout); information fades after a few seconds, errors stay while they hold. */
function status(text, kind = "info", fade = kind === "info") {
  const s = $("status");
  clearTimeout(statusTimer);
  s.textContent = text || "";
  s.className = "status" + (text ? ` ${kind}` : "");
  if (text && fade) {
    statusTimer = setTimeout(() => {
      s.classList.add("faded");
      statusTimer = setTimeout(() => { if (s.classList.contains("faded")) { s.textContent = ""; s.className = "status"; } }, 700);
    }, 5000);
  }
}
lab.status = status;

// ---------------------------------------------------------------- URL hash

function toBase64Url(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = "";
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(bin).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}
function fromBase64Url(s) {
  const b = s.replace(/-/g, "+").replace(/_/g, "/");
  const bin = atob(b + "=".repeat((4 - (b.length % 4)) % 4));
  const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
  return new TextDecoder().decode(bytes);
}
let hashTimer = null;
let lastHash = "";
/**
 * The URL keeps the scene: edits replace the current browser-history
 * entry (no entry per pointer move); loading another scene pushes one, so
 * Back returns to the scene before it, with its edits.
 */
function scheduleHash(push = false) {
  clearTimeout(hashTimer);
  const write = () => {
    lastHash = "#scene=" + toBase64Url(JSON.stringify(lab.scene));
    if (push && location.hash && location.hash !== lastHash) history.pushState(null, "", lastHash);
    else history.replaceState(null, "", lastHash);
  };
  if (push) write(); else hashTimer = setTimeout(write, 250);
}
function sceneFromHash() {
  const h = location.hash;
  if (!h.startsWith("#scene=")) return null;
  return JSON.parse(fromBase64Url(h.slice(7)));
}

// ---------------------------------------------------------------- API

/** The served Lab's HTTP API (only `/api/initial`: the physics runs in the page's engine). */
async function api(path, options = {}) {
  const r = await fetch(path, options);
  const type = r.headers.get("content-type") || "";
  const body = type.includes("json") ? await r.json() : await r.text();
  if (!r.ok) {
    const e = new Error(body && body.error ? body.error : `HTTP ${r.status}`);
    e.body = body;
    e.status = r.status;
    throw e;
  }
  return body;
}


// ---------------------------------------------------------------- render loop

/** Send the newest scene to a free worker, if it is not sent yet and one is free (two renders in flight at most, one a worker). */
function requestRender() {
  if (!lab.engine || lab.sentVersion >= lab.version || lab.engine.freeWorker() < 0) return;
  void sendRender();
}

// The time of the latest pointer move (the event's own time stamp), so that
// the latency of an image counts from the move that caused it.
let lastPointerAt = -Infinity;
// The page's pointer moves are counted (stats: how many, when, and how many
// the browser coalesced into them), so a benchmark can say how many a
// second really reached the page.
// pointerrawupdate: the same moves as they arrive (a drag acts on them, stage.js)
window.addEventListener("pointerrawupdate", (e) => { lastPointerAt = e.timeStamp; lab.stats.pointerRawUpdates++; }, { capture: true, passive: true });
window.addEventListener("pointermove", (e) => {
  lastPointerAt = Math.max(lastPointerAt, e.timeStamp);
  const st = lab.stats;
  st.pointerMoves++;
  record(st.pointerMoveTimes, e.timeStamp);
  st.pointerMovesCoalesced += e.getCoalescedEvents ? Math.max(1, e.getCoalescedEvents().length) : 1;
}, { capture: true, passive: true });
/** When each version's change was made (for the latency), by version. */
const changedAt = new Map();

async function sendRender() {
  lab.inFlight++;
  const v = lab.version;
  lab.sentVersion = v;
  const body = JSON.stringify(lab.scene);
  lab.stats.requests++;
  const t0 = performance.now();
  try {
    // the worker computes the view shown (false colour, contours) with the image
    const view = wall.viewOptions(wallOptions(lab.scene.settings?.exposure ?? 1));
    const r = await lab.engine.render(v, body, lab.scene, view, liteFrame(view));
    lab.inFlight--;
    // the last render in flight came back: the analysis of the final state need not wait for a retry
    if (!lab.inFlight) requestAnalysis();
    // the other worker may be rendering a newer scene already; this one takes the newest next
    requestRender();
    if (v > lab.renderedVersion) {
      lab.stats.lastRoundTripMs = performance.now() - t0;
      lab.stats.lastServerMs = r.renderMs;
      queueImage({ v, body, answer: r.answer, view: r.view, mirrored: r.mirrored, renderMs: r.renderMs, worker: r.worker, times: r.times, sentAt: t0, answeredAt: performance.now() });
    }
  } catch (e) {
    lab.inFlight--;
    requestRender();
    // a refusal older than an image drawn since is not news
    if (v < lab.renderedVersion) return;
    lab.errorVersion = Math.max(lab.errorVersion, v);
    lab.stats.errors++;
    if (e.body) { lab.lastError = e.body; showSceneError(e.body, e.status); }
    else status(`The Lab's engine failed: ${e.message}`, "error");
  }
}

/**
 * During a drag, in the colour and false-colour views with no pixel read
 * out, an image needs only the surfaces' RGB and display pixels: the
 * engine leaves the light layers out of the answer (less to copy out of
 * the module and to move between threads). Once the drag ends the page
 * asks for the whole answer of the final state (`wholeAgain`).
 */
function liteFrame(view) {
  return (lab.dragging || lab.dragFinishing) && !lab.cursor && (view.mode === "colour" || view.mode === "illuminance");
}

/**
 * The image drawn came without its light layers (a drag frame) and the
 * drag is over: the same scene once more, whole (the worker that kept the
 * layers renders none of them again), so that the readout, the single-light
 * views and the tests see every layer of the final state.
 */
function wholeAgain(img) {
  if (lab.dragging || img.v !== lab.version || !img.answer.whole.header.without_layers) return;
  // The drag's final state is rendered as a drag frame too (only its image leaves the worker) and analysed at once
  // on the worker that keeps its layers; the same scene is rendered whole after that (the analysis stands for it).
  if (lab.analysedVersion < img.v) { lab.wholeAfterAnalysis = img.v; requestAnalysis(); return; }
  renderWhole();
}

/** The scene drawn last (a drag frame, analysed) once more, whole: the same scene, so its analysis is this one's. */
function renderWhole() {
  lab.dragFinishing = false;
  lab.wholeAfterAnalysis = null;
  lab.version++;
  if (lab.analysedVersion === lab.version - 1) lab.analysedVersion = lab.version;
  requestRender();
}

/**
 * The wall was asked for a view of a drag frame that is only an image
 * (the view changed while it was on its way, or a redraw for another
 * reason): the same scene once more, rendered for the view shown now.
 */
function renderAgain() {
  if (lab.renderedVersion === lab.version) lab.version++;
  requestRender();
}

// Images are drawn on the wall as they arrive from the engine (the newest
// only: an image older than the one drawn is dropped, so a stale state is
// never drawn), not held back to the next animation frame: the frame that
// follows shows the newest drawn. Two images may arrive between two frames
// (the two workers take turns); the second is drawn over the first, which
// is then never on screen — the page counts both ways (`stats.images`:
// drawn on the canvas; `stats.imagesShown`: on a frame, see `watchFrames`).
// For comparison (the benchmark, SCAENA_BENCH_AB): `lab.drawing =
// "frame"` draws the newest in the next animation frame (the earlier way);
// `"paced"` draws an image as it arrives unless one drawn already waits for
// the next frame, and then just after that frame, for the one after it (no
// image drawn over, but once two arrive in one frame the images that
// follow keep a frame's delay: the median move → screen was 26–32 ms
// against 17–18 ms as they arrive, docs/PERFORMANCE.md).
lab.drawing = "arrival";
let pendingImage = null;
/** The image held for the frame after the next (paced). */
let held = null;
function queueImage(img) {
  if (img.v <= lab.renderedVersion) return;
  if (lab.drawing === "frame") {
    if (pendingImage && pendingImage.v > img.v) return;
    const first = !pendingImage;
    pendingImage = img;
    if (first) requestAnimationFrame(drawPending);
    return;
  }
  if (lab.drawing === "paced" && unshown) {
    if (!held || held.v < img.v) held = img;
    watchFrames();
    return;
  }
  drawImage(img, false);
}

function drawPending() {
  const img = pendingImage;
  pendingImage = null;
  if (img) drawImage(img, true);
}

// A task that runs once the current frame is rendered (posted from its animation frame callback).
const afterFrameChannel = new MessageChannel();
afterFrameChannel.port1.onmessage = () => {
  const img = held;
  held = null;
  if (img) drawImage(img, false);
};

/** Draw an image (`inFrame`: in an animation frame, which shows it). */
function drawImage(img, inFrame) {
  if (!img || img.v <= lab.renderedVersion) return;
  const t1 = performance.now();
  applyRender(img);
  const now = performance.now();
  const st = lab.stats;
  const at = changedAt.get(img.v);
  for (const k of changedAt.keys()) if (k <= img.v) changedAt.delete(k);
  st.images++;
  if (img.answer.whole.header.without_layers) st.imagesWithoutLayers++;
  st.imageTimes.push(now);
  // Per image: [0 latency from the change (pointer move) to the image drawn, 1 render ms in the module (the layers that changed, composite,
  //  tonemap), 2 copying the answer out of the module, 3 drawing ms, 4 version, 5 view ms (in the worker or here), 6 view computed in the
  //  worker, 7 round trip to the engine ms, 8 wait for the frame ms (0 when drawn as it arrives), 9 the worker (0, 1), 10 message to the worker ms, 11 message back ms,
  //  12 layers the module rendered (the others it kept from the worker's previous image), 13 shown: a frame rendered with it on the wall
  //  (false: drawn over by a newer image before any frame; null: not known yet), 14 latency from the change to the start of that frame,
  //  15 the change's time (performance.now()), 16 when the image was drawn (performance.now())]
  const lc = wall.lastCompute || {};
  const T = img.times || {}, o = performance.timeOrigin;
  const row = [at == null ? NaN : now - at, img.renderMs, T.copied - T.rendered, now - t1, img.v, lc.ms ?? NaN, !!lc.inWorker, img.answeredAt - img.sentAt, t1 - img.answeredAt, img.worker,
    T.received - o - img.sentAt, T.arrived - T.posted, img.answer.whole.header.layers_rendered ?? NaN, null, NaN, at == null ? NaN : at, now];
  st.imageTimings.push(row);
  st.lastApplyMs = now - t1;
  st.timings.push([st.lastRoundTripMs, st.lastServerMs, st.lastApplyMs, 0, 0]);
  for (const a of [st.imageTimes, st.imageTimings, st.timings]) trim(a);
  st.renderMs = img.renderMs;
  st.latencyMs = at == null ? st.latencyMs : now - at;
  // the image not shown yet is drawn over: it never reached the screen
  if (unshown && unshown !== row) unshown[13] = false;
  unshown = row;
  lastDrawnAt = now;
  if (inFrame) shown(now);
  else watchFrames();
  showRate();
  wholeAgain(img);
}

// Which images reached the screen. While images stream (and for half a
// second after the last), an animation-frame loop counts the page's frames
// (`stats.frames`, `frameTimes`) and marks the image on the wall when a
// frame begins as shown by that frame (`stats.imagesShown`, `shownTimes`,
// and per image its latency to that frame): the frame's rendering
// (paint, commit) puts what the canvas holds on screen.
let unshown = null;
let lastDrawnAt = -Infinity;
let frameLoop = 0;
function watchFrames() { if (!frameLoop) frameLoop = requestAnimationFrame(onFrame); }
function onFrame() {
  frameLoop = 0;
  const now = performance.now();
  const st = lab.stats;
  st.frames++;
  record(st.frameTimes, now);
  if (unshown) shown(now);
  // the image held while another waited for this frame: drawn once this frame is rendered, for the next
  if (held) afterFrameChannel.port2.postMessage(0);
  if (lab.dragging || held || now - lastDrawnAt < 500) watchFrames();
}
/** The image drawn last is on the frame that begins at `t`. */
function shown(t) {
  const row = unshown;
  if (!row) return;
  unshown = null;
  const st = lab.stats;
  row[13] = true;
  row[14] = t - row[15];
  if (Number.isFinite(row[14])) st.shownLatencyMs = row[14];
  st.imagesShown++;
  record(st.shownTimes, t);
}

/** The live rate in a corner: images per second over the last second, render ms. */
let rateBox = null;
let rateShownAt = 0;
function showRate() {
  const st = lab.stats;
  const now = performance.now();
  let n = 0;
  for (let k = st.imageTimes.length - 1; k >= 0 && st.imageTimes[k] > now - 1000; k--) n++;
  st.rate = n;
  let m = 0;
  for (let k = st.shownTimes.length - 1; k >= 0 && st.shownTimes[k] > now - 1000; k--) m++;
  st.shownRate = m;
  if (now - rateShownAt < 250) return;
  rateShownAt = now;
  if (!rateBox) {
    rateBox = document.createElement("div");
    rateBox.id = "live-rate";
    rateBox.setAttribute("aria-hidden", "true");
    Object.assign(rateBox.style, { position: "fixed", right: "6px", bottom: "6px", zIndex: "50", padding: "2px 6px", font: "11px ui-monospace, monospace", background: "rgba(0,0,0,0.7)", color: "#cfe", borderRadius: "4px", pointerEvents: "none" });
    document.body.appendChild(rateBox);
  }
  const ms = (x) => (Number.isFinite(x) ? x.toFixed(0) : "–");
  rateBox.textContent = `${n} images/s drawn, ${m} shown · render ${st.renderMs.toFixed(1)} ms · ${ms(st.shownLatencyMs)} ms to screen`;
  // shown while images come, gone two seconds after the last (at rest it would cover the verdicts)
  rateBox.style.opacity = "1";
  clearTimeout(rateBox.fade);
  rateBox.fade = setTimeout(() => { rateBox.style.opacity = "0"; }, 2000);
}

function showSceneError(j, code) {
  document.querySelectorAll(".card.invalid").forEach((c) => c.classList.remove("invalid"));
  clearFieldMessages("error");
  const f = j.location && j.location.field;
  const m = f && /^(source|occluder|surface)\[(\d+)\]/.exec(f);
  if (m) {
    const card = document.querySelector(`[data-item="${{ source: "s", occluder: "o", surface: "f" }[m[1]]}${m[2]}"]`);
    if (card) card.classList.add("invalid");
  } else if (f && f.startsWith("settings")) {
    $("settings-card").classList.add("invalid");
  }
  // the message at the field itself, in the inspector (the item is selected so that it shows)
  const text = String(j.error || "").replace(/^[^:]*\]\S*: /, "").replace(/^settings\.\S+: /, "");
  const at = f ? showFieldMessage(f, text) : null;
  if (at && !(lab.selected && cardKey(lab.selected) === at)) select({ type: { s: "source", o: "occluder", f: "surface" }[at[0]], index: Number(at.slice(1)) });
  const what = code === 413 ? "Too large for the Lab" : code === 503 ? "Server busy" : "Not a valid scene";
  const ies = f && /^source\[(\d+)\]\.ies$/.exec(f);
  const src = ies && lab.scene.source[Number(ies[1])];
  if (src && src.ies != null && src.ies_data == null) {
    // a scene file that refers to an IES profile by path: the server reads no files
    status(`${src.label || `source ${Number(ies[1]) + 1}`}: the IES file “${src.ies}” is not available to the Lab; load it with “Load .ies…” on the light's card.`, "error");
  } else {
    // shown at its field too: the message over the page fades then
    status(`${what}: ${j.error}. The image shows the last valid scene.`, "error", !!at);
  }
  $("wall-canvas").style.opacity = "0.55";
}

/** A surface the engine's worker mirrored already: only its u axis to turn (as mirrorSurface does). */
const mirroredInWorker = (s) => ({ ...s, mirrored: true, u: s.u.map((x) => -x || 0) });

function applyRender({ v, body, answer, view, mirrored }) {
  const h = answer.whole.header;
  // the views show each surface from its lit side (the worker mirrored the page's images)
  const resp = { scene: h.scene, units: h.units, intensity_unit: h.intensity_unit, exposure: h.exposure, sourceColours: h.source_colours, surfaces: surfacesOf(answer).map(mirrored ? mirroredInWorker : mirrorSurface), withoutLayers: !!h.without_layers };
  lab.lastResponse = resp;
  lab.renderedScene = JSON.parse(body);
  lab.renderedVersion = v;
  lab.lastError = null;
  lab.stats.updates++;
  record(lab.stats.updateTimes, performance.now());
  // an image older than a refused scene keeps the refusal on show (and dimmed)
  if (v > lab.errorVersion) {
    if ($("status").classList.contains("error")) status("");
    document.querySelectorAll(".card.invalid").forEach((c) => c.classList.remove("invalid"));
    clearFieldMessages("error");
    $("wall-canvas").style.opacity = "1";
  }
  // The engine's warnings (what `scaena check` says), at their fields and in
  // the status line; the page shows a light behind a surface or under the
  // floor itself (syncWarnings), before any render.
  document.querySelectorAll(".field-msg.engine").forEach((e) => e.remove());
  const pageKinds = new Set(["source_behind_surface", "source_below_floor"]);
  const warnings = (h.warnings || []).filter((w) => !pageKinds.has(w.kind));
  resp.warnings = warnings;
  for (const w of warnings) showFieldMessage(w.field, `⚠ ${w.message}`, "warning engine");
  if (warnings.length && !(v < lab.errorVersion)) status(`Probably not what you meant: ${warnings.map((w) => `${w.label}: ${w.message}`).join("; ")}.`, "info warning");
  if (lab.view.surface >= resp.surfaces.length) lab.view.surface = 0;
  drawWall(view);
  updateReadout();
  requestAnalysis();
  // the line of text under the wall: not rewritten (laid out again) for every image of a drag, at most 4 times a second
  const now = performance.now();
  if (!lab.dragging || !(now - (lab.timingShownAt || 0) < 250)) {
    lab.timingShownAt = now;
    $("timing").textContent = `Rendered in ${lab.stats.lastServerMs.toFixed(0)} ms in this page (scaena as WebAssembly, ${lab.engine.workers.length} worker${lab.engine.workers.length > 1 ? "s" : ""}); scene to image ${lab.stats.lastRoundTripMs.toFixed(0)} ms.`;
  }
  document.dispatchEvent(new CustomEvent("scaena:rendered", { detail: { version: v } }));
}

// The analysis of the last image, from the engine: at most every 150 ms
// while images stream, and always for the last one.
let analysisInFlight = false;
let analysisStartedAt = -Infinity;
let analysisRetry = null;
function requestAnalysis() {
  if (analysisInFlight || lab.analysedVersion >= lab.renderedVersion) return;
  // During a drag the engine's first worker only renders: the analysis
  // (tens of ms) waits until the scene settles (the drag ends, or no newer
  // scene is coming), then shows the final state at once.
  if (lab.dragging || lab.inFlight || lab.version !== lab.renderedVersion) {
    if (!analysisRetry) analysisRetry = setTimeout(() => { analysisRetry = null; requestAnalysis(); }, lab.dragging ? 100 : 30);
    return;
  }
  void runAnalysis();
}
lab.requestAnalysis = requestAnalysis;

async function runAnalysis() {
  analysisInFlight = true;
  analysisStartedAt = performance.now();
  const scenes = new Map([[lab.renderedVersion, lab.renderedScene]]);
  try {
    const { v, results } = await lab.engine.analyse();
    if (v > lab.analysedVersion) {
      lab.analysedVersion = v;
      lab.lastResults = results;
      lab.resultsScene = scenes.get(v) || lab.renderedScene;
      lab.stats.analyses++;
      record(lab.stats.analysisTimes, performance.now());
      if (!lab.analysisShownOnWall) { lab.analysisShownOnWall = true; drawWall(); }
      // the final state's analysis is shown at once; during a drag at most every 150 ms
      if (v === lab.version) {
        clearTimeout(analysisTimer); analysisTimer = null; drawAnalysis();
        const now = performance.now();
        lab.stats.finalAnalysisMs = now - lab.stats.lastChangeAt;
        // after a drag: from the pointer's release to the final state's analysis on screen
        if (lab.stats.dragEndedAt != null) { lab.stats.analysisAfterDragMs = now - lab.stats.dragEndedAt; lab.stats.dragEndedAt = null; }
        // the drag's final state, analysed: now whole (wholeAgain)
        if (lab.wholeAfterAnalysis === v) renderWhole();
      }
      else scheduleAnalysis();
      updateReadout();
      syncResults();
    }
  } catch (e) {
    status(`The analysis failed: ${e.message}`, "error");
    if (lab.wholeAfterAnalysis === lab.version) renderWhole();
  } finally {
    analysisInFlight = false;
    requestAnalysis();
  }
}

// What the page draws itself (stage views, card values) is redrawn once per
// animation frame, however many pointer events a drag produces.
let frame = 0;
function scheduleFrame(now = false) {
  const run = () => {
    frame = 0;
    syncCards();
    plan.fit(lab.scene);
    side.fit(lab.scene);
    drawStage();
    syncEdited();
  };
  if (now) { if (frame) cancelAnimationFrame(frame); run(); return; }
  if (!frame) frame = requestAnimationFrame(run);
}

/** The scene changed: redraw what the page draws itself, ask for a render. */
function changed({ structure = false, refit = false, push = false } = {}) {
  lab.version++;
  const now = performance.now();
  changedAt.set(lab.version, now - lastPointerAt < 100 ? lastPointerAt : now);
  lab.stats.lastChangeAt = now;
  if (structure) buildCards(); else buildItemList();
  if (refit) { plan.fit(lab.scene, true); side.fit(lab.scene, true); }
  scheduleFrame(structure);
  scheduleHash(push);
  setText($("scene-name"), lab.scene.name && !lab.presets.some((p) => p.name === lab.scene.name) ? lab.scene.name : "");
  if (!lab.restoring) hist.touch(lab.scene);
  requestRender();
  audienceSceneChanged(); // the audience view and the time slider follow the scene (audience.js)
}

/** The undo and redo buttons and the "edited" marker. */
function syncEdited() {
  $("undo").disabled = !hist.canUndo() && !hist.timer;
  $("redo").disabled = !hist.canRedo();
  // (titles only when they change: this runs every frame of a drag)
  const undo = `Undo${hist.undoLabel() ? ` ${hist.undoLabel()}` : ""} (Ctrl+Z)`, redo = `Redo${hist.redoLabel() ? ` ${hist.redoLabel()}` : ""} (Ctrl+Shift+Z or Ctrl+Y)`;
  if ($("undo").title !== undo) $("undo").title = undo;
  if ($("redo").title !== redo) $("redo").title = redo;
  if (lab.scene) $("edited").hidden = !hist.edited(lab.scene);
}
hist.onChange = () => { if (lab.scene) scheduleFrame(); };

/** Undo (-1) or redo (+1): the scene of that step, the view and the selection kept where they still make sense. */
function stepHistory(dir) {
  const s = dir < 0 ? hist.undo(lab.scene) : hist.redo(lab.scene);
  if (!s) return;
  const sel = lab.selected;
  // a field being typed in would keep its old text: let it show the restored value
  const f = document.activeElement;
  if (f && f.closest && f.closest(".inspector, .setup") && f.matches("input, select")) f.blur();
  lab.restoring = true;
  lab.scene = s;
  lab.scene.source = lab.scene.source || [];
  lab.scene.occluder = lab.scene.occluder || [];
  const list = sel && { source: s.source, aim: s.source, occluder: s.occluder, surface: s.surface || [{}] }[sel.type];
  lab.selected = sel && list && sel.index < list.length ? sel : null;
  if (lab.view.source >= s.source.length) lab.view.source = 0;
  if (lab.view.surface >= (s.surface || [{}]).length) lab.view.surface = 0;
  syncExposure();
  changed({ structure: true });
  lab.restoring = false;
  $("move-announce").textContent = dir < 0 ? "Undone" : "Redone";
}
lab.undo = () => stepHistory(-1);
lab.redo = () => stepHistory(1);

function syncExposure() {
  const stops = Math.log2(lab.scene.settings?.exposure ?? 1);
  $("exposure").min = String(Math.min(-4, Math.floor(stops) - 4));
  $("exposure").max = String(Math.max(4, Math.ceil(stops) + 4));
  $("exposure").value = String(stops);
  $("exposure-out").textContent = `×${fmt(lab.scene.settings?.exposure ?? 1)}`;
}

/**
 * Open a scene (preset, file, link, reset): one undoable step, a new
 * browser-history entry, and the new "saved" state. `label` names the step.
 */
function setScene(scene, { asBase = true, label = "open a scene", push = true } = {}) {
  if (lab.scene) hist.flush(lab.scene);
  lab.scene = clone(scene);
  lab.scene.source = lab.scene.source || [];
  lab.scene.occluder = lab.scene.occluder || [];
  if (asBase) lab.baseScene = clone(scene);
  lab.selected = null;
  lab.view.source = 0;
  lab.view.surface = 0;
  $("try").textContent = TRY[lab.scene.name] || "Try: drag a light in the plan or the side view and watch the shadows on the image move.";
  if (lab.presets.some((p) => p.name === lab.scene.name)) $("preset").value = lab.scene.name;
  syncExposure();
  lab.restoring = true;
  changed({ structure: true, refit: true, push });
  lab.restoring = false;
  hist.commit(lab.scene, label);
  hist.markSaved(lab.scene);
}

/** Ask first when the scene has edits that are in no file or link (the load can be undone anyway). */
async function confirmReplace(what) {
  hist.flush(lab.scene);
  if (!hist.edited(lab.scene)) return true;
  return askDiscard(`Your scene has edits that are not in any exported file or copied link. ${what}?`);
}
lab.confirmReplace = confirmReplace;

// ---------------------------------------------------------------- colours

/** What decides a light's resolved colour (compared with the scene last rendered). */
const colourKey = (scene, i) => {
  const s = scene && scene.source && scene.source[i];
  return s ? JSON.stringify([s.label, s.colour, s.gel, scene.settings?.units]) : "";
};

/**
 * The resolved linear colour of light i: the server's (results
 * `colour_linear_rgb`, colour temperature and gel applied) when the last
 * render had the same colour settings, else the page's guess.
 */
function colourOf(i) {
  const r = lab.lastResults;
  if (r && r.sources[i] && lab.resultsScene && colourKey(lab.resultsScene, i) === colourKey(lab.scene, i)) return r.sources[i].colour_linear_rgb;
  return guessColour(lab.scene.source[i]);
}

/** The results entry of light i, when the last render had this light (same label). */
function resultOf(i) {
  const r = lab.lastResults;
  const s = lab.scene.source[i];
  if (!r || !s || !r.sources[i] || !lab.resultsScene) return null;
  const was = lab.resultsScene.source[i];
  return was && was.label === s.label ? r.sources[i] : null;
}

// ---------------------------------------------------------------- stage views

const stageHooks = (view) => ({
  scene: () => lab.scene,
  colourOf: (i) => hexOf(colourOf(i)),
  selected: () => lab.selected,
  select: (item) => select(item),
  move: (item, p, done) => moveItem(item, p, done, view),
  snap: () => lab.snap,
  warned: (i) => (lab.warnings || []).some((w) => w.path.startsWith(`source[${i}]`)),
  dragging: (on) => {
    lab.dragging = on; hist.paused = on;
    // the page's frames are counted through the whole drag (stats.frames), in either way of drawing
    if (on) watchFrames();
    // the final state too is rendered as a drag frame, analysed, then rendered whole (wholeAgain)
    if (!on) lab.dragFinishing = true;
    if (!on) {
      lab.stats.dragEndedAt = performance.now();
      requestAnalysis();
      audienceDragEnded();
    }
  },
});
const plan = new StageView($("plan"), "plan", stageHooks("plan"));
const side = new StageView($("side"), "side", stageHooks("side"));
lab.views = { plan, side };

/** The colours the stage views show (to redraw them when a render resolves a colour differently). */
const colourSignature = () => lab.scene.source.map((_, i) => hexOf(colourOf(i))).join();

// During a drag the view being dragged is redrawn every frame and the other
// every second frame (a stage view's SVG costs a few ms of the page's frame).
let stageFrames = 0;
function drawStage() {
  lab.colourSignature = colourSignature();
  const active = plan.drag ? plan : side.drag ? side : null;
  stageFrames++;
  for (const v of [plan, side]) {
    if (lab.dragging && active && v !== active && stageFrames % 2) continue;
    v.draw(lab.scene, lab.view.surface);
  }
}

function moveItem(item, p, done) {
  lab.dragItem = done ? null : item;
  let name;
  if (item.type === "source") {
    lab.scene.source[item.index].position_m = p.map((x) => round(x));
    name = lab.scene.source[item.index].label;
  } else if (item.type === "aim") {
    setAimHandle(lab.scene.source[item.index], p);
    name = `aim of ${lab.scene.source[item.index].label}`;
  } else {
    moveOccluder(lab.scene.occluder[item.index], p);
    name = lab.scene.occluder[item.index].label || lab.scene.occluder[item.index].kind;
  }
  if (done) $("move-announce").textContent = `${name}: x ${p[0].toFixed(2)}, y ${p[1].toFixed(2)}, z ${p[2].toFixed(2)} m`;
  changed();
  // a whole drag (or one arrow-key move) is one step of the undo history
  if (done) hist.commit(lab.scene, `move ${name}`);
}

const cardKey = (item) => (item ? `${{ source: "s", aim: "s", occluder: "o", surface: "f" }[item.type]}${item.index}` : "");

function select(item) {
  const same = lab.selected && item && lab.selected.type === item.type && lab.selected.index === item.index;
  lab.selected = item;
  if (item && (item.type === "source" || item.type === "aim")) {
    lab.view.source = item.index;
    $("view-source").value = String(item.index);
    if (!same && lab.view.mode !== "colour" && lab.view.mode !== "illuminance") drawWall();
  }
  if (item && item.type === "surface" && !same && item.index !== lab.view.surface && lab.lastResponse && item.index < lab.lastResponse.surfaces.length) {
    lab.view.surface = item.index;
    setCursor(null);
    drawWall();
    drawAnalysis();
  }
  const key = cardKey(item);
  document.querySelectorAll(".card").forEach((c) => c.classList.toggle("selected", !!item && c.dataset.item === key));
  document.querySelectorAll("#item-list [data-select]").forEach((b) => b.setAttribute("aria-selected", String(b.dataset.select === key)));
  $("inspector-empty").hidden = !!item && !!document.querySelector(`.inspector [data-item="${key}"]`);
  if (!same) drawStage();
}
lab.select = select;

/** The inspector's list of items (a click selects; the stage views show the selection). */
function buildItemList() {
  const el = $("item-list");
  const html = itemListHtml(lab.scene, lab.selected, (i) => hexOf(colourOf(i)));
  // (every change calls this: a light turned into a spot or renamed shows at once; unchanged, nothing is touched)
  if (html === lab.itemListShown && el.firstChild) return;
  lab.itemListShown = html;
  el.innerHTML = html;
  el.querySelectorAll("[data-bg]").forEach((e) => { e.style.background = e.dataset.bg; });
}

// ---------------------------------------------------------------- cards

function uniqueLabel(base, taken) {
  let n = 1;
  while (taken.includes(`${base} ${n}`)) n++;
  return `${base} ${n}`;
}

function buildCards() {
  $("sources").innerHTML = lab.scene.source.map((s, i) => sourceCard(lab.scene, s, i, lab.limits)).join("");
  $("occluders").innerHTML = lab.scene.occluder.map(occluderCard).join("") ||
    '<p class="muted">No occluders: nothing casts a shadow.</p>';
  const surfaces = lab.scene.surface && lab.scene.surface.length ? lab.scene.surface : null;
  $("surfaces").innerHTML = surfaces ? surfaces.map((sf, i) => surfaceCard(sf, i, surfaces.length)).join("")
    : '<fieldset class="card" data-item="f0"><legend>wall <span class="unit">surface</span></legend><p class="muted small">No surfaces given: the scene receives on the note\'s wall (6 × 3 m at z = 5 m, 100 × 50 px). “+ Floor” adds the stage floor.</p></fieldset>';
  buildItemList();
  helpTitles();
  const vs = $("view-source");
  vs.innerHTML = lab.scene.source.map((s, i) => `<option value="${i}">${esc(s.label || `source ${i + 1}`)}</option>`).join("");
  if (lab.view.source >= lab.scene.source.length) lab.view.source = 0;
  vs.value = String(lab.view.source);
  syncCards();
  select(lab.selected);
  if (lab.experiment) lab.experiment.sync(lab.scene);
}

function syncCards() {
  // during a drag only the dragged item changes: only its card is synced, at most 4 times a second (its numbers are read,
  // not watched: the stage views follow the pointer), and all of them when it ends; a card's fields rewritten every frame
  // cost the page style, layout and paint, and widen the part of the window composited again for each frame
  const only = lab.dragging ? lab.dragItem : null;
  if (only) {
    const now = performance.now();
    if (lab.cardsSyncedFor === only && now - lab.cardsSyncedAt < 250) return;
    lab.cardsSyncedFor = only;
    lab.cardsSyncedAt = now;
  }
  lab.scene.source.forEach((s, i) => {
    if (only && !((only.type === "source" || only.type === "aim") && only.index === i)) return;
    const card = document.querySelector(`[data-item="s${i}"]`);
    if (card) syncSourceCard(card, lab.scene, s, i, resultOf(i), hexOf);
  });
  lab.scene.occluder.forEach((o, i) => {
    if (only && !(only.type === "occluder" && only.index === i)) return;
    const card = document.querySelector(`[data-item="o${i}"]`);
    if (card) syncOccluderCard(card, o);
  });
  if (only) { syncWarnings(); return; }
  syncSurfaceCards();
  syncSettings();
  syncSwatches();
  syncWarnings();
}

/** Warnings at the position fields: a light behind a surface or below the floor. */
function syncWarnings() {
  const key = JSON.stringify(sceneWarnings(lab.scene));
  if (key === lab.warningKey && document.querySelector(".field-msg.warning") || (key === "[]" && key === lab.warningKey)) return;
  lab.warningKey = key;
  clearFieldMessages("warning");
  lab.warnings = JSON.parse(key);
  for (const w of lab.warnings) showFieldMessage(w.path, `⚠ ${w.text}`, "warning");
}

function syncSurfaceCards() {
  const stats = lab.lastResults ? lab.lastResults.surfaces : [];
  (lab.scene.surface || []).forEach((sf, i) => {
    const card = document.querySelector(`[data-item="f${i}"]`);
    const st = stats[i] && stats[i].surface === (sf.label || `surface ${i + 1}`) ? stats[i] : null;
    if (card) syncSurfaceCard(card, sf, st);
  });
  const floor = hasFloor(lab.scene);
  $("add-floor").disabled = floor;
  $("add-floor").title = floor ? "The scene has a stage floor already" : "Add the stage floor: as wide as the wall, from the front of the stage (z = 0) to the wall, facing up";
}

function syncSettings() {
  const st = lab.scene.settings || {};
  const u = $("units");
  if (document.activeElement !== u) u.value = st.units || "relative";
  const e = $("epsilon");
  if (document.activeElement !== e) e.value = String(st.epsilon_m2 ?? 1e-4);
  const x = $("exposure-num");
  if (document.activeElement !== x) x.value = String(st.exposure ?? 1);
  const phot = st.units === "photometric";
  $("units-note").textContent = phot
    ? "Intensities in cd, fluxes in lm, illuminance in lx, luminance in cd/m²; colours carry luminance 1."
    : "The note's relative units (rel.): intensities, illuminance and luminance are relative numbers.";
}

/** After a render: swatches, peaks, resolved colours and surface statistics in the cards; the stage when a light's colour changed. */
function syncResults() {
  lab.scene.source.forEach((s, i) => {
    const card = document.querySelector(`[data-item="s${i}"]`);
    if (card) syncSourceResult(card, lab.scene, s, resultOf(i));
  });
  syncSurfaceCards();
  syncSwatches();
  if (colourSignature() !== lab.colourSignature) drawStage();
}

function syncSwatches() {
  document.querySelectorAll("[data-swatch]").forEach((sw) => {
    const i = Number(sw.dataset.swatch);
    if (!lab.scene.source[i]) return;
    const hex = hexOf(colourOf(i));
    sw.style.background = hex;
    sw.title = `Resolved colour ${hex}`;
    sw.dataset.colour = hex;
  });
}

function after(result, kind) {
  if (!result) return;
  if (result.removed) lab.selected = null;
  if (kind === "s" && !result.structure) {
    // a label change renames the light in the image panel
    lab.scene.source.forEach((s, i) => { const o = $("view-source").options[i]; if (o && o.textContent !== s.label) o.textContent = s.label; });
  }
  changed({ structure: result.structure, refit: result.removed || result.refit });
}

async function onSourceInput(i, f, input) {
  if (f === "ies-file") {
    const file = input.files && input.files[0];
    input.value = "";
    if (!file) return;
    if (file.size > 1 << 20) { status(`${file.name} is larger than 1 MiB; the Lab takes profiles up to 1 MiB.`, "error"); return; }
    const text = await file.text();
    const s = lab.scene.source[i];
    if (!s) return;
    setIesProfile(s, text);
    status(`${s.label}: IES profile ${file.name} loaded (it points along the aim; without an aim, straight down).`, "info");
    changed({ structure: true });
    return;
  }
  const r = editSource(lab.scene, i, f, input, resultOf(i), lab.limits);
  clearFieldMessages("error");
  if (r && r.error) { showFieldMessage(r.error.path, r.error.text); return; }
  after(r, "s");
}

function onOccluderInput(i, f, input) {
  after(editOccluder(lab.scene, i, f, input), "o");
}

function onSurfaceInput(i, f, input) {
  const r = editSurface(lab.scene, i, f, input);
  if (r && r.removed && lab.view.surface >= lab.scene.surface.length) lab.view.surface = 0;
  after(r ? { ...r, refit: true } : r, "f");
}

function wireCards(container, handler) {
  const on = (ev) => {
    const input = ev.target.closest("[data-f]");
    const card = ev.target.closest("[data-item]");
    if (!input || !card) return;
    const f = input.dataset.f;
    const onChange = input.type === "checkbox" || input.type === "file" || input.tagName === "SELECT";
    if (ev.type === "click" && f !== "remove") return;
    if (ev.type !== "click" && f === "remove") return;
    if (ev.type === "input" && onChange) return;
    if (ev.type === "change" && !onChange) return;
    void handler(Number(card.dataset.item.slice(1)), f, input);
  };
  container.addEventListener("input", on);
  container.addEventListener("change", on);
  container.addEventListener("click", on);
  container.addEventListener("focusin", (ev) => {
    const card = ev.target.closest("[data-item]");
    if (!card) return;
    const type = { s: "source", o: "occluder", f: "surface" }[card.dataset.item[0]];
    select({ type, index: Number(card.dataset.item.slice(1)) });
  });
}

function wireSettings() {
  $("units").addEventListener("change", (e) => {
    const converted = setUnits(lab.scene, e.target.value, lab.lastResults && lab.lastResults.sources);
    status(e.target.value === "photometric"
      ? "Photometric units: intensities are now candela, illuminance lux, luminance cd/m² (the numbers stay; colours are normalised to luminance 1)."
      : `Relative units (rel.).${converted.length ? ` Flux needs photometric units: ${converted.join(", ")} now ${converted.length > 1 ? "give their" : "gives its"} peak intensity instead.` : ""}`, "info");
    changed({ structure: true });
  });
  $("epsilon").addEventListener("input", (e) => {
    const v = Number(e.target.value);
    if (e.target.value.trim() === "" || !Number.isFinite(v)) return;
    lab.scene.settings = lab.scene.settings || {};
    if (v === 1e-4) delete lab.scene.settings.epsilon_m2; else lab.scene.settings.epsilon_m2 = v;
    changed();
  });
  $("exposure-num").addEventListener("input", (e) => {
    const v = Number(e.target.value);
    if (e.target.value.trim() === "" || !(v > 0)) return;
    setExposure(v);
  });
  $("add-floor").addEventListener("click", () => {
    const k = addStageFloor(lab.scene, lab.limits);
    if (k === null) { status("No room for a floor: the scene already uses all the pixels this server renders.", "error"); return; }
    const f = lab.scene.surface[k];
    status(`Added ${f.label}: ${fmt(f.size_m[0])} × ${fmt(f.size_m[1])} m, ${f.resolution[0]} × ${f.resolution[1]} px, reflectance ${f.reflectance}.`, "info");
    changed({ structure: true, refit: true });
  });
}

function setExposure(x) {
  lab.scene.settings = lab.scene.settings || {};
  if (x === 1) delete lab.scene.settings.exposure; else lab.scene.settings.exposure = x;
  const stops = Math.log2(x);
  const r = $("exposure");
  r.min = String(Math.min(Number(r.min), Math.floor(stops)));
  r.max = String(Math.max(Number(r.max), Math.ceil(stops)));
  if (document.activeElement !== r) r.value = String(stops);
  $("exposure-out").textContent = `×${fmt(x)}`;
  changed();
}

// ---------------------------------------------------------------- wall image

const wall = new WallView($("wall-canvas"), $("legend"));
wall.onNeedWhole = () => renderAgain();

function currentSurface() {
  const r = lab.lastResponse;
  return r ? r.surfaces[lab.view.surface] || r.surfaces[0] : null;
}

/** The image's largest height: less in the false-colour views, whose scale bar needs room above the verdicts. */
const wallHeight = () => (lab.wallHeight || 240) * (lab.view.mode.endsWith("illuminance") ? 0.78 : 1);

/** The options of the wall's view; `exposure` of the scene shown (or being rendered). */
function wallOptions(exposure) {
  const sa = lab.lastResults ? lab.lastResults.surfaces[lab.view.surface] : null;
  const src = lab.scene.source[lab.view.source];
  return {
    surface: lab.view.surface,
    mode: lab.view.mode,
    source: lab.view.source,
    sourceLabel: src ? src.label : "",
    exposure,
    lockScale: lab.view.lockScale,
    contours: lab.view.contours,
    units: lab.lastResponse ? lab.lastResponse.units : "",
    criteria: lab.lastResults ? lab.lastResults.criteria : null,
    clipping: sa ? sa.clipping : null,
    markSaturation: lab.view.markSaturation,
    range: lab.view.range,
    rangeMax: lab.view.rangeMax,
  };
}

/** Draw the wall; `pre`: the view the engine computed with the image (drawn as it is when it fits the options). */
function drawWall(pre = null) {
  wall.maxHeight = wallHeight();
  const surf = currentSurface();
  if (!surf) return;
  const r = lab.lastResponse;
  const pick = $("surface");
  if (pick.options.length !== r.surfaces.length || [...pick.options].some((o, k) => o.textContent !== r.surfaces[k].label)) {
    pick.innerHTML = r.surfaces.map((s, k) => `<option value="${k}">${esc(s.label)}</option>`).join("");
  }
  pick.value = String(lab.view.surface);
  $("surface-pick").hidden = r.surfaces.length < 2;
  setText($("surface-name"), surf.label);
  const needsSource = !["colour", "illuminance"].includes(lab.view.mode);
  $("view-source-pick").hidden = !needsSource;
  // each control only where it acts
  const colourView = lab.view.mode.endsWith("colour");
  const falseColour = lab.view.mode.endsWith("illuminance");
  $("exposure-wrap").hidden = !colourView;
  $("saturation-wrap").hidden = !colourView;
  $("lock-wrap").hidden = !falseColour;
  $("range-wrap").hidden = !falseColour;
  $("contours-wrap").hidden = colourView;
  const sf = (lab.scene.surface && lab.scene.surface[lab.view.surface]) || { normal: [0, 0, -1] };
  setText($("wall-seen"), seenFrom(sf));
  wall.set(surf, wallOptions(r.exposure), pre);
}

function updateReadout() {
  const el = $("readout");
  const surf = currentSurface();
  const p = lab.cursor;
  if (!surf || !p || p.row >= surf.ny || p.col >= surf.nx) {
    // (written once: not again for every image while no pixel is pointed at)
    if (!el.dataset.idle) { el.innerHTML = '<p class="muted">Point at the image (or focus it and use the arrow keys) to read the light there.</p>'; el.dataset.idle = "1"; }
    return;
  }
  const { row, col } = p;
  const i = row * surf.nx + col;
  const a = -surf.width_m / 2 + ((col + 0.5) * surf.width_m) / surf.nx;
  const b = surf.height_m / 2 - ((row + 0.5) * surf.height_m) / surf.ny;
  const w = surf.centre_m.map((c, k) => c + a * surf.u[k] + b * surf.v[k]);
  // a drag frame that is only an image (no pixel is read out while one is sent): the readout waits for the whole frame
  if (!surf.rgb) return;
  const [R, G, B] = [surf.rgb[3 * i], surf.rgb[3 * i + 1], surf.rgb[3 * i + 2]];
  const unit = lab.lastResponse.units;
  const total = lum(R, G, B);
  const rows = surf.layers.map((l) => {
    const u = l.unoccluded[i], v = l.visibility[i];
    const e = u * v;
    const light = e * lum(...l.colour);
    const reach = u <= 0 ? "sends nothing here" : v >= 0.98 ? "reaches (fully)" : v <= 0.02 ? "blocked (umbra)" : v < 0.5 ? "mostly blocked (penumbra)" : "partly (penumbra)";
    return `<tr><td>${esc(l.label)}</td><td>${reach}</td><td>${u > 0 ? (v * 100).toFixed(0) + " %" : "–"}</td>
      <td>${fmt(e * lum(...l.colour))}</td><td>${total > 0 ? ((light / total) * 100).toFixed(1) + " %" : "–"}</td></tr>`;
  });
  const off = lab.scene.source.filter((s) => s.enabled === false).map((s) => s.label);
  const sa = lab.lastResults ? lab.lastResults.surfaces[lab.view.surface] : null;
  const E = lum(R, G, B);
  const exp = lab.lastResponse.exposure;
  const saturated = [R, G, B].some((x) => x * exp > 0 && (x * exp) / (1 + x * exp) >= 0.98);
  const lumLine = sa ? ` · luminance L = ρE/π = ${fmt((sa.reflectance * E) / Math.PI)} ${sa.luminance_unit} (ρ ${fmt(sa.reflectance)})` : "";
  delete el.dataset.idle;
  el.innerHTML = `<p><b>At x ${w[0].toFixed(2)} m, y ${w[1].toFixed(2)} m, z ${w[2].toFixed(2)} m</b> <span class="muted">(pixel row ${row}, column ${col})</span></p>
    <p>RGB irradiance: R ${fmt(R)}, G ${fmt(G)}, B ${fmt(B)} ${unit} · illuminance E ${fmt(E)} ${unit}${lumLine}</p>
    ${saturated ? '<p class="warn small">⚠ The display is saturated here (a channel ≥ 0.98 after tonemapping): lower the exposure to see differences.</p>' : ""}
    <div class="table-wrap"><table><thead><tr><th>Light</th><th>Line of sight</th><th>Visible</th><th>E (${unit})</th><th>Share of light</th></tr></thead>
    <tbody>${rows.join("")}</tbody></table></div>
    ${off.length ? `<p class="muted small">Off: ${off.map(esc).join(", ")}.</p>` : ""}
    <p class="muted small">Share = the light's illuminance E here over the total E (luminance-weighted, like E).</p>`;
}

function setCursor(p) {
  lab.cursor = p;
  wall.setCursor(p);
  updateReadout();
}

function wireWall() {
  const cv = $("wall-canvas");
  cv.addEventListener("pointermove", (ev) => { const p = wall.pixelAt(ev.clientX, ev.clientY); if (p) setCursor(p); });
  cv.addEventListener("keydown", (ev) => {
    const surf = currentSurface();
    if (!surf) return;
    const d = { ArrowLeft: [0, -1], ArrowRight: [0, 1], ArrowUp: [-1, 0], ArrowDown: [1, 0] }[ev.key];
    if (!d) return;
    ev.preventDefault();
    const step = ev.shiftKey ? 10 : 1;
    const p = lab.cursor || { row: Math.floor(surf.ny / 2), col: Math.floor(surf.nx / 2) };
    setCursor({ row: Math.min(surf.ny - 1, Math.max(0, p.row + d[0] * step)), col: Math.min(surf.nx - 1, Math.max(0, p.col + d[1] * step)) });
  });
  cv.addEventListener("focus", () => { if (!lab.cursor && currentSurface()) { const s = currentSurface(); setCursor({ row: Math.floor(s.ny / 2), col: Math.floor(s.nx / 2) }); } });
  $("view-mode").addEventListener("change", (e) => { lab.view.mode = e.target.value; drawWall(); });
  $("view-source").addEventListener("change", (e) => { lab.view.source = Number(e.target.value); drawWall(); });
  $("surface").addEventListener("change", (e) => { lab.view.surface = Number(e.target.value); setCursor(null); drawWall(); drawAnalysis(); drawStage(); });
  $("lock-scale").addEventListener("change", (e) => { lab.view.lockScale = e.target.checked; drawWall(); });
  $("range-mode").addEventListener("change", (e) => {
    lab.view.range = e.target.value;
    $("range-max").hidden = e.target.value !== "manual";
    if (e.target.value === "manual" && !(lab.view.rangeMax > 0)) {
      const s = lab.lastResults && lab.lastResults.surfaces[lab.view.surface];
      lab.view.rangeMax = s ? Number(s.illuminance.avg.toPrecision(2)) : 1;
      $("range-max").value = String(lab.view.rangeMax);
    }
    drawWall();
  });
  $("range-max").addEventListener("input", (e) => { const v = Number(e.target.value); if (v > 0) { lab.view.rangeMax = v; drawWall(); } });
  $("contours").addEventListener("change", (e) => { lab.view.contours = e.target.checked; drawWall(); });
  $("mark-saturation").addEventListener("change", (e) => { lab.view.markSaturation = e.target.checked; drawWall(); });
  $("exposure").addEventListener("input", (e) => {
    const x = Number((2 ** Number(e.target.value)).toFixed(4));
    lab.scene.settings = lab.scene.settings || {};
    if (x === 1) delete lab.scene.settings.exposure; else lab.scene.settings.exposure = x;
    $("exposure-out").textContent = `×${fmt(x)}`;
    changed();
  });
}

// ---------------------------------------------------------------- analysis


const m2 = (x) => (x == null ? "–" : `${fmt(x)} m²`);
const m = (x) => (x == null ? "–" : `${fmt(x)} m`);
const ratio = (x) => (x == null ? "unbounded" : fmt(x));

// The analysis panel is a large piece of DOM: while a drag streams renders,
// rebuild it at most every 150 ms (the last state is always shown).
let analysisTimer = null;
let analysisAt = 0;
function scheduleAnalysis() {
  const wait = 150 - (performance.now() - analysisAt);
  if (wait <= 0) { clearTimeout(analysisTimer); analysisTimer = null; drawAnalysis(); return; }
  if (!analysisTimer) analysisTimer = setTimeout(() => { analysisTimer = null; drawAnalysis(); }, wait);
}

function drawAnalysis() {
  analysisAt = performance.now();
  const r = lab.lastResults;
  if (!r) return;
  const unit = r.conventions.units;
  $("verdicts").innerHTML =

    verdictHtml(`physical criteria${r.surfaces.length > 1 ? ", all surfaces" : ""}`, r.verdict.physical, physicalReasons(r), `${HELP.m1} ${HELP.physical}`) +
    verdictHtml("note-v0.1 (rules as written)", r.verdict["note-v0.1"], noteReasons(r), `${HELP.m1} ${HELP.note}`);
  const s = r.surfaces[lab.view.surface] || r.surfaces[0];
  if (!s) return;
  const st = s.illuminance;
  // the analysis names the emitter (point, soft, panel); a spot or an IES profile is a point emitter with a distribution
  const typeOf = (x) => {
    const d = (r.sources[x.source_index] || {}).distribution || "";
    return d.startsWith("spot") ? "spot" : d.startsWith("IES") ? "IES profile" : x.type;
  };
  const srcRows = s.sources.map((x) => {
    const pw = x.penumbra_width;
    return `<tr><td>${esc(srcLabel(r, x.source_index))}</td><td>${esc(typeOf(x))}</td><td>${(x.share_of_light * 100).toFixed(1)} %</td>
      <td>${x.shadow_region_count}</td><td>${m2(x.shadow_area_m2)}</td><td>${m2(x.umbra_area_m2)}</td><td>${m2(x.penumbra_area_m2)}</td>
      <td>${pw ? `${m(pw.measured_mean_m)} <span class="muted">(similar triangles ${fmt(pw.predicted_band_m[0], 2)}–${fmt(pw.predicted_band_m[1], 2)})</span>` : x.type === "point" ? "none" : "–"}</td>
      <td>${x.shadow_regions.map((g) => `x ${fmt(g.centroid_xyz_m[0], 2)}, y ${fmt(g.centroid_xyz_m[1], 2)}`).join("; ") || "–"}</td></tr>`;
  });
  const mix = s.colour_mixing;
  const zones = mix.zones.slice(0, 6).map((z) => `<li><span class="swatch" data-bg="${esc(z.mean_colour)}"></span>${z.source_indices.length ? srcLabels(r, z.source_indices).map(esc).join(" + ") : "no light"}: ${m2(z.area_m2)} (${esc(z.hue_name)}${z.colour_range ? `; from <span class="swatch" data-bg="${esc(z.colour_range[0])}"></span>${esc(z.colour_range_names[0])} to <span class="swatch" data-bg="${esc(z.colour_range[1])}"></span>${esc(z.colour_range_names[1])}` : ""})</li>`);
  const c = s.contrast;
  const n = s.note_v0_1;
  const geo = s.geometry.map((g) => `<li>${esc(geometryText(r, s, g))}</li>`);
  const surfRows = r.surfaces.map((x, k) => {
    const e = x.illuminance, l = x.luminance, cl = x.clipping;
    return `<tr class="${k === lab.view.surface ? "current" : ""}"><td>${esc(x.surface)}</td><td>${x.resolution[0]} × ${x.resolution[1]}</td><td>${fmt(x.reflectance)}</td>
      <td>${fmt(e.min)}</td><td>${fmt(e.avg)}</td><td>${fmt(e.max)}</td><td>${ratio(e.uniformity_u0)}</td><td>${fmt(l.avg)}</td><td>${fmt(l.max)}</td>
      <td>${cl.flagged ? `<span class="warn">⚠ ${(cl.saturated_fraction * 100).toFixed(1)} % saturated</span>` : "ok"}</td></tr>`;
  });
  const lu = s.luminance_unit;
  const lightRows = r.sources.map((x, k) => `<tr><td><span class="swatch" data-bg="${hexOf(x.colour_linear_rgb)}"></span>${esc(x.label)}${x.enabled ? "" : " (off)"}</td>
    <td>${esc(x.distribution)}</td><td>${fmt(x.intensity, 4)} ${esc(x.intensity_unit)}</td><td class="wrap">${esc(x.colour)}</td></tr>`);
  $("analysis").innerHTML = `
    <h3>Surfaces</h3>
    <div class="table-wrap"><table id="surface-table"><thead><tr><th>Surface</th><th>Pixels</th><th>ρ</th><th>E min</th><th>E avg</th><th>E max (${esc(unit)})</th><th>U0 ${helpMark(HELP.u0)}</th>
      <th>L avg</th><th>L max (${esc(lu)})</th><th>Display</th></tr></thead><tbody>${surfRows.join("")}</tbody></table></div>
    <p class="muted small">E: illuminance; U0 = Emin/Eavg; L = ρE/π: luminance of the diffuse surface. “Display”: whether the tonemapped image saturates (a channel ≥ 0.98).</p>
    <h3>Lights</h3>
    <div class="table-wrap"><table id="light-table"><thead><tr><th>Light</th><th>Distribution</th><th>Peak I₀</th><th>Colour</th></tr></thead><tbody>${lightRows.join("")}</tbody></table></div>
    <h3>Illuminance on “${esc(s.surface)}” (${s.resolution[0]} × ${s.resolution[1]} px)</h3>
    <dl><dt>E min / avg / max</dt><dd>${fmt(st.min)} / ${fmt(st.avg)} / ${fmt(st.max)} ${unit}</dd>
      <dt>Uniformity U0 = Emin/Eavg</dt><dd>${ratio(st.uniformity_u0)}</dd>
      <dt>Luminance L min / avg / max</dt><dd>${fmt(s.luminance.min)} / ${fmt(s.luminance.avg)} / ${fmt(s.luminance.max)} ${esc(lu)} (ρ = ${fmt(s.reflectance)})</dd></dl>
    ${(s.task_areas || []).length ? `<h4>Task areas</h4><ul class="small" id="task-areas">${s.task_areas.map((t) => `<li>${esc(t.label)} (${fmt(t.size_m[0], 2)} × ${fmt(t.size_m[1], 2)} m): E min / avg / max ${fmt(t.illuminance.min)} / ${fmt(t.illuminance.avg)} / ${fmt(t.illuminance.max)} ${unit}, U0 ${ratio(t.illuminance.uniformity_u0)}${t.surrounding ? `; surrounding ${fmt(t.surrounding.width_m, 2)} m: E avg ${fmt(t.surrounding.illuminance.avg)} ${unit}, U0 ${ratio(t.surrounding.illuminance.uniformity_u0)}` : ""}</li>`).join("")}</ul>` : ""}
    <h3>Shadows and penumbra (physical)</h3>
    <p class="small">${s.shadows.shadow_count} shadow region(s), cast by ${srcLabels(r, s.shadows.source_indices_casting_shadows).map(esc).join(", ") || "no light"}; union ${m2(s.shadows.union_area_m2)}, unlit ${m2(s.shadows.unlit_area_m2)}.</p>
    <div class="table-wrap"><table id="shadow-table"><thead><tr><th>Light</th><th>Type</th><th>Share</th><th>Regions</th><th>Shadow</th><th>Umbra</th><th>Penumbra</th><th>Penumbra width ${helpMark(HELP.penumbra)}</th><th>Shadow centre (m)</th></tr></thead>
    <tbody>${srcRows.join("")}</tbody></table></div>
    ${geo.length ? `<ul class="small">${geo.join("")}</ul>` : ""}
    <h3>Colour mixing</h3>
    <p class="small">${mix.detected ? "Detected" : "Not detected"}: lights of different colours meet on ${m2(mix.mixing_area_m2)}.</p>
    <ul class="small">${zones.join("")}</ul>
    <h3>Contrast</h3>
    <dl class="small"><dt>Emax / Emin</dt><dd>${ratio(c.max_over_min)}</dd><dt>lit / shadow (means)</dt><dd>${ratio(c.lit_over_shadow)}</dd>
      <dt>tonemapped max / min</dt><dd>${ratio(c.tonemapped_max_over_min)}</dd><dt>Michelson (tonemapped)</dt><dd>${ratio(c.michelson_tonemapped)}</dd></dl>
    ${s.clipping.flagged ? `<p class="warn small">⚠ The display hides information: ${(s.clipping.saturated_fraction * 100).toFixed(1)} % saturated, ${(s.clipping.png_clipped_fraction * 100).toFixed(1)} % clipped in the PNG.</p>` : ""}
    <h3>note-v0.1 measures</h3>
    <dl class="small"><dt>shadow regions (≥ ${r.criteria.note_min_region_pixels} px)</dt><dd>${n.shadow_count}</dd>
      <dt>gradient-band fraction</dt><dd>${(n.gradient_band_fraction * 100).toFixed(1)} % (penumbra ${n.penumbra_detected ? "detected" : "not detected"})</dd>
      <dt>pixels with all channels ≥ ${r.criteria.note_mixing_channel_min}</dt><dd>${n.mixing_pixels} (mixing ${n.mixing_detected ? "detected" : "not detected"})</dd></dl>`;
  // colours from data (inline style attributes are not allowed by the page's CSP)
  $("analysis").querySelectorAll("[data-bg]").forEach((e) => { e.style.background = e.dataset.bg; });
}

// ---------------------------------------------------------------- import / export

function download(name, blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 2000);
}
const baseName = () => (lab.scene.name || "scene").replace(/[^A-Za-z0-9._-]+/g, "_");

async function importText(text, filename = "") {
  if (!(await confirmReplace(`Open ${filename || "the file"}`))) return;
  try {
    const format = /\.json$/i.test(filename) ? "json" : /\.toml$/i.test(filename) ? "toml" : null;
    const j = await lab.engine.importText(text, format);
    setScene(j.scene, { label: `open ${filename || "a file"}` });
    const missing = j.missing_files || [];
    if (missing.length) {
      const list = missing.map((m) => `${lab.scene.source[Number(/\d+/.exec(m.field))]?.label ?? m.field}: ${m.path}`).join("; ");
      status(`Opened ${filename || "the scene"} (${j.format.toUpperCase()}). It refers to IES files the Lab cannot read (${list}): load each with “Load .ies…” on its light's card.`, "error");
    } else {
      status(`Opened ${filename || "the scene"} (${j.format.toUpperCase()}).`, "info");
    }
  } catch (e) {
    status(`Could not open ${filename || "the file"}: ${e.message}`, "error");
  }
}

function wireImportExport() {
  $("import-file").addEventListener("change", async (e) => {
    const f = e.target.files[0];
    if (f) await importText(await f.text(), f.name);
    e.target.value = "";
  });
  let depth = 0;
  const overlay = $("drop-overlay");
  const hasFiles = (e) => e.dataTransfer && [...e.dataTransfer.types].includes("Files");
  window.addEventListener("dragenter", (e) => { if (hasFiles(e)) { depth++; overlay.hidden = false; e.preventDefault(); } });
  window.addEventListener("dragover", (e) => { if (hasFiles(e)) e.preventDefault(); });
  window.addEventListener("dragleave", () => { depth = Math.max(0, depth - 1); if (!depth) overlay.hidden = true; });
  window.addEventListener("drop", async (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    depth = 0;
    overlay.hidden = true;
    const f = e.dataTransfer.files[0];
    if (f) await importText(await f.text(), f.name);
  });
  $("export-json").addEventListener("click", () => download(`${baseName()}.json`, new Blob([JSON.stringify(lab.scene, null, 2) + "\n"], { type: "application/json" })));
  $("export-toml").addEventListener("click", async () => {
    try { download(`${baseName()}.toml`, new Blob([await lab.engine.toml(JSON.stringify(lab.scene))], { type: "application/toml" })); }
    catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("export-png").addEventListener("click", async () => {
    try { download(`${baseName()}-${currentSurface()?.label || "surface"}.png`, await lab.engine.png(JSON.stringify(lab.scene), lab.view.surface)); }
    catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("export-results").addEventListener("click", async () => {
    try {
      const results = await lab.engine.results(JSON.stringify(lab.scene));
      download(`${baseName()}-results.json`, new Blob([JSON.stringify(results, null, 2) + "\n"], { type: "application/json" }));
    } catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("copy-link").addEventListener("click", async () => {
    history.replaceState(null, "", "#scene=" + toBase64Url(JSON.stringify(lab.scene)));
    // the scene is in the link itself; the page it opens is this one, so the link works where this file or server is reachable
    const where = location.protocol === "file:" ? " wherever this file is at the same path (share the file with it)" : location.hostname === "127.0.0.1" || location.hostname === "localhost" ? " on this computer (its server is local)" : "";
    try { await navigator.clipboard.writeText(location.href); status(`Link copied: it reproduces this scene${where}.`, "info"); }
    catch { status(`Copy this link: ${location.href}`, "info"); }
  });
}

// ---------------------------------------------------------------- boot

/** Tooltips from the help texts on the controls they explain. */
function helpTitles() {
  const put = (sel, text) => document.querySelectorAll(sel).forEach((e) => { if (!e.title) e.title = text; });
  put('label[for="epsilon"]', HELP.epsilon);
  put('[data-f="subsources"], label[for$="-sub"]', HELP.subsources);
  put("#view-mode", HELP.reinhard);
  put("#exposure-wrap", HELP.exposure);
  put("#lock-wrap", HELP.lock);
  put("#range-wrap", HELP.range);
}

function wireHeader() {
  // choosing a preset opens it (after asking, when there are edits; undo brings them back)
  $("preset").addEventListener("change", async () => {
    const p = lab.presets.find((x) => x.name === $("preset").value);
    if (!p) return;
    if (!(await confirmReplace(`Open the preset ${p.name}`))) { $("preset").value = lab.scene.name || ""; return; }
    setScene(atLabResolution(p.scene), { label: `open ${p.name}` });
    status(`Opened preset ${p.name}: ${p.summary}.`, "info");
  });
  $("reset").addEventListener("click", async () => {
    if (!lab.baseScene) return;
    if (!(await confirmReplace("Reset to the scene last loaded"))) return;
    setScene(lab.baseScene, { label: "reset" });
    status("Reset to the scene last loaded (Undo brings your edits back).", "info");
  });
  $("undo").addEventListener("click", () => stepHistory(-1));
  $("redo").addEventListener("click", () => stepHistory(1));
  window.addEventListener("keydown", (ev) => {
    if (!(ev.ctrlKey || ev.metaKey) || ev.altKey) return;
    const k = ev.key.toLowerCase();
    // the scene's undo, also from a field (typing is committed as a step after a pause)
    if (k === "z" && !ev.shiftKey) { ev.preventDefault(); stepHistory(-1); }
    else if ((k === "z" && ev.shiftKey) || k === "y") { ev.preventDefault(); stepHistory(1); }
  });
  $("help-button").addEventListener("click", () => {
    const names = { m1: "M1", physical: "physical criteria", note: "note-v0.1", u0: "U0", epsilon: "ε", subsources: "sub-sources", beam: "beams and IES", penumbra: "penumbra", reinhard: "Reinhard", exposure: "exposure", lock: "lock scale", range: "scale top" };
    $("help-list").innerHTML = Object.entries(names).map(([k, n]) => `<dt>${esc(n)}</dt><dd>${esc(HELP[k])}</dd>`).join("");
    $("help").showModal();
  });
  document.querySelectorAll("[data-zoom]").forEach((b) => b.addEventListener("click", () => {
    const v = lab.views[b.dataset.zoom];
    if (b.dataset.by === "fit") v.fitNow(); else v.zoomBy(Number(b.dataset.by));
  }));
  $("snap").addEventListener("change", (e) => { lab.snap = e.target.checked; });
  $("item-list").addEventListener("click", (ev) => {
    const b = ev.target.closest("[data-select]");
    if (!b) return;
    const k = b.dataset.select;
    select({ type: { s: "source", o: "occluder", f: "surface" }[k[0]], index: Number(k.slice(1)) });
  });
  const sizeRow = () => {
    const top = document.querySelector(".layout").getBoundingClientRect().top + window.scrollY;
    const row = Math.max(420, window.innerHeight - top - 10);
    document.querySelector(".layout").style.setProperty("--row", `${row}px`);
    // the image leaves room for the verdicts below it, in the same screen
    lab.wallHeight = Math.max(140, row * 0.33);
    const h = wallHeight();
    if (wall.maxHeight !== h) { wall.maxHeight = h; wall.draw(); }
  };
  sizeRow();
  new ResizeObserver(sizeRow).observe(document.querySelector(".bar"));
  window.addEventListener("resize", sizeRow);
  $("large-text").addEventListener("change", (e) => {
    document.documentElement.classList.toggle("large", e.target.checked);
    plan.measure(); side.measure();
    drawStage();
    drawWall();
  });
  $("add-source").addEventListener("click", () => {
    const taken = lab.scene.source.map((s) => s.label);
    // a useful brightness in either unit system: 5 rel., or 500 cd
    const intensity = intensityUnit(lab.scene) === "cd" ? 500 : 5;
    lab.scene.source.push({ label: uniqueLabel("light", taken), type: "point", position_m: [0, 3, 1], intensity, colour: "white" });
    lab.selected = { type: "source", index: lab.scene.source.length - 1 };
    changed({ structure: true });
  });
  for (const kind of ["person", "box", "cylinder", "sphere"]) {
    $(`add-${kind}`).addEventListener("click", () => {
      lab.scene.occluder.push(newOccluder(lab.scene, kind));
      lab.selected = { type: "occluder", index: lab.scene.occluder.length - 1 };
      changed({ structure: true });
    });
  }
  // Back and Forward: the entry's scene opens as an undoable step (nothing is lost: Forward, or Undo, brings the other back)
  const fromHistory = () => {
    if (location.hash === lastHash) return;
    try {
      const s = sceneFromHash();
      if (s && JSON.stringify(s) !== JSON.stringify(lab.scene)) {
        hist.flush(lab.scene);
        const was = hist.edited(lab.scene);
        lastHash = location.hash;
        setScene(s, { label: "go back", push: false });
        if (was) status("Opened the scene of this page in your browser history; Undo (Ctrl+Z) or Forward brings back the one you were editing.", "info");
      }
    } catch (e) { status(`The link does not hold a scene: ${e.message}`, "error"); }
  };
  window.addEventListener("popstate", fromHistory);
  window.addEventListener("hashchange", fromHistory);
  window.addEventListener("resize", () => wall.draw());
}

async function boot() {
  wireHeader();
  wireWall();
  wireImportExport();
  wireCards($("sources"), onSourceInput);
  wireCards($("occluders"), onOccluderInput);
  wireCards($("surfaces"), onSurfaceInput);
  wireSettings();
  try {
    lab.engine = await Engine.start();
    // a worker that comes free (a render or another operation answered) takes the newest scene
    lab.engine.onIdle = requestRender;
    new ExperimentPanel({ lab, download, baseName, status }).draw();
    const meta = await lab.engine.meta();
    const { presets, gels, colours } = meta;
    // the served Lab's limits (its API's) or, offline, the engine's: the same numbers
    lab.limits = lab.engine.offline ? meta.limits : (await api("/api/info")).limits;
    lookups.gels = gels;
    lookups.colours = colours.named;
    lookups.cctRange = colours.cct_k_range;
    lab.presets = presets;
    $("preset").innerHTML = presets.map((p) => `<option value="${esc(p.name)}">${esc(p.name)} — ${esc(p.summary)}</option>`).join("");
    let scene = null;
    try { scene = sceneFromHash(); } catch (e) { status(`The link does not hold a readable scene (${e.message}); opening the server's scene.`, "error"); }
    if (!scene) scene = atLabResolution(lab.engine.offline ? window.SCAENA_OFFLINE.initial : await api("/api/initial"));
    if (scene.name && presets.some((p) => p.name === scene.name)) $("preset").value = scene.name;
    // a reload, Back or Forward to this page: its undo history comes back with it
    const restored = hist.restore(scene);
    const saved = hist.savedJson;
    setScene(scene, { push: false, label: "open" });
    if (restored && saved) { hist.savedJson = saved; hist.save(); syncEdited(); }
    wireExports({ lab, status, download, baseName, hist, wall });
    attachAudience({ lab, changed }); // the audience panel and the time slider (audience.js)
    await lab.whenIdle();
    lab.ready = true;
  } catch (e) {
    lab.bootError = String((e && e.stack) || e);
    console.error(e);
    status(`Could not start: ${e.message}`, "error");
  }
}

void boot();
