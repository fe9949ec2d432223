//! Times the parts of one training step of the seed's expert (J = 38, w = 5, batch 256).
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use perceive::checkpoint::ExpertArchitecture;
use perceive_train::fit::mse;
use perceive_train::network::{initial_values, ExpertNet};
use std::time::Instant;

fn main() {
    perceive_train::set_threads(1);
    let arch = ExpertArchitecture::seed(38, 5);
    let device = Device::flex().autodiff();
    let mut model = ExpertNet::from_values(&arch, &initial_values(&arch.tensors(), 1), &device);
    let mut optim = AdamConfig::new().init();
    let x: Vec<f32> = (0..38 * 256 * 5)
        .map(|i| ((i % 17) as f32 - 8.0) / 8.0)
        .collect();
    let y: Vec<f32> = (0..256 * 38)
        .map(|i| ((i % 13) as f32 - 6.0) / 6.0)
        .collect();
    let (mut tf, mut tb, mut to) = (0.0, 0.0, 0.0);
    let n = 200;
    for _ in 0..n {
        let t0 = Instant::now();
        let xb = Tensor::<3>::from_data(TensorData::new(x.clone(), [38, 256, 5]), &device);
        let yb = Tensor::<2>::from_data(TensorData::new(y.clone(), [256, 38]), &device);
        let loss = mse(model.forward(xb, None), yb);
        let _ = loss.clone().into_scalar::<f32>();
        let t1 = Instant::now();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        let t2 = Instant::now();
        model = optim.step(1e-3, model, grads);
        let t3 = Instant::now();
        tf += (t1 - t0).as_secs_f64();
        tb += (t2 - t1).as_secs_f64();
        to += (t3 - t2).as_secs_f64();
    }
    let ms = |t: f64| t / n as f64 * 1e3;
    println!(
        "forward {:.2} ms, backward {:.2} ms, adam {:.2} ms",
        ms(tf),
        ms(tb),
        ms(to)
    );
}
