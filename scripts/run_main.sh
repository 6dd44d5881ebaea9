#!/usr/bin/env bash
# Installs SynManDex (idempotent) and runs the main job on built-in defaults.
# The main job: generate a small default dataset from the procedural manifest
# (configs/data/generate.yaml: 3 training objects, refined grasps executed by the UR5e arms in
# SynManDex-Lift-v0, admitted lifts written as a LeRobot v3 dataset) and print its funnel.
# Extra arguments are Hydra overrides of the generate config.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/install.sh"
cd "$ROOT"
export HF_HUB_OFFLINE=1
OUT="$ROOT/outputs/main"
"$ROOT/.venv/bin/python" -m synmandex_data generate out_dir="$OUT/generate" "$@"
cat "$OUT/generate/summary.md"
