#!/usr/bin/env bash
# `pip install --no-build-isolation .` into a fresh venv of Debian's python3 (with its
# system site packages, for numpy), then the package used from outside the source tree:
# imports from the venv, finds the shipped models, runs the docs' example.
# Usage: python_pip_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$1 build_dir=$2
work=$(mktemp -d /tmp/aos_pip_test.XXXXXX)
trap 'rm -rf "$work"; rm -rf "$source_dir/src/python/aos.egg-info"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
# The configured build tree is reused (AOS_BUILD_DIR): the module is built once, by CMake.
AOS_BUILD_DIR="$build_dir" "$work/venv/bin/pip" install --no-build-isolation --no-index --no-deps -q "$source_dir" \
  > "$work/pip.log" 2>&1 || { cat "$work/pip.log"; fail "pip install"; }
cd "$work"
"$work/venv/bin/python" - "$work/venv" <<'PY'
import os, sys
import aos
assert aos.__file__.startswith(sys.argv[1]), aos.__file__
assert os.path.isfile(aos.model_path("detector.json")) and aos.models_dir().startswith(sys.argv[1])
planner = aos.Planner.from_method("csasr")
env = aos.Env(width=64, height=64)
obs, info = env.reset(seed=1)
planner.begin_episode(seed=1)
assert 0 <= planner.act(obs) < 8
box, p, confidence = aos.Detector().detect(obs)
print("import, models and agent from", os.path.dirname(aos.__file__))
PY
"$build_dir/bin/aos_make_benchmark" --config /dev/stdin --out "$work/bench" --threads 2 > /dev/null 2>&1 <<'YAML' || fail "benchmark"
splits:
  train: {rooms: [1, 2], samples: 2, fixed_start: false, max_oracle_length: 60}
  val: {rooms: [21, 25], samples: 2}
  test: {rooms: [26, 30], samples: 3}
YAML
out=$("$work/venv/bin/python" "$source_dir/docs/examples/random_agent.py" "$work/bench" 3) || fail "example"
case "$out" in "R@30 "*" % over 3 test episodes") ;; *) fail "example printed '$out'" ;; esac
echo "pip install . and the example from $work: $out"
