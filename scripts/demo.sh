#!/usr/bin/env bash
# The main job: set up, build, then serve the web page (www/) on localhost and print its URL.
# Opening it runs the bundled sample at once (a simulated torso_walk, calibrated in the
# browser, before/after table); then upload files or record this device's sensors.
#
#   bash scripts/demo.sh [--port N]    the web page (default port 8080, another if it is taken)
#   bash scripts/demo.sh --cli [--json] the same sample in the terminal (node bin/imu-selfcal.mjs demo)
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
bash scripts/setup.sh
bash scripts/build.sh
if [ "${1:-}" = "--cli" ]; then
  shift
  exec node bin/imu-selfcal.mjs demo "$@"
fi
node scripts/build-www.mjs
exec node scripts/serve.mjs "$@"
