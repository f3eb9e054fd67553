// Plan (x–z, from above) and side (z–y, from stage left) views of the
// stage, as SVG, drawn in SCAENA's viewpoint convention (docs/STAGES.md):
// the plan is seen from above with the audience at the bottom, so +z
// (towards the wall) is up the page and +x (stage right) is to the LEFT;
// the side view is seen from stage left (from −x): +z to the right, y up.
//
// Each view has its own camera (centre and scale): it changes only when
// the user zooms, pans or fits, never during a drag, so a drag maps the
// same cursor spot to the same stage point all the way. Lights, aim points
// and occluders are focusable groups (arrow keys move them); the pointer is
// handled by the view itself, which knows every item under the cursor:
// pressing again at the same spot picks the next one.

import { surfaceFrame, surfacesOf, aimDirection, aimHandle, aimable, coneEdges, rayHit, panelOutline, frameC0, add, scale } from "./scene.js";

const SVG_NS = "http://www.w3.org/2000/svg";
const MARGIN0 = { left: 34, right: 8, top: 20, bottom: 30 };
/** Margins of the drawings, scaled with the page's font size ("Large text"). */
let MARGIN = MARGIN0;
/** Grid step of snapping (m). */
export const SNAP_M = 0.1;

/** The point of an occluder that a drag moves (all its points move with it). */
export function occluderAnchor(o) {
  switch (o.kind) {
    case "person": return o.position_m;
    case "cylinder": return o.base_m;
    case "sphere": return o.centre_m;
    case "box": return o.min_m.map((a, i) => (a + o.max_m[i]) / 2);
    default: return [0, 0, 0];
  }
}

/** Move an occluder so that its anchor is at `p` (in place). */
export function moveOccluder(o, p) {
  const a = occluderAnchor(o);
  const d = p.map((v, i) => v - a[i]);
  const add = (q) => q.map((v, i) => round(v + d[i]));
  switch (o.kind) {
    case "person": o.position_m = add(o.position_m); break;
    case "cylinder": o.base_m = add(o.base_m); break;
    case "sphere": o.centre_m = add(o.centre_m); break;
    case "box": o.min_m = add(o.min_m); o.max_m = add(o.max_m); break;
    default: break;
  }
}

/**
 * A rendered surface as it is drawn: seen from its lit side (right on the
 * page = v × n = −u), so its columns are reversed and its u axis flipped.
 * The raw outputs keep their own convention (column 0 = smallest u); only
 * the view is mirrored. For the note's wall this is the audience's view,
 * +x to the left.
 */
export function mirrorSurface(s) {
  if (s.mirrored) return s;
  const flip = (a, k) => {
    const out = new a.constructor(a.length);
    for (let r = 0; r < s.ny; r++) {
      const row = r * s.nx;
      for (let c = 0; c < s.nx; c++) {
        const from = (row + c) * k, to = (row + s.nx - 1 - c) * k;
        for (let j = 0; j < k; j++) out[to + j] = a[from + j];
      }
    }
    return out;
  };
  return {
    ...s,
    mirrored: true,
    u: s.u.map((x) => -x || 0),
    rgb: flip(s.rgb, 3),
    ...(s.rgba ? { rgba: flip(s.rgba, 4) } : {}),
    layers: s.layers.map((l) => ({ ...l, unoccluded: flip(l.unoccluded, 1), visibility: flip(l.visibility, 1) })),
  };
}

/** Where a surface is seen from, in words, for its heading. */
export function seenFrom(s) {
  const n = s.normal || [0, 0, -1];
  if (n[2] < -0.9) return "seen from the audience (+x to the left)";
  if (n[1] > 0.9) return "seen from above (audience at the bottom, +x to the left)";
  if (n[1] < -0.9) return "seen from below";
  return "seen from its lit side";
}

/** `v` rounded to a multiple of `step` (never -0). */
export function round(v, step = 0.001) {
  return Number((Math.round(v / step) * step).toFixed(3)) || 0;
}

/** Occluder solids for drawing: { type: 'cyl'|'sphere'|'box', ... }. */
function solids(o) {
  const label = o.label || o.kind;
  switch (o.kind) {
    case "person": {
      const h = o.height_m ?? 1.8, r = o.body_radius_m ?? 0.25, hr = o.head_radius_m ?? 0.12;
      const [x, y, z] = o.position_m;
      return { label, parts: [
        { type: "cyl", base: [x, y, z], r, h, cls: "body" },
        { type: "sphere", c: [x, y + h - 0.1, z], r: hr, cls: "head" },
      ] };
    }
    case "cylinder": return { label, parts: [{ type: "cyl", base: o.base_m, r: o.radius_m, h: o.height_m, cls: "body" }] };
    case "sphere": return { label, parts: [{ type: "sphere", c: o.centre_m, r: o.radius_m, cls: "body" }] };
    case "box": return { label, parts: [{ type: "box", min: o.min_m, max: o.max_m, cls: "body" }] };
    default: return { label, parts: [] };
  }
}

/** Corners and frame of a surface (world), from its scene-file description. */
export const surfaceCorners = surfaceFrame;

/** Sources whose aim point is drawn and can be moved. */
const hasHandle = (s) => aimable(s) && !!aimDirection(s);

/** Where the ray from `s` through `p` meets the plane of surface `sf` (or null). */
function hitPlane(s, p, sf) {
  const dir = p.map((x, i) => x - s[i]);
  const denom = dir[0] * sf.n[0] + dir[1] * sf.n[1] + dir[2] * sf.n[2];
  if (Math.abs(denom) < 1e-9) return null;
  const t = ((sf.c[0] - s[0]) * sf.n[0] + (sf.c[1] - s[1]) * sf.n[1] + (sf.c[2] - s[2]) * sf.n[2]) / denom;
  if (t <= 1) return null;
  return s.map((x, i) => x + t * dir[i]);
}

/** A light's label right of its marker, or left of it when it would run off the view. */
function labelText(x, y, text, right) {
  const l = labelAt(x, y, text, right);
  return `<text class="label" x="${l.x}" y="${l.y}"${l.end ? ' text-anchor="end"' : ""}>${esc(text)}</text>`;
}

/** Where `labelText` puts a label: { x, y, end (anchored at its end) }. */
function labelAt(x, y, text, right) {
  const end = x + 12 + text.length * 7.5 > right;
  // below the marker when it sits at the top of the drawing
  return { x: end ? x - 12 : x + 12, y: y - 10 < MARGIN.top + 12 ? y + 22 : y - 10, end };
}

/** Replace the content of `g` only when it changes (saves style and paint work during a drag). */
function setHtml(g, html) {
  if (g.lastHtml === html) return;
  g.lastHtml = html;
  g.innerHTML = html;
}

/** An SVG element as markup (attribute values and text escaped), as `el` would make it. */
function svgTag(tag, attrs, text = null) {
  let m = `<${tag}`;
  for (const [k, v] of Object.entries(attrs)) m += ` ${k}="${esc(v)}"`;
  return text == null ? `${m}/>` : `${m}>${esc(text)}</${tag}>`;
}

/** Set an attribute only when its value changes (an unchanged drawing then touches nothing). */
function setAttr(e, k, v) {
  const s = String(v);
  if (e.getAttribute(k) !== s) e.setAttribute(k, s);
}

function el(tag, attrs = {}, parent = null) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (parent) parent.appendChild(e);
  return e;
}

export function esc(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
}

function niceStep(range) {
  const raw = range / 8;
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

/**
 * One view of the stage. `kind` is "plan" (horizontal x, drawn with +x to
 * the left; vertical z) or "side" (horizontal z, vertical y). `hooks`:
 * { scene(), colourOf(i), move(item, worldPoint, done), select(item),
 * selected(), snap() (snapping on?), dragging(on) }.
 */
export class StageView {
  constructor(svg, kind, hooks) {
    this.svg = svg;
    this.kind = kind;
    this.hooks = hooks;
    this.cam = null; // { ch, cv, s }: world centre (view coordinates) and pixels per metre
    this.size = [400, 300];
    this.gridLayer = el("g", { class: "grid-layer" }, svg);
    this.back = el("g", { class: "back" }, svg);
    this.front = el("g", { class: "front" }, svg);
    this.tip = el("g", { class: "hover-tip", "pointer-events": "none" }, svg);
    this.groups = new Map();
    this.drag = null;
    this.pan = null;
    this.touches = new Map();
    this.hoverKey = null;
    this.rect = null;
    this.measure();
    new ResizeObserver((entries) => {
      const r = entries[0].contentRect;
      if (Math.abs(r.width - this.size[0]) < 0.5 && Math.abs(r.height - this.size[1]) < 0.5) return;
      this.measure(r);
      if (this.lastScene) this.redraw();
    }).observe(svg);
    const forget = () => { this.rect = null; };
    window.addEventListener("scroll", forget, { passive: true, capture: true });
    window.addEventListener("resize", forget);
    svg.addEventListener("pointerdown", (ev) => this.onDown(ev));
    svg.addEventListener("pointermove", (ev) => this.onMove(ev));
    // During a drag, the pointer's moves as they arrive (`pointerrawupdate`,
    // not held back to the next animation frame as `pointermove` is): the
    // engine starts on a move up to a frame sooner, and gets every move of a
    // mouse faster than the page draws frames. The `pointermove` that follows
    // finds the item already there and does nothing.
    if ("onpointerrawupdate" in svg) svg.addEventListener("pointerrawupdate", (ev) => { if (this.drag && this.drag.id === ev.pointerId) this.onMove(ev); });
    svg.addEventListener("pointerup", (ev) => this.onUp(ev));
    svg.addEventListener("pointercancel", (ev) => this.onUp(ev, true));
    svg.addEventListener("pointerleave", () => { if (!this.drag) this.setHover(null); });
    svg.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const [x, y] = this.local(ev);
      this.zoomAt(x, y, Math.exp(-Math.max(-200, Math.min(200, ev.deltaY)) * 0.002));
    }, { passive: false });
  }

  /** Size of the drawing (CSS pixels = SVG units). */
  measure(r = null) {
    const b = r || this.svg.getBoundingClientRect();
    const k = (parseFloat(getComputedStyle(document.documentElement).fontSize) || 16) / 16;
    MARGIN = { left: MARGIN0.left * k, right: MARGIN0.right, top: MARGIN0.top * k, bottom: MARGIN0.bottom * k };
    const before = this.cam ? this.plotArea() : null;
    this.size = [Math.max(120, b.width), Math.max(90, b.height)];
    if (before) {
      // a new size keeps the stage area in view: same centre, scale by the smaller change
      const a = this.plotArea();
      const f = Math.min((a.x1 - a.x0) / Math.max(1, before.x1 - before.x0), (a.y1 - a.y0) / Math.max(1, before.y1 - before.y0));
      if (f > 0 && Number.isFinite(f)) this.cam = { ...this.cam, s: Math.max(2, Math.min(2000, this.cam.s * f)) };
    }
    this.svg.setAttribute("viewBox", `0 0 ${this.size[0].toFixed(1)} ${this.size[1].toFixed(1)}`);
    this.rect = null;
    this.gridFor = null;
  }

  /** The SVG's client rectangle, read once per gesture (or after a scroll or resize). */
  clientRect() {
    if (!this.rect) this.rect = this.svg.getBoundingClientRect();
    return this.rect;
  }

  /** Horizontal and vertical world coordinates of a point. */
  hv(p) { return this.kind === "plan" ? [p[0], p[2]] : [p[2], p[1]]; }

  /** A world point with the view's two coordinates replaced. */
  withHv(p, h, v) {
    return this.kind === "plan" ? [h, p[1], v] : [p[0], v, h];
  }

  axisNames() { return this.kind === "plan" ? ["x", "z"] : ["z", "y"]; }

  /** +1 when the horizontal world axis runs to the right on the page, −1 when to the left (the plan's x). */
  get hSign() { return this.kind === "plan" ? -1 : 1; }

  plotArea() {
    const [W, H] = this.size;
    return { x0: MARGIN.left, y0: MARGIN.top, x1: W - MARGIN.right, y1: H - MARGIN.bottom };
  }

  /** The points a fit shows: lights, aim points, occluders, surfaces. */
  scenePoints(scene) {
    const pts = [];
    for (const s of scene.source || []) {
      pts.push(this.hv(s.position_m));
      if (hasHandle(s)) pts.push(this.hv(aimHandle(s, scene)));
    }
    for (const o of scene.occluder || []) pts.push(this.hv(occluderAnchor(o)));
    for (const s of surfacesOf(scene)) for (const c of surfaceCorners(s).corners) pts.push(this.hv(c));
    return pts;
  }

  /**
   * Show the whole scene (with `force`, or when the view has no camera yet).
   * Never called by a drag: the camera stays as the user left it.
   */
  fit(scene, force = false) {
    if (this.cam && !force) return;
    const pts = this.scenePoints(scene);
    let [h0, h1, v0, v1] = this.kind === "plan" ? [-3.5, 3.5, -0.5, 5.5] : [-0.5, 5.5, 0, 3.6];
    for (const [h, v] of pts) {
      h0 = Math.min(h0, h - 0.5); h1 = Math.max(h1, h + 0.5);
      v0 = Math.min(v0, v - 0.4); v1 = Math.max(v1, v + 0.7);
    }
    if (this.kind === "side") v0 = Math.min(v0, 0);
    const a = this.plotArea();
    const s = Math.min((a.x1 - a.x0) / (h1 - h0), (a.y1 - a.y0) / (v1 - v0));
    this.cam = { ch: (h0 + h1) / 2, cv: (v0 + v1) / 2, s: Math.max(2, Math.min(2000, s)) };
    this.gridFor = null;
  }

  /** Fit and redraw (the "fit" button). */
  fitNow() {
    this.fit(this.hooks.scene(), true);
    this.redraw();
  }

  /** Zoom by `f` about the drawing point (x, y), which stays where it is. */
  zoomAt(x, y, f) {
    if (!this.cam) return;
    const [h, v] = this.fromSvg([x, y]);
    const s = Math.max(2, Math.min(2000, this.cam.s * f));
    const a = this.plotArea();
    const px0 = (a.x0 + a.x1) / 2, py0 = (a.y0 + a.y1) / 2;
    this.cam = { s, ch: h - (this.hSign * (x - px0)) / s, cv: v + (y - py0) / s };
    this.gridFor = null;
    this.redraw();
  }

  /** Zoom about the middle of the drawing (the + and − buttons). */
  zoomBy(f) {
    const a = this.plotArea();
    this.zoomAt((a.x0 + a.x1) / 2, (a.y0 + a.y1) / 2, f);
  }

  redraw() {
    if (this.lastScene) this.draw(this.hooks.scene(), this.lastSurface);
  }

  toSvg([h, v]) {
    const c = this.cam, a = this.plotArea();
    return [(a.x0 + a.x1) / 2 + this.hSign * (h - c.ch) * c.s, (a.y0 + a.y1) / 2 - (v - c.cv) * c.s];
  }

  fromSvg([x, y]) {
    const c = this.cam, a = this.plotArea();
    return [c.ch + (this.hSign * (x - (a.x0 + a.x1) / 2)) / c.s, c.cv - (y - (a.y0 + a.y1) / 2) / c.s];
  }

  /** The stage area the view shows: { h0, h1, v0, v1 } (world, view coordinates). */
  visible() {
    const a = this.plotArea();
    const p = this.fromSvg([a.x0, a.y1]), q = this.fromSvg([a.x1, a.y0]);
    return { h0: Math.min(p[0], q[0]), h1: Math.max(p[0], q[0]), v0: Math.min(p[1], q[1]), v1: Math.max(p[1], q[1]) };
  }

  /** Viewport (client) coordinates of the world point with view coordinates [h, v]. */
  clientOf(hv) {
    const r = this.svg.getBoundingClientRect();
    const [x, y] = this.toSvg(hv);
    return [r.left + x, r.top + y];
  }

  /** Drawing coordinates of a pointer event. */
  local(ev) {
    const r = this.clientRect();
    return [ev.clientX - r.left, ev.clientY - r.top];
  }

  /** Grid, ticks, axis names and stage directions: redrawn only when the camera or the size changes. */
  drawGrid() {
    const key = `${this.cam.ch},${this.cam.cv},${this.cam.s},${this.size}`;
    if (this.gridFor === key) return;
    this.gridFor = key;
    const g = this.gridLayer;
    g.textContent = "";
    const a = this.plotArea();
    const vis = this.visible();
    const grid = el("g", { class: "grid" }, g);
    const step = niceStep(Math.max(vis.h1 - vis.h0, vis.v1 - vis.v0));
    const labelEvery = Math.max(1, Math.round(Math.max(1, 45 / (step * this.cam.s))));
    const [hn, vn] = this.axisNames();
    const lab = (v) => { const r = Math.round(v / step); return r % labelEvery === 0; };
    const num = (v) => String(Number(v.toFixed(3)) || 0);
    for (let h = Math.ceil(vis.h0 / step) * step; h <= vis.h1 + 1e-9; h += step) {
      const [x] = this.toSvg([h, 0]);
      el("line", { x1: x, x2: x, y1: a.y0, y2: a.y1, class: Math.abs(h) < 1e-9 ? "axis" : "" }, grid);
      if (lab(h)) { const t = el("text", { x, y: a.y1 + 13, "text-anchor": "middle" }, grid); t.textContent = num(h); }
    }
    for (let v = Math.ceil(vis.v0 / step) * step; v <= vis.v1 + 1e-9; v += step) {
      const [, y] = this.toSvg([0, v]);
      el("line", { x1: a.x0, x2: a.x1, y1: y, y2: y, class: Math.abs(v) < 1e-9 ? "axis" : "" }, grid);
      if (lab(v)) { const t = el("text", { x: a.x0 - 4, y: y + 4, "text-anchor": "end" }, grid); t.textContent = num(v); }
    }
    const text = (x, y, s, cls, anchor = "start") => { const t = el("text", { x, y, class: cls, "text-anchor": anchor }, g); t.textContent = s; return t; };
    // stage directions in the margins, clear of the items
    if (this.kind === "plan") {
      text(a.x0 + 2, a.y1 + 26, `← +${hn} (m)`, "axis-label");
      text(a.x0 - 30, a.y0 - 6, `${vn} ↑ (m)`, "axis-label");
      text(a.x0 + 1.3 * MARGIN.left, a.y0 - 6, "← stage right (+x)", "direction");
      text(a.x1, a.y0 - 6, "stage left (−x) →", "direction", "end");
      text((a.x0 + a.x1) / 2 + 20, a.y1 + 26, "audience ↓", "direction", "middle");
    } else {
      text(a.x1, a.y1 + 26, `${hn} (m) →`, "axis-label", "end");
      text(a.x0 - 30, a.y0 - 6, `${vn} ↑ (m)`, "axis-label");
      text(a.x0 + 2, a.y1 + 26, "← audience", "direction");
      const [, y0] = this.toSvg([0, 0]);
      if (y0 > a.y0 && y0 < a.y1) el("line", { x1: a.x0, x2: a.x1, y1: y0, y2: y0, class: "floor-line" }, g);
    }
    const clip = el("clipPath", { id: `clip-${this.kind}` }, g);
    el("rect", { x: a.x0, y: a.y0, width: a.x1 - a.x0, height: a.y1 - a.y0 }, clip);
  }

  /**
   * Surfaces and rays: computed every time as markup, put in the DOM only
   * when it changed (a drag in the plan leaves the side view's rays as
   * they are: nothing of it is styled, laid out or painted again).
   */
  drawBack(scene, surfaceIndex) {
    this.drawGrid();
    const g = this.back;
    setAttr(g, "clip-path", `url(#clip-${this.kind})`);
    const out = [];
    const files = surfacesOf(scene);
    const surfs = files.map(surfaceCorners);
    const labels = [];
    surfs.forEach((sf, i) => {
      const pts = sf.corners.map((c) => this.toSvg(this.hv(c)));
      out.push(svgTag("polygon", { points: pts.map((p) => p.join(",")).join(" "), class: "surface-shape" + (i === surfaceIndex ? " current" : "") }));
      // seen face-on: the label inside, at its bottom edge; seen edge-on as a horizontal
      // line: above its left end (below when there is no room); as an upright line: left of its middle
      let area = 0;
      for (let k = 0; k < 4; k++) { const [p, q] = [pts[k], pts[(k + 1) % 4]]; area += p[0] * q[1] - q[0] * p[1]; }
      const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
      const [left, right, top, bottom] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
      const faceOn = Math.abs(area) / 2 > 400;
      const name = files[i].label || `surface ${i + 1}`;
      const w = name.length * 7;
      let cx, y, anchor = "middle";
      if (faceOn) { cx = (left + right) / 2; y = bottom - 6; }
      else if (right - left >= bottom - top) { cx = Math.max(left, MARGIN.left) + 4 + w / 2; y = top - 6 > MARGIN.top + 28 ? top - 6 : bottom + 14; }
      else { cx = left - 6 - w / 2; y = (Math.max(top, MARGIN.top) + Math.min(bottom, this.size[1] - MARGIN.bottom)) / 2; }
      while (labels.some(([lx, ly, lw]) => Math.abs(lx - cx) < (lw + w) / 2 && Math.abs(ly - y) < 13)) y += faceOn ? -14 : 14;
      labels.push([cx, y, w]);
      this.surfaceLabels = labels;
      out.push(svgTag("text", { x: cx, y, "text-anchor": "middle", class: "surface-label" }, name));
    });
    // rays from each light through each occluder's middle to the current surface
    const sf = surfs[surfaceIndex];
    if (sf) {
      for (const s of scene.source || []) {
        if (s.enabled === false) continue;
        for (const o of scene.occluder || []) {
          const a = occluderAnchor(o);
          const mid = o.kind === "person" ? [a[0], a[1] + (o.height_m ?? 1.8) / 2, a[2]] : a;
          const hit = hitPlane(s.position_m, mid, sf);
          if (!hit) continue;
          const [x1, y1] = this.toSvg(this.hv(s.position_m));
          const [x2, y2] = this.toSvg(this.hv(hit));
          out.push(svgTag("line", { x1, y1, x2, y2, class: "ray" }));
        }
      }
    }
    this.drawBeams(scene, surfs, out);
    setHtml(g, out.join(""));
  }

  /** Aim lines, beam (50 %) and field (10 %) cones of spots, panel outlines. */
  drawBeams(scene, surfs, out) {
    const w = this.kind === "plan" ? [0, 1, 0] : [1, 0, 0];
    (scene.source || []).forEach((s, i) => {
      const d = aimDirection(s);
      if (!d || !aimable(s)) return;
      const col = this.hooks.colourOf(i);
      const off = s.enabled === false ? " off" : "";
      const p = s.position_m;
      const [x0, y0] = this.toSvg(this.hv(p));
      const line = (q, cls) => {
        const [x1, y1] = this.toSvg(this.hv(q));
        out.push(svgTag("line", { x1: x0, y1: y0, x2: x1, y2: y1, class: cls + off, stroke: col, "data-source": i }));
      };
      const h = aimHandle(s, scene);
      if (h) line(h, "aim-line");
      if (s.type === "spot" && s.beam_angle_deg > 0 && s.field_angle_deg > 0) {
        for (const [deg, cls] of [[s.beam_angle_deg, "beam-edge"], [s.field_angle_deg, "field-edge"]]) {
          const alpha = Math.min(89, deg / 2) * Math.PI / 180;
          for (const e of coneEdges(d, alpha, w)) {
            const t = rayHit(p, e, surfs) ?? 8;
            line(add(p, scale(e, Math.min(t, 40))), cls);
          }
        }
      }
      if (s.type === "panel") {
        const pts = panelOutline(s);
        if (pts) out.push(svgTag("polygon", { points: pts.map((q) => this.toSvg(this.hv(q)).join(",")).join(" "), class: "panel-shape" + off, stroke: col }));
      }
      // The photometric frame: a short tick towards C0 (an IES profile's C0
      // plane, a panel's height), foreshortened; none when C0 is along the line of sight.
      const c0 = frameC0(s);
      if (c0) {
        const [cx, cy] = this.toSvg(this.hv(add(p, c0)));
        const len = Math.hypot(cx - x0, cy - y0), seen = len / this.cam.s;
        if (seen >= 1 / 6) {
          const [ux, uy] = [(cx - x0) / len, (cy - y0) / len], [a, b] = [10, 10 + 16 * seen];
          out.push(svgTag("line", { x1: x0 + ux * a, y1: y0 + uy * a, x2: x0 + ux * b, y2: y0 + uy * b, class: "c0-tick" + off, stroke: col, "stroke-width": 3, "stroke-linecap": "round", "data-source": i }));
          out.push(svgTag("text", { x: x0 + ux * (b + 9), y: y0 + uy * (b + 9) + 4, "text-anchor": "middle", class: "c0-label" + off, "data-source": i }, "C0"));
        }
      }
    });
  }

  /** Draw everything (keeps the item groups, so focus survives). */
  draw(scene, surfaceIndex = 0) {
    if (!this.cam) this.fit(scene, true);
    this.lastScene = scene;
    this.lastSurface = surfaceIndex;
    this.drawBack(scene, surfaceIndex);
    const want = [];
    (scene.source || []).forEach((s, i) => want.push({ key: `s${i}`, type: "source", index: i }));
    (scene.occluder || []).forEach((o, i) => want.push({ key: `o${i}`, type: "occluder", index: i }));
    (scene.source || []).forEach((s, i) => { if (hasHandle(s)) want.push({ key: `a${i}`, type: "aim", index: i }); });
    const keys = new Set(want.map((w) => w.key));
    for (const [k, g] of this.groups) if (!keys.has(k)) { g.remove(); this.groups.delete(k); }
    // occluders below lights; a group is only moved in the DOM when the
    // order changes (moving a node would take the keyboard focus away)
    const order = ["occluder", "aim", "source"];
    want.sort((a, b) => order.indexOf(a.type) - order.indexOf(b.type) || a.index - b.index);
    want.forEach((w, k) => {
      let g = this.groups.get(w.key);
      if (!g) {
        g = this.makeGroup(w);
        this.groups.set(w.key, g);
      }
      if (this.front.children[k] !== g) this.front.insertBefore(g, this.front.children[k] || null);
      this.fill(g, w, scene);
      g.classList.toggle("hover", w.key === this.hoverKey);
    });
    this.separateLabels();
    setAttr(this.front, "clip-path", `url(#clip-${this.kind})`);
  }

  /** Move labels down that would sit on an earlier one (items that line up in this view). */
  separateLabels() {
    // surface labels (centred boxes) first: item labels move off them
    const placed = (this.surfaceLabels || []).map(([cx, y, w]) => [cx - w / 2, y, w]);
    for (const g of this.front.children) {
      const t = g.querySelector("text.label");
      if (!t) continue;
      const x = Number(t.getAttribute("x"));
      const w = (t.textContent.length * 7.2);
      const x0 = t.getAttribute("text-anchor") === "end" ? x - w : x;
      let y = Number(t.getAttribute("data-y") || t.getAttribute("y"));
      setAttr(t, "data-y", y);
      while (placed.some(([px, py, pw]) => x0 < px + pw + 4 && px < x0 + w + 4 && Math.abs(py - y) < 14)) y += 15;
      setAttr(t, "y", y);
      placed.push([x0, y, w]);
    }
  }

  makeGroup(w) {
    const g = el("g", { tabindex: 0, role: "button", "data-key": w.key, "data-kind": this.kind });
    g.addEventListener("keydown", (ev) => this.onKey(ev, g));
    g.addEventListener("focus", () => { if (!this.drag) this.hooks.select(this.itemOf(g), false); });
    return g;
  }

  itemOf(g) {
    const key = g.getAttribute("data-key");
    return { type: { s: "source", a: "aim", o: "occluder" }[key[0]], index: Number(key.slice(1)) };
  }

  pointOf(item, scene) {
    if (item.type === "source") return scene.source[item.index].position_m;
    if (item.type === "aim") return aimHandle(scene.source[item.index], scene);
    return occluderAnchor(scene.occluder[item.index]);
  }

  /** A person-readable name of an item. */
  nameOf(item, scene) {
    if (item.type === "source") return `${scene.source[item.index].label || `light ${item.index + 1}`} (light)`;
    if (item.type === "aim") return `aim of ${scene.source[item.index].label || `light ${item.index + 1}`}`;
    const o = scene.occluder[item.index];
    return `${o.label || o.kind} (${o.kind})`;
  }

  fill(g, w, scene) {
    const sel = this.hooks.selected();
    const selected = !!sel && sel.type === w.type && sel.index === w.index;
    const off = w.type !== "occluder" && scene.source[w.index].enabled === false;
    setAttr(g, "class", `item ${w.type === "occluder" ? "person" : w.type}${selected ? " selected" : ""}${off ? " off" : ""}`);
    const [hn, vn] = this.axisNames();
    const right = this.size[0] - MARGIN.right;
    if (w.type === "aim") {
      const s = scene.source[w.index];
      const q = aimHandle(s, scene);
      const [x, y] = this.toSvg(this.hv(q));
      const col = this.hooks.colourOf(w.index);
      const label = s.label || `source ${w.index + 1}`;
      g.hit = { x, y, r: 10, area: 1 };
      setHtml(g,
        `<circle class="target" cx="${x}" cy="${y}" r="6" stroke="${col}"/>` +
        `<path class="target-cross" d="M${x - 9},${y}h6M${x + 3},${y}h6M${x},${y - 9}v6M${x},${y + 3}v6" stroke="${col}"/>` +
        `<circle class="ring" cx="${x}" cy="${y}" r="11"/>`);
      const how = s.aim_at_m ? "target" : "pan/tilt, the point where the aim meets the floor";
      setAttr(g, "aria-label", `Aim of ${label} (${how}): x ${q[0].toFixed(2)} m, y ${q[1].toFixed(2)} m, z ${q[2].toFixed(2)} m. Arrow keys move it in ${hn} and ${vn}.`);
    } else if (w.type === "source") {
      const s = scene.source[w.index];
      const [x, y] = this.toSvg(this.hv(s.position_m));
      const col = this.hooks.colourOf(w.index);
      const d = s.type === "soft" && s.diameter_m ? s.diameter_m * this.cam.s : 0;
      const label = s.label || `source ${w.index + 1}`;
      g.hit = { x, y, r: 13, area: 2 };
      const text = `${label}${off ? " (off)" : ""}`;
      const warned = !!this.hooks.warned?.(w.index);
      const l = labelAt(x, y, text, right);
      // A light that only moved (a drag): its elements' coordinates are
      // changed in place; its markup (and the label's text, shaped again
      // when it is replaced) only when what it shows changes.
      const shape = `${d > 4}|${warned}|${l.end}|${col}|${text}`;
      const P = g.shape === shape ? g.parts : null;
      if (P) {
        if (P.size) { setAttr(P.size, "cx", x); setAttr(P.size, "cy", y); setAttr(P.size, "r", d / 2); }
        for (const c of [P.lamp, P.ring]) { setAttr(c, "cx", x); setAttr(c, "cy", y); }
        if (P.warn) { setAttr(P.warn, "x", x - 4); setAttr(P.warn, "y", y + 22); }
        // separateLabels moves a label down from its place (data-y) when it would sit on another
        setAttr(P.label, "x", l.x); setAttr(P.label, "data-y", l.y); setAttr(P.label, "y", l.y);
        g.lastHtml = null;
      } else {
        setHtml(g,
          (d > 4 ? `<circle class="size" cx="${x}" cy="${y}" r="${d / 2}"/>` : "") +
          `<circle class="lamp" cx="${x}" cy="${y}" r="8" fill="${col}"/>` +
          `<circle class="ring" cx="${x}" cy="${y}" r="14"/>` +
          (warned ? `<text class="warn-mark" x="${x - 4}" y="${y + 22}">⚠</text>` : "") +
          labelText(x, y, text, right));
        const q = (sel) => g.querySelector(sel);
        g.shape = shape;
        g.parts = { size: q("circle.size"), lamp: q("circle.lamp"), ring: q("circle.ring"), warn: q("text.warn-mark"), label: q("text.label") };
      }
      const p = s.position_m;
      setAttr(g, "aria-label", `Light ${label}${off ? ", off" : ""}: x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m, z ${p[2].toFixed(2)} m. Arrow keys move it in ${hn} and ${vn}.`);
    } else {
      const o = scene.occluder[w.index];
      const sol = solids(o);
      let html = "";
      let box = [Infinity, Infinity, -Infinity, -Infinity];
      const grow = (x0, y0, x1, y1) => { box = [Math.min(box[0], x0), Math.min(box[1], y0), Math.max(box[2], x1), Math.max(box[3], y1)]; };
      for (const part of sol.parts) {
        if (part.type === "sphere" || (part.type === "cyl" && this.kind === "plan")) {
          const c = part.type === "sphere" ? part.c : part.base;
          const [x, y] = this.toSvg(this.hv(c));
          const r = part.r * this.cam.s;
          if (part.type === "sphere" && this.kind === "plan" && o.kind === "person") continue; // head hides in the body from above
          html += `<circle class="${part.cls}" cx="${x}" cy="${y}" r="${r}"/>`;
          grow(x - r, y - r, x + r, y + r);
        } else if (part.type === "cyl") {
          const [x0, y0] = this.toSvg(this.hv([part.base[0], part.base[1] + part.h, part.base[2] - part.r]));
          const [x1, y1] = this.toSvg(this.hv([part.base[0], part.base[1], part.base[2] + part.r]));
          html += `<rect class="${part.cls}" x="${Math.min(x0, x1)}" y="${Math.min(y0, y1)}" width="${Math.abs(x1 - x0)}" height="${Math.abs(y1 - y0)}" rx="3"/>`;
          grow(Math.min(x0, x1), Math.min(y0, y1), Math.max(x0, x1), Math.max(y0, y1));
        } else if (part.type === "box") {
          const a = this.toSvg(this.hv(part.min)), b = this.toSvg(this.hv(part.max));
          html += `<rect class="${part.cls}" x="${Math.min(a[0], b[0])}" y="${Math.min(a[1], b[1])}" width="${Math.abs(b[0] - a[0])}" height="${Math.abs(b[1] - a[1])}"/>`;
          grow(Math.min(a[0], b[0]), Math.min(a[1], b[1]), Math.max(a[0], b[0]), Math.max(a[1], b[1]));
        }
      }
      const pad = 4;
      // very small objects (or far zoomed out) keep a grab area of at least 16 px
      const cx = (box[0] + box[2]) / 2, cy = (box[1] + box[3]) / 2;
      const hw = Math.max(8, (box[2] - box[0]) / 2 + pad), hh = Math.max(8, (box[3] - box[1]) / 2 + pad);
      g.hit = { x0: cx - hw, y0: cy - hh, x1: cx + hw, y1: cy + hh, area: 10 + 4 * hw * hh };
      html += `<rect class="ring" x="${cx - hw}" y="${cy - hh}" width="${2 * hw}" height="${2 * hh}" rx="4"/>` +
        labelText(cx + hw - 6, cy - hh + 14, sol.label, right);
      setHtml(g, html);
      const p = occluderAnchor(o);
      setAttr(g, "aria-label", `${o.kind} ${sol.label}: x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m, z ${p[2].toFixed(2)} m. Arrow keys move it in ${hn}${this.movesVertically(o) ? ` and ${vn}` : ""}.`);
    }
  }

  /** People stay on the floor: in the side view they move along z only. */
  movesVertically(o) { return !(this.kind === "side" && o && o.kind === "person"); }

  /**
   * The items under the drawing point (x, y), the one a press would take
   * first: the selected item if it is among them, else the smallest
   * (aim points before lights before objects).
   */
  itemsAt(x, y) {
    const out = [];
    for (const [key, g] of this.groups) {
      const h = g.hit;
      if (!h) continue;
      const inside = h.r != null ? Math.hypot(x - h.x, y - h.y) <= h.r : x >= h.x0 && x <= h.x1 && y >= h.y0 && y <= h.y1;
      if (inside) out.push({ key, g, item: this.itemOf(g), area: h.area });
    }
    // smallest first; of equal ones the one drawn on top (the later one)
    out.sort((a, b) => a.area - b.area || b.key.localeCompare(a.key));
    return out;
  }

  /**
   * Which of `hits` a press takes: the selected item when it is among them
   * (so that what the inspector shows is what a drag moves), else the
   * smallest. A click (no move) on the selected item selects the next one
   * under the cursor: clicking again cycles through stacked items.
   */
  choose(hits) {
    if (!hits.length) return null;
    // the selected item first, then the selected light's aim (the inspector shows that light)
    const sel = this.hooks.selected();
    const is = (h, type) => sel && h.item.type === type && h.item.index === sel.index;
    return hits.find((h) => is(h, sel && sel.type)) || hits.find((h) => sel && sel.type === "source" && is(h, "aim")) || hits[0];
  }

  isSelected(item) {
    const sel = this.hooks.selected();
    return !!sel && sel.type === item.type && sel.index === item.index;
  }

  /** Highlight the item a press would take, with its name (and how many are stacked here). */
  setHover(h, hits = [], x = 0, y = 0) {
    const key = h ? h.key : null;
    if (key !== this.hoverKey) {
      if (this.hoverKey && this.groups.get(this.hoverKey)) this.groups.get(this.hoverKey).classList.remove("hover");
      if (h) h.g.classList.add("hover");
      this.hoverKey = key;
    }
    this.svg.classList.toggle("over-item", !!h);
    if (!h) { this.tip.textContent = ""; this.tip.dataset.key = ""; return; }
    const scene = this.hooks.scene();
    const more = hits.length > 1 ? ` · ${hits.indexOf(h) + 1} of ${hits.length} here: ${this.isSelected(h.item) ? "click" : "click, click again"} for the next` : "";
    const text = this.nameOf(h.item, scene) + more;
    if (this.tip.dataset.key === text + x + y) return;
    this.tip.dataset.key = text + x + y;
    const w = text.length * 6.6 + 10;
    const tx = Math.max(2, Math.min(this.size[0] - w - 2, x + 12)), ty = Math.max(2, y - 30);
    this.tip.innerHTML = `<rect x="${tx}" y="${ty}" width="${w}" height="18" rx="3"/><text x="${tx + 5}" y="${ty + 13}">${esc(text)}</text>`;
  }

  onDown(ev) {
    if (ev.button !== 0 && ev.pointerType === "mouse") return;
    this.rect = null;
    const [x, y] = this.local(ev);
    if (ev.pointerType === "touch") this.touches.set(ev.pointerId, [x, y]);
    if (this.touches.size === 2) {
      // a second finger: pinch zoom instead of whatever the first one did
      this.drag = null;
      const [p, q] = [...this.touches.values()];
      this.pan = { pinch: Math.hypot(p[0] - q[0], p[1] - q[1]) };
      return;
    }
    const hits = this.itemsAt(x, y);
    const h = this.choose(hits);
    ev.preventDefault();
    this.svg.setPointerCapture(ev.pointerId);
    if (!h) {
      this.pan = { id: ev.pointerId, x, y, cam: { ...this.cam } };
      this.svg.classList.add("panning");
      return;
    }
    const wasSelected = this.isSelected(h.item);
    h.g.focus({ preventScroll: true });
    this.hooks.select(h.item);
    this.setHover(h, hits, x, y);
    const scene = this.hooks.scene();
    const start = this.hv(this.pointOf(h.item, scene));
    const at = this.fromSvg([x, y]);
    this.drag = { id: ev.pointerId, item: h.item, key: h.key, offset: [start[0] - at[0], start[1] - at[1]], x, y, moved: false, wasSelected, hits };
  }

  onMove(ev) {
    const [x, y] = this.local(ev);
    if (ev.pointerType === "touch" && this.touches.has(ev.pointerId)) this.touches.set(ev.pointerId, [x, y]);
    if (this.pan && this.pan.pinch && this.touches.size === 2) {
      const [p, q] = [...this.touches.values()];
      const d = Math.hypot(p[0] - q[0], p[1] - q[1]);
      if (d > 0 && this.pan.pinch > 0) this.zoomAt((p[0] + q[0]) / 2, (p[1] + q[1]) / 2, d / this.pan.pinch);
      this.pan.pinch = d;
      return;
    }
    if (this.pan && this.pan.id === ev.pointerId) {
      const c = this.pan.cam;
      this.cam = { s: c.s, ch: c.ch - (this.hSign * (x - this.pan.x)) / c.s, cv: c.cv + (y - this.pan.y) / c.s };
      if (Math.hypot(x - this.pan.x, y - this.pan.y) > 3) this.pan.moved = true;
      this.gridFor = null;
      this.redraw();
      return;
    }
    const d = this.drag;
    if (!d) {
      if (ev.buttons) return;
      const hits = this.itemsAt(x, y);
      this.setHover(this.choose(hits), hits, x, y);
      return;
    }
    if (d.id !== ev.pointerId) return;
    ev.preventDefault();
    if (!d.moved && Math.hypot(x - d.x, y - d.y) < 3) return; // a click, not a drag (yet)
    if (!d.moved) { d.moved = true; this.hooks.dragging?.(true); this.setHover(null); }
    const scene = this.hooks.scene();
    // the cursor's stage point, kept inside what the view shows: an item dragged past the edge stays at the edge
    const vis = this.visible();
    const inset = 6 / this.cam.s;
    const at = this.fromSvg([x, y]);
    const p = this.pointOf(d.item, scene);
    let h = Math.min(vis.h1 - inset, Math.max(vis.h0 + inset, at[0] + d.offset[0]));
    let v = Math.min(vis.v1 - inset, Math.max(vis.v0 + inset, at[1] + d.offset[1]));
    const step = this.hooks.snap?.() && !ev.shiftKey ? SNAP_M : 0.01;
    h = round(h, step); v = round(v, step);
    const o = d.item.type === "occluder" ? scene.occluder[d.item.index] : null;
    if (!this.movesVertically(o)) v = this.hv(p)[1];
    const np = this.withHv(p, h, v);
    if (np.every((c, i) => c === p[i])) return;
    this.hooks.move(d.item, np, false);
  }

  onUp(ev, cancel = false) {
    this.touches.delete(ev.pointerId);
    if (this.svg.hasPointerCapture(ev.pointerId)) this.svg.releasePointerCapture(ev.pointerId);
    if (this.pan) {
      if (this.pan.id === ev.pointerId || this.touches.size < 2) { this.pan = null; this.svg.classList.remove("panning"); }
      return;
    }
    const d = this.drag;
    if (!d || d.id !== ev.pointerId) return;
    this.drag = null;
    if (d.moved) {
      this.hooks.dragging?.(false);
      this.hooks.move(d.item, this.pointOf(d.item, this.hooks.scene()), true);
    } else if (!cancel && d.wasSelected && d.hits.length > 1) {
      // a click on the selected item: the next one under the cursor
      const k = d.hits.findIndex((h) => h.key === d.key);
      const next = d.hits[(k + 1) % d.hits.length];
      next.g.focus({ preventScroll: true });
      this.hooks.select(next.item);
    }
    const [x, y] = this.local(ev);
    const hits = this.itemsAt(x, y);
    this.setHover(this.choose(hits), hits, x, y);
  }

  onKey(ev, g) {
    const sign = this.hSign;
    const dirs = { ArrowLeft: [-sign, 0], ArrowRight: [sign, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
    const k = dirs[ev.key];
    if (!k) return;
    ev.preventDefault();
    const step = ev.shiftKey ? 0.01 : ev.altKey ? 0.5 : 0.1;
    const item = this.itemOf(g);
    const scene = this.hooks.scene();
    const p = this.pointOf(item, scene);
    const o = item.type === "occluder" ? scene.occluder[item.index] : null;
    const [h, v] = this.hv(p);
    const nv = this.movesVertically(o) ? v + k[1] * step : v;
    this.hooks.move(item, this.withHv(p, round(h + k[0] * step, 0.001), round(nv, 0.001)), true);
  }

  focusItem(item) {
    const g = this.groups.get(`${{ source: "s", aim: "a", occluder: "o" }[item.type]}${item.index}`);
    if (g) g.focus();
  }
}
