#!/usr/bin/env bash
# Builds and runs the peers: native Pinocchio on the URDFs that `cargo bench --bench dynamics`
# times: robots/human_arm_7dof.urdf and benches/fixtures/pinocchio_peer_arm.urdf.
# usage: bash benches/peers/run_peers.sh PYTHON_WITH_PIN OUTDIR
# Writes OUTDIR/pinocchio_<model>.json (read by the bench).
# Needs g++ and Eigen headers (Debian libeigen3-dev; `make bench` installs it).
set -euo pipefail
PY="${1:?python of a venv with pin installed}"
OUT="${2:?output directory}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
mkdir -p "$OUT"
PREFIX="$("$PY" -m cmeel cmake 2>/dev/null | tail -1)"
EIGEN="$(pkg-config --cflags eigen3)"
DEFS="-DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
bin="$OUT/pinocchio_urdf_bench"
if [ ! -x "$bin" ] || [ "$here/pinocchio_urdf_bench.cpp" -nt "$bin" ]; then
  echo "building $bin (about 2 minutes)" >&2
  g++ -std=c++17 -Wno-stringop-overread -O3 -march=native -DNDEBUG $DEFS -I"$PREFIX/include" $EIGEN \
      "$here/pinocchio_urdf_bench.cpp" -o "$bin" \
      -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib"
fi
for urdf in robots/human_arm_7dof.urdf benches/fixtures/pinocchio_peer_arm.urdf; do
  name="$(basename "$urdf" .urdf)"
  "$PY" "$here/dump_pinocchio_model.py" "$root/$urdf" > "$OUT/$name.model.txt"
  "$bin" "$OUT/$name.model.txt" "${PEER_CALLS:-100000}" "${PEER_REPEATS:-7}" > "$OUT/pinocchio_$name.json.tmp"
  mv "$OUT/pinocchio_$name.json.tmp" "$OUT/pinocchio_$name.json"
  cat "$OUT/pinocchio_$name.json"
done
# MuJoCo steps the shared peer's arm (the twin of benches/fixtures/pinocchio_peer_arm.urdf).
"$PY" "$here/mujoco_step.py" > "$OUT/mujoco_step.json.tmp"
mv "$OUT/mujoco_step.json.tmp" "$OUT/mujoco_step.json"
cat "$OUT/mujoco_step.json"
# The same arm under MuJoCo's RK4, beside the affordance simulations' RK4 step (benches/affordance.rs).
"$PY" "$here/mujoco_step.py" --integrator RK4 > "$OUT/mujoco_step_rk4.json.tmp"
mv "$OUT/mujoco_step_rk4.json.tmp" "$OUT/mujoco_step_rk4.json"
cat "$OUT/mujoco_step_rk4.json"
