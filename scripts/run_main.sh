#!/usr/bin/env bash
# Installs SynManDex (idempotent) and runs the main job on built-in defaults.
# The main job, on built-in defaults: generate a small dataset from the procedural manifest
# (configs/data/generate.yaml: 3 training objects, refined grasps executed by the UR5e arms in
# SynManDex-Lift-v0, admitted lifts written as a LeRobot v3 dataset) and print its funnel; train the
# point-cloud chunk policy on it briefly (a smoke-sized budget for 2 CPU cores); evaluate it closed
# loop on 2 held-out objects and print the success table. Extra arguments are Hydra overrides of the
# generate config. Outputs under outputs/main/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/install.sh"
cd "$ROOT"
export HF_HUB_OFFLINE=1
OUT="$ROOT/outputs/main"
"$ROOT/.venv/bin/python" -m synmandex_data generate out_dir="$OUT/generate" "$@"
cat "$OUT/generate/summary.md"
"$ROOT/.venv/bin/python" train.py policy=pointnet dataset.root="$OUT/generate/dataset" out_dir="$OUT/train" \
    train.epochs=2 train.batch_size=16 train.max_steps=300 train.resume=true  # a rerun continues (generate resumes too)
"$ROOT/.venv/bin/python" eval.py checkpoint="$OUT/train/checkpoints/last.pt" split=heldout num_objects=2 \
    num_envs=2 strips=1 out_dir="$OUT/eval"
cat "$OUT/eval/eval.md"
