#!/usr/bin/env bash
# Installs what is needed, builds horde and runs the main job: `horde run`
# with no arguments — the built-in horde of 1,099 demons learning on the
# simulated Critterbot for 30,000 steps, with live progress, ending with a
# report in horde-run/report.md (PNG plots by matplotlib).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
./build/horde run --threads 2 "$@"
