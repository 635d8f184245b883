#!/usr/bin/env bash
# Build the WebAssembly package into pkg/ (ES module glue + .wasm, for browsers and Node).
# `--dev` for a faster, unoptimised build. Honours CARGO_TARGET_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
profile=--release
[ "${1:-}" = "--dev" ] && profile=--dev
wasm-pack --log-level warn build --target web "$profile" --out-dir pkg
node scripts/postbuild.mjs
