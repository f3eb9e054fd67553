// Geometry and photometry helpers on scene files (the JSON of the scene-file
// schema), shared by the stage views and the cards. They mirror what the
// library does when it resolves a scene (crates/scaena/src/scene/resolve.rs
// and photometry/beam.rs); the page uses them only to draw and to propose
// values, the server remains the judge.

const DEG = Math.PI / 180;

export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale = (a, k) => [a[0] * k, a[1] * k, a[2] * k];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
/** Unit vector along `v`, or null for a zero vector. */
export function unit(v) {
  const l = Math.hypot(v[0], v[1], v[2]);
  return l > 1e-12 ? [v[0] / l, v[1] / l, v[2] / l] : null;
}

/** Direction of pan (about +y, 0 = +z, positive towards +x) and tilt (below the horizontal), degrees. */
export function panTiltDirection(panDeg, tiltDeg) {
  const p = panDeg * DEG, t = tiltDeg * DEG;
  return [Math.sin(p) * Math.cos(t), -Math.sin(t), Math.cos(p) * Math.cos(t)];
}

/** [pan, tilt] in degrees of a unit direction (inverse of panTiltDirection). */
export function panTiltOf(d) {
  const tilt = Math.asin(Math.max(-1, Math.min(1, -d[1]))) / DEG;
  const pan = Math.hypot(d[0], d[2]) < 1e-9 ? 0 : Math.atan2(d[0], d[2]) / DEG;
  return [pan, tilt];
}

/** The source has an IES profile (inline or, refused by the server, a path). */
export const isIes = (s) => s.ies_data != null || s.ies != null;

/** What the page calls the source's type: point, soft, panel, spot or ies. */
export const kindOf = (s) => (isIes(s) ? "ies" : s.type || "point");

/** The source is aimed with pan/tilt (not with a target point). */
export const usesPanTilt = (s) => s.aim_at_m == null && (s.pan_deg != null || s.tilt_deg != null);

/** The source's types that use an aim. */
export const aimable = (s) => ["spot", "panel", "ies"].includes(kindOf(s));

/** Unit aim direction of a source, or null when it has none. An IES profile without an aim points down. */
export function aimDirection(s) {
  if (s.aim_at_m) return unit(sub(s.aim_at_m, s.position_m));
  if (s.pan_deg != null || s.tilt_deg != null) return panTiltDirection(s.pan_deg ?? 0, s.tilt_deg ?? 0);
  if (isIes(s)) return [0, -1, 0];
  return null;
}

/**
 * Where the aim handle of a source is drawn: its target, or (pan/tilt) where
 * the aim first meets a surface of `scene` or the floor, 0.5 to 12 m away
 * (3 m when it meets nothing).
 */
export function aimHandle(s, scene = null) {
  if (s.aim_at_m) return s.aim_at_m;
  const d = aimDirection(s);
  if (!d) return null;
  const frames = scene ? surfacesOf(scene).map(surfaceFrame) : [];
  const t = rayHit(s.position_m, d, frames);
  return add(s.position_m, scale(d, t === null ? 3 : Math.min(12, Math.max(0.5, t))));
}

const r3 = (v) => Number(v.toFixed(3)) || 0;
const r1 = (v) => Number(v.toFixed(1)) || 0;

/** Aim source `s` at the handle point `p` (a target, or pan/tilt through `p`). */
export function setAimHandle(s, p) {
  if (usesPanTilt(s)) {
    const d = unit(sub(p, s.position_m));
    if (!d) return;
    const [pan, tilt] = panTiltOf(d);
    s.pan_deg = r1(pan);
    s.tilt_deg = r1(Math.max(-90, Math.min(90, tilt)));
  } else {
    s.aim_at_m = p.map(r3);
  }
}

/** Switch the aim of `s` between a target point and pan/tilt, keeping the direction. */
export function setAimMode(s, mode, scene = null) {
  const d = aimDirection(s) || [0, -0.6, 0.8];
  if (mode === "pan-tilt") {
    const [pan, tilt] = panTiltOf(d);
    delete s.aim_at_m;
    s.pan_deg = r1(pan);
    s.tilt_deg = r1(tilt);
  } else {
    const h = aimHandle(s, scene) || add(s.position_m, scale(d, 3));
    delete s.pan_deg;
    delete s.tilt_deg;
    s.aim_at_m = h.map(r3);
    if (!unit(sub(s.aim_at_m, s.position_m))) s.aim_at_m = add(s.position_m, [0, -1, 0]).map(r3);
  }
}

// ------------------------------------------------------------ photometric frame
// Mirrors crate::source::default_c0 / roll_c0 and resolve.rs's c0_towards
// (docs/STAGES.md, "The photometric frame").

/**
 * The default C0 of a frame with the unit axis `a`: the frame aimed at +z
 * with C0 = +y, carried to `a` by the smallest rotation (+y for every
 * horizontal aim, +z straight down; singular only straight at the audience, −z).
 */
export function defaultC0(a) {
  const [x, y, z] = a;
  const h = x * x + y * y;
  if (h === 0) return [0, 1, 0];
  const k = z >= 0 ? 1 / (1 + z) : (1 - z) / h;
  const c = [-x * y * k, 1 - y * y * k, -y];
  return unit(sub(c, scale(a, dot(c, a)))) || [0, 1, 0];
}

/**
 * C0 of a source's photometric frame (an IES profile's C0 plane, a panel's
 * height): the default turned by `roll_deg` (counter-clockwise seen from
 * behind, looking along the aim) or `c0_towards` projected across the aim;
 * null for sources without a frame (or a c0_towards the library refuses).
 */
export function frameC0(s) {
  const kind = kindOf(s);
  if (kind !== "ies" && kind !== "panel") return null;
  const a = aimDirection(s);
  if (!a) return null;
  if (Array.isArray(s.c0_towards)) {
    const t = unit(s.c0_towards.map(Number));
    const across = t && sub(t, scale(a, dot(t, a)));
    return across && Math.hypot(...across) >= 0.017452406 ? unit(across) : null;
  }
  const c0 = defaultC0(a);
  const r = (Number(s.roll_deg) || 0) * DEG;
  if (!r) return c0;
  const t = add(scale(c0, Math.cos(r)), scale(cross(c0, a), Math.sin(r)));
  return unit(sub(t, scale(a, dot(t, a)))) || c0;
}

/** A target for a source that needs an aim: the first person's chest, else the middle of the stage. */
export function defaultAim(scene, s) {
  const p = (scene.occluder || []).find((o) => o.kind === "person");
  const t = p ? [p.position_m[0], 1.2, p.position_m[2]] : [0, 1, 2.5];
  return unit(sub(t, s.position_m)) ? t : add(s.position_m, [0, -1, 0.5]);
}

// ------------------------------------------------------------ beam profile

/**
 * The library's spot profile (photometry/beam.rs): a generalised Gaussian
 * through 50 % at beam/2 and 10 % at field/2, with a smoothstep cut-off from
 * field/2 to 1.5·field/2. Returns null for angles the library refuses.
 */
export function beamProfile(beamDeg, fieldDeg) {
  if (!(beamDeg > 0 && fieldDeg > beamDeg && fieldDeg < 180)) return null;
  const hb = (beamDeg * DEG) / 2, hf = (fieldDeg * DEG) / 2;
  const p = Math.log(Math.LN10 / Math.LN2) / Math.log(hf / hb);
  const lnA = Math.log(hb) - Math.log(Math.LN2) / p;
  const t0 = hf, t1 = Math.min(1.5 * hf, Math.PI);
  const f = (t) => {
    if (t >= t1) return 0;
    const g = t > 0 ? Math.exp(-Math.exp(p * (Math.log(t) - lnA))) : 1;
    if (t <= t0) return g;
    const u = (t - t0) / (t1 - t0);
    return g * (1 - u * u * (3 - 2 * u));
  };
  // ∫ f dΩ = 2π ∫ f(θ) sin θ dθ (Simpson, fine enough for a proposal)
  const n = 2000, h = t1 / n;
  let sum = 0;
  for (let k = 0; k <= n; k++) {
    const w = k === 0 || k === n ? 1 : k % 2 ? 4 : 2;
    const t = k * h;
    sum += w * f(t) * Math.sin(t);
  }
  return { relative: f, solidAngleSr: (2 * Math.PI * sum * h) / 3 };
}

// ------------------------------------------------------------ surfaces

/** Corners of a surface (world), from its scene-file description. */
export function surfaceFrame(s) {
  const n = unit(s.normal) || [0, 0, -1];
  let u = s.u_axis ? unit(s.u_axis) || [1, 0, 0] : Math.abs(n[0]) > 0.9 ? [0, 0, 1] : [1, 0, 0];
  u = unit(sub(u, scale(n, dot(u, n)))) || [1, 0, 0];
  const v = cross(u, n);
  const [w, h] = s.size_m;
  const c = s.centre_m;
  const at = (a, b) => add(c, add(scale(u, a), scale(v, b)));
  return { corners: [at(-w / 2, -h / 2), at(w / 2, -h / 2), at(w / 2, h / 2), at(-w / 2, h / 2)], n, u, v, c, w, h };
}

/** The note's wall, which a scene without surfaces receives on. */
export const NOTE_WALL = { label: "wall", centre_m: [0, 1.5, 5], normal: [0, 0, -1], u_axis: [1, 0, 0], size_m: [6, 3], resolution: [100, 50] };

/** The receiving surfaces of a scene (without any, the note's wall). */
export const surfacesOf = (scene) => (scene.surface && scene.surface.length ? scene.surface : [NOTE_WALL]);

/** Pixels a scene may still add under the server's caps (pixels, layers, work). */
export function pixelBudget(scene, limits) {
  const surfaces = scene.surface && scene.surface.length ? scene.surface : [NOTE_WALL];
  const used = surfaces.reduce((a, s) => a + s.resolution[0] * s.resolution[1], 0);
  const enabled = (scene.source || []).filter((s) => s.enabled !== false);
  const subs = enabled.reduce((a, s) => a + (["soft", "panel"].includes(s.type) ? s.subsources ?? 16 : 1), 0);
  const solids = Math.max(1, (scene.occluder || []).reduce((a, o) => a + (o.kind === "person" ? 2 : 1), 0));
  const caps = [
    limits?.max_pixels ?? 1e6,
    (limits?.max_layer_pixels ?? 16e6) / Math.max(1, enabled.length),
    (limits?.max_work ?? 5e8) / (Math.max(1, subs) * solids),
  ];
  return Math.max(0, Math.floor(Math.min(...caps) * 0.95) - used);
}

/**
 * The stage floor for `scene`: centre [0, 0, depth/2] (between the front of
 * the stage z = 0 and the wall), normal up, as wide as the wall, with the
 * wall's pixel pitch, fewer pixels if the server's caps demand it (and at
 * most 200 × 200: the Lab redraws on every change). Null when no pixel is
 * left.
 */
export function stageFloor(scene, limits) {
  const surfaces = scene.surface && scene.surface.length ? scene.surface : [NOTE_WALL];
  const wall = surfaces.find((s) => { const n = unit(s.normal); return n && Math.abs(n[2]) > 0.9; });
  const zWall = wall ? wall.centre_m[2] : 5;
  const width = wall ? wall.size_m[0] : 6;
  const depth = zWall > 0.5 ? zWall : 5;
  const x0 = wall ? wall.centre_m[0] : 0;
  const pitch = wall ? wall.size_m[0] / wall.resolution[0] : 0.05;
  let nx = Math.max(1, Math.round(width / pitch)), ny = Math.max(1, Math.round(depth / pitch));
  const k = Math.min(1, 200 / nx, 200 / ny, Math.sqrt(pixelBudget({ ...scene, surface: surfaces }, limits) / (nx * ny)));
  if (!(k > 0)) return null;
  nx = Math.max(1, Math.floor(nx * k));
  ny = Math.max(1, Math.floor(ny * k));
  const taken = surfaces.map((s) => s.label);
  let label = "floor";
  for (let i = 2; taken.includes(label); i++) label = `floor ${i}`;
  return {
    label,
    centre_m: [x0, 0, Number((zWall - depth / 2).toFixed(3))],
    normal: [0, 1, 0],
    u_axis: [1, 0, 0],
    size_m: [width, Number(depth.toFixed(3))],
    resolution: [nx, ny],
    reflectance: 0.3,
  };
}

/** Where the ray p + t·d first meets a surface rectangle or the floor y = 0 (t, or null). */
export function rayHit(p, d, surfaces) {
  let best = null;
  const take = (t) => { if (t > 0.05 && (best === null || t < best)) best = t; };
  if (d[1] < -1e-9) take(-p[1] / d[1]);
  for (const sf of surfaces) {
    const den = dot(d, sf.n);
    if (Math.abs(den) < 1e-9) continue;
    const t = dot(sub(sf.c, p), sf.n) / den;
    if (!(t > 0)) continue;
    const q = sub(add(p, scale(d, t)), sf.c);
    if (Math.abs(dot(q, sf.u)) <= sf.w / 2 * 1.001 && Math.abs(dot(q, sf.v)) <= sf.h / 2 * 1.001) take(t);
  }
  return best;
}

/**
 * The two edge lines of a cone (apex `p`, axis `d`, half-angle `alpha` in
 * radians) seen along `w` (the view's depth axis): the silhouette
 * generators when the view sees the cone from the side, else the two
 * generators across the view. Unit directions.
 */
export function coneEdges(d, alpha, w) {
  const dw = dot(d, w);
  const wp = sub(w, scale(d, dw));
  const lw = Math.hypot(...wp);
  const ca = Math.cos(alpha), sa = Math.sin(alpha);
  let e1, e2, phi;
  if (lw < 1e-9) {
    e1 = unit(cross(d, Math.abs(d[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0]));
    e2 = cross(d, e1);
    phi = Math.PI / 2;
  } else {
    e1 = scale(wp, 1 / lw);
    e2 = cross(d, e1);
    const c = (Math.tan(alpha) * dw) / lw;
    phi = Math.abs(c) <= 1 ? Math.acos(c) : Math.PI / 2;
  }
  const g = (s) => add(scale(d, ca), scale(add(scale(e1, Math.cos(phi)), scale(e2, s * Math.sin(phi))), sa));
  return [g(1), g(-1)];
}

/** Corners of a panel (its outline, world), as the library orients it. */
export function panelOutline(s) {
  const n = aimDirection(s);
  const size = s.panel_size_m;
  if (!n || !size) return null;
  const up = frameC0(s) || defaultC0(n);
  const side = unit(cross(n, up));
  const [w, h] = s.panel_shape === "disc" ? [size[0], size[0]] : size;
  const p = s.position_m;
  if (s.panel_shape === "disc") {
    const pts = [];
    for (let k = 0; k < 24; k++) {
      const a = (k / 24) * 2 * Math.PI;
      pts.push(add(p, add(scale(side, (Math.cos(a) * w) / 2), scale(up, (Math.sin(a) * w) / 2))));
    }
    return pts;
  }
  return [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([a, b]) => add(p, add(scale(side, (a * w) / 2), scale(up, (b * h) / 2))));
}
