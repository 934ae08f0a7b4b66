#!/usr/bin/env bash
# The acceptance runs of studies/verdict_stability.py on the test split's recorded top grasps
# (reports/verdict_stability/test_sample.json, 80 per method of reports/test_v2): the protocol
# before (finger_kv 400) and after (the defaults), under MuJoCo 4.1.0 and 4.2.0, at 1 ms and
# with a 0.1 mm / 0.1 deg nudge. Releases other than the installed one come from
# `pip install --target /tmp/mjX mujoco==X mujoco-core==X mujoco-studio==X`. Resumes: a
# finished run is skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
S=reports/verdict_stability/test_sample.json
O=reports/verdict_stability/test
mkdir -p "$O"
r() {
  local name=$1 release=$2
  shift 2
  [ -f "$O/$name.json" ] || PYTHONPATH="/tmp/mj$release" python studies/verdict_stability.py \
    run "$S" -o "$O/$name.json" "$@"
}
r after_420 4.2.0
r after_410 4.1.0
r after_420_1ms 4.2.0 --timestep 0.001
r after_420_nudge 4.2.0 --nudge 1
r before_410 4.1.0 --params '{"finger_kv": 400}'
r before_420 4.2.0 --params '{"finger_kv": 400}'
r before_410_1ms 4.1.0 --params '{"finger_kv": 400}' --timestep 0.001
r before_410_nudge 4.1.0 --params '{"finger_kv": 400}' --nudge 1
