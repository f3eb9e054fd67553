// SCAENA Lab: the page's state, the render loop and the controls.
//
// The scene lives in `lab.scene` as a scene file (the JSON of the SceneFile
// schema, exactly what the command line reads), and in the URL hash. Every
// change bumps `lab.version`; at most one render request is in flight, and
// when it returns the latest scene is sent next, so intermediate states
// during a drag are skipped, never queued.

import { StageView, moveOccluder, round, esc } from "./stage.js";
import { WallView, lum, fmt } from "./wall.js";
import { setAimHandle } from "./scene.js";
import {
  lookups, sourceCard, syncSourceCard, syncSourceResult, editSource, setIesProfile, hexOf, guessColour,
  occluderCard, syncOccluderCard, editOccluder, newOccluder, surfaceCard, syncSurfaceCard, editSurface,
  addStageFloor, hasFloor, setUnits, intensityUnit,
} from "./cards.js";

const $ = (id) => document.getElementById(id);

/** The page's state; tests and curious people can read it in the console. */
const lab = {
  scene: null,
  baseScene: null,
  version: 0,
  renderedVersion: -1,
  errorVersion: -1,
  inFlight: false,
  lastResults: null,
  lastResponse: null,
  lastError: null,
  presets: [],
  limits: null,
  selected: null,
  view: { mode: "colour", source: 0, surface: 0, lockScale: false, contours: true, markSaturation: true },
  cursor: null,
  stats: { requests: 0, updates: 0, errors: 0, lastRoundTripMs: 0, lastServerMs: 0, lastApplyMs: 0, updateTimes: [], timings: [] },
  ready: false,
};
window.scaenaLab = lab;
// Script errors, for the tests (and for curious people in the console).
lab.jsErrors = [];
window.addEventListener("error", (e) => lab.jsErrors.push(String(e.message)));
window.addEventListener("unhandledrejection", (e) => lab.jsErrors.push(String(e.reason && e.reason.message ? e.reason.message : e.reason)));

/** Resolves when the latest scene has been rendered (or refused). */
lab.whenIdle = function whenIdle(timeoutMs = 20000) {
  const t0 = performance.now();
  return new Promise((resolve) => {
    const check = () => {
      const done = !lab.inFlight && !analysisTimer && (lab.renderedVersion === lab.version || lab.errorVersion === lab.version);
      if (done || performance.now() - t0 > timeoutMs) resolve(done);
      else setTimeout(check, 15);
    };
    check();
  });
};

const clone = (x) => JSON.parse(JSON.stringify(x));

// ---------------------------------------------------------------- status

function status(text, kind = "info") {
  const s = $("status");
  s.textContent = text || "";
  s.className = "status" + (text ? ` ${kind}` : "");
}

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
function scheduleHash() {
  clearTimeout(hashTimer);
  hashTimer = setTimeout(() => {
    lastHash = "#scene=" + toBase64Url(JSON.stringify(lab.scene));
    history.replaceState(null, "", lastHash);
  }, 250);
}
function sceneFromHash() {
  const h = location.hash;
  if (!h.startsWith("#scene=")) return null;
  return JSON.parse(fromBase64Url(h.slice(7)));
}

// ---------------------------------------------------------------- API

async function api(path, options = {}) {
  const r = await fetch(path, options);
  const type = r.headers.get("content-type") || "";
  const body = type.includes("json") ? await r.json() : type.startsWith("image/") ? await r.blob() : await r.text();
  if (!r.ok) {
    const e = new Error(body && body.error ? body.error : `HTTP ${r.status}`);
    e.body = body;
    e.status = r.status;
    throw e;
  }
  return body;
}
const post = (path, body) => api(path, { method: "POST", headers: { "Content-Type": "application/json" }, body });

function f32(b64) {
  let bytes;
  if (typeof Uint8Array.fromBase64 === "function") bytes = Uint8Array.fromBase64(b64);
  else {
    const bin = atob(b64);
    bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  }
  return new Float32Array(bytes.buffer, bytes.byteOffset, bytes.byteLength / 4);
}

/**
 * The answer of `/api/render?floats=1`, with Float32Arrays. `block` is the
 * float block of a binary answer (then the *_f32 fields are offsets into
 * it); without it they are base64 strings.
 */
function decode(resp, block = null) {
  const arr = (ref, n) => (block ? block.subarray(ref, ref + n) : f32(ref));
  return {
    ...resp,
    surfaces: resp.surfaces.map((s) => {
      const n = s.nx * s.ny;
      return {
        ...s,
        rgb: arr(s.rgb_f32, 3 * n),
        layers: (s.layers || []).map((l) => ({ source: l.source, label: l.label, colour: l.colour_linear_rgb, unoccluded: arr(l.unoccluded_f32, n), visibility: arr(l.visibility_f32, n) })),
      };
    }),
  };
}

/** Split a binary render answer: u32 LE header length, JSON header, padding, float32 LE block. */
function splitBinary(buf) {
  const n = new DataView(buf).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const start = Math.ceil((4 + n) / 4) * 4;
  return { header, block: new Float32Array(buf, start, (buf.byteLength - start) / 4) };
}

// ---------------------------------------------------------------- render loop

function requestRender() {
  if (lab.inFlight) return; // the response handler sends the latest scene
  void sendRender();
}

async function sendRender() {
  lab.inFlight = true;
  const v = lab.version;
  const body = JSON.stringify(lab.scene);
  lab.stats.requests++;
  const t0 = performance.now();
  let retryLater = false;
  try {
    const r = await fetch("/api/render?floats=1&png=0&format=binary", { method: "POST", headers: { "Content-Type": "application/json" }, body });
    const th = performance.now();
    let j, block = null;
    if (r.ok) ({ header: j, block } = splitBinary(await r.arrayBuffer()));
    else j = await r.json();
    lab.stats.lastHeadersMs = th - t0;
    lab.stats.lastBodyMs = performance.now() - th;
    // Send the latest scene before drawing this answer, so that the server
    // renders while the page draws (still one request in flight).
    lab.inFlight = false;
    if (lab.version !== v) requestRender();
    if (!r.ok) {
      lab.errorVersion = v;
      lab.lastError = j;
      lab.stats.errors++;
      showSceneError(j, r.status);
    } else if (v > lab.renderedVersion) {
      const t1 = performance.now();
      lab.stats.lastRoundTripMs = t1 - t0;
      applyRender(decode(j, block), v, body);
      lab.stats.lastApplyMs = performance.now() - t1;
      lab.stats.timings.push([t1 - t0, j.timing.total_ms, lab.stats.lastApplyMs, lab.stats.lastHeadersMs, lab.stats.lastBodyMs]);
      if (lab.stats.timings.length > 500) lab.stats.timings.splice(0, 250);
    }
  } catch (e) {
    lab.errorVersion = v;
    lab.stats.errors++;
    status(`The Lab server does not answer (${e.message}). Is “scaena serve” still running?`, "error");
    retryLater = true;
  } finally {
    if (retryLater) {
      lab.inFlight = false;
      if (lab.version !== v) setTimeout(requestRender, 1000);
    }
  }
}

function showSceneError(j, code) {
  document.querySelectorAll(".card.invalid").forEach((c) => c.classList.remove("invalid"));
  const f = j.location && j.location.field;
  const m = f && /^(source|occluder|surface)\[(\d+)\]/.exec(f);
  if (m) {
    const card = document.querySelector(`[data-item="${{ source: "s", occluder: "o", surface: "f" }[m[1]]}${m[2]}"]`);
    if (card) card.classList.add("invalid");
  } else if (f && f.startsWith("settings")) {
    $("settings-card").classList.add("invalid");
  }
  const what = code === 413 ? "Too large for the Lab" : code === 503 ? "Server busy" : "Not a valid scene";
  const ies = f && /^source\[(\d+)\]\.ies$/.exec(f);
  const src = ies && lab.scene.source[Number(ies[1])];
  if (src && src.ies != null && src.ies_data == null) {
    // a scene file that refers to an IES profile by path: the server reads no files
    status(`${src.label || `source ${Number(ies[1]) + 1}`}: the IES file “${src.ies}” is not available to the Lab; load it with “Load .ies…” on the light's card.`, "error");
  } else {
    status(`${what}: ${j.error}. The image shows the last valid scene.`, "error");
  }
  $("wall-canvas").style.opacity = "0.55";
}

function applyRender(resp, v, body) {
  lab.lastResponse = resp;
  lab.lastResults = resp.results;
  lab.renderedScene = JSON.parse(body);
  lab.renderedVersion = v;
  lab.lastError = null;
  lab.stats.updates++;
  lab.stats.updateTimes.push(performance.now());
  if (lab.stats.updateTimes.length > 2000) lab.stats.updateTimes.splice(0, 1000);
  lab.stats.lastServerMs = resp.timing.total_ms;
  if ($("status").classList.contains("error")) status("");
  document.querySelectorAll(".card.invalid").forEach((c) => c.classList.remove("invalid"));
  $("wall-canvas").style.opacity = "1";
  if (lab.view.surface >= resp.surfaces.length) lab.view.surface = 0;
  drawWall();
  scheduleAnalysis();
  updateReadout();
  syncResults();
  $("timing").textContent = `Rendered in ${resp.timing.total_ms.toFixed(0)} ms on the server (render ${resp.timing.render_ms.toFixed(0)} ms, analysis ${resp.timing.analysis_ms.toFixed(0)} ms); round trip ${lab.stats.lastRoundTripMs.toFixed(0)} ms.`;
  document.dispatchEvent(new CustomEvent("scaena:rendered", { detail: { version: v } }));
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
  };
  if (now) { if (frame) cancelAnimationFrame(frame); run(); return; }
  if (!frame) frame = requestAnimationFrame(run);
}

/** The scene changed: redraw what the page draws itself, ask for a render. */
function changed({ structure = false, refit = false } = {}) {
  lab.version++;
  if (structure) buildCards();
  if (refit) { plan.fit(lab.scene, true); side.fit(lab.scene, true); }
  scheduleFrame(structure);
  scheduleHash();
  $("scene-name").textContent = lab.scene.name ? `— ${lab.scene.name}` : "";
  requestRender();
}

function setScene(scene, { asBase = true } = {}) {
  lab.scene = clone(scene);
  lab.scene.source = lab.scene.source || [];
  lab.scene.occluder = lab.scene.occluder || [];
  if (asBase) lab.baseScene = clone(scene);
  lab.selected = null;
  lab.view.source = 0;
  lab.view.surface = 0;
  if (lab.presets.some((p) => p.name === lab.scene.name)) $("preset").value = lab.scene.name;
  const stops = Math.log2(lab.scene.settings?.exposure ?? 1);
  $("exposure").min = String(Math.min(-4, Math.floor(stops) - 4));
  $("exposure").max = String(Math.max(4, Math.ceil(stops) + 4));
  $("exposure").value = String(stops);
  $("exposure-out").textContent = `×${fmt(lab.scene.settings?.exposure ?? 1)}`;
  changed({ structure: true, refit: true });
}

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
  if (r && r.sources[i] && lab.renderedScene && colourKey(lab.renderedScene, i) === colourKey(lab.scene, i)) return r.sources[i].colour_linear_rgb;
  return guessColour(lab.scene.source[i]);
}

/** The results entry of light i, when the last render had this light (same label). */
function resultOf(i) {
  const r = lab.lastResults;
  const s = lab.scene.source[i];
  if (!r || !s || !r.sources[i] || !lab.renderedScene) return null;
  const was = lab.renderedScene.source[i];
  return was && was.label === s.label ? r.sources[i] : null;
}

// ---------------------------------------------------------------- stage views

const stageHooks = (view) => ({
  scene: () => lab.scene,
  colourOf: (i) => hexOf(colourOf(i)),
  selected: () => lab.selected,
  select: (item) => select(item),
  move: (item, p, done) => moveItem(item, p, done, view),
});
const plan = new StageView($("plan"), "plan", stageHooks("plan"));
const side = new StageView($("side"), "side", stageHooks("side"));
lab.views = { plan, side };

/** The colours the stage views show (to redraw them when a render resolves a colour differently). */
const colourSignature = () => lab.scene.source.map((_, i) => hexOf(colourOf(i))).join();

function drawStage() {
  lab.colourSignature = colourSignature();
  plan.draw(lab.scene, lab.view.surface);
  side.draw(lab.scene, lab.view.surface);
}

function moveItem(item, p, done) {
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
  if (!same) drawStage();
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
    : '<p class="muted">No surfaces given: the scene receives on the note\'s wall (6 × 3 m at z = 5 m).</p>';
  const vs = $("view-source");
  vs.innerHTML = lab.scene.source.map((s, i) => `<option value="${i}">${esc(s.label || `source ${i + 1}`)}</option>`).join("");
  if (lab.view.source >= lab.scene.source.length) lab.view.source = 0;
  vs.value = String(lab.view.source);
  syncCards();
  select(lab.selected);
}

function syncCards() {
  lab.scene.source.forEach((s, i) => {
    const card = document.querySelector(`[data-item="s${i}"]`);
    if (card) syncSourceCard(card, lab.scene, s, i, resultOf(i), hexOf);
  });
  lab.scene.occluder.forEach((o, i) => {
    const card = document.querySelector(`[data-item="o${i}"]`);
    if (card) syncOccluderCard(card, o);
  });
  syncSurfaceCards();
  syncSettings();
  syncSwatches();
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
  after(editSource(lab.scene, i, f, input, resultOf(i)), "s");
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

function currentSurface() {
  const r = lab.lastResponse;
  return r ? r.surfaces[lab.view.surface] || r.surfaces[0] : null;
}

function drawWall() {
  const surf = currentSurface();
  if (!surf) return;
  const r = lab.lastResponse;
  const pick = $("surface");
  if (pick.options.length !== r.surfaces.length || [...pick.options].some((o, k) => o.textContent !== r.surfaces[k].label)) {
    pick.innerHTML = r.surfaces.map((s, k) => `<option value="${k}">${esc(s.label)}</option>`).join("");
  }
  pick.value = String(lab.view.surface);
  $("surface-pick").hidden = r.surfaces.length < 2;
  $("surface-name").textContent = surf.label;
  const needsSource = !["colour", "illuminance"].includes(lab.view.mode);
  $("view-source-pick").hidden = !needsSource;
  const sa = lab.lastResults.surfaces[lab.view.surface];
  const src = lab.scene.source[lab.view.source];
  wall.set(surf, {
    mode: lab.view.mode,
    source: lab.view.source,
    sourceLabel: src ? src.label : "",
    exposure: r.exposure,
    lockScale: lab.view.lockScale,
    contours: lab.view.contours,
    units: r.units,
    criteria: lab.lastResults.criteria,
    clipping: sa ? sa.clipping : null,
    markSaturation: lab.view.markSaturation,
  });
}

function updateReadout() {
  const el = $("readout");
  const surf = currentSurface();
  const p = lab.cursor;
  if (!surf || !p || p.row >= surf.ny || p.col >= surf.nx) {
    el.innerHTML = '<p class="muted">Point at the image (or focus it and use the arrow keys) to read the light there.</p>';
    return;
  }
  const { row, col } = p;
  const i = row * surf.nx + col;
  const a = -surf.width_m / 2 + ((col + 0.5) * surf.width_m) / surf.nx;
  const b = surf.height_m / 2 - ((row + 0.5) * surf.height_m) / surf.ny;
  const w = surf.centre_m.map((c, k) => c + a * surf.u[k] + b * surf.v[k]);
  const [R, G, B] = [surf.rgb[3 * i], surf.rgb[3 * i + 1], surf.rgb[3 * i + 2]];
  const unit = lab.lastResponse.units;
  const total = R + G + B;
  const rows = surf.layers.map((l) => {
    const u = l.unoccluded[i], v = l.visibility[i];
    const e = u * v;
    const light = e * (l.colour[0] + l.colour[1] + l.colour[2]);
    const reach = u <= 0 ? "sends nothing here" : v >= 0.98 ? "reaches (fully)" : v <= 0.02 ? "blocked (umbra)" : v < 0.5 ? "mostly blocked (penumbra)" : "partly (penumbra)";
    return `<tr><td>${esc(l.label)}</td><td>${reach}</td><td>${u > 0 ? (v * 100).toFixed(0) + " %" : "–"}</td>
      <td>${fmt(e * lum(...l.colour))}</td><td>${total > 0 ? ((light / total) * 100).toFixed(1) + " %" : "–"}</td></tr>`;
  });
  const off = lab.scene.source.filter((s) => s.enabled === false).map((s) => s.label);
  const sa = lab.lastResults.surfaces[lab.view.surface];
  const E = lum(R, G, B);
  const exp = lab.lastResponse.exposure;
  const saturated = [R, G, B].some((x) => x * exp > 0 && (x * exp) / (1 + x * exp) >= 0.98);
  const lumLine = sa ? ` · luminance L = ρE/π = ${fmt((sa.reflectance * E) / Math.PI)} ${sa.luminance_unit} (ρ ${fmt(sa.reflectance)})` : "";
  el.innerHTML = `<p><b>At x ${w[0].toFixed(2)} m, y ${w[1].toFixed(2)} m, z ${w[2].toFixed(2)} m</b> <span class="muted">(pixel row ${row}, column ${col})</span></p>
    <p>RGB irradiance: R ${fmt(R)}, G ${fmt(G)}, B ${fmt(B)} ${unit} · illuminance E ${fmt(E)} ${unit}${lumLine}</p>
    ${saturated ? '<p class="warn small">⚠ The display is saturated here (a channel ≥ 0.98 after tonemapping): lower the exposure to see differences.</p>' : ""}
    <div class="table-wrap"><table><thead><tr><th>Light</th><th>Line of sight</th><th>Visible</th><th>E (${unit})</th><th>Share of light</th></tr></thead>
    <tbody>${rows.join("")}</tbody></table></div>
    ${off.length ? `<p class="muted small">Off: ${off.map(esc).join(", ")}.</p>` : ""}
    <p class="muted small">Share = the light's R+G+B here over the total, as the colour-mixing analysis counts it.</p>`;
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

const PATHS = { multiple_shadows: "multiple shadows", penumbra: "penumbra", colour_mixing: "colour mixing" };

function verdictBox(title, v, explain) {
  const refuted = v.m1 === "refuted";
  return `<div class="verdict ${v.m1}" data-verdict="${esc(title)}">
    <div class="muted small">${esc(title)}</div>
    <div class="big">${refuted ? "✗ M1 refuted" : "✓ M1 supported"}</div>
    <div>${refuted ? "by " + v.paths.map((p) => PATHS[p] || p).join(", ") : "no falsification path holds"}</div>
    <div class="small muted">${explain} · shadow count ${v.shadow_count}</div></div>`;
}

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
    `<p class="small span-all">M1: “the light comes from one ideal point source”. Judged under both criteria sets${r.surfaces.length > 1 ? " over all surfaces" : ""}:</p>` +
    verdictBox("physical criteria", r.verdict.physical, "linear visibility and illuminance") +
    verdictBox("note-v0.1 (rules as written)", r.verdict["note-v0.1"], "tonemapped image");
  const s = r.surfaces[lab.view.surface] || r.surfaces[0];
  if (!s) return;
  const st = s.illuminance;
  // the analysis names the emitter (point, soft, panel); a spot or an IES profile is a point emitter with a distribution
  const typeOf = (x) => {
    const d = (r.sources.find((q) => q.label === x.label) || {}).distribution || "";
    return d.startsWith("spot") ? "spot" : d.startsWith("IES") ? "IES profile" : x.type;
  };
  const srcRows = s.sources.map((x) => {
    const pw = x.penumbra_width;
    return `<tr><td>${esc(x.label)}</td><td>${esc(typeOf(x))}</td><td>${(x.share_of_light * 100).toFixed(1)} %</td>
      <td>${x.shadow_regions.length}</td><td>${m2(x.shadow_area_m2)}</td><td>${m2(x.umbra_area_m2)}</td><td>${m2(x.penumbra_area_m2)}</td>
      <td>${pw ? `${m(pw.measured_mean_m)} <span class="muted">(pred. ${fmt(pw.predicted_perpendicular_m, 2)}–${fmt(pw.predicted_on_surface_max_m, 2)})</span>` : x.type === "point" ? "none" : "–"}</td>
      <td>${x.shadow_regions.map((g) => `x ${fmt(g.centroid_m[0], 2)}, y ${fmt(g.centroid_m[1], 2)}`).join("; ") || "–"}</td></tr>`;
  });
  const mix = s.colour_mixing;
  const zones = mix.zones.slice(0, 6).map((z) => `<li><span class="swatch" data-bg="${esc(z.mean_colour)}"></span>${z.sources.length ? z.sources.map(esc).join(" + ") : "no light"}: ${m2(z.area_m2)} (${esc(z.hue_name)})</li>`);
  const c = s.contrast;
  const n = s.note_v0_1;
  const geo = s.geometry.map((g) => `<li>${esc(g.explanation)}</li>`);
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
    <div class="table-wrap"><table id="surface-table"><thead><tr><th>Surface</th><th>Pixels</th><th>ρ</th><th>E min</th><th>E avg</th><th>E max (${esc(unit)})</th><th>U0</th>
      <th>L avg</th><th>L max (${esc(lu)})</th><th>Display</th></tr></thead><tbody>${surfRows.join("")}</tbody></table></div>
    <p class="muted small">E: illuminance; U0 = Emin/Eavg; L = ρE/π: luminance of the diffuse surface. “Display”: whether the tonemapped image saturates (a channel ≥ 0.98).</p>
    <h3>Lights</h3>
    <div class="table-wrap"><table id="light-table"><thead><tr><th>Light</th><th>Distribution</th><th>Peak I₀</th><th>Colour</th></tr></thead><tbody>${lightRows.join("")}</tbody></table></div>
    <h3>Illuminance on “${esc(s.surface)}” (${s.resolution[0]} × ${s.resolution[1]} px)</h3>
    <dl><dt>E min / avg / max</dt><dd>${fmt(st.min)} / ${fmt(st.avg)} / ${fmt(st.max)} ${unit}</dd>
      <dt>Uniformity U0 = Emin/Eavg</dt><dd>${ratio(st.uniformity_u0)}</dd>
      <dt>Luminance L min / avg / max</dt><dd>${fmt(s.luminance.min)} / ${fmt(s.luminance.avg)} / ${fmt(s.luminance.max)} ${esc(lu)} (ρ = ${fmt(s.reflectance)})</dd></dl>
    ${(s.task_areas || []).length ? `<h4>Task areas</h4><ul class="small" id="task-areas">${s.task_areas.map((t) => `<li>${esc(t.label)} (${fmt(t.size_m[0], 2)} × ${fmt(t.size_m[1], 2)} m): E min / avg / max ${fmt(t.illuminance.min)} / ${fmt(t.illuminance.avg)} / ${fmt(t.illuminance.max)} ${unit}, U0 ${ratio(t.illuminance.uniformity_u0)}${t.surrounding ? `; surrounding ${fmt(t.surrounding.width_m, 2)} m: E avg ${fmt(t.surrounding.illuminance.avg)}, U0 ${ratio(t.surrounding.illuminance.uniformity_u0)}` : ""}</li>`).join("")}</ul>` : ""}
    <h3>Shadows and penumbra (physical)</h3>
    <p class="small">${s.shadows.shadow_count} shadow region(s), cast by ${s.shadows.sources_casting_shadows.map(esc).join(", ") || "no light"}; union ${m2(s.shadows.union_area_m2)}, unlit ${m2(s.shadows.unlit_area_m2)}.</p>
    <div class="table-wrap"><table id="shadow-table"><thead><tr><th>Light</th><th>Type</th><th>Share</th><th>Regions</th><th>Shadow</th><th>Umbra</th><th>Penumbra</th><th>Penumbra width</th><th>Shadow centre (m)</th></tr></thead>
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
  try {
    const fmtQ = /\.json$/i.test(filename) ? "?format=json" : /\.toml$/i.test(filename) ? "?format=toml" : "";
    const j = await api("/api/import" + fmtQ, { method: "POST", body: text });
    setScene(j.scene);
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
    try { download(`${baseName()}.toml`, new Blob([await post("/api/export/toml", JSON.stringify(lab.scene))], { type: "application/toml" })); }
    catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("export-png").addEventListener("click", async () => {
    try { download(`${baseName()}-${currentSurface()?.label || "surface"}.png`, await post(`/api/png?surface=${lab.view.surface}`, JSON.stringify(lab.scene))); }
    catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("export-results").addEventListener("click", async () => {
    try {
      const j = await post("/api/render?png=0", JSON.stringify(lab.scene));
      download(`${baseName()}-results.json`, new Blob([JSON.stringify(j.results, null, 2) + "\n"], { type: "application/json" }));
    } catch (e) { status(`Export failed: ${e.message}`, "error"); }
  });
  $("copy-link").addEventListener("click", async () => {
    history.replaceState(null, "", "#scene=" + toBase64Url(JSON.stringify(lab.scene)));
    try { await navigator.clipboard.writeText(location.href); status("Link copied: it reproduces this scene.", "info"); }
    catch { status(`Copy this link: ${location.href}`, "info"); }
  });
}

// ---------------------------------------------------------------- boot

function wireHeader() {
  $("load-preset").addEventListener("click", () => {
    const p = lab.presets.find((x) => x.name === $("preset").value);
    if (p) { setScene(p.scene); status(`Loaded preset ${p.name}: ${p.summary}.`, "info"); }
  });
  $("reset").addEventListener("click", () => { if (lab.baseScene) { setScene(lab.baseScene); status("Reset to the scene last loaded.", "info"); } });
  $("large-text").addEventListener("change", (e) => {
    document.documentElement.classList.toggle("large", e.target.checked);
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
  window.addEventListener("hashchange", () => {
    if (location.hash === lastHash) return;
    try { const s = sceneFromHash(); if (s) setScene(s); } catch (e) { status(`The link does not hold a scene: ${e.message}`, "error"); }
  });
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
    const [info, presets, gels, colours] = await Promise.all([api("/api/info"), api("/api/presets"), api("/api/gels"), api("/api/colours")]);
    lab.limits = info.limits;
    lookups.gels = gels;
    lookups.colours = colours.named;
    lookups.cctRange = colours.cct_k_range;
    lab.presets = presets;
    $("preset").innerHTML = presets.map((p) => `<option value="${esc(p.name)}">${esc(p.name)} — ${esc(p.summary)}</option>`).join("");
    let scene = null;
    try { scene = sceneFromHash(); } catch (e) { status(`The link does not hold a readable scene (${e.message}); opening the server's scene.`, "error"); }
    if (!scene) scene = await api("/api/initial");
    if (scene.name && presets.some((p) => p.name === scene.name)) $("preset").value = scene.name;
    setScene(scene);
    await lab.whenIdle();
    lab.ready = true;
  } catch (e) {
    status(`Could not start: ${e.message}`, "error");
  }
}

void boot();
