// The image of a receiving surface, drawn on a canvas: tonemapped colour,
// false-colour illuminance with isolux contours, one light alone, or one
// light's visibility (penumbra map). The pixels, contours and saturation
// outline of each new image come computed from the engine's worker
// (view.js, off the main thread); the page computes them itself only when
// the view changes without a new image. Layout is read once (on resize or
// a font change), never per image, so a stream of images forces no layout.

import { paletteCss } from "./palettes.js";
import { computeView, viewKey, saturationPaths, SATURATED, niceStep, fmt } from "./view.js";

export { lum, SATURATED, saturationPaths, reinhard, srgbEncode, srgbDecode, niceStep, niceCeil, fmt, contourSegments, scaleTop } from "./view.js";

const M0 = { left: 52, right: 12, top: 8, bottom: 36 };
let M = M0;
/** Canvas text follows the page's font size ("Large text" for projectors). */
let FONT = "12px system-ui, sans-serif";
let pageK = 1;
/** Reads the page's font size (a layout read): on resize and font changes only. */
function scaleToPage(measure = true) {
  if (!measure) return pageK;
  const k = (parseFloat(getComputedStyle(document.documentElement).fontSize) || 16) / 16;
  M = { left: M0.left * k, right: M0.right, top: M0.top, bottom: M0.bottom * k };
  FONT = `${Math.round(12 * k)}px system-ui, sans-serif`;
  pageK = k;
  return k;
}

let hatchTile = null;
/** A diagonal hatch tile: black lines on transparent, readable on any colour and for every colour vision. */
function hatch(ctx) {
  if (!hatchTile) {
    hatchTile = document.createElement("canvas");
    hatchTile.width = hatchTile.height = 8;
    const t = hatchTile.getContext("2d");
    t.strokeStyle = "rgba(0,0,0,0.8)";
    t.lineWidth = 1.6;
    t.beginPath();
    t.moveTo(-2, 10); t.lineTo(10, -2);
    t.moveTo(-2, 2); t.lineTo(2, -2);
    t.moveTo(6, 10); t.lineTo(10, 6);
    t.stroke();
  }
  return ctx.createPattern(hatchTile, "repeat");
}

/** Hatch the saturated area and outline it with black-and-white dashes, in the rectangle (x, y, sx·nx, sy·ny). */
export function drawSaturation(ctx, paths, x, y, sx, sy) {
  ctx.save();
  const area = new Path2D();
  const { runs, edges } = paths;
  for (let k = 0; k < runs.length; k += 3) area.rect(x + runs[k + 1] * sx, y + runs[k] * sy, (runs[k + 2] - runs[k + 1]) * sx, sy);
  ctx.fillStyle = hatch(ctx);
  ctx.fill(area);
  ctx.beginPath();
  for (let k = 0; k < edges.length; k += 4) {
    ctx.moveTo(x + edges[k] * sx, y + edges[k + 1] * sy);
    ctx.lineTo(x + edges[k + 2] * sx, y + edges[k + 3] * sy);
  }
  ctx.lineWidth = 2;
  ctx.strokeStyle = "#000";
  ctx.stroke();
  ctx.setLineDash([4, 4]);
  ctx.strokeStyle = "#fff";
  ctx.stroke();
  ctx.restore();
}
function axisName(vec) {
  const names = ["x", "y", "z"];
  for (let i = 0; i < 3; i++) if (Math.abs(Math.abs(vec[i]) - 1) < 1e-6) return { name: names[i], i, sign: Math.sign(vec[i]) };
  return null;
}

export class WallView {
  constructor(canvas, legend) {
    this.canvas = canvas;
    this.legend = legend;
    this.surf = null;
    this.opts = null;
    this.cursor = null;
    this.image = document.createElement("canvas");
    this.lockedMax = null;
    this.info = null;
    // redraw in the next frame: drawing sets the canvas height, which would re-trigger the observer in the same frame
    let pending = 0;
    new ResizeObserver(() => { if (!pending) pending = requestAnimationFrame(() => { pending = 0; this.measure(); this.draw(); }); }).observe(canvas);
    this.box = null;
  }

  /** Read the layout the drawing needs (canvas width, font size, window height). */
  measure() {
    this.k = scaleToPage();
    this.box = { width: this.canvas.clientWidth, legendWidth: this.legend.clientWidth, innerHeight: window.innerHeight, large: document.documentElement.classList.contains("large") };
    return this.box;
  }

  /** The layout read last; read again when the window or the text size changed. */
  layout() {
    const b = this.box;
    if (!b || b.innerHeight !== window.innerHeight || b.large !== document.documentElement.classList.contains("large")) return this.measure();
    return b;
  }

  /**
   * New data (decoded surface of a render) or new view options. `pre`:
   * the view the engine's worker computed with the image ({ key, rgba,
   * info }), used when it was computed for these options.
   */
  set(surf, opts, pre = null) {
    this.surf = surf;
    this.opts = opts;
    this.compute(pre);
    this.draw();
    this.drawLegend();
  }

  /** The options of the view (with the locked scale, if any), as the worker gets them. */
  viewOptions(opts) {
    return { ...opts, lockedMax: opts.lockScale ? this.lockedMax : null };
  }

  /** Fill the offscreen image and the contours: from the worker's view, or computed here. */
  compute(pre = null) {
    const s = this.surf;
    if (!s) return;
    const o = this.viewOptions(this.opts);
    const t0 = performance.now();
    const fits = (p) => p && p.key === viewKey(o) && p.rgba.length === 4 * s.nx * s.ny;
    if (!s.rgb) {
      // a drag frame that is only the worker's image: drawn again as it is; another
      // view of it cannot be computed here, so the page asks for the whole frame
      if (!fits(pre)) pre = this.imageOnly && this.imageOnly.surf === s && fits(this.imageOnly.pre) ? this.imageOnly.pre : null;
      if (!pre) { if (this.onNeedWhole) this.onNeedWhole(); return; }
      this.imageOnly = { surf: s, pre };
    } else {
      this.imageOnly = null;
    }
    const fresh = !fits(pre);
    const v = fresh ? computeView(s, o, false) : pre;
    this.lastCompute = { inWorker: !fresh, ms: fresh ? performance.now() - t0 : pre.ms };
    if (v.info.field && o.lockScale && !this.lockedMax) this.lockedMax = v.info.max;
    if (!o.lockScale) this.lockedMax = null;
    this.image.width = s.nx;
    this.image.height = s.ny;
    this.image.getContext("2d").putImageData(new ImageData(v.rgba, s.nx, s.ny), 0, 0);
    this.info = v.info;
  }

  /** Image area in CSS pixels: {x, y, w, h}. */
  area() {
    const box = this.layout();
    let w = Math.max(50, box.width - M.left - M.right);
    const s = this.surf;
    const aspect = s ? s.height_m / s.width_m : 0.5;
    const maxH = this.maxHeight || Math.max(200, 0.62 * box.innerHeight);
    if (w * aspect > maxH) w = maxH / aspect; // a deep floor should not push everything off screen
    return { x: M.left, y: M.top, w, h: w * aspect };
  }

  pixelAt(clientX, clientY) {
    if (!this.surf) return null;
    const rect = this.canvas.getBoundingClientRect();
    const a = this.area();
    const x = clientX - rect.left - a.x, y = clientY - rect.top - a.y;
    if (x < 0 || y < 0 || x >= a.w || y >= a.h) return null;
    return { row: Math.floor((y / a.h) * this.surf.ny), col: Math.floor((x / a.w) * this.surf.nx) };
  }

  setCursor(p) {
    this.cursor = p;
    this.draw();
  }

  draw() {
    const cv = this.canvas;
    const a = this.area();
    this.k = scaleToPage(false);
    const cssW = this.box.width;
    const cssH = a.h + M.top + M.bottom;
    const dpr = window.devicePixelRatio || 1;
    const W = Math.round(cssW * dpr), H = Math.round(cssH * dpr);
    const hCss = `${cssH}px`;
    if (this.heightCss !== hCss) { cv.style.height = hCss; this.heightCss = hCss; }
    if (cv.width !== W || cv.height !== H) { cv.width = W; cv.height = H; }
    const ctx = cv.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, cssW, cssH);
    const s = this.surf;
    if (!s) return;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.image, a.x, a.y, a.w, a.h);
    const sx = a.w / s.nx, sy = a.h / s.ny;
    // contours
    if (this.info && this.info.segs && this.info.segs.length) {
      ctx.save();
      ctx.lineJoin = "round";
      for (const pass of [0, 1]) {
        ctx.beginPath();
        for (const { segs } of this.info.segs) {
          for (let k = 0; k < segs.length; k += 4) {
            ctx.moveTo(a.x + segs[k] * sx, a.y + segs[k + 1] * sy);
            ctx.lineTo(a.x + segs[k + 2] * sx, a.y + segs[k + 3] * sy);
          }
        }
        ctx.strokeStyle = pass === 0 ? "rgba(0,0,0,0.85)" : "rgba(255,255,255,0.95)";
        ctx.lineWidth = pass === 0 ? 3 : 1.3;
        ctx.stroke();
      }
      // one label per level, spread along the width
      ctx.font = FONT;
      ctx.textBaseline = "middle";
      const placed = []; // label boxes drawn so far: a label that would overlap one is left out
      this.info.segs.forEach(({ L, segs }, k) => {
        if (!segs.length) return;
        const tx = s.nx * (0.15 + (0.7 * (k + 0.5)) / this.info.segs.length), ty = s.ny * 0.5;
        let best = -1, bd = Infinity;
        for (let j = 0; j < segs.length; j += 4) {
          const mx = (segs[j] + segs[j + 2]) / 2, my = (segs[j + 1] + segs[j + 3]) / 2;
          const d = (mx - tx) ** 2 + ((my - ty) * 2) ** 2;
          if (d < bd) { bd = d; best = j; }
        }
        const x = a.x + ((segs[best] + segs[best + 2]) / 2) * sx, y = a.y + ((segs[best + 1] + segs[best + 3]) / 2) * sy;
        const text = fmt(L);
        const w = ctx.measureText(text).width + 6;
        if (placed.some(([px, py, pw]) => Math.abs(px - x) < (pw + w) / 2 + 2 && Math.abs(py - y) < 18)) return;
        placed.push([x, y, w]);
        ctx.fillStyle = "rgba(0,0,0,0.75)";
        ctx.fillRect(x - w / 2, y - 8, w, 16);
        ctx.fillStyle = "#fff";
        ctx.textAlign = "center";
        ctx.fillText(text, x, y);
      });
      ctx.restore();
    }
    if (this.opts.markSaturation && this.info && this.info.satPaths) drawSaturation(ctx, this.info.satPaths, a.x, a.y, sx, sy);
    this.drawCachedAxes(ctx, a, W, H, dpr);
    if (this.cursor) {
      const { row, col } = this.cursor;
      const x = a.x + (col + 0.5) * sx, y = a.y + (row + 0.5) * sy;
      ctx.save();
      for (const [col2, lw] of [["#000", 3], ["#ffd23f", 1.5]]) {
        ctx.strokeStyle = col2; ctx.lineWidth = lw;
        ctx.beginPath();
        ctx.moveTo(x - 12, y); ctx.lineTo(x - 4, y); ctx.moveTo(x + 4, y); ctx.lineTo(x + 12, y);
        ctx.moveTo(x, y - 12); ctx.lineTo(x, y - 4); ctx.moveTo(x, y + 4); ctx.lineTo(x, y + 12);
        ctx.stroke();
      }
      ctx.restore();
    }
  }

  /**
   * The axes (ticks, numbers, names) drawn once into a canvas of their own
   * and copied into the margins for each image: their text is the dearest
   * part of drawing an image, and it changes only with the surface, the
   * layout or the text size, not during a drag. The axes lie in the left
   * and bottom margins only, so only those strips are copied.
   */
  drawCachedAxes(ctx, a, W, H, dpr) {
    const s = this.surf;
    const key = JSON.stringify([W, H, dpr, a.x, a.y, a.w, a.h, FONT, this.k, s.u, s.v, s.centre_m, s.width_m, s.height_m]);
    if (this.axesKey !== key) {
      if (!this.axes) this.axes = document.createElement("canvas");
      this.axes.width = W;
      this.axes.height = H;
      const c = this.axes.getContext("2d");
      c.setTransform(dpr, 0, 0, dpr, 0, 0);
      c.clearRect(0, 0, W, H);
      this.drawAxes(c, a);
      this.axesKey = key;
    }
    const left = Math.min(W, Math.ceil(a.x * dpr)), top = Math.max(0, Math.floor((a.y + a.h) * dpr));
    ctx.save();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    if (left > 0 && H > 0) ctx.drawImage(this.axes, 0, 0, left, H, 0, 0, left, H);
    if (top < H && W > 0) ctx.drawImage(this.axes, 0, top, W, H - top, 0, top, W, H - top);
    ctx.restore();
  }

  drawAxes(ctx, a) {
    const s = this.surf;
    ctx.save();
    ctx.fillStyle = "#c8ccd4";
    ctx.strokeStyle = "#8a909a";
    ctx.font = FONT;
    const au = axisName(s.u), av = axisName(s.v);
    // along u (columns): world coordinate when u is along an axis
    const uStep = niceStep(s.width_m, Math.max(3, Math.round(a.w / 70)));
    const u0 = au ? s.centre_m[au.i] * au.sign - s.width_m / 2 : -s.width_m / 2;
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (let t = Math.ceil(u0 / uStep - 1e-9) * uStep; t <= u0 + s.width_m + 1e-9; t += uStep) {
      const x = a.x + ((t - u0) / s.width_m) * a.w;
      ctx.beginPath(); ctx.moveTo(x, a.y + a.h); ctx.lineTo(x, a.y + a.h + 5); ctx.stroke();
      ctx.fillText(fmt(au ? t * au.sign : t), x, a.y + a.h + 7);
    }
    ctx.textAlign = "right";
    ctx.fillText(au ? `${au.name} (m)` : "u from centre (m)", a.x + a.w, a.y + a.h + 7 + 14 * this.k);
    const vStep = niceStep(s.height_m, Math.max(2, Math.round(a.h / 50)));
    const v0 = av ? s.centre_m[av.i] * av.sign - s.height_m / 2 : -s.height_m / 2;
    ctx.textBaseline = "middle";
    for (let t = Math.ceil(v0 / vStep - 1e-9) * vStep; t <= v0 + s.height_m + 1e-9; t += vStep) {
      const y = a.y + a.h - ((t - v0) / s.height_m) * a.h;
      ctx.beginPath(); ctx.moveTo(a.x - 5, y); ctx.lineTo(a.x, y); ctx.stroke();
      ctx.fillText(fmt(av ? t * av.sign : t), a.x - 7, y);
    }
    ctx.save();
    ctx.translate(12 * this.k, a.y + a.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = "center";
    ctx.fillText(av ? `${av.name} (m)` : "v from centre (m)", 0, 0);
    ctx.restore();
    ctx.restore();
  }

  drawLegend() {
    const el = this.legend;
    const info = this.info, o = this.opts;
    if (!info) { el.textContent = ""; this.legendKey = null; return; }
    // rebuilt only when what it shows changes (not for every image of a drag)
    const n = this.surf.nx * this.surf.ny;
    const key = JSON.stringify([info.mode, info.max, info.levels, info.palette, info.note, info.field, o.exposure, o.units, o.lockScale, o.contours,
      o.markSaturation, o.sourceLabel, info.satCount ? ((info.satCount / n) * 100).toFixed(1) : 0, o.clipping && o.clipping.flagged ? o.clipping.saturated_fraction.toFixed(3) : null,
      this.layout().legendWidth, scaleToPage(false)]);
    if (key === this.legendKey) return;
    this.legendKey = key;
    el.textContent = "";
    const p = document.createElement("p");
    p.className = "small";
    if (info.mode === "colour" || info.mode === "source-colour") {
      p.textContent = `Tonemapped colour (Reinhard x/(1+x) after exposure ×${fmt(o.exposure)}, sRGB, as in the PNG); false colour shows values.`;
      el.appendChild(p);
      const n = this.surf.nx * this.surf.ny;
      if (info.satCount && o.markSaturation) {
        const w = document.createElement("p");
        w.className = "small saturation-legend";
        const sw = document.createElement("canvas");
        sw.width = 28; sw.height = 16;
        sw.className = "hatch-swatch";
        sw.setAttribute("aria-hidden", "true");
        const c = sw.getContext("2d");
        c.fillStyle = "#f4f4f4"; c.fillRect(0, 0, 28, 16);
        drawSaturation(c, saturationPaths(new Uint8Array([1]), 1, 1), 2, 2, 24, 12);
        w.appendChild(sw);
        w.appendChild(document.createTextNode(
          ` Hatched, with a black-and-white outline: the display saturates there (a channel ≥ ${SATURATED} after tonemapping), ` +
          `${((info.satCount / n) * 100).toFixed(1)} % of ${info.mode === "colour" ? "the surface" : "this light's image"}. Differences there cannot be seen: lower the exposure or use false colour.`));
        el.appendChild(w);
      } else if (o.clipping && o.clipping.flagged) {
        const w = document.createElement("p");
        w.className = "small warn";
        w.textContent = `⚠ ${(o.clipping.saturated_fraction * 100).toFixed(1)} % of the surface is displayed as (nearly) flat white: lower the exposure or use false colour.`;
        el.appendChild(w);
      }
      return;
    }
    if (!info.field) { p.textContent = info.note; el.appendChild(p); return; }
    const cv = document.createElement("canvas");
    const k = scaleToPage(false);
    const cssW = Math.max(200, this.layout().legendWidth || 400), cssH = 26 + 14 * k;
    const dpr = window.devicePixelRatio || 1;
    cv.width = cssW * dpr; cv.height = cssH * dpr;
    cv.style.height = `${cssH}px`;
    cv.setAttribute("role", "img");
    el.appendChild(cv);
    const ctx = cv.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const x0 = 10, x1 = cssW - 14, barH = 14;
    for (let x = x0; x < x1; x++) {
      ctx.fillStyle = paletteCss(info.palette, (x - x0) / (x1 - x0));
      ctx.fillRect(x, 2, 1.5, barH);
    }
    ctx.strokeStyle = "#000"; ctx.strokeRect(x0, 2, x1 - x0, barH);
    ctx.fillStyle = "#e8e8e8"; ctx.strokeStyle = "#e8e8e8";
    ctx.font = FONT; ctx.textAlign = "center"; ctx.textBaseline = "top";
    // marks at the contour levels; labels where they do not collide
    const ticks = [0, ...info.levels, info.max];
    let lastX = -Infinity;
    ticks.forEach((t, k) => {
      const x = x0 + (t / info.max) * (x1 - x0);
      ctx.beginPath(); ctx.moveTo(x, 2); ctx.lineTo(x, barH + 6); ctx.stroke();
      const label = fmt(t);
      const w = ctx.measureText(label).width;
      const last = k === ticks.length - 1;
      const nextX = last ? Infinity : x0 + (ticks[k + 1] / info.max) * (x1 - x0);
      if (x - lastX < w + 8 || (!last && k > 0 && nextX - x < w + 8 && k === ticks.length - 2)) return;
      ctx.fillText(label, Math.min(x1 - w / 2, Math.max(x0 + w / 2, x)), barH + 8);
      lastX = x;
    });
    const unit = o.units || "rel.";
    if (info.mode === "visibility") {
      p.textContent = `Visibility v of “${o.sourceLabel}”: the fraction of the light that arrives (cividis: dark = hidden, light = fully seen). ` +
        `Lines at v = ${info.levels.map((x) => fmt(x)).join(", ")}: umbra ≤ ${fmt(info.levels[0])}, shadow < ${fmt(info.levels[1])}, penumbra < ${fmt(info.levels[2])}. ` +
        "Hatched grey: the light sends nothing there.";
      cv.setAttribute("aria-label", "Colour scale from 0 (dark blue) to 1 (yellow)");
    } else {
      const what = info.mode === "illuminance" ? "Illuminance E" : `Illuminance E of “${o.sourceLabel}” alone`;
      p.textContent = `${what}, ${unit} (viridis, 0 to ${fmt(info.max)} ${unit}${o.lockScale ? ", locked" : ""}). ` +
        (o.contours ? `Isolux lines every ${fmt(info.levels.length ? info.levels[0] : info.max)} ${unit}${unit.endsWith(".") ? "" : "."}` : "") + (info.note ? ` ${info.note}` : "");
      cv.setAttribute("aria-label", `Colour scale from 0 to ${fmt(info.max)} ${unit}`);
    }
    el.appendChild(p);
  }
}
