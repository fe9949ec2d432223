#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (fuzz/corpus/NAME/) from the project's fixtures.

Each target's folder starts from small good files of its format and the matching files of the
corrupt-input corpus (tests/fixtures/corrupt/); libFuzzer runs (fuzz/README.md) grow them and
`cargo fuzz cmin` keeps the inputs that add coverage. Targets whose harness picks a reader by
the first byte (config, rgbd_png, train_config) get that byte prepended.
Run from the repository root: python3 fuzz/corpus/generate.py
`--check` writes nothing and fails when a seed it would write is missing or differs (`make test`
runs it, so a seed corpus cannot fall behind the fixtures and configurations it copies); inputs the
fuzzers found (`regression_*`) and real parts are kept as committed and not compared.
"""
import pathlib
import struct
import sys
import zlib

root = pathlib.Path(__file__).resolve().parents[2]
corpus = root / "fuzz/corpus"
fixtures = root / "tests/fixtures"
corrupt = fixtures / "corrupt"


check = sys.argv[1:] == ["--check"]
if sys.argv[1:] not in ([], ["--check"]):
    sys.exit("usage: python3 fuzz/corpus/generate.py [--check]")
stale = []


def put(target, name, data):
    folder = corpus / target
    path = folder / name
    data = data if isinstance(data, bytes) else data.encode()
    if check:
        if not path.is_file():
            stale.append(f"{path.relative_to(root)} is missing")
        elif path.read_bytes() != data:
            stale.append(f"{path.relative_to(root)} differs from what generate.py writes")
        return
    folder.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)


def files(folder, pattern):
    return sorted((root / folder).glob(pattern))


# URDF: the project's arms and the bad-input fixtures of the URDF reader.
for p in files("robots", "*.urdf") + files("tests/fixtures/urdf", "*.urdf"):
    put("urdf", p.name, p.read_bytes())
# A continuous joint, which no file above has (the reader's joints without limits).
put("urdf", "human_arm_continuous_wrist.urdf", (root / "robots/human_arm_7dof.urdf").read_bytes()
    .replace(b'<joint name="wrist_deviation" type="revolute">',
             b'<joint name="wrist_deviation" type="continuous">', 1))

# MCAP: one recording of ours (written by `perceive record`, 5 samples), foreign files of the
# MCAP conformance suite, the corrupt ones.
put("mcap", "ours_5_samples.mcap", (corpus / "ours_5_samples.mcap.seed").read_bytes())
for name in ["OneMessage/OneMessage-ch-chx-mx-rch-rsh-st-sum.mcap",
             "TenMessages/TenMessages-ch-chx-mx-rch-rsh-st-sum.mcap",
             "OneMetadata/OneMetadata-mdx-st-sum.mcap", "NoData/NoData.mcap"]:
    p = fixtures / "mcap-conformance/conformance" / name
    if p.exists():
        put("mcap", p.name, p.read_bytes())
for p in files("tests/fixtures/corrupt", "mcap_*"):
    put("mcap", p.name, p.read_bytes())

# Checkpoints (safetensors with the manifest): the committed expert fixture, the corrupt ones.
expert = (fixtures / "checkpoints/expert_small/model.safetensors").read_bytes()
for target in ["checkpoint", "candle_checkpoint"]:
    put(target, "expert_small.safetensors", expert)
    for p in files("tests/fixtures/corrupt", "checkpoint_*"):
        put(target, p.name, p.read_bytes())


# PCD in all three encodings (binary_compressed with LZF literal runs and one back reference).
def pcd_header(n, data):
    return ("VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
            f"WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n").encode()


points = [(0.1 * i, -0.05 * i, 1.0 + 0.01 * i, 0x00FF8040 + i) for i in range(6)]
put("pcd", "six_points_ascii.pcd", pcd_header(6, "ascii")
    + "".join(f"{x} {y} {z} {c}\n" for x, y, z, c in points).encode())
put("pcd", "six_points_binary.pcd", pcd_header(6, "binary")
    + b"".join(struct.pack("<fffI", *p) for p in points))
soa = b"".join(struct.pack("<6f", *[p[k] for p in points]) for k in range(3)) \
    + struct.pack("<6I", *[p[3] for p in points])


def lzf_literals(data):
    out = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i:i + 32]
        out += bytes([len(chunk) - 1]) + chunk
    return bytes(out)


packed = lzf_literals(soa)
put("pcd", "six_points_binary_compressed.pcd", pcd_header(6, "binary_compressed")
    + struct.pack("<II", len(packed), len(soa)) + packed)
# 24 zero bytes: 8 literals, then a back reference copying 16 (length 7 + 7 extra + 2, offset 8).
backref = bytes([7]) + bytes(8) + bytes([0xE0, 16 - 2 - 7, 7])
put("pcd", "two_points_backref.pcd",
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
     "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary_compressed\n").encode()
    + struct.pack("<II", len(backref), 24) + backref)
for p in files("tests/fixtures/corrupt", "pcd_*"):
    put("pcd", p.name, p.read_bytes())


# RGBD PNGs: colour (first byte 0) and 16-bit depth (first byte 1), small and made here.
def png(width, height, colour_type, bit_depth, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    raw = b"".join(b"\0" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


colour = png(4, 3, 2, 8, [b"".join(bytes([40 * x, 60 * y, 200]) for x in range(4)) for y in range(3)])
depth = png(4, 3, 0, 16, [b"".join(struct.pack(">H", 800 + 10 * x + 100 * y) for x in range(4)) for y in range(3)])
put("rgbd_png", "colour_4x3.png", b"\0" + colour)
put("rgbd_png", "depth_4x3_mm.png", b"\1" + depth)
put("rgbd_png", "depth_4x3_kinect.png", b"\2" + depth)
for p in files("tests/fixtures/corrupt", "png_*"):
    put("rgbd_png", p.name, b"\0" + p.read_bytes())
    put("rgbd_png", "depth_" + p.name, b"\1" + p.read_bytes())

# Fixation CSVs (the NUS layout; the first 40 rows of the fixture) and maps (PNG and JPEG).
rows = (fixtures / "saliency-nus-scene/fixations.csv").read_text().splitlines()[:40]
put("fixation_csv", "nus_40_rows.csv", "\n".join(r.replace("001,", "1,", 1) for r in rows) + "\n")
put("fixation_csv", "img_three_rows.csv", "image,x,y\nimg,1,2\na,3.5,4\nimg,-1,1e3\n")
put("fixation_map", "grey_4x3.png", png(4, 3, 0, 8, [bytes([20 * x + 60 * y for x in range(4)]) for y in range(3)]))
put("fixation_map", "colour_4x3.png", colour)
maps = files("tests/fixtures/saliency-mit1003/fixation_maps", "*.jpg")
if maps:
    smallest = min(maps, key=lambda p: p.stat().st_size)
    put("fixation_map", "mit1003_" + smallest.name, smallest.read_bytes())

# Saccade recordings (trial, time, position) and the corrupt ones.
put("saccade_csv", "two_trials.csv", "trial,time_s,position_deg\n"
    + "".join(f"a,{t / 1000:.3f},{min(t, 10) * 1.0}\n" for t in range(15))
    + "".join(f"b,{t / 1000:.3f},{min(2 * t, 20) * 1.0}\n" for t in range(15)))
for p in files("tests/fixtures/corrupt", "saccades_*"):
    put("saccade_csv", p.name, p.read_bytes())

# TOML configurations; the first byte picks the reader (fuzz/harness/src/lib.rs `config`).
for p in files("scenarios", "*.toml"):
    put("config", "scenario_" + p.name, b"\0" + p.read_bytes())
for p in files("robots", "*.toml"):
    # robots/eye_*.toml are infomax eyes (InfomaxParams), the others arms
    if p.name.startswith("eye_"):
        put("config", "infomax_" + p.name, b"\3" + p.read_bytes())
    else:
        put("config", "arm_" + p.name, b"\1" + p.read_bytes())
put("config", "affordance.toml", b"\2" + (root / "scenarios/affordance.toml").read_bytes())
put("config", "infomax_fitted.toml", b"\3" + b"rho = 2\nbeta = 2.14\ngamma = 7.3e-6\nq = 3.8e-5\n"
    b"c_noise = 0.0\nmotor_noise = 0.05\ntarget_noise = 0.0\nsnr = 16.5\n\n[plant]\ntau1 = 0.224\ntau2 = 0.013\n")
put("config", "intrinsics_table_scene.toml",
    b"\4" + (fixtures / "pcl-table-cylinders/table_scene_mug_intrinsics.toml").read_bytes())
put("config", "dataset_nus.toml", b"\5" + (fixtures / "saliency-nus-scene/dataset.toml").read_bytes())
put("config", "segments_main_sequence.toml", b"\6" + b"amplitudes = [5.0, 10.0, 20.0, 30.0, 40.0, 50.0]\n"
    b"segments_ms = [29.1, 40.4, 61.0, 84.3, 108.9, 130.9]\n")
for p in files("tests/fixtures/corrupt", "segments_*"):
    put("config", p.name, b"\6" + p.read_bytes())
for p in files("tests/fixtures/corrupt", "scenario_*"):
    put("config", p.name, b"\0" + p.read_bytes())
for p in files("tests/fixtures/corrupt", "arm_*"):
    put("config", p.name, b"\1" + p.read_bytes())

# Suites and training configurations.
for p in files("eval/suites", "*.toml"):
    put("suite", p.name, p.read_bytes())
for p in files("train/configs", "*.toml"):
    put("train_config", p.name, (b"\1" if p.name == "emi.toml" else b"\0") + p.read_bytes())
expert = (root / "train/configs/expert.toml").read_bytes()
put("train_config", "expert_data_parallel.toml",
    b"\0" + expert.replace(b"threads = 1", b'threads = 1\ndevices = ["flex", "cpu", "cuda:1", "wgpu:0"]', 1))
for p in files("tests/fixtures/corrupt", "trainconfig_*"):
    put("train_config", p.name, b"\0" + p.read_bytes())

# The parts of sharded runs (sensitivity_part, suite_part, tune_part) are not written here: their seeds
# are real parts, `perceive affordance sensitivity --shard 0/1` of a two-level, one-seed sweep,
# `perceive-eval run --shard 0/1 --trials 2` of a one-experiment suite and `perceive tune --kp 3,9
# --ki 3 --kd 0.3 --joint 3 --shard 0/2`, kept as committed.

if stale:
    sys.exit("stale seed corpora (run python3 fuzz/corpus/generate.py, then python3 fuzz/dictionary.py):\n  "
             + "\n  ".join(stale))
