//! The simulated pneumatic arm under the baseline PID: it reaches and holds the horizontal
//! pose, heavier rods make the elbow drop more, a step response settles, runs are
//! bit-identical per seed, and bad configurations or a diverging run are clear errors.

use std::path::Path;

use perceive::experiment::{run_scenario, Scenario};
use perceive::robot::{Command, Robot};
use perceive::sim::{rod, ArmConfig, PneumaticArm, SimError};

use super::common::repo_path;

fn arm_config() -> ArmConfig {
    ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).unwrap()
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&repo_path(&format!("scenarios/{name}.toml"))).unwrap()
}

fn joint(arm: &PneumaticArm, name: &str) -> usize {
    arm.joint_names().iter().position(|n| n == name).unwrap()
}

#[test]
fn pid_raises_the_arm_to_horizontal_and_holds_it() {
    let mut arm = PneumaticArm::new(arm_config(), 1).unwrap();
    let s = scenario("mounoud_bower");
    let trace = run_scenario(&mut arm, &s, None, 1, |_| {}).unwrap();
    let shoulder = joint(&arm, "shoulder_flexion");
    let elbow = joint(&arm, "elbow_flexion");
    // Between 6 and 8 s (after the 4 s rise, before the grasp) the arm holds the pose.
    for (i, &t) in trace.time_secs.iter().enumerate() {
        if (6.0..8.0).contains(&t) {
            let angle = trace.angles_rad[i][shoulder];
            assert!(
                (angle + std::f64::consts::FRAC_PI_2).abs() < 0.08,
                "t {t}: shoulder {angle}"
            );
            let q = trace.q_volts[i][elbow];
            assert!((q - 1.4).abs() < 0.08, "t {t}: elbow reading {q} V");
        }
    }
    // No object presented, so none is held.
    assert!(trace.grasp_time_secs.is_none());
}

#[test]
fn heavier_rod_makes_the_elbow_drop_more_under_pid() {
    let drop = |label: &str| {
        let mut arm = PneumaticArm::new(arm_config(), 2).unwrap();
        let trace =
            run_scenario(&mut arm, &scenario("mounoud_bower"), rod(label), 2, |_| {}).unwrap();
        let t = trace.grasp_time_secs.expect("the hand closes on the rod");
        assert!((8.5..9.5).contains(&t), "grasp at {t} s");
        trace
            .drop_after_grasp(joint(&arm, "elbow_flexion"), 0.5)
            .unwrap()
    };
    let (light, heavy) = (drop("1"), drop("3"));
    assert!(
        heavy > light + 0.05,
        "rod 3 drop {heavy} V vs rod 1 {light} V"
    );
}

#[test]
fn elbow_step_response_settles() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("step.toml");
    std::fs::write(
        &path,
        r#"
name = "elbow-step"
duration_secs = 4.0
[motion]
kind = "keyframes"
[[motion.keyframe]]
time_secs = 0.5
volts = { elbow_flexion = 1.3 }
[[motion.keyframe]]
time_secs = 0.51
volts = { elbow_flexion = 2.3 }
"#,
    )
    .unwrap();
    let s = Scenario::load(&path).unwrap();
    let mut arm = PneumaticArm::new(arm_config(), 3).unwrap();
    let trace = run_scenario(&mut arm, &s, None, 3, |_| {}).unwrap();
    let elbow = joint(&arm, "elbow_flexion");
    let q: Vec<(f64, f64)> = trace
        .time_secs
        .iter()
        .zip(&trace.q_volts)
        .map(|(&t, row)| (t, row[elbow]))
        .collect();
    let rise = q
        .iter()
        .find(|(t, v)| *t > 0.5 && *v > 1.3 + 0.9 * 1.0)
        .map(|(t, _)| t - 0.5);
    let rise = rise.expect("reaches 90 % of the step");
    assert!(rise < 1.0, "rise time {rise} s");
    let peak = q.iter().map(|(_, v)| *v).fold(f64::MIN, f64::max);
    assert!(peak < 2.3 + 0.3, "overshoot to {peak} V");
    let settled: Vec<f64> = q
        .iter()
        .filter(|(t, _)| *t > 3.0)
        .map(|(_, v)| *v)
        .collect();
    let mean = settled.iter().sum::<f64>() / settled.len() as f64;
    assert!((mean - 2.3).abs() < 0.05, "settles at {mean} V");
}

#[test]
fn same_seed_same_trajectory_other_seed_differs() {
    let run = |seed| {
        let mut arm = PneumaticArm::new(arm_config(), seed).unwrap();
        run_scenario(&mut arm, &scenario("mounoud_bower"), rod("2"), seed, |_| {}).unwrap()
    };
    let a = run(7);
    let b = run(7);
    assert_eq!(a, b);
    let bits = |t: &perceive::experiment::Trace| -> Vec<u64> {
        t.angles_rad.iter().flatten().map(|v| v.to_bits()).collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(a.q_volts, run(8).q_volts);
}

/// Writes `robots/pneumatic_arm.toml`, changed by `edit`, to `dir/arm.toml` with its URDF
/// path made absolute; returns the path.
fn edited_arm_config(dir: &Path, edit: impl Fn(&str) -> String) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo_path("robots/pneumatic_arm.toml")).unwrap();
    let path = dir.join("arm.toml");
    let edited = edit(&text).replace(
        "urdf = \"pneumatic_arm.urdf\"",
        &format!(
            "urdf = {:?}",
            repo_path("robots/pneumatic_arm.urdf").display().to_string()
        ),
    );
    std::fs::write(&path, edited).unwrap();
    path
}

fn config_error(edit: impl Fn(&str) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = edited_arm_config(dir.path(), edit);
    match ArmConfig::load(&path).and_then(|c| PneumaticArm::new(c, 0)) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn invalid_configurations_are_clear_errors() {
    let e = config_error(|t| t.replacen("bore_m = 0.025", "bore_m = -0.025", 1));
    assert!(
        e.contains("torso_pitch") && e.contains("bore_m = -0.025"),
        "{e}"
    );
    let e = config_error(|t| t.replace("supply_pa = 701325.0", "supply_pa = 90000.0"));
    assert!(e.contains("supply_pa") && e.contains("atmospheric"), "{e}");
    let e = config_error(|t| t.replace("physics_hz = 1000.0", "physics_hz = 100.0"));
    assert!(e.contains("physics_hz") && e.contains("stable"), "{e}");
    let e = config_error(|t| t.replace("control_hz = 100.0", "control_hz = 300.0"));
    assert!(e.contains("whole multiple"), "{e}");
    let e = config_error(|t| t.replace("pot_gain = 0.95", "pot_gain = -0.95"));
    assert!(e.contains("pot_gain") && e.contains("moment arm"), "{e}");
    let e = config_error(|t| t.replace("seal_friction = true", "seal_friction = true\nbogus = 1"));
    assert!(e.contains("arm.toml") && e.contains("bogus"), "{e}");
    let e = config_error(|t| {
        let i = t.find("[[joint]]\nname = \"hand_close\"").unwrap();
        t[..i].to_string()
    });
    assert!(
        e.contains("hand_close") && e.contains("no [[joint]] entry"),
        "{e}"
    );
}

#[test]
fn bad_valve_commands_are_refused() {
    let mut arm = PneumaticArm::new(arm_config(), 0).unwrap();
    let n = arm.joint_names().len();
    assert!(matches!(
        arm.write(&Command::Valves {
            ext_volts: vec![5.0; n - 1],
            flex_volts: vec![5.0; n],
        }),
        Err(SimError::Command { .. })
    ));
    let mut bad = vec![5.0; n];
    bad[2] = f64::NAN;
    let e = arm
        .write(&Command::Valves {
            ext_volts: bad,
            flex_volts: vec![5.0; n],
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("shoulder_abduction") && e.contains("NaN"), "{e}");
}

#[test]
fn a_blow_up_stops_the_run_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let arm = edited_arm_config(dir.path(), |t| {
        t.replace(
            "max_joint_speed_rad_s = 40.0",
            "max_joint_speed_rad_s = 0.05",
        )
    });
    let out = dir.path().join("report");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "sim",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "3",
            "--arm",
        ])
        .arg(&arm)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!status.status.success());
    let err = String::from_utf8_lossy(&status.stderr);
    assert!(
        err.contains("blew up") && err.contains("rate beyond"),
        "{err}"
    );
    assert!(!Path::new(&out).exists(), "no report after a blow-up");
}

#[test]
fn sim_command_writes_a_deterministic_report() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sub: &str| {
        let out = dir.path().join(sub);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_perceive"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "sim",
                "--scenario",
                "scenarios/mounoud_bower.toml",
                "--object",
                "decoy",
                "--seed",
                "4",
                "--trials",
                "3",
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert!(summary.contains("3 trials (run in parallel)"), "{summary}");
        (
            std::fs::read(out.join("trace.csv")).unwrap(),
            std::fs::read(out.join("elbow.svg")).unwrap(),
            summary,
            std::fs::read(out.join("results.json")).unwrap(),
        )
    };
    assert_eq!(run("a"), run("b"));
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "sim",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "7",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--object \"7\""));
}

#[test]
fn the_38_joint_preset_builds_and_holds_still() {
    let config = ArmConfig::load(&repo_path("robots/pneumatic_humanoid_38.toml")).unwrap();
    let mut arm = PneumaticArm::new(config, 0).unwrap();
    assert_eq!(arm.joint_names().len(), 38, "the seed's 38 potentiometers");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hold.toml");
    std::fs::write(
        &path,
        "name = \"hold\"\nduration_secs = 2.0\n[motion]\nkind = \"keyframes\"\n[[motion.keyframe]]\ntime_secs = 0.0\n",
    )
    .unwrap();
    let trace = run_scenario(&mut arm, &Scenario::load(&path).unwrap(), None, 0, |_| {}).unwrap();
    assert_eq!(trace.q_volts[0].len(), 38);
    let rms = trace.rms_error(1.0);
    assert!(rms.iter().all(|e| *e < 0.5), "holding errors {rms:?}");
}

#[test]
fn opening_the_hand_releases_the_rod() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("release.toml");
    std::fs::write(
        &path,
        r#"
name = "grasp-and-release"
duration_secs = 5.0
present_object_at_secs = 0.5
[motion]
kind = "keyframes"
[[motion.keyframe]]
time_secs = 1.0
angles_rad = { hand_close = 0.1 }
[[motion.keyframe]]
time_secs = 1.6
angles_rad = { hand_close = 1.35 }
[[motion.keyframe]]
time_secs = 3.0
angles_rad = { hand_close = 1.35 }
[[motion.keyframe]]
time_secs = 3.6
angles_rad = { hand_close = 0.1 }
"#,
    )
    .unwrap();
    let mut arm = PneumaticArm::new(arm_config(), 5).unwrap();
    let trace = run_scenario(
        &mut arm,
        &Scenario::load(&path).unwrap(),
        rod("4"),
        5,
        |_| {},
    )
    .unwrap();
    let held_at = |t: f64| {
        let i = trace.time_secs.iter().position(|&x| x >= t).unwrap();
        trace.holding[i]
    };
    assert!(!held_at(1.0), "not held before the hand closes");
    assert!(held_at(2.8), "held while closed");
    assert!(!held_at(4.9), "released once the hand opens");
    assert!(arm.held().is_none());
}

#[test]
fn unmodelled_effects_are_switchable_and_matter() {
    let run = |switch: &dyn Fn(&mut ArmConfig)| {
        let mut config = arm_config();
        switch(&mut config);
        let mut arm = PneumaticArm::new(config, 9).unwrap();
        run_scenario(&mut arm, &scenario("elbow_step"), None, 9, |_| {}).unwrap()
    };
    let all = run(&|_| {});
    let angles = |t: &perceive::experiment::Trace| t.angles_rad.clone();
    for (name, switch) in [
        (
            "seal friction",
            &(|c: &mut ArmConfig| c.effects.seal_friction = false) as &dyn Fn(&mut ArmConfig),
        ),
        ("hoses", &|c: &mut ArmConfig| c.effects.hoses = false),
        ("calibration offsets", &|c: &mut ArmConfig| {
            c.effects.calibration_offsets = false
        }),
    ] {
        let off = run(switch);
        assert_ne!(
            angles(&all),
            angles(&off),
            "switching off {name} changed nothing"
        );
    }
}

#[test]
fn malformed_scenarios_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("not_toml", "this is = = not toml", "not_toml.toml"),
        (
            "times",
            "name = \"x\"\nduration_secs = 3.0\n[motion]\nkind = \"keyframes\"\n[[motion.keyframe]]\ntime_secs = 2.0\n[[motion.keyframe]]\ntime_secs = 1.0\n",
            "keyframe times must increase",
        ),
        (
            "nan",
            "name = \"x\"\nduration_secs = 3.0\n[motion]\nkind = \"keyframes\"\n[[motion.keyframe]]\ntime_secs = 1.0\nangles_rad = { elbow_flexion = nan }\n",
            "not finite",
        ),
        (
            "duration",
            "name = \"x\"\nduration_secs = -1.0\n[motion]\nkind = \"free\"\n",
            "duration_secs -1",
        ),
        (
            "kind",
            "name = \"x\"\nduration_secs = 1.0\n[motion]\nkind = \"teleport\"\n",
            "teleport",
        ),
        (
            "fraction",
            "name = \"x\"\nduration_secs = 1.0\n[motion]\nkind = \"free\"\nrange_fraction = 3.0\n",
            "range_fraction 3",
        ),
    ];
    for (name, text, fragment) in cases {
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let e = Scenario::load(&path).unwrap_err().to_string();
        assert!(e.contains(fragment), "{name}: {e}");
        assert!(
            e.contains(&format!("{name}.toml")),
            "{name}: the error names the file: {e}"
        );
    }
    // A joint the arm does not have is refused when the run starts.
    let path = dir.path().join("unknown_joint.toml");
    std::fs::write(
        &path,
        "name = \"x\"\nduration_secs = 1.0\n[motion]\nkind = \"keyframes\"\n[[motion.keyframe]]\ntime_secs = 0.5\nangles_rad = { tail_wag = 0.3 }\n",
    )
    .unwrap();
    let mut arm = PneumaticArm::new(arm_config(), 0).unwrap();
    let e = run_scenario(&mut arm, &Scenario::load(&path).unwrap(), None, 0, |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("tail_wag"), "{e}");
}

/// A feed-forward that fails, returns NaN or the wrong length runs PID alone that period and
/// is counted; the trace is then PID's, bit for bit.
struct Faulty {
    calls: usize,
}

impl perceive::control::InverseModel for Faulty {
    fn window(&self) -> (usize, usize) {
        (2, 2)
    }

    fn pressure_differences(
        &mut self,
        request: &perceive::control::ModelRequest,
    ) -> Result<Option<Vec<f64>>, perceive::robot::InverseModelError> {
        self.calls += 1;
        assert_eq!(request.desired_window_volts.len(), 9 * 5);
        match self.calls % 3 {
            0 => Err(perceive::robot::InverseModelError::Input(
                "model failed".into(),
            )),
            1 => Ok(Some(vec![f64::NAN; 9])),
            _ => Ok(Some(vec![0.0; 3])),
        }
    }
}

/// Feed-forward of a constant lift at the elbow once the hand's potentiometer says it has
/// closed.
struct ElbowLift {
    elbow: usize,
    cue: perceive::robot::GraspCue,
}

impl perceive::control::InverseModel for ElbowLift {
    fn window(&self) -> (usize, usize) {
        (0, 0)
    }

    fn pressure_differences(
        &mut self,
        request: &perceive::control::ModelRequest,
    ) -> Result<Option<Vec<f64>>, perceive::robot::InverseModelError> {
        let mut ff = vec![0.0; 9];
        if self.cue.update_with(request) {
            ff[self.elbow] = 1.5;
        }
        Ok(Some(ff))
    }
}

#[test]
fn feed_forward_failures_fall_back_to_pid_and_are_counted() {
    use perceive::control::PidOnly;
    use perceive::experiment::scenario::run_scenario_with;
    let s = scenario("mounoud_bower");
    let run = |ff: &mut dyn perceive::control::InverseModel| {
        let mut arm = PneumaticArm::new(arm_config(), 3).unwrap();
        run_scenario_with(
            &mut arm,
            &s,
            rod("3"),
            3,
            ff,
            |_| {},
            |_| Ok::<(), SimError>(()),
        )
        .unwrap()
    };
    let pid = run(&mut PidOnly);
    let faulty = run(&mut Faulty { calls: 0 });
    assert_eq!(pid.feed_forward_fallbacks, 0);
    assert_eq!(faulty.feed_forward_fallbacks, faulty.time_secs.len());
    assert_eq!(faulty.q_volts, pid.q_volts);
    // A lift at the elbow once the rod is held: a smaller drop than PID's.
    let arm = PneumaticArm::new(arm_config(), 3).unwrap();
    let elbow = joint(&arm, "elbow_flexion");
    let cue = arm.grasp_cue(perceive::robot::GraspSignal::HandPotentiometer, 0.8);
    let lifted = run(&mut ElbowLift { elbow, cue });
    let delta =
        |t: &perceive::experiment::scenario::Trace| t.delta_after_grasp(elbow, 0.5).unwrap();
    assert!(
        (delta(&lifted) - 1.4).abs() < (delta(&pid) - 1.4).abs(),
        "δ lifted {} vs PID {}",
        delta(&lifted),
        delta(&pid)
    );
    // δ is a reading (V), near the 1.4 V target; ρ of a run against itself has no delay.
    assert!((0.8..1.6).contains(&delta(&pid)));
    let (rho, s) = pid.tracking_error(300, 0.01, 20).unwrap();
    assert!(rho > 0.0 && rho.is_finite() && s <= 20);
}

/// An inverse model that keeps every window it is shown and feeds nothing forward.
struct WindowRecorder {
    window: (usize, usize),
    seen: Vec<(f64, Vec<f64>)>,
}

impl perceive::robot::InverseModel for WindowRecorder {
    fn window(&self) -> (usize, usize) {
        self.window
    }

    fn pressure_differences(
        &mut self,
        request: &perceive::robot::ModelRequest,
    ) -> Result<Option<Vec<f64>>, perceive::robot::InverseModelError> {
        self.seen
            .push((request.time_secs, request.desired_window_volts.to_vec()));
        Ok(None)
    }
}

#[test]
fn a_model_sees_in_control_the_window_it_was_trained_on() {
    use perceive::control::ControlLoop;
    use perceive::dataset::{Recording, Windows};
    let mut arm = PneumaticArm::new(arm_config(), 3).unwrap();
    let joints = arm.joint_names().len();
    let period = arm.control_period_secs();
    // A trace of desired readings on the control grid, distinct in every joint and sample.
    let samples: Vec<Vec<f64>> = (0..60)
        .map(|i| {
            (0..joints)
                .map(|j| 2.5 + 0.01 * (i as f64 * 0.37 + j as f64).sin() + j as f64 * 1e-3)
                .collect()
        })
        .collect();
    let desired = |t: f64| samples[((t / period).round() as usize).min(samples.len() - 1)].clone();
    let (before, after) = (2, 2);
    let mut model = WindowRecorder {
        window: (before, after),
        seen: Vec::new(),
    };
    let mut control = ControlLoop::new(arm.pid_gains().to_vec(), period, &mut model);
    for _ in 0..samples.len() - after {
        let t = arm.time();
        control.step(&mut arm, t, &desired).unwrap();
        arm.advance().unwrap();
    }
    drop(control);
    // The same trace as a recording, windowed as training windows it.
    let recording = Recording {
        joint_names: arm.joint_names().to_vec(),
        time_ns: (0..samples.len() as u64).map(|i| i * 10_000_000).collect(),
        position: samples.clone(),
        effort: vec![vec![0.0; joints]; samples.len()],
        velocity: vec![Vec::new(); samples.len()],
        ..Recording::default()
    };
    let training = Windows::from_recording(&recording, before, after).unwrap();
    let width = training.input_len();
    let mut compared = 0;
    for (k, &centre) in training.centers.iter().enumerate() {
        let Some((_, seen)) = model.seen.get(centre) else {
            continue;
        };
        let trained = &training.inputs[k * width..(k + 1) * width];
        let same = seen
            .iter()
            .zip(trained)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(
            same && seen.len() == trained.len(),
            "window at sample {centre}"
        );
        compared += 1;
    }
    assert!(compared >= 50, "{compared} windows compared");
}

/// A model that keeps everything it is given, field by field: a field added to
/// `ModelRequest` fails to compile here until the test below accounts for it.
#[derive(Default)]
struct RequestRecorder {
    seen: Vec<(u64, Vec<u64>, Vec<u64>, perceive::robot::SensorFrame)>,
}

impl perceive::robot::InverseModel for RequestRecorder {
    fn window(&self) -> (usize, usize) {
        (3, 3)
    }

    fn pressure_differences(
        &mut self,
        request: &perceive::robot::ModelRequest,
    ) -> Result<Option<Vec<f64>>, perceive::robot::InverseModelError> {
        let perceive::robot::ModelRequest {
            time_secs,
            desired_window_volts,
            desired_now_volts,
            sensors,
        } = request;
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        self.seen.push((
            time_secs.to_bits(),
            bits(desired_window_volts),
            bits(desired_now_volts),
            (*sensors).clone(),
        ));
        Ok(None)
    }
}

/// A robot that passes everything through to the simulated arm and keeps each sensor frame it
/// gave out.
struct FrameLogger<'a> {
    arm: &'a mut PneumaticArm,
    frames: Vec<perceive::robot::SensorFrame>,
}

impl Robot for FrameLogger<'_> {
    type Error = SimError;
    fn joint_names(&self) -> &[String] {
        self.arm.joint_names()
    }
    fn actuation(&self) -> perceive::robot::Actuation {
        self.arm.actuation()
    }
    fn control_period_secs(&self) -> f64 {
        self.arm.control_period_secs()
    }
    fn read_sensors(&mut self) -> perceive::robot::SensorFrame {
        let frame = self.arm.read_sensors();
        self.frames.push(frame.clone());
        frame
    }
    fn write(&mut self, command: &Command) -> Result<(), SimError> {
        self.arm.write(command)
    }
    fn advance(&mut self) -> Result<(), SimError> {
        self.arm.advance()
    }
}

#[test]
fn no_model_input_carries_simulator_state() {
    use perceive::control::ControlLoop;
    use perceive::experiment::scenario::desired_trajectory;
    // The Mounoud & Bower trial with the rod presented and without: until the hand's own
    // sensors feel the rod, a model must be shown exactly the same, and what it is shown of
    // the robot is exactly what the robot's sensors reported.
    let s = scenario("mounoud_bower");
    let run = |object: bool| {
        let mut arm = PneumaticArm::new(arm_config(), 5).unwrap();
        let angles = desired_trajectory(&s, &arm, 5).unwrap();
        let pots = arm.nominal_potentiometers().to_vec();
        let desired = move |t: f64| -> Vec<f64> {
            angles(t)
                .iter()
                .zip(&pots)
                .map(|(a, p)| p.gain * a + p.offset)
                .collect()
        };
        let period = arm.control_period_secs();
        let gains = arm.pid_gains().to_vec();
        let mut model = RequestRecorder::default();
        let mut grasped = None;
        {
            let mut robot = FrameLogger {
                arm: &mut arm,
                frames: Vec::new(),
            };
            let mut control = ControlLoop::new(gains, period, &mut model);
            let mut presented = !object;
            for k in 0..(s.duration_secs / period).round() as usize {
                let t = robot.arm.time();
                if !presented && t + 1e-9 >= s.present_object_at_secs.unwrap() {
                    robot.arm.present(rod("3").unwrap());
                    presented = true;
                }
                control.step(&mut robot, t, &desired).unwrap();
                robot.advance().unwrap();
                if robot.arm.held().is_some() && grasped.is_none() {
                    // attached during this period's physics steps
                    grasped = Some(k);
                }
            }
            drop(control);
            let frames = robot.frames;
            (std::mem::take(&mut model.seen), frames, grasped)
        }
    };
    let (with_rod, frames, grasped) = run(true);
    let (without, _, never) = run(false);
    let grasped = grasped.expect("the hand closed on the rod");
    assert!(never.is_none());
    assert_eq!(with_rod.len(), frames.len());
    for (seen, frame) in with_rod.iter().zip(&frames) {
        assert_eq!(&seen.3, frame, "a model is shown the robot's own readings");
    }
    // The grasp changes nothing a model is shown in its own period; it shows from the next
    // reading on, through the sensors.
    let first_difference = with_rod
        .iter()
        .zip(&without)
        .position(|(a, b)| a != b)
        .expect("the rod's load shows in the readings");
    assert!(
        first_difference > grasped,
        "a model saw the grasp at period {first_difference}, the simulator attached the rod at \
         {grasped}"
    );
    assert!(frames[first_difference] != without[first_difference].3);
}

#[test]
fn long_lines_delay_and_soften_the_chambers() {
    // 3.43 m of extra line: with the 0.3 m the dead volumes hold, τ = 3.73 m / 343.2 m/s
    // = 10.9 ms, 11 physics steps. A valve opened now reaches the chamber after the first
    // control period (10 ms), and the extra volume makes the pressure rise more slowly.
    let dir = tempfile::tempdir().unwrap();
    let run = |lines: &str| {
        let path = edited_arm_config(dir.path(), |t| format!("{t}\n[lines]\n{lines}\n"));
        let config = ArmConfig::load(&path).unwrap();
        let mut arm = PneumaticArm::new(config, 2).unwrap();
        let n = arm.joint_names().len();
        let before = arm.read_sensors().pressures.unwrap().ext_volts[0];
        let mut ext = vec![5.0; n];
        ext[0] = 10.0;
        arm.write(&Command::Valves {
            ext_volts: ext,
            flex_volts: vec![5.0; n],
        })
        .unwrap();
        let mut rise = Vec::new();
        for _ in 0..4 {
            arm.advance().unwrap();
            rise.push(arm.read_sensors().pressures.unwrap().ext_volts[0] - before);
        }
        rise
    };
    let direct = run("extra_length_m = 0.0");
    let delayed = run("extra_length_m = 3.43\ninner_diameter_m = 0.004\ntransport_delay = true");
    let softer = run("extra_length_m = 3.43\ninner_diameter_m = 0.004");
    assert!(
        direct[0] > 0.05,
        "the open valve fills the chamber: {direct:?}"
    );
    assert!(
        delayed[0].abs() < 0.02,
        "the command is still in the line: {delayed:?}"
    );
    assert!(delayed[1] > 0.02, "and arrives: {delayed:?}");
    assert!(
        softer[0] < direct[0] && softer[0] > 0.0,
        "{softer:?} vs {direct:?}"
    );
    let err = config_error(|t| format!("{t}\n[lines]\nextra_length_m = -1.0\n"));
    assert!(err.contains("lines.extra_length_m"), "{err}");
}

#[test]
fn calibration_tunes_each_candidate_and_measures_pid_beside_the_seed() {
    use perceive::experiment::calibration::{
        calibrate, nearest, CalibrationSettings, Candidate, PidFigures,
    };
    use perceive::experiment::gain_search::AdaptiveSettings;
    let settings = CalibrationSettings {
        candidates: vec![Candidate {
            extra_line_m: 0.5,
            supply_gauge_pa: 0.6e6,
            valve_area_m2: 2.0e-6,
        }],
        inner_diameter_m: 0.004,
        // One round on a fine grid: gains within 1 % of the arm's, which hold every rod.
        gains: AdaptiveSettings {
            rounds: 1,
            ratio: 1.01,
            alpha: 0.01,
            max_delay: 50,
            skip_rows: 100,
            seed: 0,
        },
        grasp_scenario: scenario("mounoud_bower"),
        tracking_scenario: scenario("free_holding_40s"),
        trials: 2,
        tracking_trials: 1,
        seed: 3,
    };
    let seen = std::sync::Mutex::new(0);
    let results = calibrate(&arm_config(), &settings, &|_| *seen.lock().unwrap() += 1).unwrap();
    assert_eq!((results.len(), *seen.lock().unwrap()), (1, 1));
    let r = &results[0];
    assert_eq!(r.interior_joints.1, 9);
    let f = r.figures.expect("PID holds every rod at these gains");
    assert!(f.delta_rod_3 > 0.5 && f.delta_rod_3 < 1.6, "{f:?}");
    assert!(
        f.delta_decoy > f.delta_rod_4,
        "the light decoy sags less: {f:?}"
    );
    assert!(f.rho > 0.0 && f.rho.is_finite());
    let e = r.max_relative_error.unwrap();
    assert!((e - f.max_relative_error(&PidFigures::SEED)).abs() < 1e-12);
    assert_eq!(nearest(&results), Some(0));
    let exact = PidFigures::SEED;
    assert_eq!(exact.max_relative_error(&PidFigures::SEED), 0.0);
    let off = PidFigures {
        rho: 0.066 * 1.5,
        ..exact
    };
    assert!((off.max_relative_error(&exact) - 0.5).abs() < 1e-12);
}
