#!/usr/bin/env bash
# Every test: cargo test, wasm-pack test --node, the JS tests, and the browser tests when present.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
bash scripts/setup.sh
bash scripts/build.sh
# The tests on real data use the BROAD recordings when they are there, and skip without them.
broad="${IMU_SELFCAL_BROAD_DIR:-../shared/data/broad}"
broad_note() {
  if [ -f "$broad/05_undisturbed_slow_rotation_with_breaks_B.imu.csv" ]; then
    echo "== BROAD recordings: $broad (the tests on real data run)" >&2
  else
    echo "== BROAD recordings not found at $broad: the tests on real data were skipped (set IMU_SELFCAL_BROAD_DIR to their directory)" >&2
  fi
}
broad_note
echo "== cargo test" >&2
cargo test
echo "== wasm-pack test --node" >&2
wasm-pack --log-level warn test --node wasm --test wasm
echo "== node --test tests/js" >&2
node --test tests/js/
if [ -d tests/browser ] && ls tests/browser/*.test.mjs >/dev/null 2>&1; then
  echo "== node --test tests/browser" >&2
  node --test tests/browser/
fi
broad_note
