//! Recorded datasets: `perceive record` writes an MCAP that our reader and the official Python
//! `mcap` + `mcap-ros2-support` decode; same seed, same bytes; broken files are clear errors;
//! training windows and the block split do not leak.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use perceive::dataset::messages::JointState;
use perceive::dataset::{topics, DatasetError, DatasetWriter, Recording, Windows};

fn record(dir: &Path, name: &str, seed: &str) -> PathBuf {
    let out = dir.join(name);
    let o = Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "record",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "3",
            "--seconds",
            "10",
            "--seed",
            seed,
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn record_then_read_and_window() {
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path(), "obj3.mcap", "1");
    let rec = Recording::read(&path).unwrap();
    assert_eq!(rec.time_ns.len(), 1000);
    assert_eq!(rec.joint_names.len(), 9);
    assert_eq!(rec.joint_names[4], "elbow_flexion");
    assert_eq!(rec.counts[topics::DESIRED], 1000);
    assert_eq!(rec.counts[topics::PNEUMATICS], 1000);
    assert_eq!(rec.counts[topics::ROBOT_DESCRIPTION], 1);
    // The rod as presented at 8 s, then as the camera measured it over the frames of the hold.
    assert_eq!(rec.objects.len(), 2);
    assert_eq!(rec.objects[0].1.label, "3");
    assert!(!rec.objects[0].1.measured && rec.objects[1].1.measured);
    assert!((rec.objects[1].1.radius_m - 0.025).abs() < 0.002);
    assert!((rec.objects[1].1.length_m - 0.23).abs() < 0.005);
    let frames = rec.counts[topics::CAMERA_COLOR];
    // The 10 s recording ends during the hold: fewer than the 60 frames asked for.
    assert!(
        (5..60).contains(&frames),
        "{frames} frames between the settled grasp and the end"
    );
    assert_eq!(rec.counts[topics::CAMERA_DEPTH], frames);
    assert_eq!(rec.counts[topics::CAMERA_INFO], frames);
    assert_eq!(rec.metadata["session/seed"], "1");
    assert!((rec.duration_secs() - 9.99).abs() < 1e-9);
    let w = Windows::from_recording(&rec, 2, 2).unwrap();
    assert_eq!(w.len(), 996);
    assert_eq!(w.inputs.len(), 996 * 9 * 5);
    // Window 0 is centred on sample 2: joint 0's readings 0..=4, then joint 1's.
    assert_eq!(
        &w.inputs[..5],
        &(0..5).map(|s| rec.position[s][0]).collect::<Vec<_>>()[..]
    );
    assert_eq!(&w.targets[..9], &rec.effort[2][..]);
    let (train, val) = w.block_split(200, 0.2, 7);
    assert!(!train.is_empty() && !val.is_empty());
    // No validation window shares a sample with a training window.
    let samples = |idx: &[usize]| -> std::collections::BTreeSet<usize> {
        idx.iter()
            .flat_map(|&i| w.centers[i] - 2..=w.centers[i] + 2)
            .collect()
    };
    assert!(samples(&train).is_disjoint(&samples(&val)));
    // Streaming from the file and parsing the bytes in memory agree, metadata included.
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(Recording::from_bytes(&path, &bytes).unwrap(), rec);
    // Object features per window are the camera's measurement, for the whole session.
    let f = w.object_features(&rec).unwrap();
    assert_eq!(f.len(), 2 * w.len());
    assert_eq!(f[0], rec.objects[1].1.length_m);
    assert_eq!(f[1], rec.objects[1].1.radius_m);
    // The recorded frames measure as the recording said.
    let mut measured = Vec::new();
    let count = perceive::vision::recorded::for_each_recorded_frame(&path, |_, frame, k| {
        measured.push(perceive::vision::measure_frame(
            &frame,
            &k,
            perceive::vision::ObjectMode::Red,
            &perceive::vision::MeasureSettings::default(),
        )?);
        Ok(())
    })
    .unwrap();
    assert_eq!(count as u64, frames);
    let summary = perceive::vision::RodSummary::of(&measured);
    assert_eq!(summary.found, count);
    // Depth is stored in millimetres, so the re-measurement differs a little.
    assert!((summary.radius_m.unwrap().mean - rec.objects[1].1.radius_m).abs() < 0.001);
}

#[test]
fn same_seed_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let a = std::fs::read(record(dir.path(), "a.mcap", "4")).unwrap();
    let b = std::fs::read(record(dir.path(), "b.mcap", "4")).unwrap();
    assert_eq!(a, b);
    let c = std::fs::read(record(dir.path(), "c.mcap", "5")).unwrap();
    assert_ne!(a, c);
}

/// A byte-flipped lz4 chunk used to abort the process: a corrupt record length inside the
/// chunk made the MCAP reader allocate exabytes. The reader now bounds record lengths.
#[test]
fn broken_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path(), "good.mcap", "2");
    let bytes = std::fs::read(&path).unwrap();
    let read = |name: &str, data: &[u8]| -> String {
        let p = dir.path().join(name);
        std::fs::write(&p, data).unwrap();
        Recording::read(&p).unwrap_err().to_string()
    };
    let e = read("truncated.mcap", &bytes[..bytes.len() / 2]);
    assert!(
        e.contains("truncated.mcap") && e.contains("unfinished or truncated"),
        "{e}"
    );
    let mut flipped = bytes.clone();
    let mid = flipped.len() / 2;
    for b in &mut flipped[mid..mid + 64] {
        *b ^= 0x5a;
    }
    let e = read("flipped.mcap", &flipped);
    assert!(e.contains("flipped.mcap"), "{e}");
    let e = read("garbage.mcap", b"not an mcap file at all");
    assert!(e.contains("garbage.mcap"), "{e}");
    let e = Recording::read(&dir.path().join("absent.mcap"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("absent.mcap"), "{e}");
}

#[test]
fn missing_topic_and_nan_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.mcap");
    let mut w = DatasetWriter::create(&path, BTreeMap::new()).unwrap();
    w.robot_description(0, "<robot name=\"x\"/>").unwrap();
    let nan = JointState {
        stamp_ns: 1,
        name: vec!["a".into()],
        position: vec![f64::NAN],
        velocity: vec![],
        effort: vec![0.0],
    };
    assert!(matches!(
        w.joint_states(topics::JOINT_STATES, &nan),
        Err(DatasetError::NonFinite { .. })
    ));
    w.finish().unwrap();
    let e = Recording::read(&path).unwrap_err().to_string();
    assert!(e.contains("no messages on /joint_states"), "{e}");
}

/// The Python with the official `mcap` clients (`make test` sets `PERCEIVE_PYTHON` and
/// requires it); `None` when a plain `cargo test` runs without them.
fn python_clients() -> Option<String> {
    match std::env::var("PERCEIVE_PYTHON") {
        Ok(p) => Some(p),
        Err(_) => {
            assert!(
                std::env::var("PERCEIVE_REQUIRE_PYTHON").is_err(),
                "PERCEIVE_PYTHON must name a Python with mcap and mcap-ros2-support"
            );
            eprintln!("PERCEIVE_PYTHON not set: `make test` provides the Python clients");
            None
        }
    }
}

/// Runs a Python `script` on `path` and returns its standard output.
fn run_python(python: &str, script: &str, path: &Path) -> String {
    let o = Command::new(python)
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// The official Python packages decode every message we write, with our values.
#[test]
fn python_mcap_ros2_decodes_our_recording() {
    let Some(python) = python_clients() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path(), "py.mcap", "3");
    let rec = Recording::read(&path).unwrap();
    let script = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
counts = {}
last = None
with open(sys.argv[1], "rb") as f:
    for schema, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic == "/joint_states":
            last = msg
        if channel.topic == "/camera/color/image_raw":
            color = msg
        if channel.topic == "/camera/depth/image_raw":
            depth = msg
        if channel.topic == "/camera/camera_info":
            info = msg
print(counts["/joint_states"], counts["/pneumatics"], counts["/desired"], counts["/object"], counts["/tf"], counts["/tf_static"])
print(" ".join(last.name))
print(" ".join(repr(v) for v in last.position))
print(" ".join(repr(v) for v in last.effort))
print(counts["/camera/color/image_raw"], counts["/camera/depth/image_raw"], counts["/camera/camera_info"])
print(color.width, color.height, color.encoding, color.step, len(color.data), depth.encoding, depth.step, len(depth.data))
print(" ".join(repr(v) for v in info.k), info.distortion_model, len(info.d))
print(color.header.stamp.sec * 1000000000 + color.header.stamp.nanosec, sum(bytes(color.data)), sum(bytes(depth.data)))
"#;
    let text = run_python(&python, script, &path);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "1000 1000 1000 2 500 2");
    let frames = rec.counts[topics::CAMERA_COLOR];
    assert_eq!(lines[4], format!("{frames} {frames} {frames}"));
    assert_eq!(lines[5], "640 480 rgb8 1920 921600 16UC1 1280 614400");
    assert_eq!(
        lines[6],
        "525.0 0.0 319.5 0.0 525.0 239.5 0.0 0.0 1.0 plumb_bob 5"
    );
    // The last frame's pixels, summed, as our reader decodes them.
    let mut last = None;
    perceive::vision::recorded::for_each_recorded_frame(&path, |t, frame, _| {
        last = Some((t, frame));
        Ok(())
    })
    .unwrap();
    let (t, frame) = last.unwrap();
    let color_sum: u64 = frame.color.rgb.iter().map(|&b| u64::from(b)).sum();
    let depth_sum: u64 = frame
        .depth
        .to_u16(1000.0)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .map(u64::from)
        .sum();
    assert_eq!(lines[7], format!("{t} {color_sum} {depth_sum}"));
    assert_eq!(lines[1], rec.joint_names.join(" "));
    let parse = |l: &str| -> Vec<f64> { l.split(' ').map(|v| v.parse().unwrap()).collect() };
    assert_eq!(parse(lines[2]), *rec.position.last().unwrap());
    assert_eq!(parse(lines[3]), *rec.effort.last().unwrap());
}

/// A ROS 2 bag written by the official Python packages is read and windowed by our reader.
#[test]
fn python_written_ros2_bag_reads_and_windows() {
    let Some(python) = python_clients() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("python_bag.mcap");
    let script = r#"
import math, sys
from mcap_ros2.writer import Writer
MSGDEF = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
with open(sys.argv[1], "wb") as f:
    w = Writer(f)
    schema = w.register_msgdef("sensor_msgs/msg/JointState", MSGDEF)
    for i in range(300):
        t = i * 10_000_000
        w.write_message(topic="/joint_states", schema=schema, log_time=t, publish_time=t, message={
            "header": {"stamp": {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}, "frame_id": "base"},
            "name": ["shoulder", "elbow"],
            "position": [math.sin(i * 0.01), math.cos(i * 0.01)],
            "velocity": [0.1 * i, -0.1 * i],
            "effort": [float(i), float(-i)],
        })
    w.finish()
"#;
    let o = Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = Recording::read(&path).unwrap();
    assert_eq!(rec.joint_names, vec!["shoulder", "elbow"]);
    assert_eq!(rec.time_ns.len(), 300);
    assert_eq!(rec.position[100], vec![1.0f64.sin(), 1.0f64.cos()]);
    assert_eq!(rec.effort[7], vec![7.0, -7.0]);
    let w = Windows::from_recording(&rec, 2, 2).unwrap();
    assert_eq!(w.len(), 296);
    assert_eq!(w.targets[..2], [2.0, -2.0]);
}

#[test]
fn time_order_joint_names_and_schemas_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let js = |t: u64, names: &[&str]| JointState {
        stamp_ns: t,
        name: names.iter().map(|s| s.to_string()).collect(),
        position: vec![1.0; names.len()],
        velocity: vec![],
        effort: vec![0.0; names.len()],
    };
    let write = |name: &str, msgs: &[JointState]| {
        let path = dir.path().join(name);
        let mut w = DatasetWriter::create(&path, BTreeMap::new()).unwrap();
        for m in msgs {
            w.joint_states(topics::JOINT_STATES, m).unwrap();
        }
        w.finish().unwrap();
        Recording::read(&path).unwrap_err().to_string()
    };
    let e = write(
        "backwards.mcap",
        &[js(20, &["a", "b"]), js(10, &["a", "b"])],
    );
    assert!(
        e.contains("backwards.mcap") && e.contains("timestamps must increase"),
        "{e}"
    );
    let e = write("renamed.mcap", &[js(10, &["a", "b"]), js(20, &["a", "c"])]);
    assert!(
        e.contains("renamed.mcap") && e.contains("joint names"),
        "{e}"
    );

    // /joint_states carrying another schema.
    let path = dir.path().join("schema.mcap");
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::Writer::new(f).unwrap();
        let s = w
            .add_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
            .unwrap();
        let ch = w
            .add_channel(s, "/joint_states", "cdr", &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 1,
                log_time: 1,
                publish_time: 1,
            },
            &perceive::dataset::messages::encode_string("hello"),
        )
        .unwrap();
        w.finish().unwrap();
    }
    let e = Recording::read(&path).unwrap_err().to_string();
    assert!(
        e.contains("schema.mcap") && e.contains("std_msgs/msg/String") && e.contains("JointState"),
        "{e}"
    );
}

/// With `skip_bad_samples`, a NaN reading, a repeated timestamp and renamed joints each cost
/// one message (counted by reason) and the windows around the gap; without it, an error.
#[test]
fn bad_samples_are_skipped_and_counted_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("glitches.mcap");
    let names = |n: &[&str]| -> Vec<String> { n.iter().map(|s| s.to_string()).collect() };
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::Writer::new(f).unwrap();
        let schema = perceive::dataset::messages::joint_state_schema();
        let s = w
            .add_schema("sensor_msgs/msg/JointState", "ros2msg", schema.as_bytes())
            .unwrap();
        let ch = w
            .add_channel(s, "/joint_states", "cdr", &BTreeMap::new())
            .unwrap();
        for i in 0..100u64 {
            let mut t = i * 10_000_000;
            let mut msg = JointState {
                stamp_ns: t,
                name: names(&["a", "b"]),
                position: vec![1.0 + i as f64 * 1e-3, 2.0],
                velocity: vec![],
                effort: vec![0.1, 0.2],
            };
            match i {
                40 => msg.position[1] = f64::NAN,
                60 => t = 59 * 10_000_000,
                70 => msg.name = names(&["a", "c"]),
                _ => {}
            }
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: i as u32,
                    log_time: t,
                    publish_time: t,
                },
                &msg.encode(),
            )
            .unwrap();
        }
        w.finish().unwrap();
    }
    let e = Recording::read(&path).unwrap_err().to_string();
    assert!(e.contains("glitches.mcap") && e.contains("NaN"), "{e}");
    let rec = Recording::read_with(
        &path,
        perceive::dataset::ReadOptions {
            skip_bad_samples: true,
        },
    )
    .unwrap();
    assert_eq!(rec.time_ns.len(), 97);
    assert_eq!(rec.skipped.values().sum::<u64>(), 3);
    assert_eq!(rec.skipped["a non-finite value"], 1);
    assert_eq!(rec.skipped["timestamp does not follow the previous one"], 1);
    assert_eq!(
        rec.skipped["joint names differ from the first message's"],
        1
    );
    let w = Windows::from_recording(&rec, 2, 2).unwrap();
    // 93 windows of 5 samples in 97, less 4 around each of the 3 gaps.
    assert_eq!(w.len(), 81);
    for &c in &w.centers {
        for s in c - 2..c + 2 {
            assert_eq!(
                rec.time_ns[s + 1] - rec.time_ns[s],
                10_000_000,
                "window at {c}"
            );
        }
    }
}

/// `/tf` and `/tf_static` decode with the official Python packages, and composing them from the
/// root gives every link where our forward kinematics puts it.
#[test]
fn python_tf_frames_match_our_forward_kinematics() {
    use perceive::dataset::messages::TfMessage;
    use perceive::dataset::transforms::RobotFrames;
    let Some(python) = python_clients() else {
        return;
    };
    let urdf_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/pneumatic_arm.urdf");
    let urdf = std::fs::read_to_string(&urdf_path).unwrap();
    let model = perceive::dynamics::urdf::load_urdf_str(&urdf).unwrap();
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let angles: Vec<f64> = (0..names.len())
        .map(|k| 0.3 * (k as f64 + 1.0) - 0.7)
        .collect();
    let mut frames = RobotFrames::new(&urdf, &names).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tf.mcap");
    let mut writer = DatasetWriter::create(&path, BTreeMap::new()).unwrap();
    writer.robot_description(0, &urdf).unwrap();
    writer
        .transforms(
            topics::TF_STATIC,
            &TfMessage {
                stamp_ns: 0,
                transforms: frames.fixed(),
            },
        )
        .unwrap();
    writer
        .transforms(
            topics::TF,
            &TfMessage {
                stamp_ns: 10_000_000,
                transforms: frames.moving(&angles).unwrap(),
            },
        )
        .unwrap();
    writer.finish().unwrap();
    let script = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
parent = {}
with open(sys.argv[1], "rb") as f:
    for schema, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        if channel.topic in ("/tf", "/tf_static"):
            assert schema.name == "tf2_msgs/msg/TFMessage", schema.name
            for t in msg.transforms:
                r, v = t.transform.rotation, t.transform.translation
                parent[t.child_frame_id] = (t.header.frame_id, (v.x, v.y, v.z), (r.w, r.x, r.y, r.z))
def mul(a, b):
    aw, ax, ay, az = a; bw, bx, by, bz = b
    return (aw*bw - ax*bx - ay*by - az*bz, aw*bx + ax*bw + ay*bz - az*by,
            aw*by - ax*bz + ay*bw + az*bx, aw*bz + ax*by - ay*bx + az*bw)
def rotate(q, v):
    w, x, y, z = mul(mul(q, (0.0,) + tuple(v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)
def world(name):
    if name not in parent:
        return (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
    p, t, q = parent[name]
    pp, pq = world(p)
    r = rotate(pq, t)
    return (pp[0] + r[0], pp[1] + r[1], pp[2] + r[2]), mul(pq, q)
for name in sorted(parent):
    p, q = world(name)
    print(name, " ".join(repr(v) for v in p + q))
"#;
    let text = run_python(&python, script, &path);
    let links = model.frames.len() - 1;
    assert_eq!(
        text.lines().count(),
        links,
        "one frame per non-root link:\n{text}"
    );
    for line in text.lines() {
        let mut parts = line.split(' ');
        let name = parts.next().unwrap();
        let v: Vec<f64> = parts.map(|x| x.parse().unwrap()).collect();
        let ours = frames.world_placement(name).unwrap();
        let position = ours.translation;
        for k in 0..3 {
            assert!(
                (v[k] - position[k]).abs() < 1e-12,
                "{name}: {v:?} vs {position:?}"
            );
        }
        // the rotation: R(q) applied to the x axis equals our rotation's first column, etc.
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            v[3], v[4], v[5], v[6],
        ));
        let diff = q.to_rotation_matrix().matrix() - ours.rotation;
        assert!(
            diff.abs().max() < 1e-12,
            "{name}: rotation differs by {diff}"
        );
    }
}

/// Streaming a recording in short segments gives each window of the whole recording exactly
/// once, with the same readings, in both input forms.
#[test]
fn segments_stream_the_whole_recordings_windows() {
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path(), "obj3.mcap", "2");
    let whole = Recording::read(&path).unwrap();
    let period = perceive::dataset::windows::sample_period(&whole).unwrap();
    for form in [
        perceive::checkpoint::InputForm::Potentiometer,
        perceive::checkpoint::InputForm::PositionVelocityAcceleration,
    ] {
        let expected = Windows::from_recording_as(&whole, form, 2, 2).unwrap();
        let (before, after) = Windows::span(form, 2, 2);
        let segment = 97;
        let (mut centers, mut inputs, mut targets) = (Vec::new(), Vec::new(), Vec::new());
        let mut segments = 0;
        let (samples, last) = Recording::stream_segments::<DatasetError>(
            &path,
            Default::default(),
            segment,
            before + after,
            |seg, first| {
                segments += 1;
                assert!(seg.time_ns.len() <= segment + before + after);
                // Memory follows the segment: /desired is not kept from earlier segments.
                assert!(
                    seg.desired.len() <= seg.time_ns.len() + 1,
                    "{}",
                    seg.desired.len()
                );
                assert!(seg
                    .desired
                    .first()
                    .is_none_or(|(t, _)| *t >= seg.time_ns[0]));
                assert_eq!(seg.time_ns[0], whole.time_ns[first]);
                let w = Windows::from_recording_as_with_period(seg, form, 2, 2, period)?;
                let len = w.input_len();
                for (i, &c) in w.centers.iter().enumerate() {
                    if c - before < segment {
                        centers.push(first + c);
                        inputs.extend_from_slice(&w.inputs[i * len..(i + 1) * len]);
                        targets.extend_from_slice(&w.targets[i * 9..(i + 1) * 9]);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(samples, 1000);
        assert_eq!(segments, 1000usize.div_ceil(segment));
        assert_eq!(last.joint_names, whole.joint_names);
        assert_eq!(last.objects, whole.objects);
        assert_eq!(centers, expected.centers, "{form:?}");
        assert!(inputs == expected.inputs, "{form:?}: inputs differ");
        assert!(targets == expected.targets, "{form:?}: targets differ");
    }
    // A cut file fails as the whole read does, naming it.
    let cut = dir.path().join("cut.mcap");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e =
        Recording::stream_segments::<DatasetError>(&cut, Default::default(), 97, 4, |_, _| Ok(()))
            .unwrap_err()
            .to_string();
    assert!(e.contains("cut.mcap") && e.contains("truncated"), "{e}");
}
