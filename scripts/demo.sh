#!/usr/bin/env bash
# The main job of the README on a bundled example: plan grasps on a partial view of a YCB mustard
# bottle, write the grasp file and a picture of the best grasps into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
mkdir -p out
steingrasp plan assets/objects/006_mustard_bottle/views/yaw000_h0.10/cloud.ply \
  -o out/grasps.json --render out/grasps.png
