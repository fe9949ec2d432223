//! iLQG (seed chapter 3): one saccade solve on the second-order eye plant, 300 steps of 1 ms to
//! 10° from rest (the problem of `benches/peers/ilqr_eye_numpy.py`, a textbook iLQR in numpy),
//! on one core. Prints our median beside the peer's (`make bench` runs it into
//! `$PERCEIVE_PEER_DIR/ilqr_eye_numpy.json`) and the target of 10 ms.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::Criterion;
use nalgebra::DVector;
use perceive::ilqg::{solve, Settings};
use perceive::oculomotor::SaccadeLq;

#[path = "common/criterion_median.rs"]
mod criterion_median;
use criterion_median::{median_ns, target_dir};

fn main() {
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    let problem = SaccadeLq::peer();
    let x0 = DVector::zeros(2);
    let u0 = vec![DVector::zeros(1); problem.steps];
    let settings = Settings::default();
    let iterations = solve(&problem, &x0, &u0, &settings)
        .expect("solve")
        .history
        .len();
    let mut group = c.benchmark_group("ilqg");
    group.sample_size(50);
    group.bench_function("saccade_300_steps", |b| {
        b.iter(|| solve(black_box(&problem), &x0, &u0, &settings).expect("solve"))
    });
    group.finish();
    c.final_summary();

    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let peer_file = peer_dir.join("ilqr_eye_numpy.json");
    let peer: Option<serde_json::Value> = std::fs::read(&peer_file)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let theirs = peer
        .as_ref()
        .and_then(|p| p["results"]["solve_total_ms"]["median"].as_f64());
    let their_iterations = peer
        .as_ref()
        .and_then(|p| p["results"]["iterations"]["median"].as_f64());
    let mine = median_ns("ilqg", "saccade_300_steps").map(|ns| ns / 1e6);
    let fmt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
    println!("\none saccade solve, 300 steps of 1 ms, one thread (median, ms):");
    println!(
        "{:<20} {:>10} {:>12} {:>8} {:>8}",
        "", "perceive", "numpy iLQR", "ratio", "target"
    );
    let ratio = match (mine, theirs) {
        (Some(a), Some(b)) => format!("{:.3}", a / b),
        _ => "—".into(),
    };
    println!(
        "{:<20} {:>10} {:>12} {ratio:>8} {:>8}",
        "saccade_300_steps",
        fmt(mine),
        fmt(theirs),
        "10"
    );
    println!(
        "iterations: perceive {iterations}, numpy {}",
        their_iterations.map_or("—".into(), |v| format!("{v}"))
    );
    if peer.is_none() {
        println!(
            "(no peer figures in {}: `make bench` runs benches/peers/ilqr_eye_numpy.py)",
            peer_file.display()
        );
    }
}
