//! The batched tensor iLQG of `perceive_train::oculomotor` (burn, f64, CPU `flex`, one
//! thread): one solve of the six main-sequence saccades (5-50°) and the fitted error's gradient
//! (unrolled and one-step), beside the core's nalgebra solves of the same six trials, one after
//! another on one thread (the reference, and the pattern search's objective).

use std::time::Duration;

use burn::tensor::Device;
use criterion::{criterion_group, criterion_main, Criterion};
use perceive::oculomotor::fit::{model_velocity, published_duration, FitParameter, FitSettings};
use perceive::oculomotor::{InfomaxParams, MainSequence};
use perceive_train::oculomotor::{error_and_gradient, solve, Batch, Differentiation};

const AMPLITUDES: [f64; 6] = [5.0, 10.0, 20.0, 30.0, 40.0, 50.0];

fn bench(c: &mut Criterion) {
    perceive_train::set_threads(1);
    let params = InfomaxParams::default();
    let settings = FitSettings {
        stall_window: 2,
        ..FitSettings::default()
    };
    let durations: Vec<f64> = AMPLITUDES.iter().map(|&a| published_duration(a)).collect();
    let batch = Batch::new(&AMPLITUDES, &durations, settings.fixation, 1.0)
        .unwrap_or_else(|e| panic!("{e}"));
    let trials = MainSequence::default()
        .trials(&AMPLITUDES)
        .unwrap_or_else(|e| panic!("{e}"));
    let fitted = [
        FitParameter::Beta,
        FitParameter::Gamma,
        FitParameter::Q,
        FitParameter::Snr,
    ];
    let device = Device::flex();
    let mut group = c.benchmark_group("oculomotor_batched");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("core_six_solves", |b| {
        b.iter(|| {
            for &a in &AMPLITUDES {
                std::hint::black_box(model_velocity(&params, a, &settings));
            }
        })
    });
    group.bench_function("burn_batched_solve_six", |b| {
        b.iter(|| solve(&params, &batch, &settings.solver(), &device))
    });
    for (name, d) in [
        ("burn_error_gradient_unrolled", Differentiation::Unrolled),
        ("burn_error_gradient_one_step", Differentiation::OneStep),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| error_and_gradient(&params, &fitted, &trials, &settings, d))
        });
    }
    group.finish();
    // the figures side by side, timed the same way (mean of repeated calls)
    let time = |f: &dyn Fn()| {
        f();
        let start = std::time::Instant::now();
        for _ in 0..5 {
            f();
        }
        start.elapsed().as_secs_f64() / 5.0 * 1e3
    };
    let core = time(&|| {
        for &a in &AMPLITUDES {
            std::hint::black_box(model_velocity(&params, a, &settings));
        }
    });
    let batched = time(&|| {
        std::hint::black_box(solve(&params, &batch, &settings.solver(), &device).ok());
    });
    let gradient = time(&|| {
        std::hint::black_box(
            error_and_gradient(
                &params,
                &fitted,
                &trials,
                &settings,
                Differentiation::Unrolled,
            )
            .ok(),
        );
    });
    println!(
        "six main-sequence saccades, 1 thread: core nalgebra solves {core:.1} ms; burn batched solve {batched:.1} ms (ratio {:.1}); unrolled error gradient {gradient:.0} ms",
        batched / core
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
