//! Hot paths of the dynamics module per call: RNEA, CRBA, ABA and the joint-torque regressor,
//! over 1,024 random states cycled like the peer's, on two 7-DoF arms: the seed's human arm
//! (robots/human_arm_7dof.urdf) and the shared Pinocchio peer's arm
//! (benches/fixtures/pinocchio_peer_arm.urdf). After criterion's run it prints each median
//! beside native Pinocchio's on the same URDF (benches/peers/pinocchio_urdf_bench.cpp, built and
//! run by `make bench` into `$PERCEIVE_PEER_DIR/pinocchio_<model>.json`).
//!
//! Target (issue: each no slower than Pinocchio in C++ on the same machine); figures recorded
//! on the shared 2-core machine for the peer's own arm: RNEA 0.86 µs, ABA 2.03 µs,
//! regressor 1.91 µs.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, Throughput};
use perceive::dynamics::{aba, crba, joint_torque_regressor, load_urdf_file, rnea};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STATES: usize = 1024;

struct States {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn states(model: &perceive::dynamics::Model) -> States {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let n = model.dof();
    let mut s = States {
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for _ in 0..STATES {
        s.q.push(model.random_configuration(&mut rng));
        s.qd.push((0..n).map(|_| rng.random_range(-2.0..2.0)).collect());
        s.qdd
            .push((0..n).map(|_| rng.random_range(-5.0..5.0)).collect());
        s.tau
            .push((0..n).map(|_| rng.random_range(-20.0..20.0)).collect());
    }
    s
}

#[path = "common/criterion_median.rs"]
mod criterion_median;
use criterion_median::{median_ns, target_dir};

/// (criterion group, URDF relative to the package root)
const MODELS: [(&str, &str); 2] = [
    ("human_arm_7dof", "robots/human_arm_7dof.urdf"),
    (
        "pinocchio_peer_arm",
        "benches/fixtures/pinocchio_peer_arm.urdf",
    ),
];

fn bench_dynamics(c: &mut Criterion, group_name: &str, urdf: &str) {
    let model = load_urdf_file(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(urdf))
        .expect("the committed URDF loads");
    let s = states(&model);
    let mut data = model.data();
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(1));
    let mut i = 0usize;
    group.bench_function("rnea", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(rnea(&model, &mut data, &s.q[i], &s.qd[i], &s.qdd[i]).map(|t| t[0]))
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(crba(&model, &mut data, &s.q[i]).map(|m| m[(0, 0)]))
        })
    });
    group.bench_function("aba", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(aba(&model, &mut data, &s.q[i], &s.qd[i], &s.tau[i]).map(|t| t[0]))
        })
    });
    group.bench_function("regressor", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(
                joint_torque_regressor(&model, &mut data, &s.q[i], &s.qd[i], &s.qdd[i])
                    .map(|y| y[(0, 0)]),
            )
        })
    });
    group.finish();
}

/// Median of a finished criterion benchmark, in µs.
fn our_median_us(group: &str, name: &str) -> Option<f64> {
    Some(median_ns(group, name)? / 1000.0)
}

fn print_peer_comparison(group: &str, urdf: &str) {
    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let peer_file = peer_dir.join(format!("pinocchio_{group}.json"));
    let peer: Option<serde_json::Value> = std::fs::read(&peer_file)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    println!("\nper call on {urdf} (median, µs):");
    println!(
        "{:<12} {:>10} {:>16} {:>8}",
        "algorithm", "perceive", "Pinocchio C++", "ratio"
    );
    for (ours, theirs) in [
        ("rnea", "rnea_us"),
        ("crba", "crba_us"),
        ("aba", "aba_us"),
        ("regressor", "joint_torque_regressor_us"),
    ] {
        let mine = our_median_us(group, ours);
        let peer_us = peer
            .as_ref()
            .and_then(|p| p["results"][theirs]["median"].as_f64());
        let fmt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
        let ratio = match (mine, peer_us) {
            (Some(a), Some(b)) => format!("{:.2}", a / b),
            _ => "—".into(),
        };
        println!(
            "{ours:<12} {:>10} {:>16} {ratio:>8}",
            fmt(mine),
            fmt(peer_us)
        );
    }
    if peer.is_none() {
        println!(
            "(no peer figures in {}: `make bench` builds and runs the Pinocchio peer)",
            peer_file.display()
        );
    }
}

fn main() {
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    for (group, urdf) in MODELS {
        bench_dynamics(&mut c, group, urdf);
    }
    c.final_summary();
    for (group, urdf) in MODELS {
        print_peer_comparison(group, urdf);
    }
}
