#!/usr/bin/env bash
# The main job of the README on bundled examples: plan grasps on a partial view of a YCB mustard
# bottle, write the grasp file and a picture of the best grasps into out/, lift-and-shake the
# three best in MuJoCo, and print the test split's success rate beside that one view. Then the
# same on a hard view (a mug seen from low down). It installs only the `sim` extra (MuJoCo,
# CoACD, trimesh): planning needs no torch, the models' energies run in the Rust core.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh sim
. .venv/bin/activate
mkdir -p out
view=assets/objects/006_mustard_bottle/views/yaw000_h0.70
steingrasp plan "$view/cloud.ply" -o out/grasps.json --render out/grasps.png
steingrasp evaluate --grasps out/grasps.json --scene "$view" --top 3 -o out/outcomes.json
python scripts/test_split_rate.py reports/test_v8/split_report.json
echo
echo "A hard view: a mug seen from low down (out/mug_grasps.json, out/mug_grasps.png)"
mug=assets/objects/025_mug/views/yaw180_h0.10
steingrasp plan "$mug/cloud.ply" -o out/mug_grasps.json --render out/mug_grasps.png -q
steingrasp evaluate --grasps out/mug_grasps.json --scene "$mug" --top 3 -o out/mug_outcomes.json
