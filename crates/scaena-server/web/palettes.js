// Colour-blind-safe palettes: 33 samples (t = 0, 1/32, ..., 1) of matplotlib's
// viridis and cividis (perceptually uniform, readable with colour-vision
// deficiencies and in greyscale), interpolated linearly between samples.

const VIRIDIS = [
  "440154", "470d60", "48186a", "482374", "472d7b", "453781", "424086", "3e4989",
  "3b528b", "375b8d", "33638d", "2f6b8e", "2c728e", "297a8e", "26828e", "23898e",
  "21918c", "1f988b", "1fa088", "22a785", "28ae80", "32b67a", "3fbc73", "4ec36b",
  "5ec962", "70cf57", "84d44b", "98d83e", "addc30", "c2df23", "d8e219", "ece51b",
  "fde725",
];
const CIVIDIS = [
  "00224e", "00285b", "002e6a", "053371", "1a386f", "273e6e", "32436d", "3b496c",
  "434e6c", "4b546c", "535a6d", "5a5f6e", "61656f", "686a71", "6f7073", "767676",
  "7d7c78", "848279", "8c8878", "938e78", "9b9476", "a39a74", "aba072", "b4a76f",
  "bcae6c", "c4b468", "cdbb63", "d5c25e", "dec958", "e7d150", "f0d846", "f9e03a",
  "fee838",
];

function toRgb(hex) {
  return [parseInt(hex.slice(0, 2), 16), parseInt(hex.slice(2, 4), 16), parseInt(hex.slice(4, 6), 16)];
}

function table(samples) {
  const rgb = samples.map(toRgb);
  const lut = new Uint8ClampedArray(256 * 3);
  for (let i = 0; i < 256; i++) {
    const t = (i / 255) * (rgb.length - 1);
    const k = Math.min(rgb.length - 2, Math.floor(t));
    const f = t - k;
    for (let c = 0; c < 3; c++) lut[3 * i + c] = Math.round(rgb[k][c] * (1 - f) + rgb[k + 1][c] * f);
  }
  return lut;
}

/** 256-entry RGB look-up tables, 3 bytes per entry. */
export const PALETTES = { viridis: table(VIRIDIS), cividis: table(CIVIDIS) };

/** CSS colour of palette `name` at t in [0, 1]. */
export function paletteCss(name, t) {
  const lut = PALETTES[name];
  const i = Math.max(0, Math.min(255, Math.round(t * 255)));
  return `rgb(${lut[3 * i]}, ${lut[3 * i + 1]}, ${lut[3 * i + 2]})`;
}
