#!/usr/bin/env bash
# Builds and runs the native Pinocchio peer on robots/human_arm_7dof.urdf.
# usage: bash benches/peers/run_pinocchio.sh PYTHON_WITH_PIN OUTDIR
# Writes OUTDIR/pinocchio_native.json (read by `cargo bench --bench dynamics`).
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
"$PY" "$here/dump_pinocchio_model.py" "$root/robots/human_arm_7dof.urdf" > "$OUT/human_arm_7dof.model.txt"
"$bin" "$OUT/human_arm_7dof.model.txt" "${PEER_CALLS:-100000}" "${PEER_REPEATS:-7}" > "$OUT/pinocchio_native.json.tmp"
mv "$OUT/pinocchio_native.json.tmp" "$OUT/pinocchio_native.json"
cat "$OUT/pinocchio_native.json"
