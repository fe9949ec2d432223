//! Hot paths of the Chapter 4 simulations: one RK4 step of a 7-DoF arm (four articulated-body
//! passes) on the shared peer's arm, printed beside MuJoCo's RK4 `mj_step` on its MJCF twin
//! (benches/peers/mujoco_step.py --integrator RK4, run by `make bench` into
//! `$PERCEIVE_PEER_DIR/mujoco_step_rk4.json`), and one whole holding trial of Simulation I on
//! the human arm (reach, settle, 3 s hold: 5,000 RK4 steps and 500 controller plans), which has
//! no peer.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::Criterion;
use perceive::affordance::arm::{simulate_holding, Integrator};
use perceive::affordance::{AffordanceConfig, HeldObject, Material};
use perceive::dynamics::load_urdf_file;

#[path = "common/criterion_median.rs"]
mod criterion_median;
use criterion_median::{median_ns, target_dir};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("affordance");
    let mut peer =
        load_urdf_file(root().join("benches/fixtures/pinocchio_peer_arm.urdf")).expect("peer arm");
    for j in &mut peer.joints {
        j.damping = 0.1;
    }
    let mut integrator = Integrator::new(&peer);
    let (mut q, mut qd) = (vec![0.0; 7], vec![0.0; 7]);
    let tau = vec![0.5; 7];
    group.bench_function("rk4_step_peer_arm", |b| {
        b.iter(|| {
            integrator
                .step(&mut q, &mut qd, &tau, 1e-3)
                .expect("finite");
            black_box(q[0])
        })
    });
    let mut config = AffordanceConfig::default();
    config.arm.urdf = root().join(&config.arm.urdf);
    let lab = config.lab().expect("the default lab");
    let rod = HeldObject::rod("rod", &Material::steel(), 0.23, 0.025);
    let truth = rod.true_inertia();
    let believed = HeldObject::rod("rod", &Material::wood(), 0.23, 0.025).true_inertia();
    group.sample_size(20);
    group.bench_function("holding_trial", |b| {
        b.iter(|| {
            let r = simulate_holding(&lab.arm, &truth, &believed, &rod.centroid(), &lab.settings)
                .expect("stable");
            black_box(r.height.len())
        })
    });
    group.finish();
}

fn main() {
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    bench(&mut c);
    c.final_summary();
    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let mujoco: Option<f64> = std::fs::read(peer_dir.join("mujoco_step_rk4.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|m| m["results"]["step_nstep_const_torque_us"]["median"].as_f64());
    println!("\nmedians:");
    if let Some(ours) = median_ns("affordance", "rk4_step_peer_arm").map(|n| n / 1e3) {
        match mujoco {
            Some(theirs) => println!(
                "RK4 step, peer 7-DoF arm: perceive {ours:.2} µs, MuJoCo RK4 mj_step {theirs:.2} µs (ratio {:.2})",
                ours / theirs
            ),
            None => println!(
                "RK4 step, peer 7-DoF arm: perceive {ours:.2} µs (no MuJoCo figures in {}; `make bench` runs the peer)",
                peer_dir.display()
            ),
        }
    }
    if let Some(trial) = median_ns("affordance", "holding_trial").map(|n| n / 1e6) {
        println!(
            "one holding trial (5 s simulated): {trial:.2} ms = {:.0}× real time",
            5000.0 / trial
        );
    }
}
