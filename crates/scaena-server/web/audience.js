// SCAENA Lab: the audience panel and the time slider (issue 20).
//
// The audience view: the stage as a camera of the scene sees it (its first
// camera, a choice when there are several), or, when the scene has none,
// from a seat in the stalls the user can move (the engine's default seat:
// (0, 1.2, -6) m looking at the centre of the first surface, 30° vertical
// field of view). The engine renders it in a worker with the library's own
// render_view and the tonemapping of the PNG `scaena render` writes
// (crates/scaena-wasm/src/view.rs), at a modest resolution (320 columns,
// adjustable), the latest scene only: while one image is being rendered,
// changes only mark it stale, and the next render takes the newest scene,
// after a pause as long as the last render took (so that during a drag the
// audience view uses at most half of the worker it shares with the wall).
// During a drag of the stage it waits until the pointer pauses or lets go
// (the wall keeps both workers). With haze (`settings.medium`) a quarter of the columns while the scene
// changes, the full image once it has been still for 0.4 s.
//
// The time slider and Play (scenes with [[keyframe]]): the slider sets t
// and the engine writes the scene at t (the library's Timeline, what
// `scaena animate` renders at t) into the Lab's scene; the wall, the stage
// views and the audience view then show it. Play advances t in real time,
// dropping the times it cannot draw (a new t only once the last one is on
// the wall). Editing while paused: an item moved by hand at t moves at
// every time (its keyframes shift by the move; the library's carry_edits);
// a spot that follows a performer keeps following.

const $ = (id) => document.getElementById(id);
const SETTLE_MS = 400;

/** The panel's state; tests read it as `scaenaLab.audience`. */
const aud = {
  camera: 0, seat: null, columns: 320,
  header: null, drawnVersion: -1, images: 0, busy: false, coarse: false, error: null, deferred: 0,
  sceneObj: null, sceneName: null,
  timeline: null, t: 0, playing: false, timeBusy: false, wantT: null, carryBusy: false, carried: 0,
};
let ctx = null;
let seq = 0;
const pending = new Map();
let lastChangeAt = 0;
let settleTimer = 0;
let gapTimer = 0;

const fmt = (x) => (Math.abs(x) >= 100 ? x.toFixed(0) : Math.abs(x) >= 10 ? x.toFixed(1) : x.toFixed(2));

function worker() {
  const w = ctx.lab.engine.workers;
  return w[w.length - 1];
}

/** One operation of the module's view export, on the last worker. */
function viewCall(op, input) {
  const id = `view-${++seq}`;
  return new Promise((resolve, reject) => {
    pending.set(id, { resolve, reject });
    worker().postMessage({ type: "view", id, op, input });
  });
}

function onWorkerMessage(e) {
  const m = e.data;
  if (typeof m.id !== "string" || !m.id.startsWith("view-")) return;
  const p = pending.get(m.id);
  if (!p) return;
  pending.delete(m.id);
  if (m.type === "crash") { p.reject(new Error(m.message)); return; }
  if (m.code === 0) { p.resolve(m.out); return; }
  const j = JSON.parse(new TextDecoder().decode(new Uint8Array(m.out)));
  const err = new Error(j.error);
  err.body = j;
  p.reject(err);
}

const jsonOf = (buf) => JSON.parse(new TextDecoder().decode(new Uint8Array(buf)));

// ---------------------------------------------------------------- the view

// During a drag of the stage the wall has both workers: the audience view
// waits until the pointer pauses (no change for PAUSE_MS) or lets go, so
// that it never takes a worker from the wall's 60 images a second.
const PAUSE_MS = 150;
let pauseTimer = 0;
function requestView() {
  if (!ctx || !ctx.lab.engine || !ctx.lab.scene) return;
  if (ctx.lab.dragging) {
    const wait = lastChangeAt + PAUSE_MS - performance.now();
    if (wait > 0) {
      clearTimeout(pauseTimer);
      pauseTimer = setTimeout(() => { pauseTimer = 0; requestView(); }, wait + 1);
      aud.deferred++;
      return;
    }
  }
  if (aud.busy || gapTimer) return; // the answer's handler asks for the newest scene
  void renderView();
}

/** lab.js calls this when a drag of the stage ends: the audience view catches up at once. */
export function dragEnded() {
  clearTimeout(pauseTimer);
  pauseTimer = 0;
  requestView();
}

async function renderView() {
  const lab = ctx.lab;
  aud.busy = true;
  const v = lab.version;
  const hazy = !!(lab.scene.settings && lab.scene.settings.medium);
  const moving = performance.now() - lastChangeAt < SETTLE_MS;
  const coarse = hazy && moving;
  const columns = coarse ? Math.max(40, Math.round(aud.columns / 4)) : aud.columns;
  const req = { scene: lab.scene, camera: aud.camera, columns };
  const t0 = performance.now();
  if (aud.seat) req.seat = aud.seat;
  try {
    const out = await viewCall("image", JSON.stringify(req));
    const n = new DataView(out).getUint32(0, true);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(out, 4, n)));
    const start = Math.ceil((4 + n) / 4) * 4;
    const { nx, ny } = header.camera;
    const canvas = $("audience-canvas");
    if (canvas.width !== nx || canvas.height !== ny) { canvas.width = nx; canvas.height = ny; }
    const rgba = new Uint8ClampedArray(out, start + header.rgba_u8, 4 * nx * ny);
    canvas.getContext("2d").putImageData(new ImageData(rgba, nx, ny), 0, 0);
    aud.header = header;
    aud.coarse = coarse;
    aud.drawnVersion = v;
    aud.images++;
    aud.error = null;
    syncPanel();
    if (coarse) { clearTimeout(settleTimer); settleTimer = setTimeout(requestView, SETTLE_MS); }
  } catch (e) {
    aud.error = e.message;
    aud.drawnVersion = v;
    $("audience-note").textContent = `No audience view: ${e.message}`;
  }
  aud.busy = false;
  aud.ms = performance.now() - t0;
  // the next scene after a pause as long as this render took: the audience
  // view takes at most half of its worker, whose other work is the wall's
  if (lab.version !== v) gapTimer = setTimeout(() => { gapTimer = 0; requestView(); }, Math.min(250, aud.ms));
}

/** Camera choice, seat fields and the caption, from the last answer. */
function syncPanel() {
  const h = aud.header;
  if (!h) return;
  const pick = $("audience-camera");
  const options = [...h.cameras.map((l, i) => [String(i), `camera “${l}”`]), ["seat", h.cameras.length ? "a seat you move" : "a seat in the stalls (movable)"]];
  const key = options.map((o) => o[0] + o[1]).join("|");
  if (pick.dataset.key !== key) {
    pick.innerHTML = options.map(([v, l]) => `<option value="${v}">${l.replace(/</g, "&lt;")}</option>`).join("");
    pick.dataset.key = key;
  }
  pick.value = h.seat ? "seat" : String(aud.camera);
  $("audience-camera-pick").hidden = options.length < 2;
  const seatBox = $("audience-seat");
  seatBox.hidden = !h.seat;
  if (h.seat) {
    for (const [k, arr] of [["pos", h.camera.position_m], ["look", h.camera.look_at_m]]) {
      arr.forEach((x, i) => {
        const f = $(`audience-${k}-${i}`);
        if (document.activeElement !== f) f.value = String(Number(x.toFixed(3)));
      });
    }
  }
  const c = h.camera;
  $("audience-seen").textContent = h.seat
    ? `from a seat at (${c.position_m.map(fmt).join(", ")}) m`
    : `from camera “${c.label}”`;
  const notes = [`${c.nx} × ${c.ny} pixels, ${fmt(c.fov_deg)}° high; as scaena render draws it: stage right (+x) on the left.`];
  if (h.medium) notes.push(aud.coarse ? "Haze: a coarse image while the scene changes, the full one when it stops." : "Haze: rendered in full once the scene is still (coarse while it changes).");
  $("audience-note").textContent = notes.join(" ");
}

function readSeat() {
  const v = (k, i) => Number($(`audience-${k}-${i}`).value);
  const position_m = [0, 1, 2].map((i) => v("pos", i));
  const look_at_m = [0, 1, 2].map((i) => v("look", i));
  if (![...position_m, ...look_at_m].every(Number.isFinite)) return;
  aud.seat = { position_m, look_at_m };
  requestView();
}

// ---------------------------------------------------------------- time

function hasKeyframes(scene) {
  return Array.isArray(scene.keyframe) && scene.keyframe.length > 0;
}

/** Write the engine's scene at time t (its `at` answer) into the Lab's scene. */
function applyAt(a) {
  const scene = ctx.lab.scene;
  const before = JSON.stringify(scene);
  for (const p of a.sources) {
    const s = scene.source[p.index];
    if (!s) continue;
    s.position_m = p.position_m;
    if (p.aim_at_m) { s.aim_at_m = p.aim_at_m; delete s.pan_deg; delete s.tilt_deg; }
    if (p.intensity != null) s.intensity = p.intensity;
  }
  for (const p of a.occluders) if (scene.occluder[p.index]) scene.occluder[p.index] = p.occluder;
  if (JSON.stringify(scene) === before) return;
  aud.applying = true;
  try { ctx.changed(); } finally { aud.applying = false; }
}

/** Show the scene at time t (latest only: a t asked while one is computed waits). */
async function setTime(t) {
  aud.wantT = t;
  if (aud.timeBusy) return;
  aud.timeBusy = true;
  while (aud.wantT != null) {
    const want = aud.wantT;
    aud.wantT = null;
    const obj = ctx.lab.scene;
    try {
      const a = jsonOf(await viewCall("at", JSON.stringify({ scene: obj, time_s: want })));
      aud.timeline = { end_s: a.end_s, moving: a.moving };
      aud.t = a.time_s;
      syncTime();
      if (ctx.lab.scene === obj) applyAt(a);
    } catch (e) {
      $("time-note").textContent = `The scene's keyframes: ${e.message}`;
    }
  }
  aud.timeBusy = false;
}

function syncTime() {
  const tl = aud.timeline;
  const box = $("timeline");
  const show = !!(tl && tl.moving && hasKeyframes(ctx.lab.scene));
  box.hidden = !show;
  if (!show) return;
  const slider = $("time-slider");
  slider.max = String(tl.end_s);
  if (document.activeElement !== slider || aud.playing) slider.value = String(aud.t);
  $("time-out").textContent = `${aud.t.toFixed(2)} s of ${fmt(tl.end_s)} s`;
  $("time-play").textContent = aud.playing ? "❚❚ Pause" : "▶ Play";
  $("time-play").setAttribute("aria-pressed", String(aud.playing));
}

let playFrom = 0;
function play() {
  const tl = aud.timeline;
  if (!tl || !(tl.end_s > 0)) return;
  if (aud.t >= tl.end_s) aud.t = 0;
  aud.playing = true;
  playFrom = performance.now() - aud.t * 1000;
  aud.playedTimes = [];
  syncTime();
  requestAnimationFrame(tick);
}

function pause() {
  aud.playing = false;
  syncTime();
}

function tick() {
  if (!aud.playing) return;
  const lab = ctx.lab;
  const end = aud.timeline.end_s;
  const t = Math.min(end, (performance.now() - playFrom) / 1000);
  if (t >= end) {
    // the last time is always drawn (after the one in flight, if any)
    aud.playing = false;
    aud.playedTimes.push(end);
    void setTime(end);
    syncTime();
    return;
  }
  // a new time only once the last one is drawn on the wall: the others are dropped
  if (!aud.timeBusy && lab.renderedVersion >= lab.version) {
    aud.playedTimes.push(t);
    void setTime(t);
  }
  requestAnimationFrame(tick);
}

/** After an edit at time t: the item moves at every time (its keyframes shift). */
async function carry() {
  if (aud.carryBusy) { aud.carryAgain = true; return; }
  aud.carryBusy = true;
  do {
    aud.carryAgain = false;
    const obj = ctx.lab.scene;
    const sent = JSON.stringify(obj.keyframe);
    try {
      const a = jsonOf(await viewCall("carry", JSON.stringify({ scene: obj, time_s: aud.t })));
      if (a.moved > 0 && ctx.lab.scene === obj && JSON.stringify(obj.keyframe) === sent) {
        obj.keyframe = a.keyframe;
        aud.carried += a.moved;
        $("time-note").textContent = `Moved at every time: ${a.moved === 1 ? "its keyframes follow" : `${a.moved} tracks of keyframes follow`} the move made at ${aud.t.toFixed(2)} s.`;
        aud.applying = true;
        try { ctx.changed(); } finally { aud.applying = false; }
      }
    } catch (e) {
      // a scene the engine refuses: the wall shows the message
    }
  } while (aud.carryAgain);
  aud.carryBusy = false;
}

// ---------------------------------------------------------------- hooks

/** lab.js calls this after every change of the scene. */
export function sceneChanged() {
  if (!ctx || !ctx.lab.scene) return;
  const lab = ctx.lab;
  lastChangeAt = performance.now();
  if (lab.scene !== aud.sceneObj) {
    // a new scene (opened, reset, undone): its own cameras and keyframes
    const fresh = lab.scene.name !== aud.sceneName;
    aud.sceneObj = lab.scene;
    aud.sceneName = lab.scene.name;
    if (fresh) {
      aud.camera = 0;
      aud.seat = null;
      aud.t = 0;
      aud.playing = false;
      $("time-note").textContent = "";
    }
    aud.timeline = null;
    if (hasKeyframes(lab.scene)) void setTime(aud.t);
    else syncTime();
  } else if (!aud.applying && hasKeyframes(lab.scene)) {
    void carry();
  }
  requestView();
}

/** Start the panel: `lab` the page's state, `changed` its change handler. */
export function attachAudience({ lab, changed }) {
  ctx = { lab, changed };
  lab.audience = aud;
  for (const w of lab.engine.workers) w.addEventListener("message", onWorkerMessage);
  $("audience-camera").addEventListener("change", (e) => {
    const v = e.target.value;
    if (v === "seat") {
      const c = aud.header && aud.header.camera;
      aud.seat = c ? { position_m: c.position_m, look_at_m: c.look_at_m, fov_deg: c.fov_deg } : null;
      if (!aud.seat) aud.seat = { position_m: [0, 1.2, -6], look_at_m: [0, 1.5, 5] };
    } else {
      aud.seat = null;
      aud.camera = Number(v);
    }
    requestView();
  });
  $("audience-columns").addEventListener("change", (e) => { aud.columns = Number(e.target.value) || 320; requestView(); });
  for (const k of ["pos", "look"]) for (let i = 0; i < 3; i++) $(`audience-${k}-${i}`).addEventListener("change", readSeat);
  $("time-slider").addEventListener("input", (e) => { if (aud.playing) pause(); void setTime(Number(e.target.value)); });
  $("time-play").addEventListener("click", () => (aud.playing ? pause() : play()));
  aud.play = play;
  aud.pause = pause;
  aud.setTime = setTime;
  aud.whenDrawn = () => new Promise((resolve) => {
    const t0 = performance.now();
    const check = () => {
      const done = !aud.busy && !aud.timeBusy && !aud.carryBusy && aud.drawnVersion === lab.version;
      if (done || performance.now() - t0 > 30000) resolve(done);
      else setTimeout(check, 20);
    };
    check();
  });
  sceneChanged();
}
