// The image of a receiving surface as the Lab shows it, computed from the
// engine's float layers: tonemapped colour, false-colour illuminance with
// isolux contours, one light alone, or one light's visibility (penumbra
// map). The engine's worker computes it for each new image (off the main
// thread, during a drag), the page only when the view changes without a
// new image. Plain functions, no DOM: the same file runs in the worker and
// in the page.

import { PALETTES } from "./palettes.js";

export const lum = (r, g, b) => 0.2126 * r + 0.7152 * g + 0.0722 * b;
/** Tonemapped value at which the display counts as saturated (the results' clipping uses the same). */
export const SATURATED = 0.98;

export const reinhard = (x) => (x > 0 ? x / (1 + x) : 0);
export function srgbEncode(l) {
  const x = Math.min(1, Math.max(0, l));
  return x <= 0.0031308 ? 12.92 * x : 1.055 * x ** (1 / 2.4) - 0.055;
}
export function srgbDecode(e) {
  const x = Math.min(1, Math.max(0, e));
  return x <= 0.04045 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4;
}

/** "Nice" step for about `n` divisions of `range`. */
export function niceStep(range, n = 6) {
  if (!(range > 0)) return 1;
  const raw = range / n;
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * p >= raw * 0.999) return m * p;
  return 10 * p;
}
/** A round number ≥ v (for the top of a scale). */
export function niceCeil(v) {
  if (!(v > 0)) return 1;
  const s = niceStep(v, 5);
  return Math.ceil(v / s - 1e-9) * s;
}
export function fmt(v, digits = 3) {
  if (!Number.isFinite(v)) return "–";
  digits = Math.min(21, Math.max(1, Math.round(digits) || 3));
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e7 || a < 0.001) return v.toExponential(2);
  if (a >= 1000) {
    // 11 300 rather than 1.13e+4: candela, lumens and lux run into thousands
    const r = Number(v.toPrecision(Math.max(digits, 3)));
    return (r < 0 ? "−" : "") + String(Math.round(Math.abs(r))).replace(/\B(?=(\d{3})+(?!\d))/g, "\u202f");
  }
  return Number(v.toPrecision(digits)).toString();
}

/**
 * The saturated pixels of a mask (1 = saturated), in pixel-grid units:
 * `runs` [row, col0, col1) per row, and the outline `edges` [x1, y1, x2, y2]
 * between saturated and other pixels (or the image border).
 */
export function saturationPaths(mask, nx, ny) {
  const runs = [], edges = [];
  const at = (r, c) => r >= 0 && r < ny && c >= 0 && c < nx && mask[r * nx + c] === 1;
  for (let r = 0; r < ny; r++) {
    let c0 = -1;
    for (let c = 0; c <= nx; c++) {
      const on = c < nx && mask[r * nx + c] === 1;
      if (on && c0 < 0) c0 = c;
      if (!on && c0 >= 0) { runs.push(r, c0, c); c0 = -1; }
      if (!on) continue;
      if (!at(r - 1, c)) edges.push(c, r, c + 1, r);
      if (!at(r + 1, c)) edges.push(c, r + 1, c + 1, r + 1);
      if (!at(r, c - 1)) edges.push(c, r, c, r + 1);
      if (!at(r, c + 1)) edges.push(c + 1, r, c + 1, r + 1);
    }
  }
  return { runs, edges };
}

/** Line segments [x1, y1, x2, y2] (pixel-grid units) where field f crosses L. */
export function contourSegments(f, nx, ny, L) {
  return contourSegmentsAll(f, nx, ny, [L])[0];
}

/**
 * The segments of every level at once (one array per level): one pass over
 * the cells, each cell looked at only for the levels between its corners
 * (levels ascending, as the views make them; any order works, slower).
 * No allocation per cell: this runs for every image of a drag.
 *
 * With ascending levels, each value's band is found once per pixel (how
 * many levels are ≤ it; NaN has a band of its own), and a cell is looked
 * at only when its corners' bands differ: level k crosses a cell exactly
 * when lo < L_k ≤ hi, i.e. band(lo) ≤ k < band(hi), and the band of the
 * cell's smallest (largest) corner is the smallest (largest) of the four.
 * The same cells, levels and segments in the same order as looking at
 * every cell, at a fraction of the cost (most cells lie between two
 * levels).
 */
export function contourSegmentsAll(f, nx, ny, levels) {
  const outs = levels.map(() => []);
  const nl = levels.length;
  const sorted = levels.every((L, k) => k === 0 || L >= levels[k - 1]);
  if (!sorted || nl > 254) return contourCells(f, nx, ny, levels, outs, sorted);
  const NAN_BAND = 255;
  const band = new Uint8Array(nx * ny);
  for (let i = 0, n = nx * ny; i < n; i++) {
    const v = f[i];
    if (v !== v) { band[i] = NAN_BAND; continue; }
    let k = 0;
    while (k < nl && levels[k] <= v) k++;
    band[i] = k;
  }
  for (let r = 0; r + 1 < ny; r++) {
    const top = r * nx, bot = top + nx;
    let qb = band[top], qe = band[bot];
    for (let c = 0; c + 1 < nx; c++) {
      const qa = qb, qd = qe;
      qb = band[top + c + 1];
      qe = band[bot + c + 1];
      if (qa === qb && qa === qd && qa === qe) continue;
      // NaN corners (a light that sends nothing there): no line
      if (qa === NAN_BAND || qb === NAN_BAND || qd === NAN_BAND || qe === NAN_BAND) continue;
      let k0 = qa < qb ? qa : qb, k1 = qa < qb ? qb : qa;
      if (qd < k0) k0 = qd; else if (qd > k1) k1 = qd;
      if (qe < k0) k0 = qe; else if (qe > k1) k1 = qe;
      const a = f[top + c], b = f[top + c + 1], d = f[bot + c], e = f[bot + c + 1];
      for (let k = k0; k < k1; k++) cell(outs[k], a, b, d, e, c + 0.5, r + 0.5, levels[k]);
    }
  }
  return outs;
}

/** Every cell looked at for every level between its corners (levels in any order). */
function contourCells(f, nx, ny, levels, outs, sorted) {
  const nl = levels.length;
  for (let r = 0; r + 1 < ny; r++) {
    const top = r * nx, bot = top + nx;
    let b = f[top], e = f[bot];
    for (let c = 0; c + 1 < nx; c++) {
      const a = b, d = e;
      b = f[top + c + 1];
      e = f[bot + c + 1];
      // NaN corners (a light that sends nothing there): no line
      if (a !== a || b !== b || d !== d || e !== e) continue;
      const lo = Math.min(a, b, d, e), hi = Math.max(a, b, d, e);
      if (lo === hi) continue;
      for (let k = 0; k < nl; k++) {
        const L = levels[k];
        if (L > hi) { if (sorted) break; continue; }
        if (L <= lo) continue;
        cell(outs[k], a, b, d, e, c + 0.5, r + 0.5, L);
      }
    }
  }
  return outs;
}

/** The segments of one cell (corners a b / d e, top-left at x0, y0) at level L. */
function cell(out, a, b, d, e, x0, y0, L) {
  const idx = (a >= L ? 8 : 0) | (b >= L ? 4 : 0) | (e >= L ? 2 : 0) | (d >= L ? 1 : 0);
  if (idx === 0 || idx === 15) return;
  const t = (p, q) => (q === p ? 0.5 : (L - p) / (q - p));
  // the crossing on each side: top (x, y0), right (x0 + 1, y), bottom (x, y0 + 1), left (x0, y)
  const T = 1, R = 2, B = 3, Lf = 4;
  const x = (side) => (side === T ? x0 + t(a, b) : side === R ? x0 + 1 : side === B ? x0 + t(d, e) : x0);
  const y = (side) => (side === T ? y0 : side === R ? y0 + t(b, e) : side === B ? y0 + 1 : y0 + t(a, d));
  const seg = (p, q) => out.push(x(p), y(p), x(q), y(q));
  const high = (a + b + d + e) / 4 >= L;
  switch (idx) {
    case 1: case 14: seg(Lf, B); break;
    case 2: case 13: seg(B, R); break;
    case 3: case 12: seg(Lf, R); break;
    case 4: case 11: seg(T, R); break;
    case 6: case 9: seg(T, B); break;
    case 7: case 8: seg(Lf, T); break;
    case 5: if (high) { seg(Lf, T); seg(B, R); } else { seg(T, R); seg(Lf, B); } break;
    case 10: if (high) { seg(T, R); seg(Lf, B); } else { seg(Lf, T); seg(B, R); } break;
    default: break;
  }
}

/**
 * Top of the false-colour scale: the largest value `m`, a percentile of the
 * field (`o.range` "p99", "p95": a small hot spot is left out, so the
 * shadows get colours), or `o.rangeMax` ("manual").
 */
export function scaleTop(field, m, o) {
  if (o.range === "manual" && o.rangeMax > 0) return o.rangeMax;
  const q = { p99: 0.99, p95: 0.95 }[o.range];
  if (!q || !field.length) return m;
  const sorted = Float32Array.from(field).sort();
  return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))] || m;
}

/** What a view depends on besides the image: the worker's view is used only when these match the page's. */
export function viewKey(o) {
  const cr = o.criteria || {};
  return JSON.stringify([o.surface, o.mode, o.source, o.exposure, !!o.contours, o.range, o.rangeMax, o.lockScale ? o.lockedMax : null,
    cr.umbra_visibility, cr.shadow_visibility, cr.penumbra_visibility]);
}

/** A palette as 256 RGBA pixels (alpha 255) in 32-bit words of the machine's byte order, made once. */
const WORDS = {};
function rgbaWords(name) {
  if (WORDS[name]) return WORDS[name];
  const lut = PALETTES[name];
  const w = new Uint32Array(256);
  const b = new Uint8Array(w.buffer);
  for (let k = 0; k < 256; k++) { b[4 * k] = lut[3 * k]; b[4 * k + 1] = lut[3 * k + 1]; b[4 * k + 2] = lut[3 * k + 2]; b[4 * k + 3] = 255; }
  return (WORDS[name] = w);
}
/**
 * Math.round(y) for y ≥ 0 (and NaN for NaN), without calling it (several
 * times slower in the false-colour loop): floor(y + 0.5), less one where
 * the sum itself was rounded up to the next integer (y just below a half,
 * as 0.49999999999999994). Tested against Math.round (browser_view.rs).
 */
export function roundHalfUp(y) {
  const x = Math.floor(y + 0.5);
  return y < x - 0.5 ? x - 1 : x;
}

/** The pixel of a NaN value: black, alpha 255 (the channels of an undefined palette entry are 0). */
const NAN_PIXEL = new Uint32Array(new Uint8Array([0, 0, 0, 255]).buffer)[0];

/**
 * The view of surface `s` ({ nx, ny, rgb, rgba, layers }) with options `o`
 * ({ mode, source, exposure, contours, range, rangeMax, lockScale,
 * lockedMax, criteria }). `flip`: the surface is shown mirrored (from its
 * lit side) and `s` is not mirrored yet: the view is mirrored here.
 * Returns { rgba (the image's pixels), info } with info = { mode, field
 * (true when there is a scalar field), levels, max, palette, segs [{ L,
 * segs }], note, satCount, satPaths }.
 */
export function computeView(s, o, flip = false) {
  const nx = s.nx, ny = s.ny, n = nx * ny;
  const px = new Uint8ClampedArray(4 * n);
  // where pixel i of `s` goes in the image
  const to = flip ? (i) => { const r = (i / nx) | 0; return r * nx + (nx - 1 - (i - r * nx)); } : (i) => i;
  const exp = o.exposure;
  let field = null, levels = [], max = 0, palette = "viridis", note = "";
  const mode = o.mode;
  const layer = s.layers ? s.layers.find((l) => l.source === o.source) || null : null;
  const needsLayer = mode !== "colour" && mode !== "illuminance";
  if (needsLayer && !layer) {
    // the chosen light is off: nothing of it reaches the surface
    for (let i = 0; i < n; i++) { px[4 * i] = 40; px[4 * i + 1] = 40; px[4 * i + 2] = 40; px[4 * i + 3] = 255; }
    return { rgba: px, info: { mode, field: null, levels: [], max: 0, palette, segs: [], note: "This light is off: it sends nothing.", satCount: 0, satPaths: null } };
  }
  let sat = null, satCount = 0;
  if (mode === "colour" && s.rgba) {
    // the engine's display pixels (Reinhard, sRGB: the PNG's), and where they saturate
    if (flip) for (let i = 0; i < n; i++) { const j = 4 * to(i); px[j] = s.rgba[4 * i]; px[j + 1] = s.rgba[4 * i + 1]; px[j + 2] = s.rgba[4 * i + 2]; px[j + 3] = 255; }
    else px.set(s.rgba);
    sat = new Uint8Array(n);
    const t = SATURATED / (1 - SATURATED); // x/(1+x) ≥ 0.98 ⟺ x ≥ 49
    const rgb = s.rgb;
    for (let i = 0; i < n; i++) {
      if (rgb[3 * i] * exp >= t || rgb[3 * i + 1] * exp >= t || rgb[3 * i + 2] * exp >= t) { sat[to(i)] = 1; satCount++; }
    }
  } else if (mode === "colour" || mode === "source-colour") {
    const c = layer ? layer.colour : null;
    sat = new Uint8Array(n);
    for (let i = 0; i < n; i++) {
      let r, g, b;
      if (mode === "colour") { r = s.rgb[3 * i]; g = s.rgb[3 * i + 1]; b = s.rgb[3 * i + 2]; }
      else { const e = layer.unoccluded[i] * layer.visibility[i]; r = e * c[0]; g = e * c[1]; b = e * c[2]; }
      const tr = reinhard(r * exp), tg = reinhard(g * exp), tb = reinhard(b * exp);
      const j = 4 * to(i);
      px[j] = Math.round(srgbEncode(tr) * 255);
      px[j + 1] = Math.round(srgbEncode(tg) * 255);
      px[j + 2] = Math.round(srgbEncode(tb) * 255);
      px[j + 3] = 255;
      // the display saturates: some channel at ≥ 0.98 after tonemapping (as the results' clipping counts it)
      if (tr >= SATURATED || tg >= SATURATED || tb >= SATURATED) { sat[to(i)] = 1; satCount++; }
    }
  } else if (mode === "illuminance" || mode === "source-illuminance") {
    field = new Float32Array(n);
    const rgb = s.rgb;
    if (mode === "illuminance" && !flip) for (let i = 0; i < n; i++) field[i] = lum(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
    else if (mode === "illuminance") for (let i = 0; i < n; i++) field[to(i)] = lum(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
    else {
      const y = lum(...layer.colour);
      for (let i = 0; i < n; i++) field[to(i)] = layer.unoccluded[i] * layer.visibility[i] * y;
    }
    let m = 0;
    for (let i = 0; i < n; i++) if (field[i] > m) m = field[i];
    max = o.lockScale && o.lockedMax ? o.lockedMax : niceCeil(scaleTop(field, m, o));
    // one 32-bit store a pixel from the palette's 256 RGBA words (the same bytes as channel by channel)
    const lut = rgbaWords("viridis");
    const px32 = new Uint32Array(px.buffer, px.byteOffset, n);
    for (let i = 0; i < n; i++) {
      const y = (field[i] / max) * 255;
      const x = roundHalfUp(y);
      // NaN (no value) stays transparent black with full alpha, as before
      px32[i] = y >= 0 ? lut[x <= 255 ? x : 255] : y < 0 ? lut[0] : NAN_PIXEL;
    }
    const step = niceStep(max, 6);
    for (let v = step; v < max - 1e-9 * max; v += step) levels.push(Number(v.toPrecision(6)));
    if (m > max) note = `Values above ${fmt(max)} (up to ${fmt(m)}) are shown in the top colour.`;
  } else if (mode === "visibility") {
    palette = "cividis";
    field = new Float32Array(n);
    const lut = PALETTES.cividis;
    for (let i = 0; i < n; i++) {
      const u = layer.unoccluded[i];
      const j = to(i);
      if (u > 0) {
        const v = layer.visibility[i];
        field[j] = v;
        const k = Math.max(0, Math.min(255, Math.round(v * 255)));
        px[4 * j] = lut[3 * k]; px[4 * j + 1] = lut[3 * k + 1]; px[4 * j + 2] = lut[3 * k + 2];
      } else {
        field[j] = NaN;
        const r = Math.floor(j / nx), c = j % nx;
        const hatch = (r + c) % 6 < 2 ? 90 : 55;
        px[4 * j] = hatch; px[4 * j + 1] = hatch; px[4 * j + 2] = hatch;
      }
      px[4 * j + 3] = 255;
    }
    max = 1;
    const cr = o.criteria || {};
    levels = [cr.umbra_visibility ?? 0.02, cr.shadow_visibility ?? 0.5, cr.penumbra_visibility ?? 0.98];
  }
  const all = o.contours && field ? contourSegmentsAll(field, nx, ny, levels) : null;
  const segs = all ? levels.map((L, k) => ({ L, segs: all[k] })) : [];
  return { rgba: px, info: { mode, field: !!field, levels, max, palette, segs, note, satCount, satPaths: satCount ? saturationPaths(sat, nx, ny) : null } };
}
