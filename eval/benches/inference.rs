//! Single-sample inference latency of the seed's expert (J = 38, w = 5) on candle, one
//! thread, from a checkpoint file: the controller's per-cycle cost (budget 10 ms at 100 Hz;
//! PyTorch here 56-89 µs, target at most 20 µs).

use std::collections::BTreeMap;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use perceive::checkpoint::{
    to_bytes, Architecture, ExpertArchitecture, InputForm, Manifest, ModelKind, Normalisation,
    FORMAT,
};
use perceive_eval::CandleExpert;

fn bench(c: &mut Criterion) {
    let arch = ExpertArchitecture::seed(38, 5);
    let tensors = perceive_train::network::initial_values(&arch.tensors(), 1);
    let manifest = Manifest {
        format: FORMAT.into(),
        kind: ModelKind::Expert,
        architecture: Architecture::Expert(arch),
        input_form: InputForm::Potentiometer,
        window_before: 2,
        window_after: 2,
        joint_names: (0..38).map(|j| format!("joint{j}")).collect(),
        feature_names: Vec::new(),
        normalisation: Normalisation {
            input_mean: vec![2.5; 190],
            input_std: vec![0.5; 190],
            target_mean: vec![0.0; 38],
            target_std: vec![1.0; 38],
            feature_mean: Vec::new(),
            feature_std: Vec::new(),
        },
        datasets: Vec::new(),
        experts: Vec::new(),
        git_revision: "bench".into(),
        software_version: "bench".into(),
        seed: 1,
        epochs: 0,
        metrics: BTreeMap::new(),
    };
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    let path = dir.path().join("model.safetensors");
    std::fs::write(
        &path,
        to_bytes(&manifest, &tensors).unwrap_or_else(|e| panic!("{e}")),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let expert = CandleExpert::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let window: Vec<f64> = (0..190).map(|i| 2.0 + 0.01 * i as f64).collect();
    let mut group = c.benchmark_group("expert_inference");
    group.measurement_time(Duration::from_secs(4));
    group.bench_function("candle_single_sample_j38_w5", |b| {
        b.iter(|| expert.predict(std::hint::black_box(&window), &[]))
    });
    group.finish();
    let n = 20_000;
    let start = std::time::Instant::now();
    for _ in 0..n {
        let _ = expert.predict(&window, &[]);
    }
    let torch = std::env::var("PERCEIVE_PEER_DIR")
        .ok()
        .and_then(|d| std::fs::read_to_string(std::path::Path::new(&d).join("torch_mlp.json")).ok())
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["results"]["branched_bmm"]["infer_us_threads1"]["median"].as_f64())
        .map_or(
            "PyTorch: run `make peers` (stored runs here: 56-89 µs)".to_string(),
            |us| format!("PyTorch branched, measured now: {us:.1} µs"),
        );
    println!(
        "candle single-sample inference (J = 38, w = 5): {:.1} µs mean over {n} calls (target ≤ 20 µs); {torch}",
        start.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
