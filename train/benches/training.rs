//! Training throughput of the seed's expert (Table 5.2: J = 38, w = 5, 5-10-5 branches,
//! 190-240-70-38 trunk), batch 256, one thread: forward, MSE, backward and an Adam step, in
//! samples per second, beside PyTorch's figure for the same network measured on this machine
//! (`../shared/peers/torch_mlp.py`, branched_bmm with one thread).

use std::time::Duration;

use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use perceive::checkpoint::ExpertArchitecture;
use perceive_train::fit::mse;
use perceive_train::network::{initial_values, ExpertNet};
use rand::{Rng, SeedableRng};

const BATCH: usize = 256;

/// PyTorch's one-thread training samples/s (branched_bmm, plain MLP): from this machine's live
/// run (`make peers` writes `$PERCEIVE_PEER_DIR/torch_mlp.json`), else the median of the runs
/// stored beside the project (`../shared/peers/results/torch_mlp.jsonl`).
fn torch_figure() -> Option<(f64, f64, &'static str)> {
    let figure = |v: &serde_json::Value| -> Option<(f64, f64)> {
        let r = &v["results"];
        Some((
            r["branched_bmm"]["train_samples_per_s_threads1"]["median"].as_f64()?,
            r["plain_mlp"]["train_samples_per_s_threads1"]["median"].as_f64()?,
        ))
    };
    if let Ok(dir) = std::env::var("PERCEIVE_PEER_DIR") {
        let path = std::path::Path::new(&dir).join("torch_mlp.json");
        if let Ok(text) = std::fs::read_to_string(path) {
            if let Some((b, p)) = serde_json::from_str(&text).ok().as_ref().and_then(figure) {
                return Some((b, p, "measured now"));
            }
        }
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/peers/results/torch_mlp.jsonl"
    );
    let text = std::fs::read_to_string(path).ok()?;
    let (mut branched, mut plain) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let (b, p) = figure(&serde_json::from_str(line).ok()?)?;
        branched.push(b);
        plain.push(p);
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Some((med(branched), med(plain), "stored runs"))
}

fn bench(c: &mut Criterion) {
    perceive_train::set_threads(1);
    let arch = ExpertArchitecture::seed(38, 5);
    let device = Device::flex().autodiff();
    let mut model = Some(ExpertNet::from_values(
        &arch,
        &initial_values(&arch.tensors(), 1),
        &device,
    ));
    let mut optim = AdamConfig::new().init();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let x: Vec<f32> = (0..38 * BATCH * 5)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let y: Vec<f32> = (0..BATCH * 38)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut group = c.benchmark_group("expert_training");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("step_j38_w5_batch256", |b| {
        b.iter(|| {
            let m = model.take().unwrap_or_else(|| unreachable!());
            let xb = Tensor::<3>::from_data(TensorData::new(x.clone(), [38, BATCH, 5]), &device);
            let yb = Tensor::<2>::from_data(TensorData::new(y.clone(), [BATCH, 38]), &device);
            let loss = mse(m.forward(xb, None), yb);
            let grads = GradientsParams::from_grads(loss.backward(), &m);
            model = Some(optim.step(1e-3, m, grads));
        })
    });
    group.finish();
    // Our figure the same way as the peer's: samples / wall time over repeated steps.
    let start = std::time::Instant::now();
    let steps = 300;
    for _ in 0..steps {
        let m = model.take().unwrap_or_else(|| unreachable!());
        let xb = Tensor::<3>::from_data(TensorData::new(x.clone(), [38, BATCH, 5]), &device);
        let yb = Tensor::<2>::from_data(TensorData::new(y.clone(), [BATCH, 38]), &device);
        let loss = mse(m.forward(xb, None), yb);
        let _ = loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(loss.backward(), &m);
        model = Some(optim.step(1e-3, m, grads));
    }
    let ours = (steps * BATCH) as f64 / start.elapsed().as_secs_f64();
    match torch_figure() {
        Some((branched, plain, source)) => println!(
            "expert training, batch 256, 1 thread: burn {ours:.0} samples/s; PyTorch ({source}) branched {branched:.0} (ratio {:.2}), plain MLP {plain:.0}",
            ours / branched
        ),
        None => println!("expert training, batch 256, 1 thread: burn {ours:.0} samples/s (peer results not found)"),
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
