// Exports of the Lab: the scene as compact TOML (defaults left out, as a
// person writes it), the view as shown (PNG), the scene's figure and
// report from the library's own figure and report code, run by the page's
// engine (the same SVG as `scaena render` writes; no server, so it works
// in the offline file too) with the images in the view the page shows
// (false colour, isolux lines, one light, visibility: `figureView`), the
// figure as PNG (the SVG rasterised in the page).

const DEFAULTS = {
  settings: { epsilon_m2: 1e-4, units: "relative", exposure: 1 },
  source: { type: "point", subsources: 16, enabled: true },
  surface: { reflectance: 1 },
  person: { height_m: 1.8, body_radius_m: 0.25, head_radius_m: 0.12 },
};
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/** The scene without the fields that only repeat the library's defaults. */
export function compactScene(scene) {
  const s = JSON.parse(JSON.stringify(scene));
  const strip = (o, d) => { for (const [k, v] of Object.entries(d)) if (k in o && same(o[k], v)) delete o[k]; };
  if (s.settings) { strip(s.settings, DEFAULTS.settings); if (!Object.keys(s.settings).length) delete s.settings; }
  for (const src of s.source || []) {
    strip(src, DEFAULTS.source);
    // sub-sources matter only for soft lights and panels
    if (!["soft", "panel"].includes(src.type)) delete src.subsources;
  }
  for (const f of s.surface || []) {
    strip(f, DEFAULTS.surface);
    const n = f.normal || [0, 0, -1];
    if (f.u_axis && same(f.u_axis, [1, 0, 0]) && Math.abs(n[0]) < 0.9 * Math.hypot(...n)) delete f.u_axis;
  }
  for (const o of s.occluder || []) if (o.kind === "person") strip(o, DEFAULTS.person);
  return s;
}

const bare = /^[A-Za-z0-9_-]+$/;
function tomlValue(v) {
  if (typeof v === "string") return JSON.stringify(v);
  if (typeof v === "number") return Number.isFinite(v) ? String(v) : "nan";
  if (typeof v === "boolean") return String(v);
  if (Array.isArray(v)) return `[${v.map(tomlValue).join(", ")}]`;
  if (v && typeof v === "object") return `{ ${Object.entries(v).map(([k, x]) => `${bare.test(k) ? k : JSON.stringify(k)} = ${tomlValue(x)}`).join(", ")} }`;
  return '""';
}

/** TOML of a scene file: one line per field, arrays inline, tables and arrays of tables as a person writes them. */
export function sceneToml(scene) {
  const s = compactScene(scene);
  const out = ["# SCAENA scene, exported from SCAENA Lab"];
  const scalars = (o) => {
    for (const [k, v] of Object.entries(o)) if (v !== null && !(typeof v === "object" && !Array.isArray(v))) out.push(`${bare.test(k) ? k : JSON.stringify(k)} = ${tomlValue(v)}`);
    for (const [k, v] of Object.entries(o)) if (v && typeof v === "object" && !Array.isArray(v)) out.push(`${k} = ${tomlValue(v)}`);
  };
  const top = {};
  for (const [k, v] of Object.entries(s)) if (!["settings", "surface", "occluder", "source"].includes(k)) top[k] = v;
  scalars(top);
  if (s.settings) { out.push("", "[settings]"); scalars(s.settings); }
  for (const key of ["surface", "occluder", "source"]) {
    for (const item of s[key] || []) { out.push("", `[[${key}]]`); scalars(item); }
  }
  return out.join("\n") + "\n";
}

function loadImage(url) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error("the figure could not be drawn"));
    img.src = url;
  });
}
const toBlob = (cv) => new Promise((resolve) => cv.toBlob(resolve, "image/png"));

/** The image panel as shown (image with axes, false colour, isolux lines, legend), as one PNG. */
export async function viewPng(title) {
  const wall = document.getElementById("wall-canvas");
  const legend = document.getElementById("legend");
  const bar = legend.querySelector("canvas");
  const texts = [...legend.querySelectorAll("p")].map((p) => p.textContent.trim()).filter(Boolean);
  const dpr = wall.width / Math.max(1, wall.clientWidth);
  const W = wall.width;
  const pad = Math.round(10 * dpr), line = Math.round(16 * dpr);
  const ctx0 = document.createElement("canvas").getContext("2d");
  ctx0.font = `${Math.round(12 * dpr)}px sans-serif`;
  // wrap the legend text to the width
  const lines = [];
  for (const t of texts) {
    let cur = "";
    for (const w of t.split(/\s+/)) {
      const next = cur ? `${cur} ${w}` : w;
      if (ctx0.measureText(next).width > W - 2 * pad && cur) { lines.push(cur); cur = w; } else cur = next;
    }
    if (cur) lines.push(cur);
  }
  const H = pad + line + wall.height + (bar ? bar.height + pad : 0) + lines.length * line + pad;
  const cv = document.createElement("canvas");
  cv.width = W; cv.height = H;
  const ctx = cv.getContext("2d");
  ctx.fillStyle = "#15171b"; ctx.fillRect(0, 0, W, H);
  ctx.fillStyle = "#f0f0f0"; ctx.font = `bold ${Math.round(13 * dpr)}px sans-serif`; ctx.textBaseline = "top";
  ctx.fillText(title, pad, pad);
  let y = pad + line;
  ctx.drawImage(wall, 0, y); y += wall.height;
  if (bar) { y += pad; ctx.drawImage(bar, 0, y); y += bar.height; }
  ctx.font = `${Math.round(12 * dpr)}px sans-serif`; ctx.fillStyle = "#d8dbe0";
  for (const l of lines) { ctx.fillText(l, pad, y + 2); y += line; }
  return toBlob(cv);
}

/** Rasterise an SVG text to a PNG blob at `scale`. */
export async function svgToPng(svg, scale = 1.5) {
  const url = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
  try {
    const img = await loadImage(url);
    const cv = document.createElement("canvas");
    cv.width = Math.round(img.naturalWidth * scale);
    cv.height = Math.round(img.naturalHeight * scale);
    const ctx = cv.getContext("2d");
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, cv.width, cv.height);
    ctx.drawImage(img, 0, 0, cv.width, cv.height);
    return await toBlob(cv);
  } finally {
    URL.revokeObjectURL(url);
  }
}

/**
 * The Lab's current view (`lab.view`) as the figure request's `view`, in
 * the words of `scaena render --figure-view/--figure-source/--figure-range/--isolux`:
 * the library's figure then draws the images as the page shows them
 * (false colour with the same scale top and isolux lines, one light, its
 * visibility). `lockedMax`: the locked scale's top, when locked.
 */
export function figureView(view, lockedMax = null) {
  const m = view.mode;
  const mode = m.endsWith("illuminance") ? "false-colour" : m === "visibility" ? "visibility" : "tonemapped";
  const out = { mode };
  if (m.startsWith("source-") || m === "visibility") out.source = view.source;
  if (mode === "false-colour") {
    if (view.lockScale && lockedMax > 0) out.range = String(lockedMax);
    else if (view.range === "manual" && view.rangeMax > 0) out.range = String(view.rangeMax);
    else if (view.range === "p99" || view.range === "p95") out.range = view.range;
  }
  if (mode !== "tonemapped") out.isolux = view.contours ? "auto" : "off";
  return out;
}

/** The export menu's actions. `ctx`: { lab, status, download, baseName, hist, wall }. */
export function wireExports({ lab, status, download, baseName, hist, wall = null }) {
  const $ = (id) => document.getElementById(id);
  const close = () => { $("export-menu").open = false; };
  // the library's figure (and the report around it) with the images as shown
  const figure = async (format) => {
    const view = figureView(lab.view, wall ? wall.lockedMax : null);
    const req = `{"scene":${JSON.stringify(lab.scene)},"format":${JSON.stringify(format)},"view":${JSON.stringify(view)}}`;
    return new TextDecoder().decode(new Uint8Array(await lab.engine.call("figure", req)));
  };
  const run = (id, f) => {
    const b = $(id);
    // replace the old listener (lab.js's) by cloning the button
    const nb = b.cloneNode(true);
    b.replaceWith(nb);
    nb.addEventListener("click", async () => {
      close();
      try { await f(); } catch (e) { status(`Export failed: ${e.message}`, "error"); }
    });
  };
  run("export-toml", async () => {
    download(`${baseName()}.toml`, new Blob([sceneToml(lab.scene)], { type: "application/toml" }));
    hist.markSaved(lab.scene);
  });
  $("export-json").addEventListener("click", () => { close(); hist.markSaved(lab.scene); });
  $("copy-link").addEventListener("click", () => { close(); hist.markSaved(lab.scene); });
  $("export-png").addEventListener("click", close);
  $("export-results").addEventListener("click", close);
  run("export-view-png", async () => {
    const surf = $("surface-name").textContent || "surface";
    const mode = $("view-mode").selectedOptions[0]?.textContent || "";
    download(`${baseName()}-${surf}-view.png`, await viewPng(`${lab.scene.name || "scene"} — ${surf}, seen from its lit side — ${mode}`));
  });
  run("export-figure-svg", async () => download(`${baseName()}.svg`, new Blob([await figure("svg")], { type: "image/svg+xml" })));
  run("export-figure-png", async () => download(`${baseName()}.png`, await svgToPng(await figure("svg"))));
  run("export-report-md", async () => download(`${baseName()}-report.md`, new Blob([await figure("md")], { type: "text/markdown" })));
  run("export-report-html", async () => download(`${baseName()}-report.html`, new Blob([await figure("html")], { type: "text/html" })));
  lab.exports = { sceneToml, compactScene, viewPng, svgToPng, figure, figureView };
}
