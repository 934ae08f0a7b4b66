#!/usr/bin/env bash
# The main job of the README on a bundled example: plan grasps on a partial view of a YCB mug,
# write the grasp file and a picture of the best grasps into out/, then lift-and-shake the three
# best in MuJoCo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
mkdir -p out
view=assets/objects/025_mug/views/yaw180_h0.10
steingrasp plan "$view/cloud.ply" -o out/grasps.json --render out/grasps.png
steingrasp evaluate --grasps out/grasps.json --scene "$view" --top 3 -o out/outcomes.json
