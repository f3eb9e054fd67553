// The Lab's engine (the built WebAssembly module) timed outside the
// browser, in Node, on what the native example `frame_time` times: note-b
// with its key light dragged, whole frames as the page asks for them.
// Compare the two for the wasm/native ratio (docs/PERFORMANCE.md, Lab).
//
//   node crates/scaena-wasm/bench/frame_time.mjs [W H N] [--module FILE]
//
// V8 first runs a module's functions from a quick baseline compile and
// optimises the hot ones as they run: the first frames are slower. Prints
// the median of the first 20 frames and of the 60 after them.
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";

const args = process.argv.slice(2);
const mi = args.indexOf("--module");
const file = mi >= 0 ? args.splice(mi, 2)[1] : fileURLToPath(new URL("../../scaena-server/web/scaena.wasm", import.meta.url));
const [W, H, N] = args.length ? args.map(Number) : [400, 200, 16];
const wasm = new WebAssembly.Instance(new WebAssembly.Module(readFileSync(file)), {}).exports;
const enc = new TextEncoder(), dec = new TextDecoder();
const OPS = { meta: 1, render: 4 };
function call(op, input) {
  const b = enc.encode(input);
  new Uint8Array(wasm.memory.buffer, wasm.scaena_input(b.length), b.length).set(b);
  const code = wasm.scaena_call(OPS[op]);
  const out = new Uint8Array(wasm.memory.buffer, wasm.scaena_output_ptr(), wasm.scaena_output_len()).slice().buffer;
  if (code !== 0) throw new Error(dec.decode(out));
  return out;
}
const scene = JSON.parse(dec.decode(call("meta", ""))).presets.find((p) => p.name === "note-b").scene;
for (const s of scene.surface) s.resolution = [W, H];
for (const s of scene.source) if (s.type === "soft" || s.type === "panel") s.subsources = N;
const median = (a) => a.slice().sort((x, y) => x - y)[a.length >> 1];
const times = [];
for (let k = 0; k < 80; k++) {
  scene.source[0].position_m[0] = -1.5 + 3 * ((k % 60) / 60);
  const req = `{"scene":${JSON.stringify(scene)},"whole":true,"mirror":true}`;
  const t0 = performance.now();
  call("render", req);
  times.push(performance.now() - t0);
}
console.log(`note-b ${W} x ${H} x ${N}, key light dragged, whole frames in the module (Node ${process.version}):`);
console.log(`  first 20 frames: median ${median(times.slice(0, 20)).toFixed(2)} ms; the 60 after: median ${median(times.slice(20)).toFixed(2)} ms, fastest ${Math.min(...times).toFixed(2)} ms`);
