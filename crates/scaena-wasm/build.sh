#!/usr/bin/env bash
# Rebuild the Lab's engine: the scaena library compiled to WebAssembly,
# committed as crates/scaena-server/web/scaena.wasm (the served page and
# `scaena export-lab` embed it). Needs the wasm target once:
#   rustup target add wasm32-unknown-unknown
# The build is reproducible: the same sources and toolchain give the same
# bytes in any checkout folder (paths are remapped). `.ci/run` rebuilds it
# and fails if the committed module differs.
#   crates/scaena-wasm/build.sh          # rebuild and copy into web/
#   crates/scaena-wasm/build.sh --check  # rebuild, fail if web/ differs
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd -P)
cargo_home=$(cd "${CARGO_HOME:-$HOME/.cargo}" 2>/dev/null && pwd -P || echo "${CARGO_HOME:-$HOME/.cargo}")
export RUSTFLAGS="-C target-feature=+simd128 --remap-path-prefix=$root=/scaena --remap-path-prefix=$cargo_home=/cargo"
unset CARGO_ENCODED_RUSTFLAGS
cargo build -p scaena-wasm --profile wasm --target wasm32-unknown-unknown --locked --quiet
built=target/wasm32-unknown-unknown/wasm/scaena_wasm.wasm
asset=crates/scaena-server/web/scaena.wasm
stamp=crates/scaena-server/web/scaena.wasm.txt
rustc_v=$(rustc --version)
if [ "${1:-}" = "--check" ]; then
  if cmp -s "$built" "$asset"; then
    echo "scaena.wasm is up to date ($(wc -c <"$asset") bytes, $rustc_v)"
    exit 0
  fi
  echo "error: $asset differs from a fresh build of the sources ($rustc_v;"
  echo "  the committed one was built with: $(head -n 1 "$stamp" 2>/dev/null || echo unknown))."
  echo "  Rebuild it with crates/scaena-wasm/build.sh and commit it."
  exit 1
fi
cp "$built" "$asset"
printf '%s\n%s  scaena.wasm\n' "$rustc_v" "$(sha256sum "$asset" | cut -d' ' -f1)" >"$stamp"
echo "wrote $asset ($(wc -c <"$asset") bytes, $rustc_v)"
