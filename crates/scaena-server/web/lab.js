// SCAENA Lab: the page's state, the render loop and the controls.
//
// The scene lives in `lab.scene` as a scene file (the JSON of the SceneFile
// schema, exactly what the command line reads), and in the URL hash. Every
// change bumps `lab.version`; at most one render request is in flight, and
// when it returns the latest scene is sent next, so intermediate states
// during a drag are skipped, never queued.

import { StageView, occluderAnchor, moveOccluder, round, esc } from "./stage.js";
import { WallView, lum, fmt, srgbEncode, srgbDecode } from "./wall.js";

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
  view: { mode: "colour", source: 0, surface: 0, lockScale: false, contours: true },
  cursor: null,
  stats: { requests: 0, updates: 0, errors: 0, lastRoundTripMs: 0, lastServerMs: 0, lastApplyMs: 0, updateTimes: [], timings: [] },
  ready: false,
};
window.scaenaLab = lab;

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

const NAMED = {
  white: [1, 1, 1], "warm-white": [1, 0.72, 0.42], "cool-white": [0.86, 0.93, 1], daylight: [0.95, 0.98, 1],
  red: [1, 0, 0], green: [0, 1, 0], blue: [0, 0, 1], cyan: [0, 1, 1], magenta: [1, 0, 1], yellow: [1, 1, 0], amber: [1, 0.5, 0],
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
      applyRender(decode(j, block), v);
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
  const m = f && /^(source|occluder)\[(\d+)\]/.exec(f);
  if (m) {
    const card = document.querySelector(`[data-item="${m[1] === "source" ? "s" : "o"}${m[2]}"]`);
    if (card) card.classList.add("invalid");
  }
  const what = code === 413 ? "Too large for the Lab" : code === 503 ? "Server busy" : "Not a valid scene";
  status(`${what}: ${j.error}. The image shows the last valid scene.`, "error");
  $("wall-canvas").style.opacity = "0.55";
}

function applyRender(resp, v) {
  lab.lastResponse = resp;
  lab.lastResults = resp.results;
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
  syncSwatches();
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

function colourOf(i) {
  const r = lab.lastResults;
  const s = lab.scene.source[i];
  let c = null;
  if (r && r.sources[i] && r.sources[i].label === (s.label || `source ${i + 1}`)) c = r.sources[i].colour_linear_rgb;
  else if (Array.isArray(s.colour)) c = s.colour;
  else if (typeof s.colour === "string") c = NAMED[s.colour] || null;
  return c || [1, 1, 1];
}
function hexOf(c) {
  const m = Math.max(c[0], c[1], c[2], 1e-9);
  return "#" + c.map((x) => Math.round(srgbEncode(x / m) * 255).toString(16).padStart(2, "0")).join("");
}
function linearOf(hex) {
  const v = [1, 3, 5].map((k) => srgbDecode(parseInt(hex.slice(k, k + 2), 16) / 255));
  return v.map((x) => Number(x.toFixed(4)));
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

function drawStage() {
  plan.draw(lab.scene, lab.view.surface);
  side.draw(lab.scene, lab.view.surface);
}

function moveItem(item, p, done) {
  if (item.type === "source") lab.scene.source[item.index].position_m = p.map((x) => round(x));
  else moveOccluder(lab.scene.occluder[item.index], p);
  if (done) {
    const name = item.type === "source" ? lab.scene.source[item.index].label : lab.scene.occluder[item.index].label || lab.scene.occluder[item.index].kind;
    $("move-announce").textContent = `${name}: x ${p[0].toFixed(2)}, y ${p[1].toFixed(2)}, z ${p[2].toFixed(2)} m`;
  }
  changed();
}

function select(item) {
  const same = lab.selected && item && lab.selected.type === item.type && lab.selected.index === item.index;
  lab.selected = item;
  if (item && item.type === "source") {
    lab.view.source = item.index;
    $("view-source").value = String(item.index);
    if (!same && lab.view.mode !== "colour" && lab.view.mode !== "illuminance") drawWall();
  }
  document.querySelectorAll(".card").forEach((c) => c.classList.toggle("selected", !!item && c.dataset.item === `${item.type === "source" ? "s" : "o"}${item.index}`));
  if (!same) drawStage();
}

// ---------------------------------------------------------------- cards

function uniqueLabel(base, taken) {
  let n = 1;
  while (taken.includes(`${base} ${n}`)) n++;
  return `${base} ${n}`;
}

function num(input, fallback) {
  const v = Number(input.value);
  return input.value.trim() !== "" && Number.isFinite(v) ? v : fallback;
}

function field(label, id, html) {
  return `<label for="${id}">${label}</label>${html}`;
}

function sourceCard(s, i) {
  const id = (k) => `s${i}-${k}`;
  const units = lab.scene.settings?.units === "photometric" ? "cd" : "rel.";
  const types = ["point", "soft"].concat(s.type && !["point", "soft"].includes(s.type) ? [s.type] : []);
  const named = Object.keys(NAMED);
  const nameSel = typeof s.colour === "string" ? s.colour : s.colour === undefined ? "white" : "";
  return `<fieldset class="card" data-item="s${i}">
    <legend><span class="swatch" data-swatch="${i}"></span>
      <input type="text" id="${id("label")}" data-f="label" aria-label="Name of light ${i + 1}" value="${esc(s.label || "")}" size="12"></legend>
    <div class="fields">
      ${field("On", id("on"), `<input type="checkbox" id="${id("on")}" data-f="enabled">`)}
      ${field("Type", id("type"), `<select id="${id("type")}" data-f="type">${types.map((t) => `<option value="${t}">${t === "soft" ? "soft (disc)" : t}</option>`).join("")}</select>`)}
      ${field("Intensity", id("int"), `<span class="inline"><input type="number" id="${id("int")}" data-f="intensity" min="0" step="0.1">
        <input type="range" data-f="intensity-range" min="0" max="30" step="0.1" aria-label="Intensity of ${esc(s.label || "")} (slider)"><span class="unit">${units}</span></span>`)}
      ${field("Colour", id("col"), `<span class="inline"><input type="color" id="${id("col")}" data-f="colour-pick">
        <select data-f="colour-name" aria-label="Named colour of ${esc(s.label || "")}"><option value="">custom</option>${named.map((n) => `<option${n === nameSel ? " selected" : ""}>${n}</option>`).join("")}</select></span>`)}
      <label for="${id("dia")}" data-soft>Soft size</label><span class="inline" data-soft><input type="number" id="${id("dia")}" data-f="diameter_m" min="0.01" max="50" step="0.05"><span class="unit">m diameter</span></span>
      <label for="${id("sub")}" data-soft>Sub-sources</label><span class="inline" data-soft><input type="number" id="${id("sub")}" data-f="subsources" min="1" max="${lab.limits?.max_subsources ?? 1024}" step="1"><span class="unit">samples</span></span>
      <label for="${id("x")}">Position</label><span class="inline xyz">
        <input type="number" id="${id("x")}" data-f="x" step="0.05" aria-label="x of ${esc(s.label || "")} (m)">
        <input type="number" data-f="y" step="0.05" aria-label="y of ${esc(s.label || "")} (m)">
        <input type="number" data-f="z" step="0.05" aria-label="z of ${esc(s.label || "")} (m)"><span class="unit">x, y, z m</span></span>
    </div>
    <button type="button" class="remove" data-f="remove">Remove light</button>
  </fieldset>`;
}

function occluderCard(o, i) {
  const id = (k) => `o${i}-${k}`;
  const isPerson = o.kind === "person";
  return `<fieldset class="card" data-item="o${i}">
    <legend><input type="text" id="${id("label")}" data-f="label" aria-label="Name of ${o.kind} ${i + 1}" value="${esc(o.label || "")}" size="12"> <span class="unit">${o.kind}</span></legend>
    <div class="fields">
      <label for="${id("x")}">${isPerson ? "Stands at" : "Position"}</label><span class="inline xyz">
        <input type="number" id="${id("x")}" data-f="x" step="0.05" aria-label="x of ${esc(o.label || o.kind)} (m)">
        <input type="number" data-f="y" step="0.05" aria-label="y of ${esc(o.label || o.kind)} (m)">
        <input type="number" data-f="z" step="0.05" aria-label="z of ${esc(o.label || o.kind)} (m)"><span class="unit">x, y, z m</span></span>
      ${isPerson ? field("Height", id("h"), `<span class="inline"><input type="number" id="${id("h")}" data-f="height_m" min="0.1" max="10" step="0.05"><span class="unit">m</span></span>`) : ""}
    </div>
    <button type="button" class="remove" data-f="remove">Remove ${esc(o.kind)}</button>
  </fieldset>`;
}

function buildCards() {
  $("sources").innerHTML = lab.scene.source.map(sourceCard).join("");
  $("occluders").innerHTML = lab.scene.occluder.map(occluderCard).join("") ||
    '<p class="muted">No occluders: nothing casts a shadow.</p>';
  const vs = $("view-source");
  vs.innerHTML = lab.scene.source.map((s, i) => `<option value="${i}">${esc(s.label || `source ${i + 1}`)}</option>`).join("");
  if (lab.view.source >= lab.scene.source.length) lab.view.source = 0;
  vs.value = String(lab.view.source);
  syncCards();
  select(lab.selected);
}

function setIfIdle(input, value) {
  if (!input || document.activeElement === input) return;
  if (input.type === "checkbox") input.checked = !!value;
  else input.value = value;
}

function syncCards() {
  lab.scene.source.forEach((s, i) => {
    const card = document.querySelector(`[data-item="s${i}"]`);
    if (!card) return;
    const q = (f) => card.querySelector(`[data-f="${f}"]`);
    setIfIdle(q("label"), s.label || "");
    setIfIdle(q("enabled"), s.enabled !== false);
    setIfIdle(q("type"), s.type || "point");
    setIfIdle(q("intensity"), s.intensity ?? "");
    const range = q("intensity-range");
    if (range) range.max = String(Math.max(30, Math.ceil((s.intensity ?? 0) * 1.5)));
    setIfIdle(range, s.intensity ?? 0);
    setIfIdle(q("diameter_m"), s.diameter_m ?? "");
    setIfIdle(q("subsources"), s.subsources ?? 16);
    const soft = s.type === "soft" || s.type === "panel";
    card.querySelectorAll("[data-soft]").forEach((e) => { e.hidden = !soft; });
    if (s.type === "panel") card.querySelectorAll("[data-soft]").forEach((e, k) => { if (k < 2) e.hidden = true; });
    ["x", "y", "z"].forEach((a, k) => setIfIdle(q(a), s.position_m[k]));
    q("remove").disabled = lab.scene.source.length <= 1;
  });
  lab.scene.occluder.forEach((o, i) => {
    const card = document.querySelector(`[data-item="o${i}"]`);
    if (!card) return;
    const q = (f) => card.querySelector(`[data-f="${f}"]`);
    setIfIdle(q("label"), o.label || "");
    const p = occluderAnchor(o);
    ["x", "y", "z"].forEach((a, k) => setIfIdle(q(a), round(p[k])));
    setIfIdle(q("height_m"), o.height_m ?? 1.8);
  });
  syncSwatches();
}

function syncSwatches() {
  document.querySelectorAll("[data-swatch]").forEach((sw) => {
    const i = Number(sw.dataset.swatch);
    if (!lab.scene.source[i]) return;
    const hex = hexOf(colourOf(i));
    sw.style.background = hex;
    const pick = sw.closest(".card").querySelector('[data-f="colour-pick"]');
    setIfIdle(pick, hex);
  });
}

function onSourceInput(i, f, input) {
  const s = lab.scene.source[i];
  let structure = false;
  switch (f) {
    case "label": s.label = input.value; structure = false; break;
    case "enabled": if (input.checked) delete s.enabled; else s.enabled = false; break;
    case "type":
      s.type = input.value;
      if (s.type === "point" || s.type === "spot") { delete s.diameter_m; delete s.subsources; }
      if (s.type === "soft") { s.diameter_m = s.diameter_m ?? 0.3; s.subsources = s.subsources ?? 16; }
      break;
    case "intensity": case "intensity-range": s.intensity = Math.max(0, num(input, s.intensity ?? 0)); break;
    case "colour-pick": s.colour = linearOf(input.value); input.closest(".card").querySelector('[data-f="colour-name"]').value = ""; break;
    case "colour-name": if (input.value) s.colour = input.value; break;
    case "diameter_m": s.diameter_m = num(input, s.diameter_m ?? 0.3); break;
    case "subsources": s.subsources = Math.round(num(input, s.subsources ?? 16)); break;
    case "x": case "y": case "z": s.position_m["xyz".indexOf(f)] = num(input, s.position_m["xyz".indexOf(f)]); break;
    case "remove":
      if (lab.scene.source.length <= 1) return;
      lab.scene.source.splice(i, 1);
      lab.selected = null;
      structure = true;
      break;
    default: return;
  }
  if (f === "label") {
    const opt = $("view-source").options[i];
    if (opt) opt.textContent = s.label;
  }
  changed({ structure });
}

function onOccluderInput(i, f, input) {
  const o = lab.scene.occluder[i];
  let structure = false;
  switch (f) {
    case "label": o.label = input.value; break;
    case "x": case "y": case "z": {
      const p = occluderAnchor(o).slice();
      const k = "xyz".indexOf(f);
      p[k] = num(input, p[k]);
      moveOccluder(o, p);
      break;
    }
    case "height_m": o.height_m = num(input, o.height_m ?? 1.8); break;
    case "remove": lab.scene.occluder.splice(i, 1); lab.selected = null; structure = true; break;
    default: return;
  }
  changed({ structure });
}

function wireCards(container, handler) {
  const on = (ev) => {
    const input = ev.target.closest("[data-f]");
    const card = ev.target.closest("[data-item]");
    if (!input || !card) return;
    const f = input.dataset.f;
    if (ev.type === "click" && f !== "remove") return;
    if (ev.type !== "click" && f === "remove") return;
    if (ev.type === "input" && (input.type === "checkbox" || input.tagName === "SELECT")) return;
    if (ev.type === "change" && input.type !== "checkbox" && input.tagName !== "SELECT") return;
    handler(Number(card.dataset.item.slice(1)), f, input);
  };
  container.addEventListener("input", on);
  container.addEventListener("change", on);
  container.addEventListener("click", on);
  container.addEventListener("focusin", (ev) => {
    const card = ev.target.closest("[data-item]");
    if (card) select({ type: card.dataset.item[0] === "s" ? "source" : "occluder", index: Number(card.dataset.item.slice(1)) });
  });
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
  el.innerHTML = `<p><b>At x ${w[0].toFixed(2)} m, y ${w[1].toFixed(2)} m, z ${w[2].toFixed(2)} m</b> <span class="muted">(pixel row ${row}, column ${col})</span></p>
    <p>RGB irradiance: R ${fmt(R)}, G ${fmt(G)}, B ${fmt(B)} ${unit} · illuminance E ${fmt(lum(R, G, B))} ${unit}</p>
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
  const srcRows = s.sources.map((x) => {
    const pw = x.penumbra_width;
    return `<tr><td>${esc(x.label)}</td><td>${esc(x.type)}</td><td>${(x.share_of_light * 100).toFixed(1)} %</td>
      <td>${x.shadow_regions.length}</td><td>${m2(x.shadow_area_m2)}</td><td>${m2(x.umbra_area_m2)}</td><td>${m2(x.penumbra_area_m2)}</td>
      <td>${pw ? `${m(pw.measured_mean_m)} <span class="muted">(pred. ${fmt(pw.predicted_perpendicular_m, 2)}–${fmt(pw.predicted_on_surface_max_m, 2)})</span>` : x.type === "point" ? "none" : "–"}</td>
      <td>${x.shadow_regions.map((g) => `x ${fmt(g.centroid_m[0], 2)}, y ${fmt(g.centroid_m[1], 2)}`).join("; ") || "–"}</td></tr>`;
  });
  const mix = s.colour_mixing;
  const zones = mix.zones.slice(0, 6).map((z) => `<li><span class="swatch" data-bg="${esc(z.mean_colour)}"></span>${z.sources.length ? z.sources.map(esc).join(" + ") : "no light"}: ${m2(z.area_m2)} (${esc(z.hue_name)})</li>`);
  const c = s.contrast;
  const n = s.note_v0_1;
  const geo = s.geometry.map((g) => `<li>${esc(g.explanation)}</li>`);
  $("analysis").innerHTML = `
    <h3>Illuminance on “${esc(s.surface)}” (${s.resolution[0]} × ${s.resolution[1]} px)</h3>
    <dl><dt>E min / avg / max</dt><dd>${fmt(st.min)} / ${fmt(st.avg)} / ${fmt(st.max)} ${unit}</dd>
      <dt>Uniformity U0 = Emin/Eavg</dt><dd>${ratio(st.uniformity_u0)}</dd></dl>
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
    status(`Opened ${filename || "the scene"} (${j.format.toUpperCase()}).`, "info");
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
    lab.scene.source.push({ label: uniqueLabel("light", taken), type: "point", position_m: [0, 3, 1], intensity: 5, colour: "white" });
    lab.selected = { type: "source", index: lab.scene.source.length - 1 };
    changed({ structure: true });
  });
  $("add-person").addEventListener("click", () => {
    const taken = lab.scene.occluder.map((o) => o.label);
    const x = lab.scene.occluder.length % 2 ? -1 : 1;
    lab.scene.occluder.push({ kind: "person", label: uniqueLabel("person", taken), position_m: [x, 0, 3] });
    lab.selected = { type: "occluder", index: lab.scene.occluder.length - 1 };
    changed({ structure: true });
  });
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
  try {
    const [info, presets] = await Promise.all([api("/api/info"), api("/api/presets")]);
    lab.limits = info.limits;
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
