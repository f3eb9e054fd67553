// Reasons in plain words: which rule of each criteria set fired and why
// (from the results JSON and its criteria), the help texts behind the "?"
// marks, and one "what to try" line per preset.

import { esc } from "./stage.js";
import { fmt } from "./wall.js";

const list = (xs) => (xs.length <= 1 ? xs.join("") : `${xs.slice(0, -1).join(", ")} and ${xs[xs.length - 1]}`);
const pct = (x) => `${(x * 100).toFixed(1)} %`;
const on = (r, s) => (r.surfaces.length > 1 ? ` on “${esc(s.surface)}”` : "");

/** The label of source `i` (the results name each source once, at the top, and refer to it by index). */
export const srcLabel = (r, i) => (r.sources[i] ? r.sources[i].label : `source ${i}`);
/** The labels of the sources at `indices`. */
export const srcLabels = (r, indices) => indices.map((i) => srcLabel(r, i));
/** A geometry entry's sentence with the labels put into its template (one pass). */
export function geometryText(r, s, g) {
  const names = { source: srcLabel(r, g.source_index), occluder: (r.occluders[g.occluder_index] || {}).label || `occluder ${g.occluder_index}`, surface: s.surface };
  return g.explanation_template.replace(/\{(source|occluder|surface)\}/g, (_, k) => names[k]);
}

/** Reasons of the physical verdict: one short line per rule, fired or not. */
export function physicalReasons(r) {
  const c = r.criteria;
  const fired = new Set(r.verdict.physical.paths);
  const out = [];
  const casting = r.surfaces.map((s) => ({ s, who: srcLabels(r, s.shadows.source_indices_casting_shadows) }));
  const most = casting.reduce((a, b) => (b.who.length > a.who.length ? b : a), casting[0]);
  const need = c.multiple_shadow_sources;
  if (fired.has("multiple_shadows")) {
    out.push({ fired: true, text: `Shadows from ${most.who.length} lights (${list(most.who.map(esc))})${on(r, most.s)}: the rule needs ≥ ${need}; one point source casts one.` });
  } else {
    const n = most ? most.who.length : 0;
    out.push({ fired: false, text: `Shadows: ${n ? `only ${list(most.who.map(esc))} casts one` : "none"} (the rule needs ≥ ${need} lights casting them).` });
  }
  const pen = [];
  for (const s of r.surfaces) for (const x of s.sources) if (x.penumbra_width && x.penumbra_width.measured_mean_m != null) pen.push({ s, x });
  const wide = pen.filter((p) => p.x.penumbra_width.measured_mean_m >= c.min_penumbra_width_m);
  if (fired.has("penumbra")) {
    const p = wide[0] || pen[0];
    out.push({ fired: true, text: p ? `Penumbra: ${esc(srcLabel(r, p.x.source_index))}'s shadow edge is ${fmt(p.x.penumbra_width.measured_mean_m)} m wide (≥ ${fmt(c.min_penumbra_width_m)} m); a point source's is sharp.` : "Penumbra: a soft shadow edge; a point source's is sharp." });
  } else {
    out.push({ fired: false, text: `Penumbra: none, the edges are sharp (< ${fmt(c.min_penumbra_width_m)} m).` });
  }
  const mix = r.surfaces.find((s) => s.colour_mixing.detected);
  if (fired.has("colour_mixing") && mix) {
    const z = mix.colour_mixing.zones.find((q) => q.source_indices.length > 1);
    out.push({ fired: true, text: `Colour mixing: ${z ? list(srcLabels(r, z.source_indices).map(esc)) : "lights of different colours"} each give ≥ ${pct(c.mixing_min_share)} on ${fmt(mix.colour_mixing.mixing_area_m2)} m²${on(r, mix)}; one source has one colour.` });
  } else {
    out.push({ fired: false, text: "Colour mixing: none (no two clearly different colours meet)." });
  }
  return out;
}

/** Reasons of the note-v0.1 verdict (the note's rules as written, on the tonemapped image). */
export function noteReasons(r) {
  const c = r.criteria;
  const fired = new Set(r.verdict["note-v0.1"].paths);
  const out = [];
  const best = (f) => r.surfaces.reduce((a, b) => (f(b) > f(a) ? b : a), r.surfaces[0]);
  const sh = best((s) => s.note_v0_1.shadow_count);
  const n = sh.note_v0_1.shadow_count;
  if (fired.has("multiple_shadows")) {
    out.push({ fired: true, text: `“Multiple shadows”: the note's literal rule is “shadows ≥ ${c.note_shadow_count}”, so ${n === 1 ? "one shadow fires it" : `${n} shadows fire it`} (${n} region${n === 1 ? "" : "s"} ≥ ${c.note_min_region_pixels} px${on(r, sh)}).` });
  } else {
    out.push({ fired: false, text: `“Multiple shadows”: ${n} region${n === 1 ? "" : "s"} ≥ ${c.note_min_region_pixels} px (needs ≥ ${c.note_shadow_count}).` });
  }
  const gb = best((s) => s.note_v0_1.gradient_band_fraction);
  if (fired.has("penumbra")) {
    out.push({ fired: true, text: `“Penumbra”: ${pct(gb.note_v0_1.gradient_band_fraction)} of pixels in the gradient band ${c.note_gradient_low}–${c.note_gradient_high} (needs ≥ ${pct(c.note_penumbra_fraction)}).` });
  } else {
    out.push({ fired: false, text: `“Penumbra”: ${pct(gb.note_v0_1.gradient_band_fraction)} in the gradient band (needs ${pct(c.note_penumbra_fraction)}).` });
  }
  const mx = best((s) => s.note_v0_1.mixing_pixels);
  if (fired.has("colour_mixing")) {
    const lights = r.sources.filter((s) => s.enabled).length;
    out.push({ fired: true, text: `“Colour mixing”: ${mx.note_v0_1.mixing_pixels} px have all three channels > ${c.note_mixing_channel_min} (needs ${c.note_mixing_min_pixels}); ${lights <= 1 ? `white light has all three above ${c.note_mixing_channel_min}, so the rule fires on one white light.` : "white light passes this too, mixed or not."}` });
  } else {
    out.push({ fired: false, text: `“Colour mixing”: ${mx.note_v0_1.mixing_pixels} px with all channels > ${c.note_mixing_channel_min} (needs ${c.note_mixing_min_pixels}).` });
  }
  return out;
}

/** One verdict box with its reasons. */
export function verdictHtml(title, v, reasons, help) {
  const refuted = v.m1 === "refuted";
  return `<div class="verdict ${v.m1}" data-verdict="${esc(title)}">
    <div class="verdict-head"><span class="muted small">${esc(title)}</span>${helpMark(help)}</div>
    <div class="big" title="M1: the light comes from one ideal point source">${refuted ? "✗ M1 refuted" : "✓ M1 supported"}</div>
    <ul class="reasons">${reasons.map((x) => `<li class="${x.fired ? "fired" : "quiet"}">${x.fired ? "<b>✗</b> " : "<span aria-hidden=\"true\">·</span> "}${x.text}</li>`).join("")}</ul></div>`;
}

/** Help texts (tooltips and the help panel). */
export const HELP = {
  m1: "M1 is the note's hypothesis: “the light comes from one ideal point source”. A criteria set refutes it when one of its rules fires.",
  physical: "Physical criteria: measured on the linear light (visibility and illuminance), independent of exposure. Shadows from ≥ 2 lights, a soft shadow edge (penumbra) or lights of different colours meeting each refute M1.",
  note: "note-v0.1: the note's rules as written, applied to the tonemapped image (so they depend on exposure). Some fire where physics would not: one shadow counts as “shadows ≥ 1”, and white light passes the colour rule.",
  u0: "U0 = Emin / Eavg: uniformity of the illuminance. 1 is perfectly even; a shadow makes it small.",
  epsilon: "ε in 1/(r² + ε): keeps the inverse-square law finite when a light touches the surface. 1e-4 m² changes nothing at stage distances.",
  subsources: "Sub-sources: a soft light or panel is sampled as this many point lights (the note's method). More samples, smoother penumbra, slower render. Tick \"converged\" (sampling = \"converged\" in a scene file) for the limit of many sub-sources: the exact penumbra of a soft disc or a rectangular panel, slower to render. A scene file that gives a soft light or panel no sub-sources gets it converged.",
  beam: "Beams on a wall: a spot's 50 % edge on a flat wall looks narrower than its beam angle (a 40° beam shows 36.7° on a facing wall: cos³θ falloff); measure beams on a sphere. An IES profile's C0 plane points along the fixture's up (the short tick labelled C0 in the stage views; by default world up for a horizontal aim, upstage for a downlight), C90 is up × aim: a downlight with C0 upstage throws C90 to stage right. The roll field turns the profile about its aim (positive: counter-clockwise seen from behind the fixture).",
  penumbra: "Penumbra: the half-shadow where part of a soft light is hidden. A point light casts none: its shadow edge is sharp.",
  reinhard: "Reinhard tonemapping x/(1+x) per channel after exposure maps any brightness into the display's 0–1, as the PNG does. Exposure changes only the picture, not the physics.",
  exposure: "Exposure multiplies the light before tonemapping: display only (it also changes what the note's image rules see).",
  lock: "Lock scale keeps the false-colour scale while you move lights, so brighter and darker can be compared.",
  range: "Scale top: ‘max’ uses the brightest pixel; a percentile ignores a small hot spot so the shadows get colours; ‘manual’ takes your number.",
};

export const helpMark = (text) => (text ? `<button type="button" class="help-mark" title="${esc(text)}" aria-label="${esc(text)}">?</button>` : "");

/** What a student can try with each preset (one line). */
export const TRY = {
  "note-a": "Try: drag the point light sideways and watch its one shadow move the other way; make it soft in the inspector and a penumbra appears.",
  "note-b": "Try: drag the key light across the plan; its shadow crosses the wall. Switch a light off and count the shadows again.",
  "note-c": "Try: as loaded the lights are high and cast no shadow on the wall: lower them in the side view, or add the floor (“+ Floor” in the inspector), to see coloured shadows.",
  "note-a-floor": "Try: choose the floor above the image: the shadow on the floor and on the wall come from the same light; drag the light in the side view.",
  followspot: "Try: drag the spot's aim (⊕) off the singer and watch the beam and field edges; zoom out (wheel or −) to see the spot 12 m away.",
  "cross-light": "Try: the two aim points sit on top of each other: click once for one, again at the same spot for the other, then drag it.",
};
