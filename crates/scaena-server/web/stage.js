// Plan (x–z, from above) and side (z–y) views of the stage, as SVG. Lights,
// the aim points of aimed lights and occluders are focusable groups: drag
// them with the mouse, or move them with the arrow keys.

import { surfaceFrame, surfacesOf, aimDirection, aimHandle, aimable, coneEdges, rayHit, panelOutline, add, scale } from "./scene.js";

const SVG_NS = "http://www.w3.org/2000/svg";
const PX_PER_M = 62; // SVG units per metre (the SVG scales to its box)
const MARGIN = { left: 44, right: 14, top: 12, bottom: 38 };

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
  const wide = x + 12 + text.length * 7.5 > right;
  return `<text class="label" x="${wide ? x - 12 : x + 12}" y="${y - 10}"${wide ? ' text-anchor="end"' : ""}>${esc(text)}</text>`;
}

/** Replace the content of `g` only when it changes (saves style and paint work during a drag). */
function setHtml(g, html) {
  if (g.lastHtml === html) return;
  g.lastHtml = html;
  g.innerHTML = html;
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
 * One view of the stage. `kind` is "plan" (horizontal x, vertical z) or
 * "side" (horizontal z, vertical y). `hooks`: { scene(), colourOf(i),
 * move(item, worldPoint, done), select(item), selected() }.
 */
export class StageView {
  constructor(svg, kind, hooks) {
    this.svg = svg;
    this.kind = kind;
    this.hooks = hooks;
    this.bounds = null;
    this.gridLayer = el("g", { class: "grid-layer" }, svg);
    this.back = el("g", { class: "back" }, svg);
    this.front = el("g", { class: "front" }, svg);
    this.groups = new Map();
    this.drag = null;
  }

  /** Horizontal and vertical world coordinates of a point. */
  hv(p) { return this.kind === "plan" ? [p[0], p[2]] : [p[2], p[1]]; }

  /** A world point with the view's two coordinates replaced. */
  withHv(p, h, v) {
    return this.kind === "plan" ? [h, p[1], v] : [p[0], v, h];
  }

  axisNames() { return this.kind === "plan" ? ["x", "z"] : ["z", "y"]; }

  /** Choose the visible area from the scene (kept during a drag). */
  fit(scene, force = false) {
    const pts = [];
    for (const s of scene.source || []) {
      pts.push(this.hv(s.position_m));
      if (hasHandle(s)) pts.push(this.hv(aimHandle(s, scene)));
    }
    for (const o of scene.occluder || []) pts.push(this.hv(occluderAnchor(o)));
    for (const s of surfacesOf(scene)) for (const c of surfaceCorners(s).corners) pts.push(this.hv(c));
    let [h0, h1, v0, v1] = this.kind === "plan" ? [-3.5, 3.5, -0.5, 5.5] : [-0.5, 5.5, 0, 3.6];
    for (const [h, v] of pts) {
      h0 = Math.min(h0, h - 0.5); h1 = Math.max(h1, h + 0.5);
      v0 = Math.min(v0, v - 0.4); v1 = Math.max(v1, v + 0.4);
    }
    if (this.kind === "side") v0 = Math.min(v0, 0);
    const b = { h0: Math.floor(h0 * 2) / 2, h1: Math.ceil(h1 * 2) / 2, v0: Math.floor(v0 * 2) / 2, v1: Math.ceil(v1 * 2) / 2 };
    const old = this.bounds;
    const inside = old && pts.every(([h, v]) => h > old.h0 && h < old.h1 && v > old.v0 && v < old.v1);
    if (!force && inside) return;
    this.bounds = b;
    // the view changed under a drag: its screen matrix is read again at the next move
    if (this.drag) this.drag.inv = null;
    const w = (b.h1 - b.h0) * PX_PER_M + MARGIN.left + MARGIN.right;
    const hgt = (b.v1 - b.v0) * PX_PER_M + MARGIN.top + MARGIN.bottom;
    this.svg.setAttribute("viewBox", `0 0 ${w.toFixed(1)} ${hgt.toFixed(1)}`);
    this.size = [w, hgt];
  }

  toSvg([h, v]) {
    const b = this.bounds;
    return [MARGIN.left + (h - b.h0) * PX_PER_M, MARGIN.top + (b.v1 - v) * PX_PER_M];
  }

  fromSvg([x, y]) {
    const b = this.bounds;
    return [b.h0 + (x - MARGIN.left) / PX_PER_M, b.v1 - (y - MARGIN.top) / PX_PER_M];
  }

  /** Viewport (client) coordinates of the world point with view coordinates [h, v]. */
  clientOf(hv) {
    const m = this.svg.getScreenCTM();
    const [x, y] = this.toSvg(hv);
    const p = new DOMPoint(x, y).matrixTransform(m);
    return [p.x, p.y];
  }

  /** View-box coordinates of a pointer event; `inv` is the inverse screen matrix read at the gesture's start. */
  eventPoint(ev, inv = null) {
    if (!inv) {
      const m = this.svg.getScreenCTM();
      if (!m) return [0, 0];
      inv = m.inverse();
    }
    const p = new DOMPoint(ev.clientX, ev.clientY).matrixTransform(inv);
    return [p.x, p.y];
  }

  /** Grid, ticks and axis names: redrawn only when the bounds change. */
  drawGrid() {
    const b = this.bounds;
    if (this.gridFor === b) return;
    this.gridFor = b;
    const g = this.gridLayer;
    g.textContent = "";
    const grid = el("g", { class: "grid" }, g);
    const step = niceStep(Math.max(b.h1 - b.h0, b.v1 - b.v0)) >= 1 ? 1 : 0.5;
    const [hn, vn] = this.axisNames();
    for (let h = Math.ceil(b.h0 / step) * step; h <= b.h1 + 1e-9; h += step) {
      const [x] = this.toSvg([h, 0]);
      el("line", { x1: x, x2: x, y1: MARGIN.top, y2: this.size[1] - MARGIN.bottom, class: Math.abs(h) < 1e-9 ? "axis" : "" }, grid);
      if (Math.abs(h / 1 - Math.round(h)) < 1e-9) {
        const t = el("text", { x, y: this.size[1] - MARGIN.bottom + 15, "text-anchor": "middle" }, grid);
        t.textContent = String(Math.round(h));
      }
    }
    for (let v = Math.ceil(b.v0 / step) * step; v <= b.v1 + 1e-9; v += step) {
      const [, y] = this.toSvg([0, v]);
      el("line", { x1: MARGIN.left, x2: this.size[0] - MARGIN.right, y1: y, y2: y, class: Math.abs(v) < 1e-9 ? "axis" : "" }, grid);
      if (Math.abs(v - Math.round(v)) < 1e-9) {
        const t = el("text", { x: MARGIN.left - 6, y: y + 4, "text-anchor": "end" }, grid);
        t.textContent = String(Math.round(v));
      }
    }
    const xl = el("text", { x: this.size[0] - MARGIN.right, y: this.size[1] - 6, "text-anchor": "end", class: "axis-label" }, g);
    xl.textContent = `${hn} (m) →`;
    const yl = el("text", { x: 4, y: MARGIN.top + 10, class: "axis-label" }, g);
    yl.textContent = `${vn} ↑`;
    if (this.kind === "side") {
      const [, y0] = this.toSvg([0, 0]);
      el("line", { x1: MARGIN.left, x2: this.size[0] - MARGIN.right, y1: y0, y2: y0, stroke: "#8a7a5a", "stroke-width": 3 }, g);
    }
    const clip = el("clipPath", { id: `clip-${this.kind}` }, g);
    el("rect", { x: MARGIN.left, y: MARGIN.top, width: this.size[0] - MARGIN.left - MARGIN.right, height: this.size[1] - MARGIN.top - MARGIN.bottom }, clip);
  }

  /** Surfaces and rays: redrawn every time. */
  drawBack(scene, surfaceIndex) {
    this.drawGrid();
    const g = this.back;
    g.textContent = "";
    // receiving surfaces
    const files = surfacesOf(scene);
    const surfs = files.map(surfaceCorners);
    surfs.forEach((sf, i) => {
      const pts = sf.corners.map((c) => this.toSvg(this.hv(c)));
      el("polygon", { points: pts.map((p) => p.join(",")).join(" "), class: "surface-shape" + (i === surfaceIndex ? " current" : "") }, g);
      // seen edge-on: label above the line; seen face-on: label inside, at the top
      let area = 0;
      for (let k = 0; k < 4; k++) { const [a, b] = [pts[k], pts[(k + 1) % 4]]; area += a[0] * b[1] - b[0] * a[1]; }
      const cx = pts.reduce((a, p) => a + p[0], 0) / 4;
      const top = Math.min(...pts.map((p) => p[1]));
      const y = Math.abs(area) / 2 > 400 ? top + 16 : Math.max(12, top - 6);
      const t = el("text", { x: cx, y, "text-anchor": "middle", class: "surface-label" }, g);
      t.textContent = files[i].label || `surface ${i + 1}`;
    });
    // rays from each light through each occluder's middle to the current surface
    const sf = surfs[surfaceIndex];
    const rays = el("g", { "clip-path": `url(#clip-${this.kind})` }, g);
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
          el("line", { x1, y1, x2, y2, class: "ray" }, rays);
        }
      }
    }
    this.drawBeams(scene, surfs, rays);
  }

  /** Aim lines, beam (50 %) and field (10 %) cones of spots, panel outlines. */
  drawBeams(scene, surfs, g) {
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
        el("line", { x1: x0, y1: y0, x2: x1, y2: y1, class: cls + off, stroke: col, "data-source": i }, g);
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
        if (pts) el("polygon", { points: pts.map((q) => this.toSvg(this.hv(q)).join(",")).join(" "), class: "panel-shape" + off, stroke: col }, g);
      }
    });
  }

  /** Draw everything (keeps the item groups, so drag and focus survive). */
  draw(scene, surfaceIndex = 0) {
    if (!this.bounds) this.fit(scene, true);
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
    });
    this.separateLabels();
  }

  /** Move labels down that would sit on an earlier one (lights that line up in this view). */
  separateLabels() {
    const placed = [];
    for (const g of this.front.children) {
      const t = g.querySelector("text.label");
      if (!t) continue;
      const x = Number(t.getAttribute("x"));
      let y = Number(t.getAttribute("data-y") || t.getAttribute("y"));
      t.setAttribute("data-y", String(y));
      while (placed.some(([px, py]) => Math.abs(px - x) < 60 && Math.abs(py - y) < 13)) y += 14;
      t.setAttribute("y", String(y));
      placed.push([x, y]);
    }
  }

  makeGroup(w) {
    const g = el("g", { tabindex: 0, role: "button", "data-key": w.key, "data-kind": this.kind });
    g.addEventListener("pointerdown", (ev) => this.onDown(ev, g));
    g.addEventListener("pointermove", (ev) => this.onMove(ev));
    g.addEventListener("pointerup", (ev) => this.onUp(ev, g));
    g.addEventListener("pointercancel", (ev) => this.onUp(ev, g));
    g.addEventListener("keydown", (ev) => this.onKey(ev, g));
    g.addEventListener("focus", () => this.hooks.select(this.itemOf(g), false));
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

  fill(g, w, scene) {
    const sel = this.hooks.selected();
    const selected = !!sel && sel.type === w.type && sel.index === w.index;
    const off = w.type !== "occluder" && scene.source[w.index].enabled === false;
    g.setAttribute("class", `item ${w.type === "occluder" ? "person" : w.type}${selected ? " selected" : ""}${off ? " off" : ""}`);
    const [hn, vn] = this.axisNames();
    if (w.type === "aim") {
      const s = scene.source[w.index];
      const q = aimHandle(s, scene);
      const [x, y] = this.toSvg(this.hv(q));
      const col = this.hooks.colourOf(w.index);
      const label = s.label || `source ${w.index + 1}`;
      setHtml(g,
        `<circle class="hit" cx="${x}" cy="${y}" r="12"/>` +
        `<circle class="target" cx="${x}" cy="${y}" r="6" stroke="${col}"/>` +
        `<path class="target-cross" d="M${x - 9},${y}h6M${x + 3},${y}h6M${x},${y - 9}v6M${x},${y + 3}v6" stroke="${col}"/>` +
        `<circle class="ring" cx="${x}" cy="${y}" r="11"/>`);
      const how = s.aim_at_m ? "target" : "pan/tilt, the point where the aim meets the floor";
      g.setAttribute("aria-label", `Aim of ${label} (${how}): x ${q[0].toFixed(2)} m, y ${q[1].toFixed(2)} m, z ${q[2].toFixed(2)} m. Arrow keys move it in ${hn} and ${vn}.`);
    } else if (w.type === "source") {
      const s = scene.source[w.index];
      const [x, y] = this.toSvg(this.hv(s.position_m));
      const col = this.hooks.colourOf(w.index);
      const d = s.type === "soft" && s.diameter_m ? s.diameter_m * PX_PER_M : 0;
      const label = s.label || `source ${w.index + 1}`;
      setHtml(g,
        `<circle class="hit" cx="${x}" cy="${y}" r="16"/>` +
        (d > 4 ? `<circle class="size" cx="${x}" cy="${y}" r="${d / 2}"/>` : "") +
        `<circle class="lamp" cx="${x}" cy="${y}" r="8" fill="${col}"/>` +
        `<circle class="ring" cx="${x}" cy="${y}" r="14"/>` +
        labelText(x, y, `${label}${off ? " (off)" : ""}`, this.size[0] - MARGIN.right));
      const p = s.position_m;
      g.setAttribute("aria-label", `Light ${label}${off ? ", off" : ""}: x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m, z ${p[2].toFixed(2)} m. Arrow keys move it in ${hn} and ${vn}.`);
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
          const r = part.r * PX_PER_M;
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
      const pad = 5;
      html = `<rect class="hit" x="${box[0] - pad}" y="${box[1] - pad}" width="${box[2] - box[0] + 2 * pad}" height="${box[3] - box[1] + 2 * pad}"/>` + html +
        `<rect class="ring" x="${box[0] - pad}" y="${box[1] - pad}" width="${box[2] - box[0] + 2 * pad}" height="${box[3] - box[1] + 2 * pad}" rx="4"/>` +
        `<text class="label" x="${box[2] + 6}" y="${box[1] + 12}">${esc(sol.label)}</text>`;
      setHtml(g, html);
      const p = occluderAnchor(o);
      g.setAttribute("aria-label", `${o.kind} ${sol.label}: x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m, z ${p[2].toFixed(2)} m. Arrow keys move it in ${hn}${this.movesVertically(o) ? ` and ${vn}` : ""}.`);
    }
  }

  /** People stay on the floor: in the side view they move along z only. */
  movesVertically(o) { return !(this.kind === "side" && o && o.kind === "person"); }

  onDown(ev, g) {
    if (ev.button !== 0) return;
    ev.preventDefault();
    g.focus({ preventScroll: true });
    g.setPointerCapture(ev.pointerId);
    const item = this.itemOf(g);
    const scene = this.hooks.scene();
    const start = this.hv(this.pointOf(item, scene));
    // layout is read once per gesture: the screen matrix, here (not on every move)
    const m = this.svg.getScreenCTM();
    const inv = m ? m.inverse() : null;
    const at = this.fromSvg(this.eventPoint(ev, inv));
    this.drag = { id: ev.pointerId, item, offset: [start[0] - at[0], start[1] - at[1]], moved: false, inv };
  }

  onMove(ev) {
    const d = this.drag;
    if (!d || d.id !== ev.pointerId) return;
    ev.preventDefault();
    const scene = this.hooks.scene();
    if (!d.inv) { const m = this.svg.getScreenCTM(); d.inv = m ? m.inverse() : null; }
    const at = this.fromSvg(this.eventPoint(ev, d.inv));
    const p = this.pointOf(d.item, scene);
    let [h, v] = [at[0] + d.offset[0], at[1] + d.offset[1]];
    const o = d.item.type === "occluder" ? scene.occluder[d.item.index] : null;
    if (!this.movesVertically(o)) v = this.hv(p)[1];
    const np = this.withHv(p, round(h, 0.01), round(v, 0.01));
    if (np.every((x, i) => x === p[i])) return;
    d.moved = true;
    this.hooks.move(d.item, np, false);
  }

  onUp(ev, g) {
    const d = this.drag;
    if (!d || d.id !== ev.pointerId) return;
    this.drag = null;
    if (g.hasPointerCapture(ev.pointerId)) g.releasePointerCapture(ev.pointerId);
    const scene = this.hooks.scene();
    this.hooks.move(d.item, this.pointOf(d.item, scene), true);
  }

  onKey(ev, g) {
    const dirs = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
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
