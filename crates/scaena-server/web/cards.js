// The cards of the Lab: lights, people and objects, receiving surfaces, and
// the scene settings. Each card is a <fieldset> whose inputs carry a
// `data-f` field name; the cards are built when the scene's structure
// changes (a light added, a type changed to IES, …) and synced from the
// scene otherwise, so that typing and dragging never lose the focus.

import { esc, occluderAnchor, moveOccluder, round } from "./stage.js";
import {
  kindOf, isIes, usesPanTilt, aimDirection, setAimMode, defaultAim, beamProfile, unit, stageFloor, NOTE_WALL,
} from "./scene.js";
import { fmt } from "./wall.js";

/** The lookups the cards need (filled by lab.js at boot). */
export const lookups = { gels: [], colours: [], cctRange: [1000, 40000] };

/** Names compared as the library compares them (case, spaces, hyphens, underscores ignored). */
export const normName = (n) => String(n).toLowerCase().replace(/[\s_-]+/g, "");
/** The library's gel of this name (canonical or shorthand), or null. */
export function gelOf(name) {
  if (typeof name !== "string") return null;
  const alias = { cto: "fullcto", ctb: "fullctb", "1/2cto": "halfcto", "1/4cto": "quartercto", "1/2ctb": "halfctb", "1/4ctb": "quarterctb", "+green": "plusgreen" };
  const k = normName(name);
  const key = alias[k] || k;
  return lookups.gels.find((g) => normName(g.name) === key) || null;
}
export function namedColour(name) {
  return typeof name === "string" ? lookups.colours.find((c) => normName(c.name) === normName(name)) || null : null;
}

const TYPE_NAMES = { point: "point", soft: "soft (disc)", panel: "panel (soft box)", spot: "spot", ies: "IES profile" };
const SHOW = (kinds) => `data-show="${kinds}"`;
const field = (label, id, html, show = "") => `<label for="${id}" ${show}>${label}</label>${html}`;
const xyz = (f, id, what, step = 0.05) =>
  ["x", "y", "z"].map((a, k) => `<input type="number" ${k === 0 && id ? `id="${id}"` : ""} data-f="${f}${a}" step="${step}" aria-label="${a} of ${what} (m)">`).join("");

/** Intensity unit of the scene ("rel." or "cd"). */
export const intensityUnit = (scene) => (scene.settings?.units === "photometric" ? "cd" : "rel.");
export const photometric = (scene) => scene.settings?.units === "photometric";

// ---------------------------------------------------------------- lights

export function sourceCard(scene, s, i, limits) {
  const id = (k) => `s${i}-${k}`;
  const name = esc(s.label || `light ${i + 1}`);
  const kind = kindOf(s);
  const types = ["point", "soft", "panel", "spot"].concat(kind === "ies" ? ["ies"] : []);
  const colourOpts = lookups.colours.filter((c) => c.luminance > 0)
    .map((c) => `<option value="${esc(c.name)}">${esc(c.name)}</option>`).join("");
  const gelOpts = lookups.gels.map((g) => `<option value="${esc(g.name)}" title="${esc(g.description)}">${esc(g.name)}</option>`).join("");
  const customGel = Array.isArray(s.gel) ? `<option value="__custom">custom [${s.gel.map((x) => fmt(x)).join(", ")}]</option>`
    : s.gel != null && !gelOf(s.gel) ? `<option value="__custom">${esc(s.gel)}</option>` : "";
  const [k0, k1] = [Math.max(1000, lookups.cctRange[0]), Math.min(12000, lookups.cctRange[1])];
  return `<fieldset class="card" data-item="s${i}" data-kind="${kind}">
    <legend><span class="swatch" data-swatch="${i}"></span>
      <input type="text" id="${id("label")}" data-f="label" aria-label="Name of light ${i + 1}" value="${esc(s.label || "")}" size="12"></legend>
    <div class="fields">
      ${field("On", id("on"), `<input type="checkbox" id="${id("on")}" data-f="enabled">`)}
      ${field("Type", id("type"), `<select id="${id("type")}" data-f="type">${types.map((t) => `<option value="${t}">${TYPE_NAMES[t]}</option>`).join("")}</select>`)}
      <label for="${id("x")}">Position</label><span class="inline xyz">${xyz("", id("x"), name)}<span class="unit">x, y, z m</span></span>
      ${field("Soft size", id("dia"), `<span class="inline" ${SHOW("soft")}><input type="number" id="${id("dia")}" data-f="diameter_m" min="0.01" max="50" step="0.05"><span class="unit">m diameter</span></span>`, SHOW("soft"))}
      ${field("Panel", id("pw"), `<span class="inline" ${SHOW("panel")}><input type="number" id="${id("pw")}" data-f="panel-w" min="0.01" max="50" step="0.05" aria-label="Panel width of ${name} (m)">×
        <input type="number" data-f="panel-h" min="0.01" max="50" step="0.05" aria-label="Panel height of ${name} (m)"><span class="unit">m</span>
        <select data-f="panel_shape" aria-label="Panel shape of ${name}"><option value="rect">rectangle</option><option value="disc">disc (⌀ = width)</option></select></span>`, SHOW("panel"))}
      ${field("Sub-sources", id("sub"), `<span class="inline" ${SHOW("soft panel")}><input type="number" id="${id("sub")}" data-f="subsources" min="1" max="${limits?.max_subsources ?? 1024}" step="1"><span class="unit">samples</span>
        <label class="unit" title="The limit of many sub-sources: the exact penumbra (a soft disc or a rectangular panel); slower to render"><input type="checkbox" data-f="sampling" aria-label="Converged sampling of ${name} (the exact penumbra, slower)"> converged</label></span>`, SHOW("soft panel"))}
      ${field("Beam", id("beam"), `<span class="inline" ${SHOW("spot")}><input type="number" id="${id("beam")}" data-f="beam_angle_deg" min="0.5" max="178" step="1">
        <input type="range" data-f="beam-range" min="1" max="120" step="1" aria-label="Beam angle of ${name} (slider)"><span class="unit">° (50 %)</span></span>`, SHOW("spot"))}
      ${field("Field", id("field"), `<span class="inline" ${SHOW("spot")}><input type="number" id="${id("field")}" data-f="field_angle_deg" min="1" max="179" step="1"><span class="unit">° (10 %)</span></span>`, SHOW("spot"))}
      ${field("Aim", id("aimmode"), `<span class="inline" ${SHOW("spot panel ies")}><select id="${id("aimmode")}" data-f="aim-mode"><option value="target">at a point</option><option value="pan-tilt">pan / tilt</option></select></span>`, SHOW("spot panel ies"))}
      <label for="${id("ax")}" ${SHOW("spot panel ies")} data-aim="target">Aim at</label><span class="inline xyz" ${SHOW("spot panel ies")} data-aim="target">${xyz("aim-", id("ax"), `the aim of ${name}`)}<span class="unit">x, y, z m</span></span>
      <label for="${id("pan")}" ${SHOW("spot panel ies")} data-aim="pan-tilt">Pan / tilt</label><span class="inline" ${SHOW("spot panel ies")} data-aim="pan-tilt">
        <input type="number" id="${id("pan")}" data-f="pan_deg" min="-360" max="360" step="1" aria-label="Pan of ${name} (degrees, 0 = towards +z, positive towards +x)">
        <input type="number" data-f="tilt_deg" min="-90" max="90" step="1" aria-label="Tilt of ${name} (degrees below the horizontal)"><span class="unit">° pan, ° tilt down</span></span>
      ${field("Roll", id("roll"), `<span class="inline" ${SHOW("panel ies")}><input type="number" id="${id("roll")}" data-f="roll_deg" min="-360" max="360" step="5" aria-label="Roll of ${name} about its aim (degrees, counter-clockwise seen from behind the fixture; turns the profile's C0 or the panel's height)"><span class="unit">° about the aim (C0 tick)</span></span>`, SHOW("panel ies"))}
      ${field("Give", id("imode"), `<span class="inline" ${SHOW("spot")}><select id="${id("imode")}" data-f="intensity-mode"><option value="intensity">peak intensity</option><option value="flux">luminous flux (lm)</option></select>
        <span class="unit" data-flux-note>flux needs photometric units</span></span>`, SHOW("spot"))}
      <label for="${id("int")}" data-int>Intensity</label><span class="inline" data-int><input type="number" id="${id("int")}" data-f="intensity" min="0" max="1000000000" step="0.1">
        <input type="range" data-f="intensity-range" min="0" max="30" step="0.1" aria-label="Intensity of ${name} (slider)"><span class="unit" data-unit="intensity"></span></span>
      <label for="${id("flux")}" data-flux>Flux</label><span class="inline" data-flux><input type="number" id="${id("flux")}" data-f="flux_lm" min="0" step="10">
        <input type="range" data-f="flux-range" min="0" max="20000" step="10" aria-label="Flux of ${name} (slider)"><span class="unit">lm</span></span>
      ${field("Profile ×", id("mult"), `<span class="inline" ${SHOW("ies")}><input type="number" id="${id("mult")}" data-f="ies_multiplier" min="0" step="0.1"><span class="unit">× the file's candela</span></span>`, SHOW("ies"))}
      <span class="label-like" ${SHOW("spot ies")}>Peak</span><output class="peak" data-peak ${SHOW("spot ies")} aria-live="off">–</output>
      ${field("Colour", id("col"), `<span class="inline"><select id="${id("col")}" data-f="colour-mode" aria-label="Colour of ${name}">
        <option value="custom">custom (picker)</option>${colourOpts}<option value="cct">colour temperature</option></select>
        <input type="color" data-f="colour-pick" aria-label="Custom colour of ${name}"></span>`)}
      <label for="${id("cct")}" data-cct>Temperature</label><span class="inline" data-cct>
        <input type="range" id="${id("cct")}" data-f="cct-range" min="${k0}" max="${k1}" step="50" aria-label="Colour temperature of ${name} (slider, kelvin)">
        <input type="number" data-f="cct_k" min="${lookups.cctRange[0]}" max="${lookups.cctRange[1]}" step="50" aria-label="Colour temperature of ${name} (kelvin)"><span class="unit">K</span></span>
      ${field("Gel", id("gel"), `<select id="${id("gel")}" data-f="gel"><option value="">none</option>${gelOpts}${customGel}</select>`)}
      <span class="label-like">Result</span><span class="resolved small" data-colour-desc>–</span>
      ${field("IES file", id("ies"), `<span class="inline" ${SHOW("point spot ies")}><span class="small muted" data-ies-info></span>
        <label class="button small-button" for="${id("ies")}">${s.ies_data != null ? "Replace .ies…" : "Load .ies…"}</label>
        <input type="file" id="${id("ies")}" class="visually-hidden" data-f="ies-file" accept=".ies,.IES,text/plain"></span>`, SHOW("point spot ies"))}
    </div>
    <button type="button" class="remove" data-f="remove">Remove light</button>
  </fieldset>`;
}

/** The colour-select value of a source: "custom", a name, or "cct". */
/**
 * Whether light `s` renders with the converged sampling, as the engine
 * resolves it: asked for, or the default of a soft disc or a rectangular
 * panel that gives no sub-sources.
 */
function convergedOf(s) {
  if (s.sampling != null) return s.sampling === "converged";
  const rect = s.type === "panel" && s.panel_shape !== "disc";
  return (s.type === "soft" || rect) && s.subsources == null;
}

function colourMode(s) {
  if (s.colour == null) return "white";
  if (typeof s.colour === "string") return s.colour.startsWith("#") ? "custom" : (namedColour(s.colour)?.name ?? "custom");
  if (Array.isArray(s.colour)) return "custom";
  return "cct";
}

function setIfIdle(input, value) {
  if (!input || document.activeElement === input) return;
  if (input.type === "checkbox") input.checked = !!value;
  else if (String(input.value) !== String(value)) input.value = value;
}

/** One line about an inline IES profile: its luminaire (or test) keyword and size. */
function iesInfo(s) {
  if (s.ies_data == null) return s.ies ? `file ${s.ies} (not readable here: load it)` : "";
  const lines = String(s.ies_data).split(/\r?\n/);
  const kw = ["LUMINAIRE", "LUMCAT", "TEST"].map((k) => lines.find((l) => l.trim().toUpperCase().startsWith(`[${k}]`))).find(Boolean) || lines[0] || "";
  return `${kw.replace(/^\[[A-Z]+\]\s*/i, "").slice(0, 60)} (${lines.length} lines)`;
}

export function syncSourceCard(card, scene, s, i, res, hexOf) {
  const q = (f) => card.querySelector(`[data-f="${f}"]`);
  const kind = kindOf(s);
  const phot = photometric(scene);
  const spotFlux = kind === "spot" && s.flux_lm != null;
  card.dataset.kind = kind;
  card.querySelectorAll("[data-show]").forEach((e) => { e.hidden = !e.dataset.show.split(" ").includes(kind); });
  const aimMode = usesPanTilt(s) ? "pan-tilt" : "target";
  card.querySelectorAll("[data-aim]").forEach((e) => { e.hidden = e.hidden || e.dataset.aim !== aimMode; });
  card.querySelectorAll("[data-int]").forEach((e) => { e.hidden = kind === "ies" || spotFlux; });
  card.querySelectorAll("[data-flux]").forEach((e) => { e.hidden = !spotFlux; });
  const cm = colourMode(s);
  card.querySelectorAll("[data-cct]").forEach((e) => { e.hidden = cm !== "cct"; });
  q("colour-pick").hidden = cm !== "custom";
  setIfIdle(q("label"), s.label || "");
  setIfIdle(q("enabled"), s.enabled !== false);
  setIfIdle(q("type"), kind);
  ["x", "y", "z"].forEach((a, k) => setIfIdle(q(a), s.position_m[k]));
  setIfIdle(q("diameter_m"), s.diameter_m ?? "");
  const converged = convergedOf(s);
  setIfIdle(q("subsources"), converged ? "" : s.subsources ?? 16);
  q("subsources").disabled = converged;
  setIfIdle(q("sampling"), converged);
  q("sampling").disabled = !converged && kind === "panel" && s.panel_shape === "disc";
  setIfIdle(q("panel-w"), s.panel_size_m?.[0] ?? "");
  setIfIdle(q("panel-h"), s.panel_size_m?.[1] ?? "");
  q("panel-h").disabled = s.panel_shape === "disc";
  setIfIdle(q("panel_shape"), s.panel_shape || "rect");
  setIfIdle(q("beam_angle_deg"), s.beam_angle_deg ?? "");
  setIfIdle(q("beam-range"), s.beam_angle_deg ?? 30);
  setIfIdle(q("field_angle_deg"), s.field_angle_deg ?? "");
  setIfIdle(q("aim-mode"), aimMode);
  ["x", "y", "z"].forEach((a, k) => setIfIdle(q(`aim-${a}`), s.aim_at_m ? s.aim_at_m[k] : ""));
  const d = aimDirection(s);
  setIfIdle(q("pan_deg"), s.pan_deg ?? (d ? 0 : ""));
  setIfIdle(q("tilt_deg"), s.tilt_deg ?? (d ? 0 : ""));
  setIfIdle(q("roll_deg"), s.roll_deg ?? (s.c0_towards ? "" : 0));
  const im = q("intensity-mode");
  setIfIdle(im, spotFlux ? "flux" : "intensity");
  im.querySelector('[value="flux"]').disabled = !phot;
  im.querySelector('[value="intensity"]').textContent = `peak intensity (${intensityUnit(scene)})`;
  card.querySelector("[data-flux-note]").hidden = phot;
  card.querySelector('[data-unit="intensity"]').textContent = intensityUnit(scene);
  setIfIdle(q("intensity"), s.intensity ?? "");
  const range = q("intensity-range");
  if (document.activeElement !== range) range.max = String(Math.max(phot ? 2000 : 30, Math.ceil((s.intensity ?? 0) * 1.5)));
  setIfIdle(range, s.intensity ?? 0);
  setIfIdle(q("flux_lm"), s.flux_lm ?? "");
  const fr = q("flux-range");
  if (document.activeElement !== fr) fr.max = String(Math.max(20000, Math.ceil((s.flux_lm ?? 0) * 1.5)));
  setIfIdle(fr, s.flux_lm ?? 0);
  setIfIdle(q("ies_multiplier"), s.ies_multiplier ?? 1);
  setIfIdle(q("colour-mode"), cm);
  const k = s.colour && typeof s.colour === "object" && !Array.isArray(s.colour) ? s.colour.cct_k : 3200;
  setIfIdle(q("cct-range"), k);
  setIfIdle(q("cct_k"), k);
  if (cm === "custom") {
    const own = Array.isArray(s.colour) ? hexOf(s.colour) : typeof s.colour === "string" ? s.colour.toLowerCase() : "#ffffff";
    setIfIdle(q("colour-pick"), own);
  }
  const g = s.gel == null ? "" : Array.isArray(s.gel) || !gelOf(s.gel) ? "__custom" : gelOf(s.gel).name;
  setIfIdle(q("gel"), g);
  const info = card.querySelector("[data-ies-info]");
  if (info) info.textContent = iesInfo(s);
  syncSourceResult(card, scene, s, res);
  q("remove").disabled = scene.source.length <= 1;
}

/** What the last render says about the light: its peak intensity and its resolved colour. */
export function syncSourceResult(card, scene, s, res) {
  const peak = card.querySelector("[data-peak]");
  const desc = card.querySelector("[data-colour-desc]");
  if (!res) { peak.textContent = "–"; desc.textContent = "–"; return; }
  const how = s.flux_lm != null ? ` from ${fmt(s.flux_lm, 4)} lm` : isIes(s) ? " (profile)" : "";
  peak.textContent = `I₀ = ${fmt(res.intensity, 4)} ${res.intensity_unit}${how}`;
  peak.dataset.value = String(res.intensity);
  desc.textContent = res.colour;
}

/**
 * Apply an edit of light `i`. Returns { structure } (the cards must be
 * rebuilt) or null when nothing changed. `res` is what the last render says
 * about the light (for conversions that keep the light as it is).
 */
export function editSource(scene, i, f, input, res, limits = null) {
  const s = scene.source[i];
  const num = (fallback) => {
    const v = Number(input.value);
    return input.value.trim() !== "" && Number.isFinite(v) ? v : fallback;
  };
  let structure = false;
  switch (f) {
    case "label": s.label = input.value; break;
    case "enabled": if (input.checked) delete s.enabled; else s.enabled = false; break;
    case "type": structure = setKind(scene, s, input.value, res); break;
    case "x": case "y": case "z": { const k = "xyz".indexOf(f); s.position_m[k] = num(s.position_m[k]); break; }
    case "diameter_m": s.diameter_m = num(s.diameter_m ?? 0.3); break;
    case "subsources": {
      // the Lab's own cap, from the server (GET /api/info): one limit for the field and its message
      const n = Math.round(num(s.subsources ?? 16));
      const cap = limits?.max_subsources ?? 1024;
      if (!(n >= 1 && n <= cap)) {
        return { structure: false, error: { path: `source[${i}].subsources`, text: `${n} sub-sources: the Lab renders 1 to ${cap} (the command line takes more). The image keeps ${s.subsources ?? 16}.` } };
      }
      s.subsources = n;
      break;
    }
    case "panel-w": case "panel-h": {
      const p = s.panel_size_m ? s.panel_size_m.slice() : [0.6, 0.6];
      const k = f === "panel-w" ? 0 : 1;
      p[k] = num(p[k]);
      s.panel_size_m = p;
      break;
    }
    case "sampling":
      // the converged sampling has no sub-sources; back to the note's 16
      if (input.checked) { s.sampling = "converged"; delete s.subsources; } else { delete s.sampling; s.subsources = 16; }
      break;
    case "panel_shape":
      if (input.value === "rect") delete s.panel_shape; else s.panel_shape = input.value;
      // a disc-shaped panel has only sub-sources
      if (s.panel_shape === "disc" && s.sampling === "converged") { delete s.sampling; s.subsources = 16; }
      break;
    case "beam_angle_deg": case "beam-range": {
      const b = num(s.beam_angle_deg ?? 30);
      // keep the beam inside the field, as the library requires
      if (!(s.field_angle_deg > b)) s.field_angle_deg = Math.min(179, Math.round(b * 1.5 + 1));
      s.beam_angle_deg = b;
      break;
    }
    case "field_angle_deg": s.field_angle_deg = num(s.field_angle_deg ?? 45); break;
    case "aim-mode": setAimMode(s, input.value, scene); break;
    case "aim-x": case "aim-y": case "aim-z": {
      if (!s.aim_at_m) setAimMode(s, "target", scene);
      const k = "xyz".indexOf(f.slice(4));
      s.aim_at_m[k] = num(s.aim_at_m[k]);
      break;
    }
    case "pan_deg": case "tilt_deg":
      if (s.aim_at_m || (s.pan_deg == null && s.tilt_deg == null)) setAimMode(s, "pan-tilt", scene);
      s[f] = num(s[f] ?? 0);
      break;
    case "roll_deg": {
      // the roll replaces a c0_towards read from a file (the library takes one of the two)
      const r = num(0);
      delete s.c0_towards;
      if (r === 0) delete s.roll_deg; else s.roll_deg = r;
      break;
    }
    case "intensity-mode": setIntensityMode(s, input.value, res); break;
    case "intensity": case "intensity-range": s.intensity = num(s.intensity ?? 0); break; // a negative value goes to the library, which refuses it at the field
    case "flux_lm": case "flux-range": s.flux_lm = num(s.flux_lm ?? 0); break;
    case "ies_multiplier": { const m = num(1); if (m === 1) delete s.ies_multiplier; else s.ies_multiplier = m; break; }
    case "colour-mode": setColourMode(s, input.value, res); break;
    case "colour-pick": s.colour = linearOf(input.value); break;
    case "cct-range": case "cct_k": s.colour = { cct_k: Math.round(num(3200)) }; break;
    case "gel":
      if (input.value === "__custom") return null;
      if (input.value) s.gel = input.value; else delete s.gel;
      break;
    case "remove":
      if (scene.source.length <= 1) return null;
      scene.source.splice(i, 1);
      return { structure: true, removed: true };
    default: return null;
  }
  return { structure };
}

/** Light the same way (peak `res.intensity`) after a change of how it is given. */
function setIntensityMode(s, mode, res) {
  const prof = beamProfile(s.beam_angle_deg, s.field_angle_deg);
  if (mode === "flux" && s.flux_lm == null) {
    const peak = res ? res.intensity : s.intensity ?? 1000;
    s.flux_lm = Math.round(prof ? peak * prof.solidAngleSr : peak);
    delete s.intensity;
  } else if (mode === "intensity" && s.flux_lm != null) {
    s.intensity = Number((res ? res.intensity : prof ? s.flux_lm / prof.solidAngleSr : s.flux_lm).toPrecision(5));
    delete s.flux_lm;
  }
}

const FRAME = ["roll_deg", "c0_towards"]; // only profiles and panels have a photometric frame
const DROP = {
  point: ["diameter_m", "subsources", "sampling", "panel_size_m", "panel_shape", "beam_angle_deg", "field_angle_deg", "flux_lm", "aim_at_m", "pan_deg", "tilt_deg", ...FRAME],
  soft: ["panel_size_m", "panel_shape", "beam_angle_deg", "field_angle_deg", "flux_lm", "aim_at_m", "pan_deg", "tilt_deg", ...FRAME],
  panel: ["diameter_m", "beam_angle_deg", "field_angle_deg", "flux_lm"],
  spot: ["diameter_m", "subsources", "sampling", "panel_size_m", "panel_shape", ...FRAME],
};

/** Change the type of a light, with the fields the new type needs. Returns whether the card must be rebuilt. */
function setKind(scene, s, kind, res) {
  const wasConverged = convergedOf(s);
  const was = kindOf(s);
  if (kind === was || !DROP[kind]) return false;
  const peak = res ? res.intensity : null;
  if (was === "ies") {
    delete s.ies; delete s.ies_data; delete s.ies_multiplier;
    s.intensity = Number((peak ?? 5).toPrecision(5));
  }
  if (s.flux_lm != null && kind !== "spot") {
    s.intensity = Number((peak ?? s.flux_lm / 10).toPrecision(5));
  }
  for (const k of DROP[kind]) delete s[k];
  if (kind === "point") delete s.type; else s.type = kind;
  const sub = wasConverged ? undefined : s.subsources ?? 16;
  if (kind === "soft") { s.diameter_m = 0.3; if (sub != null) s.subsources = sub; }
  if (kind === "panel") {
    s.panel_size_m = [0.6, 0.6];
    if (sub != null) s.subsources = sub;
    // (a panel takes the converged sampling only as a rectangle)
    if (s.panel_shape === "disc" && s.sampling === "converged") { delete s.sampling; s.subsources = 16; }
  }
  if (kind === "spot") { s.beam_angle_deg = 30; s.field_angle_deg = 45; }
  if ((kind === "spot" || kind === "panel") && !aimDirection(s)) s.aim_at_m = defaultAim(scene, s);
  if (s.intensity == null && s.flux_lm == null) s.intensity = photometric(scene) ? 1000 : 5;
  return was === "ies";
}

/** Make light `s` an IES source with the profile `text` (keeps its position, aim and colour). */
export function setIesProfile(s, text) {
  for (const k of ["diameter_m", "subsources", "panel_size_m", "panel_shape", "beam_angle_deg", "field_angle_deg", "flux_lm", "intensity", "ies"]) delete s[k];
  if (s.type !== "spot") delete s.type;
  s.ies_data = text;
}

function setColourMode(s, mode, res) {
  if (mode === "cct") {
    if (!(s.colour && typeof s.colour === "object" && !Array.isArray(s.colour))) s.colour = { cct_k: 3200 };
  } else if (mode === "custom") {
    // start from the colour the light has now, before its gel
    let c = res ? res.colour_linear_rgb.slice() : [1, 1, 1];
    const g = Array.isArray(s.gel) ? s.gel : gelOf(s.gel)?.transmission;
    if (g) c = c.map((x, k) => (g[k] > 1e-6 ? x / g[k] : x));
    const m = Math.max(...c, 1e-9);
    s.colour = c.map((x) => Number((x / m).toFixed(4)));
  } else if (mode === "white") {
    delete s.colour;
  } else {
    s.colour = mode;
  }
}

export function srgbEncode(l) {
  const x = Math.min(1, Math.max(0, l));
  return x <= 0.0031308 ? 12.92 * x : 1.055 * x ** (1 / 2.4) - 0.055;
}
function srgbDecode(e) {
  const x = Math.min(1, Math.max(0, e));
  return x <= 0.04045 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4;
}
/** A linear colour normalised to its largest channel, sRGB-encoded: what a swatch shows. */
export function hexOf(c) {
  const m = Math.max(c[0], c[1], c[2], 1e-9);
  return "#" + c.map((x) => Math.round(srgbEncode(x / m) * 255).toString(16).padStart(2, "0")).join("");
}
export function linearOf(hex) {
  const v = [1, 3, 5].map((k) => srgbDecode(parseInt(hex.slice(k, k + 2), 16) / 255));
  if (v.every((x) => x === 0)) return [0.001, 0.001, 0.001];
  return v.map((x) => Number(x.toFixed(4)));
}

/** The colour a light has before the server has said (name, triple, gel), linear. */
export function guessColour(s) {
  let c = [1, 1, 1];
  if (Array.isArray(s.colour)) c = s.colour;
  else if (typeof s.colour === "string") c = s.colour.startsWith("#") ? linearOf(s.colour) : namedColour(s.colour)?.linear_rgb || c;
  const g = Array.isArray(s.gel) ? s.gel : gelOf(s.gel)?.transmission;
  return g ? c.map((x, k) => x * g[k]) : c;
}

// ---------------------------------------------------------------- people and objects

const OCCLUDER_NEW = {
  person: (x) => ({ kind: "person", position_m: [x, 0, 3] }),
  box: (x) => ({ kind: "box", min_m: [x - 0.5, 0, 3.5], max_m: [x + 0.5, 0.4, 4.1] }),
  cylinder: (x) => ({ kind: "cylinder", base_m: [x, 0, 3.5], radius_m: 0.2, height_m: 1.2 }),
  sphere: (x) => ({ kind: "sphere", centre_m: [x, 1.0, 3.5], radius_m: 0.3 }),
};
export const OCCLUDER_KINDS = Object.keys(OCCLUDER_NEW);

/**
 * A new occluder of `kind` with a unique label, placed (in plan) at least
 * 1.4 m from every other occluder and light when there is such a place
 * on the stage.
 */
export function newOccluder(scene, kind) {
  const taken = scene.occluder.map((o) => o.label);
  let n = 1;
  while (taken.includes(`${kind} ${n}`)) n++;
  const others = scene.occluder.map(occluderAnchor).concat(scene.source.map((s) => s.position_m));
  const spots = [];
  for (const z of [3, 2, 4, 1.5]) for (const x of [1, -1, 2, -2, 0, 3, -3]) spots.push([x, z]);
  const free = spots.find(([x, z]) => others.every((p) => Math.hypot(p[0] - x, p[2] - z) >= 1.4)) || spots[scene.occluder.length % spots.length];
  const o = OCCLUDER_NEW[kind](0);
  moveOccluder(o, [free[0], occluderAnchor(o)[1], free[1]]);
  return { ...o, label: `${kind} ${n}` };
}

export function occluderCard(o, i) {
  const id = (k) => `o${i}-${k}`;
  const name = esc(o.label || o.kind);
  const num = (f, label, attrs, unit = "m") =>
    field(label, id(f), `<span class="inline"><input type="number" id="${id(f)}" data-f="${f}" ${attrs}><span class="unit">${unit}</span></span>`);
  let rows = "";
  if (o.kind === "box") {
    rows = `<label for="${id("minx")}">Min corner</label><span class="inline xyz">${xyz("min-", id("minx"), `the low corner of ${name}`)}<span class="unit">x, y, z m</span></span>
      <label for="${id("maxx")}">Max corner</label><span class="inline xyz">${xyz("max-", id("maxx"), `the high corner of ${name}`)}<span class="unit">x, y, z m</span></span>`;
  } else {
    const where = { person: "Stands at", cylinder: "Base", sphere: "Centre" }[o.kind] || "Position";
    rows = `<label for="${id("x")}">${where}</label><span class="inline xyz">${xyz("", id("x"), name)}<span class="unit">x, y, z m</span></span>`;
  }
  if (o.kind === "person") {
    rows += num("height_m", "Height", 'min="0.1" max="10" step="0.05"') + num("body_radius_m", "Body radius", 'min="0.01" max="5" step="0.01"') +
      num("head_radius_m", "Head radius", 'min="0.01" max="5" step="0.01"');
  }
  if (o.kind === "cylinder") rows += num("radius_m", "Radius", 'min="0.01" max="100" step="0.05"') + num("height_m", "Height", 'min="0.01" max="100" step="0.05"');
  if (o.kind === "sphere") rows += num("radius_m", "Radius", 'min="0.01" max="100" step="0.05"');
  return `<fieldset class="card" data-item="o${i}">
    <legend><input type="text" id="${id("label")}" data-f="label" aria-label="Name of ${esc(o.kind)} ${i + 1}" value="${esc(o.label || "")}" size="12"> <span class="unit">${esc(o.kind)}</span></legend>
    <div class="fields">${rows}</div>
    <button type="button" class="remove" data-f="remove">Remove ${esc(o.kind)}</button>
  </fieldset>`;
}

export function syncOccluderCard(card, o) {
  const q = (f) => card.querySelector(`[data-f="${f}"]`);
  setIfIdle(q("label"), o.label || "");
  if (o.kind === "box") {
    ["x", "y", "z"].forEach((a, k) => { setIfIdle(q(`min-${a}`), o.min_m[k]); setIfIdle(q(`max-${a}`), o.max_m[k]); });
  } else {
    const p = occluderAnchor(o);
    ["x", "y", "z"].forEach((a, k) => setIfIdle(q(a), round(p[k])));
  }
  const defaults = o.kind === "person" ? { height_m: 1.8, body_radius_m: 0.25, head_radius_m: 0.12 } : {};
  for (const f of ["height_m", "body_radius_m", "head_radius_m", "radius_m"]) if (q(f)) setIfIdle(q(f), o[f] ?? defaults[f] ?? "");
}

export function editOccluder(scene, i, f, input) {
  const o = scene.occluder[i];
  const v = Number(input.value);
  const ok = input.value.trim() !== "" && Number.isFinite(v);
  switch (f) {
    case "label": o.label = input.value; break;
    case "x": case "y": case "z": {
      if (!ok) return null;
      const p = occluderAnchor(o).slice();
      p["xyz".indexOf(f)] = v;
      moveOccluder(o, p);
      break;
    }
    case "min-x": case "min-y": case "min-z": if (ok) o.min_m["xyz".indexOf(f[4])] = v; break;
    case "max-x": case "max-y": case "max-z": if (ok) o.max_m["xyz".indexOf(f[4])] = v; break;
    case "height_m": case "body_radius_m": case "head_radius_m": case "radius_m": if (ok) o[f] = v; break;
    case "remove": scene.occluder.splice(i, 1); return { structure: true, removed: true };
    default: return null;
  }
  return { structure: false };
}

// ---------------------------------------------------------------- surfaces

const FACINGS = [
  ["0,0,-1", "towards −z (back wall)"], ["0,1,0", "up (floor)"], ["0,-1,0", "down (ceiling)"],
  ["1,0,0", "towards +x (wall at stage right)"], ["-1,0,0", "towards −x (wall at stage left)"], ["0,0,1", "towards +z (front)"],
];
const facingOf = (n) => { const u = unit(n); return u ? u.map((x) => Math.round(x * 1e6) / 1e6).join(",") : ""; };

/** The scene's surfaces, made explicit (a scene without any receives on the note's wall). */
export function explicitSurfaces(scene) {
  if (!scene.surface || !scene.surface.length) scene.surface = [JSON.parse(JSON.stringify(NOTE_WALL))];
  return scene.surface;
}

export function surfaceCard(sf, i, count) {
  const id = (k) => `f${i}-${k}`;
  const name = esc(sf.label || `surface ${i + 1}`);
  const f0 = facingOf(sf.normal);
  const custom = FACINGS.some(([v]) => v === f0) ? "" : `<option value="${f0}">custom [${sf.normal.map((x) => fmt(x)).join(", ")}]</option>`;
  return `<fieldset class="card" data-item="f${i}">
    <legend><input type="text" id="${id("label")}" data-f="label" aria-label="Name of surface ${i + 1}" value="${esc(sf.label || "")}" size="12"> <span class="unit">surface</span></legend>
    <div class="fields">
      ${field("Faces", id("n"), `<select id="${id("n")}" data-f="normal">${FACINGS.map(([v, t]) => `<option value="${v}">${t}</option>`).join("")}${custom}</select>`)}
      <label for="${id("x")}">Centre</label><span class="inline xyz">${xyz("", id("x"), `the centre of ${name}`)}<span class="unit">x, y, z m</span></span>
      ${field("Size", id("w"), `<span class="inline"><input type="number" id="${id("w")}" data-f="w" min="0.01" max="1000" step="0.1" aria-label="Width of ${name} (m)">×
        <input type="number" data-f="h" min="0.01" max="1000" step="0.1" aria-label="Height of ${name} (m)"><span class="unit">m</span></span>`)}
      ${field("Resolution", id("nx"), `<span class="inline"><input type="number" id="${id("nx")}" data-f="nx" min="1" max="4096" step="1" aria-label="Pixels across ${name}">×
        <input type="number" data-f="ny" min="1" max="4096" step="1" aria-label="Pixels up ${name}"><span class="unit">px</span></span>`)}
      ${field("Reflectance", id("rho"), `<span class="inline"><input type="number" id="${id("rho")}" data-f="reflectance" min="0" max="1" step="0.05">
        <input type="range" data-f="reflectance-range" min="0" max="1" step="0.01" aria-label="Reflectance of ${name} (slider)"><span class="unit">ρ (diffuse)</span></span>`)}
      <span class="label-like">Light</span><span class="small" data-surface-stats>–</span>
    </div>
    <button type="button" class="remove" data-f="remove" ${count <= 1 ? "disabled" : ""}>Remove surface</button>
  </fieldset>`;
}

export function syncSurfaceCard(card, sf, stats) {
  const q = (f) => card.querySelector(`[data-f="${f}"]`);
  setIfIdle(q("label"), sf.label || "");
  setIfIdle(q("normal"), facingOf(sf.normal));
  ["x", "y", "z"].forEach((a, k) => setIfIdle(q(a), sf.centre_m[k]));
  setIfIdle(q("w"), sf.size_m[0]);
  setIfIdle(q("h"), sf.size_m[1]);
  setIfIdle(q("nx"), sf.resolution[0]);
  setIfIdle(q("ny"), sf.resolution[1]);
  setIfIdle(q("reflectance"), sf.reflectance ?? 1);
  setIfIdle(q("reflectance-range"), sf.reflectance ?? 1);
  const st = card.querySelector("[data-surface-stats]");
  st.textContent = stats
    ? `E avg ${fmt(stats.illuminance.avg)} ${stats.illuminance_unit} · L avg ${fmt(stats.luminance.avg)} ${stats.luminance_unit} · ${fmt(sf.resolution[0] * sf.resolution[1], 6)} px`
    : `${sf.resolution[0] * sf.resolution[1]} px`;
}

export function editSurface(scene, i, f, input) {
  const sf = scene.surface[i];
  const v = Number(input.value);
  const ok = input.value.trim() !== "" && Number.isFinite(v);
  switch (f) {
    case "label": sf.label = input.value; return { structure: false, relabel: true };
    case "normal": {
      const n = input.value.split(",").map(Number);
      if (n.length !== 3 || n.some((x) => !Number.isFinite(x))) return null;
      sf.normal = n;
      sf.u_axis = Math.abs(n[0]) > 0.9 ? [0, 0, n[0] > 0 ? -1 : 1] : [1, 0, 0];
      break;
    }
    case "x": case "y": case "z": if (ok) sf.centre_m["xyz".indexOf(f)] = v; break;
    case "w": if (ok) sf.size_m[0] = v; break;
    case "h": if (ok) sf.size_m[1] = v; break;
    case "nx": if (ok) sf.resolution[0] = Math.max(1, Math.round(v)); break;
    case "ny": if (ok) sf.resolution[1] = Math.max(1, Math.round(v)); break;
    case "reflectance": case "reflectance-range": if (ok) { if (v === 1) delete sf.reflectance; else sf.reflectance = v; } break;
    case "remove":
      if (scene.surface.length <= 1) return null;
      scene.surface.splice(i, 1);
      return { structure: true, removed: true };
    default: return null;
  }
  return { structure: false };
}

/** Add the stage floor (see scene.js stageFloor); returns its index, or null when the caps leave no pixel. */
export function addStageFloor(scene, limits) {
  const surfaces = explicitSurfaces(scene);
  const floor = stageFloor(scene, limits);
  if (!floor) return null;
  surfaces.push(floor);
  return surfaces.length - 1;
}

/** The scene already has a floor (a surface facing up at y = 0). */
export function hasFloor(scene) {
  return (scene.surface || []).some((s) => { const n = unit(s.normal); return n && n[1] > 0.99 && Math.abs(s.centre_m[1]) < 1e-6; });
}

// ---------------------------------------------------------------- settings

/** Switch the scene's units; spots given by flux get their peak intensity (flux needs photometric units). */
export function setUnits(scene, units, resultsSources) {
  scene.settings = scene.settings || {};
  const was = scene.settings.units || "relative";
  if (was === units) return [];
  scene.settings.units = units;
  const converted = [];
  if (units === "relative") {
    scene.source.forEach((s, i) => {
      if (s.flux_lm == null) return;
      const r = resultsSources?.[i];
      const prof = beamProfile(s.beam_angle_deg, s.field_angle_deg);
      s.intensity = Number((r ? r.intensity : prof ? s.flux_lm / prof.solidAngleSr : s.flux_lm).toPrecision(5));
      delete s.flux_lm;
      converted.push(s.label || `source ${i + 1}`);
    });
  }
  return converted;
}

// ---------------------------------------------------------------- inspector: item list and messages at the fields

/** The buttons of the inspector's item list (lights, people and objects, surfaces). */
export function itemListHtml(scene, selected, swatchOf) {
  const sel = selected ? `${{ source: "s", aim: "s", occluder: "o", surface: "f" }[selected.type]}${selected.index}` : "";
  const chip = (key, label, kind, extra = "") =>
    `<button type="button" class="item-chip" role="option" data-select="${key}" aria-selected="${key === sel}">${extra}${esc(label)} <span class="kind">${esc(kind)}</span></button>`;
  const out = [];
  (scene.source || []).forEach((s, i) => out.push(chip(`s${i}`, s.label || `light ${i + 1}`, s.enabled === false ? `${kindOf(s)}, off` : kindOf(s),
    `<span class="swatch" data-bg="${swatchOf(i)}"></span>`)));
  (scene.occluder || []).forEach((o, i) => out.push(chip(`o${i}`, o.label || o.kind, o.label && o.label !== o.kind ? o.kind : "")));
  (scene.surface && scene.surface.length ? scene.surface : [NOTE_WALL]).forEach((f, i) => out.push(chip(`f${i}`, f.label || `surface ${i + 1}`, "")));
  return out.join("");
}

const XYZ = ["x", "y", "z"];
/** The `data-f` of an input for a field path below an item ("position_m[1]" → "y"), or null. */
function fieldOf(kind, rest) {
  const m = /^([a-z_]+)(?:\[(\d+)\])?/.exec(rest || "");
  if (!m) return null;
  const [, name, k] = m;
  const idx = k == null ? null : Number(k);
  const axis = idx != null && idx < 3 ? XYZ[idx] : "x";
  if (kind === "s") {
    if (name === "position_m") return axis;
    if (name === "aim_at_m") return `aim-${axis}`;
    if (name === "panel_size_m") return idx === 1 ? "panel-h" : "panel-w";
    if (name === "colour") return "colour-mode";
    if (name === "roll_deg" || name === "c0_towards") return "roll_deg";
    if (["intensity", "subsources", "diameter_m", "beam_angle_deg", "field_angle_deg", "pan_deg", "tilt_deg", "flux_lm", "ies_multiplier", "gel", "label", "type"].includes(name)) return name;
    return null;
  }
  if (kind === "o") {
    if (["position_m", "base_m", "centre_m"].includes(name)) return axis;
    if (name === "min_m" || name === "max_m") return `${name.slice(0, 3)}-${axis}`;
    return ["height_m", "body_radius_m", "head_radius_m", "radius_m", "label"].includes(name) ? name : null;
  }
  if (name === "centre_m") return axis;
  if (name === "size_m") return idx === 1 ? "h" : "w";
  if (name === "resolution") return idx === 1 ? "ny" : "nx";
  return ["reflectance", "normal", "label"].includes(name) ? name : null;
}

/**
 * Where a message about the scene field `path` ("source[1].subsources",
 * "settings.epsilon_m2", …) goes: { item: "s1" | null, input } (input may
 * be null: then the item's card as a whole).
 */
export function locateField(path) {
  if (!path) return null;
  const m = /^(source|occluder|surface)\[(\d+)\](?:\.(.*))?$/.exec(path);
  if (m) {
    const item = `${{ source: "s", occluder: "o", surface: "f" }[m[1]]}${m[2]}`;
    const f = fieldOf(item[0], m[3]);
    const card = document.querySelector(`[data-item="${item}"]`);
    const input = card && f ? card.querySelector(`[data-f="${f}"]`) : null;
    return { item, card, input };
  }
  const id = { "settings.epsilon_m2": "epsilon", "settings.exposure": "exposure-num", "settings.units": "units" }[path];
  return id ? { item: null, card: document.getElementById("settings-card"), input: document.getElementById(id) } : null;
}

/** Remove every message at a field (or those of one kind: "error" or "warning"). */
export function clearFieldMessages(kind = null) {
  document.querySelectorAll(`.field-msg${kind ? `.${kind}` : ""}`).forEach((e) => {
    const input = e.previousInput;
    if (input && kind !== "warning") input.removeAttribute("aria-invalid");
    e.remove();
  });
  if (kind !== "warning") document.querySelectorAll('[aria-invalid="true"]').forEach((e) => e.removeAttribute("aria-invalid"));
}

/**
 * Show `text` next to the input of scene field `path` (kind "error" marks
 * the input invalid; "warning" only explains). Returns the located item
 * key ("s0", …) or null when the field has no input on the page.
 */
export function showFieldMessage(path, text, kind = "error") {
  const at = locateField(path);
  if (!at || !at.card) return null;
  const msg = document.createElement("span");
  msg.className = `field-msg ${kind}`;
  msg.setAttribute("role", kind === "error" ? "alert" : "note");
  msg.dataset.field = path;
  msg.textContent = text;
  const input = at.input;
  if (input) {
    if (kind === "error") input.setAttribute("aria-invalid", "true");
    msg.previousInput = input;
    // after the row that holds the input (a grid cell of the card's fields)
    let row = input;
    while (row.parentElement && !row.parentElement.classList.contains("fields")) row = row.parentElement;
    if (row.parentElement) row.after(msg); else at.card.appendChild(msg);
  } else {
    const fields = at.card.querySelector(".fields") || at.card;
    fields.prepend(msg);
  }
  return at.item;
}

/**
 * Warnings the page can see before any render: a light that is behind a
 * surface (it sends that surface no light) or below the stage floor.
 * [{ path, text }].
 */
export function sceneWarnings(scene) {
  const out = [];
  const surfaces = scene.surface && scene.surface.length ? scene.surface : [NOTE_WALL];
  (scene.source || []).forEach((s, i) => {
    if (s.enabled === false) return;
    const p = s.position_m;
    const behind = surfaces.filter((f) => {
      const n = unit(f.normal) || [0, 0, -1];
      return (p[0] - f.centre_m[0]) * n[0] + (p[1] - f.centre_m[1]) * n[1] + (p[2] - f.centre_m[2]) * n[2] <= 0;
    }).map((f) => f.label || "surface");
    const name = s.label || `light ${i + 1}`;
    if (behind.length) {
      out.push({ path: `source[${i}].position_m[${behind.length && surfaces.find((f) => (f.label || "surface") === behind[0] && Math.abs((unit(f.normal) || [0, 0, -1])[1]) > 0.9) ? 1 : 2}]`,
        text: `${name} sends no light to the ${list(behind)}: it is behind ${behind.length > 1 ? "them" : "it"}.` });
    } else if (p[1] < 0) {
      out.push({ path: `source[${i}].position_m[1]`, text: `${name} is below the stage floor (y < 0).` });
    }
  });
  return out;
}
const list = (xs) => (xs.length <= 1 ? xs.join("") : `${xs.slice(0, -1).join(", ")} and ${xs[xs.length - 1]}`);
