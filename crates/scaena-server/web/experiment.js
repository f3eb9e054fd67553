// The Lab's "Experiment" panel: vary one field of the current scene over a
// range, measure, and plot the measure against the varied value with the
// law's prediction — the library's own sweep, measures and predictions
// (scaena::experiment, as `scaena sweep` runs them), run by the page's
// engine on both workers, each point drawn as it comes. Exports the CSV
// and the plot (SVG, PNG) that `scaena sweep` writes for the same sweep.

import { niceStep, fmt } from "./view.js";
import { svgToPng } from "./export.js";

const $ = (id) => document.getElementById(id);

/** The fields a sweep can vary in `scene`: { path, label, value, unit, kind }. */
export function fieldsOf(scene) {
  const out = [];
  (scene.source || []).forEach((s, i) => {
    const name = s.label || `light ${i + 1}`;
    const p = s.position_m || [0, 0, 0];
    ["x", "y", "z"].forEach((a, k) => out.push({ path: `source[${i}].position_m.${a}`, label: `${name}: position ${a}`, value: p[k], unit: "m", kind: "position" }));
    if (s.intensity != null) out.push({ path: `source[${i}].intensity`, label: `${name}: intensity`, value: s.intensity, unit: "", kind: "intensity" });
    if (s.type === "soft") out.push({ path: `source[${i}].diameter_m`, label: `${name}: diameter`, value: s.diameter_m ?? 0.3, unit: "m", kind: "size" });
    if (s.type === "panel") {
      const ps = s.panel_size_m || [0.5, 0.5];
      out.push({ path: `source[${i}].panel_size_m[0]`, label: `${name}: panel width`, value: ps[0], unit: "m", kind: "size" });
      out.push({ path: `source[${i}].panel_size_m[1]`, label: `${name}: panel height`, value: ps[1], unit: "m", kind: "size" });
    }
  });
  (scene.occluder || []).forEach((o, i) => {
    const name = o.label || `${o.kind} ${i + 1}`;
    const key = { person: "position_m", cylinder: "base_m", sphere: "centre_m" }[o.kind];
    if (!key || !o[key]) return;
    ["x", "y", "z"].forEach((a, k) => {
      if (o.kind !== "sphere" && a === "y") return; // people and cylinders stand on the floor
      out.push({ path: `occluder[${i}].${key}.${a}`, label: `${name}: position ${a}`, value: o[key][k], unit: "m", kind: "position" });
    });
  });
  return out;
}

/** The two world coordinates of a surface's centre that `E:SURFACE:A,B` takes (its u and v axes). */
function centreCoords(f) {
  const n = f.normal || [0, 0, -1];
  const c = f.centre_m || [0, 1.5, 5];
  const ax = n.map(Math.abs);
  const i = ax.indexOf(Math.max(...ax));
  const pair = i === 2 ? [0, 1] : i === 1 ? [0, 2] : [2, 1];
  return pair.map((k) => Number(c[k].toFixed(3)));
}

/** The measures offered for `scene`: { text, label }. */
export function measuresOf(scene, point = null) {
  const out = [];
  const surfaces = scene.surface && scene.surface.length ? scene.surface : [{ label: "wall", normal: [0, 0, -1], centre_m: [0, 1.5, 5] }];
  const f0 = surfaces[0];
  const at = point || centreCoords(f0).join(",");
  out.push({ text: `E:[0]:${at}`, label: `Illuminance at a point of “${f0.label || "surface 1"}”`, point: true });
  (scene.source || []).forEach((s, i) => {
    const name = s.label || `light ${i + 1}`;
    out.push({ text: `penumbra_width:[${i}]`, label: `Penumbra width of ${name}'s shadow` });
    out.push({ text: `shadow_area:[${i}]`, label: `Shadow area of ${name}` });
  });
  out.push({ text: "contrast:lit_over_shadow", label: "Contrast: lit / shadow" });
  out.push({ text: "contrast:max_over_min", label: "Contrast: Emax / Emin" });
  out.push({ text: "U0", label: "Uniformity U0 = Emin / Eavg" });
  out.push({ text: "shadows", label: "Number of shadow regions" });
  return out;
}

/** A default range around the current value of a field. */
function rangeOf(f) {
  const v = Number(f.value) || 0;
  if (f.kind === "intensity") return [v / 4 || 0.25, 2 * v || 2];
  // (a size must be more than 0: a soft light's diameter, a panel's side)
  if (f.kind === "size") return [Number((Math.max(0.6, 2 * v) / 12).toFixed(3)), Math.max(0.6, 2 * v)];
  return [Number((v - 1).toFixed(3)), Number((v + 1).toFixed(3))];
}

export class ExperimentPanel {
  /** `ctx`: { lab, download, baseName, status }. */
  constructor(ctx) {
    this.ctx = ctx;
    this.result = null;
    this.generation = 0;
    this.canvas = $("exp-plot");
    $("exp-field").addEventListener("change", () => this.syncRange());
    $("exp-measure").addEventListener("change", () => this.syncMeasure());
    $("exp-run").addEventListener("click", () => void this.run());
    $("exp-csv").addEventListener("click", () => void this.exportFile("csv"));
    $("exp-svg").addEventListener("click", () => void this.exportFile("svg"));
    $("exp-png").addEventListener("click", () => void this.exportFile("png"));
    new ResizeObserver(() => this.draw()).observe(this.canvas);
    ctx.lab.experiment = this;
  }

  /** The scene's structure changed: rebuild the choices, keeping the ones still there. */
  sync(scene) {
    const fields = fieldsOf(scene), measures = measuresOf(scene);
    const keepF = $("exp-field").value, keepM = $("exp-measure").value;
    const sigF = JSON.stringify(fields.map((f) => [f.path, f.label])), sigM = JSON.stringify(measures.map((m) => [m.text, m.label]));
    if (sigF !== this.sigF) {
      this.sigF = sigF;
      $("exp-field").innerHTML = fields.map((f) => `<option value="${f.path}">${escapeHtml(f.label)}</option>`).join("");
      if (fields.some((f) => f.path === keepF)) $("exp-field").value = keepF;
      else this.preferDefault(fields);
      this.syncRange();
    }
    if (sigM !== this.sigM) {
      this.sigM = sigM;
      $("exp-measure").innerHTML = measures.map((m) => `<option value="${escapeHtml(m.text)}">${escapeHtml(m.label)}</option>`).join("");
      if (measures.some((m) => m.text === keepM)) $("exp-measure").value = keepM;
      this.syncMeasure();
    }
    this.fields = fields;
  }

  /** The first light's distance from the wall, a good first experiment (inverse square). */
  preferDefault(fields) {
    const z = fields.find((f) => f.path === "source[0].position_m.z");
    if (z) $("exp-field").value = z.path;
  }

  syncRange() {
    const f = (this.fields || fieldsOf(this.ctx.lab.scene)).find((x) => x.path === $("exp-field").value) || fieldsOf(this.ctx.lab.scene).find((x) => x.path === $("exp-field").value);
    if (!f) return;
    const [a, b] = rangeOf(f);
    $("exp-start").value = String(a);
    $("exp-end").value = String(b);
    $("exp-unit").textContent = f.unit;
  }

  syncMeasure() {
    const text = $("exp-measure").value;
    const point = /^E:/.test(text);
    $("exp-point-wrap").hidden = !point;
    if (point) $("exp-point").value = text.split(":")[2] || "0,1.5";
  }

  /** The sweep the controls describe: { scene, vary, measure }. */
  request() {
    const lab = this.ctx.lab;
    let measure = $("exp-measure").value;
    if (/^E:/.test(measure)) {
      const parts = measure.split(":");
      parts[2] = $("exp-point").value.replace(/\s+/g, "");
      measure = parts.join(":");
    }
    return {
      scene: lab.scene,
      vary: { path: $("exp-field").value, start: Number($("exp-start").value), end: Number($("exp-end").value), steps: Math.round(Number($("exp-steps").value)) },
      measure,
    };
  }

  /** Run the sweep: the runs shared between the engine's workers, each point plotted as it comes. */
  async run() {
    const lab = this.ctx.lab;
    const gen = ++this.generation;
    const req = this.request();
    const text = { ...req, scene: JSON.parse(JSON.stringify(req.scene)) };
    $("exp-command").textContent = `scaena sweep SCENE --vary ${req.vary.path}=${req.vary.start}:${req.vary.end}:${req.vary.steps} --measure ${req.measure}`;
    $("exp-csv").disabled = $("exp-svg").disabled = $("exp-png").disabled = true;
    this.setStatus("Running…");
    const t0 = performance.now();
    let first;
    try {
      first = await lab.engine.sweep(text, 0, 1);
    } catch (e) {
      if (gen === this.generation) { this.result = null; this.draw(); this.setStatus(e.message, true); }
      return;
    }
    if (gen !== this.generation) return;
    const total = first.total;
    this.result = { req: text, measures: first.measures, path: first.path, total, runs: new Array(total).fill(null), done: 1 };
    this.result.runs[0] = first.runs[0];
    this.draw();
    let next = 1;
    const workers = lab.engine.workers.length;
    const work = async (w) => {
      while (next < total && gen === this.generation) {
        const i = next++;
        const r = await lab.engine.sweep(text, i, i + 1, w);
        if (gen !== this.generation) return;
        this.result.runs[i] = r.runs[0];
        this.result.done++;
        this.setStatus(`Running: ${this.result.done} of ${total}…`);
        this.draw();
      }
    };
    try {
      await Promise.all(Array.from({ length: workers }, (_, w) => work(w)));
    } catch (e) {
      if (gen === this.generation) this.setStatus(e.message, true);
      return;
    }
    if (gen !== this.generation) return;
    this.result.ms = performance.now() - t0;
    $("exp-csv").disabled = $("exp-svg").disabled = $("exp-png").disabled = false;
    this.setStatus(`${total} runs in ${(this.result.ms / 1000).toFixed(1)} s, at the scene's resolution. ${this.summary()}`);
    this.table();
    this.draw();
    document.dispatchEvent(new CustomEvent("scaena:experiment", { detail: { total } }));
  }

  /** Measured against predicted, in words (largest relative difference). */
  summary() {
    const r = this.result, m = r.measures[0];
    if (!m || !m.has_prediction) return "This measure has no closed-form law to compare with.";
    let worst = 0, n = 0;
    for (const run of r.runs) {
      const y = run && run.readings[0].value, p = run && run.readings[0].predicted;
      if (typeof y === "number" && typeof p === "number" && p !== 0) { worst = Math.max(worst, Math.abs(y - p) / Math.abs(p)); n++; }
    }
    return n ? `Measured and predicted (${m.law}) differ by at most ${(100 * worst).toFixed(1)} % over ${n} runs.` : "";
  }

  setStatus(text, error = false) {
    const el = $("exp-status");
    el.textContent = text;
    el.className = `small${error ? " warn" : ""}`;
  }

  table() {
    const r = this.result, m = r.measures[0];
    const unit = m.unit ? ` (${m.unit})` : "";
    const rows = r.runs.map((run) => {
      const rd = run.readings[0];
      const cell = (x) => (typeof x === "number" ? fmt(x, 4) : x == null ? "–" : escapeHtml(String(x)));
      return `<tr><td>${fmt(run.values[0], 4)}</td><td>${cell(rd.value)}</td>${m.has_prediction ? `<td>${cell(rd.predicted)}</td>` : ""}</tr>`;
    });
    $("exp-table").innerHTML = `<table><thead><tr><th>${escapeHtml(r.path)}</th><th>${escapeHtml(m.text)}${escapeHtml(unit)}</th>${m.has_prediction ? "<th>predicted</th>" : ""}</tr></thead><tbody>${rows.join("")}</tbody></table>`;
  }

  /** The plot: measured points, the law's prediction as a line. */
  draw() {
    const cv = this.canvas;
    const cssW = Math.max(240, cv.clientWidth || 480), cssH = 240;
    const dpr = window.devicePixelRatio || 1;
    if (cv.width !== Math.round(cssW * dpr)) cv.width = Math.round(cssW * dpr);
    if (cv.height !== Math.round(cssH * dpr)) cv.height = Math.round(cssH * dpr);
    cv.style.height = `${cssH}px`;
    const ctx = cv.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, cssW, cssH);
    const r = this.result;
    ctx.font = "12px system-ui, sans-serif";
    ctx.fillStyle = "#c8ccd4";
    if (!r) { ctx.fillText("Choose what to vary and what to measure, then Run.", 12, 24); return; }
    const m = r.measures[0];
    const pts = r.runs.filter(Boolean).map((run) => ({ x: run.values[0], y: run.readings[0].value, p: run.readings[0].predicted }));
    const xs = [r.req.vary.start, r.req.vary.end];
    const ys = [];
    for (const q of pts) { if (typeof q.y === "number") ys.push(q.y); if (typeof q.p === "number") ys.push(q.p); }
    const x0 = Math.min(...xs), x1 = Math.max(...xs) === x0 ? x0 + 1 : Math.max(...xs);
    let y0 = Math.min(0, ...ys), y1 = ys.length ? Math.max(...ys) : 1;
    if (!(y1 > y0)) y1 = y0 + 1;
    const L = 64, R = 14, T = 12, B = 40;
    const X = (x) => L + ((x - x0) / (x1 - x0)) * (cssW - L - R);
    const Y = (y) => cssH - B - ((y - y0) / (y1 - y0)) * (cssH - T - B);
    ctx.strokeStyle = "#8a909a";
    ctx.strokeRect(L, T, cssW - L - R, cssH - T - B);
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    const xs_ = niceStep(x1 - x0, 6);
    for (let t = Math.ceil(x0 / xs_ - 1e-9) * xs_; t <= x1 + 1e-9; t += xs_) { ctx.fillText(fmt(t), X(t), cssH - B + 4); }
    ctx.fillText(`${r.path}${r.req.vary.path.includes("_m") || r.req.vary.path.includes("position") ? " (m)" : ""}`, L + (cssW - L - R) / 2, cssH - B + 20);
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    const ys_ = niceStep(y1 - y0, 5);
    for (let t = Math.ceil(y0 / ys_ - 1e-9) * ys_; t <= y1 + 1e-9; t += ys_) { ctx.fillText(fmt(t), L - 5, Y(t)); }
    ctx.save(); ctx.translate(12, T + (cssH - T - B) / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
    ctx.fillText(`${m.text}${m.unit ? ` (${m.unit})` : ""}`, 0, 0); ctx.restore();
    // the law's prediction: a line through the predicted values
    const pred = pts.filter((q) => typeof q.p === "number").sort((a, b) => a.x - b.x);
    if (pred.length > 1) {
      ctx.strokeStyle = "#ff9f40"; ctx.lineWidth = 2; ctx.setLineDash([6, 4]);
      ctx.beginPath(); pred.forEach((q, k) => (k ? ctx.lineTo(X(q.x), Y(q.p)) : ctx.moveTo(X(q.x), Y(q.p)))); ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.fillStyle = "#6cc6ff"; ctx.strokeStyle = "#000"; ctx.lineWidth = 1;
    for (const q of pts) if (typeof q.y === "number") { ctx.beginPath(); ctx.arc(X(q.x), Y(q.y), 4, 0, 2 * Math.PI); ctx.fill(); ctx.stroke(); }
    // legend
    ctx.textAlign = "left"; ctx.textBaseline = "middle"; ctx.fillStyle = "#e8e8e8";
    ctx.beginPath(); ctx.fillStyle = "#6cc6ff"; ctx.arc(L + 12, T + 12, 4, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#e8e8e8"; ctx.fillText("measured (SCAENA's render)", L + 22, T + 12);
    if (m.has_prediction) {
      ctx.strokeStyle = "#ff9f40"; ctx.lineWidth = 2; ctx.setLineDash([6, 4]);
      ctx.beginPath(); ctx.moveTo(L + 4, T + 28); ctx.lineTo(L + 20, T + 28); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillText(`predicted: ${m.law.split(" (")[0]}`, L + 22, T + 28);
    }
  }

  async exportFile(kind) {
    const r = this.result;
    if (!r || r.runs.some((x) => !x)) return;
    try {
      const files = await this.ctx.lab.engine.sweepFiles(r.req, r.runs);
      const name = `${this.ctx.baseName()}-sweep`;
      if (kind === "csv") this.ctx.download(`${name}.csv`, new Blob([files.csv], { type: "text/csv" }));
      else if (kind === "svg") this.ctx.download(`${name}.svg`, new Blob([files.svg], { type: "image/svg+xml" }));
      else this.ctx.download(`${name}.png`, await svgToPng(files.svg));
      this.lastFiles = files;
    } catch (e) {
      this.ctx.status(`Export failed: ${e.message}`, "error");
    }
  }
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
}
