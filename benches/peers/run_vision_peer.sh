#!/usr/bin/env bash
# Builds and runs the rod-measurement peer (benches/peers/rod_measure.cpp: OpenCV + PCL in C++)
# on the frame that `cargo bench --bench vision` measures: the first simulated Kinect frame of
# rod 3 with seed 1, written by the perceive binary.
# usage: bash benches/peers/run_vision_peer.sh PERCEIVE_BINARY OUTDIR
# Writes OUTDIR/rod_measure.json (read by the bench). Needs g++, libopencv-dev, libpcl-dev.
set -euo pipefail
BIN="${1:?the perceive binary}"
OUT="${2:?output directory}"
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$OUT"
peer="$OUT/rod_measure"
if [ ! -x "$peer" ] || [ "$here/rod_measure.cpp" -nt "$peer" ]; then
  echo "building $peer" >&2
  g++ -O3 -std=c++17 -w "$here/rod_measure.cpp" -o "$peer" \
      $(pkg-config --cflags --libs opencv4 pcl_segmentation pcl_features pcl_search pcl_kdtree pcl_sample_consensus pcl_common eigen3)
fi
"$BIN" measure-rod --scenario scenarios/mounoud_bower.toml --rod 3 --frames 1 --seed 1 -o "$OUT/rod_frame" >/dev/null
"$peer" "$OUT/rod_frame/frame_color.png" "$OUT/rod_frame/frame_depth.png" "${PEER_REPEATS:-30}" > "$OUT/rod_measure.json.tmp"
mv "$OUT/rod_measure.json.tmp" "$OUT/rod_measure.json"
cat "$OUT/rod_measure.json"
