//! Static EMI (seed 2.21) on a 640×480 RGB frame, on one core: the default model (3×3 Sobel,
//! 5×5 box pooling of J'J, η_θ = 1, η_w = 100: the formula of the OpenCV peer
//! `benches/peers/opencv_saliency.py` with `blur5`), the unpooled formula, and Gaussian
//! derivatives in Lab. Prints the medians beside the peer's numpy and OpenCV versions of the
//! same formula and OpenCV's spectral residual, run by `make bench` into
//! `$PERCEIVE_PEER_DIR/opencv_saliency.json`, and the target of 2 ms.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::Criterion;
use perceive::saliency::{ColorSpace, Derivative, EmiSettings, Pooling, RgbImage, StaticEmi};
use rand::{Rng, SeedableRng};

#[path = "common/criterion_median.rs"]
mod criterion_median;
use criterion_median::{median_ns, target_dir};

/// A 640×480 frame like the peer's: a smooth colour field, filled discs and bars, noise.
fn frame(seed: u64) -> RgbImage {
    let (w, h) = (640usize, 480usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let field: Vec<[f32; 3]> = (0..48)
        .map(|_| [0; 3].map(|_: i32| rng.random_range(0.0..255.0f32)))
        .collect();
    let mut data = vec![0u8; 3 * w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32 / w as f32 * 7.0, y as f32 / h as f32 * 5.0);
            let (i, j) = (fx as usize, fy as usize);
            let (u, v) = (fx - i as f32, fy - j as f32);
            for c in 0..3 {
                let g = |a: usize, b: usize| field[(b.min(5)) * 8 + a.min(7)][c];
                let value = g(i, j) * (1.0 - u) * (1.0 - v)
                    + g(i + 1, j) * u * (1.0 - v)
                    + g(i, j + 1) * (1.0 - u) * v
                    + g(i + 1, j + 1) * u * v;
                data[3 * (y * w + x) + c] = value as u8;
            }
        }
    }
    for _ in 0..25 {
        let colour = [0; 3].map(|_: i32| rng.random_range(0..=255u8));
        let (cx, cy) = (rng.random_range(0..w) as i64, rng.random_range(0..h) as i64);
        let r = rng.random_range((h / 40) as i64..(h / 6) as i64);
        let disc = rng.random_bool(0.5);
        for y in (cy - r).max(0)..(cy + r).min(h as i64) {
            for x in (cx - r).max(0)..(cx + r).min(w as i64) {
                let inside = if disc {
                    (x - cx).pow(2) + (y - cy).pow(2) <= r * r
                } else {
                    (y - cy).abs() <= r / 2
                };
                if inside {
                    let i = 3 * (y as usize * w + x as usize);
                    data[i..i + 3].copy_from_slice(&colour);
                }
            }
        }
    }
    for v in data.iter_mut() {
        let noise: f32 = rng.random_range(-10.0..10.0);
        *v = (*v as f32 + noise).clamp(0.0, 255.0) as u8;
    }
    RgbImage::new(w, h, data).expect("frame")
}

fn main() {
    let mut c = Criterion::default()
        .output_directory(&target_dir().join("criterion"))
        .configure_from_args();
    let frames: Vec<RgbImage> = (0..4).map(frame).collect();
    let models = [
        ("emi_sobel_box5", EmiSettings::default()),
        (
            "emi_sobel_unpooled",
            EmiSettings {
                pooling: Pooling::None,
                ..EmiSettings::default()
            },
        ),
        (
            "emi_gaussian_lab",
            EmiSettings {
                derivative: Derivative::Gaussian { sigma: 1.0 },
                pooling: Pooling::Gaussian { sigma: 2.0 },
                color_space: ColorSpace::Lab,
                ..EmiSettings::default()
            },
        ),
    ];
    let mut group = c.benchmark_group("saliency");
    group.sample_size(40);
    for (name, settings) in &models {
        let emi = StaticEmi::new(settings.clone()).expect("settings");
        let mut i = 0;
        group.bench_function(*name, |b| {
            b.iter(|| {
                i = (i + 1) % frames.len();
                emi.map(black_box(&frames[i]))
            })
        });
    }
    group.finish();
    c.final_summary();

    let peer_dir = std::env::var_os("PERCEIVE_PEER_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("peers"));
    let peer_file = peer_dir.join("opencv_saliency.json");
    let peer: Option<serde_json::Value> = std::fs::read(&peer_file)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let peer_ms = |key: &str| {
        peer.as_ref()
            .and_then(|p| p["results"]["640x480"][key]["median"].as_f64())
    };
    let mine = |name: &str| median_ns("saliency", name).map(|ns| ns / 1e6);
    let fmt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => format!("{:.2}", a / b),
        _ => "—".into(),
    };
    println!("\nstatic EMI, one 640×480 RGB frame, one thread (median, ms):");
    println!(
        "{:<20} {:>10} {:>12} {:>12} {:>10} {:>8}",
        "", "perceive", "peer numpy", "peer OpenCV", "ratio cv", "target"
    );
    for (name, numpy, cv) in [
        (
            "emi_sobel_box5",
            "emi_numpy_blur5_ms",
            "emi_cv2_blur5_ms_threads1",
        ),
        ("emi_sobel_unpooled", "emi_numpy_ms", "emi_cv2_ms_threads1"),
    ] {
        let m = mine(name);
        println!(
            "{name:<20} {:>10} {:>12} {:>12} {:>10} {:>8}",
            fmt(m),
            fmt(peer_ms(numpy)),
            fmt(peer_ms(cv)),
            ratio(m, peer_ms(cv)),
            "2"
        );
    }
    println!(
        "{:<20} {:>10}   (Gaussian derivatives σ 1, Gaussian pooling σ 2, Lab)",
        "emi_gaussian_lab",
        fmt(mine("emi_gaussian_lab"))
    );
    println!(
        "OpenCV spectral residual (peer, one thread): {} ms",
        fmt(peer_ms("saliency_spectral_residual_ms_threads1"))
    );
    if peer.is_none() {
        println!(
            "(no peer figures in {}: `make bench` runs benches/peers/opencv_saliency.py)",
            peer_file.display()
        );
    }
}
