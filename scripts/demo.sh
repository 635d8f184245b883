#!/usr/bin/env bash
# Set up, build, then run the demo: simulate the bundled sample, calibrate, print the
# before/after metrics table.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
bash scripts/setup.sh
bash scripts/build.sh
node bin/imu-selfcal.mjs demo "$@"
