//! Real-time factor of the simulated pneumatic arm (robots/pneumatic_arm.toml: 9 joints,
//! pneumatics sub-stepped at 0.5 ms, 1 kHz physics) under the cascaded PID at 100 Hz, and a
//! plain rigid-body step of the shared peer's 7-DoF arm (ABA + semi-implicit Euler with joint
//! damping 0.1, as MuJoCo's Euler integrator) beside MuJoCo's `mj_step` on the same arm
//! (benches/peers/mujoco_step.py, run by `make bench` into `$PERCEIVE_PEER_DIR/mujoco_step.json`).
//!
//! Targets: at least 100× real time for the arm with pneumatics and PID; MuJoCo steps a
//! comparable 7-DoF arm in about 3 µs (about 330× real time at 1 kHz).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::Criterion;
use perceive::control::CascadedPid;
use perceive::dynamics::{aba, load_urdf_file};
use perceive::pneumatics::valve_voltages;
use perceive::robot::{Command, Robot};
use perceive::sim::{ArmConfig, PneumaticArm};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

fn bench_sim(c: &mut Criterion) {
    let config = ArmConfig::load(&root().join("robots/pneumatic_arm.toml")).expect("arm config");
    let mut arm = PneumaticArm::new(config, 0).expect("arm");
    let mut pid = CascadedPid::new(arm.pid_gains().to_vec(), arm.control_period_secs());
    let hold: Vec<f64> = arm.read_sensors().positions;
    let mut group = c.benchmark_group("sim");
    group.bench_function("control_period_pid_10_physics_steps", |b| {
        b.iter(|| {
            let frame = arm.read_sensors();
            let difference = frame.pressure_difference_volts().expect("pressures");
            let u = pid.step(&hold, &frame.positions, &difference, None);
            let (ext_volts, flex_volts): (Vec<f64>, Vec<f64>) =
                u.iter().map(|&u| valve_voltages(u)).unzip();
            arm.write(&Command::Valves {
                ext_volts,
                flex_volts,
            })
            .expect("valid commands");
            arm.advance().expect("stable");
            black_box(arm.q[0])
        })
    });
    group.bench_function("physics_step", |b| {
        b.iter(|| {
            arm.physics_step().expect("stable");
            black_box(arm.q[0])
        })
    });

    let mut peer =
        load_urdf_file(root().join("benches/fixtures/pinocchio_peer_arm.urdf")).expect("peer arm");
    for j in &mut peer.joints {
        j.damping = 0.1;
    }
    let mut data = peer.data();
    let (mut q, mut qd) = (vec![0.0; 7], vec![0.0; 7]);
    let tau = vec![0.5; 7];
    let h = 1e-3;
    group.bench_function("rigid_step_peer_arm", |b| {
        b.iter(|| {
            let qdd = aba(&peer, &mut data, &q, &qd, &tau).expect("finite state");
            for j in 0..7 {
                qd[j] += h * qdd[j];
                q[j] += h * qd[j];
            }
            black_box(q[0])
        })
    });
    // The same 9-DoF arm as a rapier multibody (torques only, no pneumatics): why the arm's
    // joints are integrated with the articulated-body code.
    let rapier_model = perceive::sim::rapier_arm::with_minimum_inertia(arm.model(), 0.02, 2e-6);
    let mut rapier =
        perceive::sim::rapier_arm::RapierArm::new(&rapier_model, 1e-3).expect("rapier arm");
    let torques = vec![0.1; rapier_model.dof()];
    group.bench_function("rapier_multibody_step_pneumatic_arm", |b| {
        b.iter(|| {
            rapier.step(&torques);
            black_box(rapier.joint_state().0[0])
        })
    });
    group.finish();
}

fn median_us(name: &str) -> Option<f64> {
    let path = target_dir()
        .join("criterion/sim")
        .join(name)
        .join("new/estimates.json");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? / 1000.0)
}

fn main() {
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    bench_sim(&mut c);
    c.final_summary();
    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let mujoco: Option<serde_json::Value> = std::fs::read(peer_dir.join("mujoco_step.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let mj = mujoco.as_ref().and_then(|m| {
        m["results"]["step_nstep_const_torque_us"]["median"]
            .as_f64()
            .or_else(|| m["results"]["step_nstep_no_torque_us"]["median"].as_f64())
    });
    println!("\nper 1 ms physics step (median):");
    if let Some(period) = median_us("control_period_pid_10_physics_steps") {
        println!(
            "pneumatic arm + PID: {:.2} µs per 1 ms step = {:.0}× real time (target ≥ 100×)",
            period / 10.0,
            10_000.0 / period
        );
    }
    if let Some(step) = median_us("physics_step") {
        println!("pneumatic arm physics step alone: {step:.2} µs");
    }
    if let Some(step) = median_us("rapier_multibody_step_pneumatic_arm") {
        println!("the same arm's rapier multibody step (rigid only): {step:.2} µs");
    }
    match (median_us("rigid_step_peer_arm"), mj) {
        (Some(ours), Some(theirs)) => println!(
            "peer 7-DoF arm, rigid step: perceive {ours:.2} µs, MuJoCo mj_step {theirs:.2} µs (ratio {:.2})",
            ours / theirs
        ),
        (Some(ours), None) => println!(
            "peer 7-DoF arm, rigid step: perceive {ours:.2} µs (no MuJoCo figures in {}; `make bench` runs the peer)",
            peer_dir.display()
        ),
        _ => {}
    }
}
