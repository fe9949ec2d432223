//! Checkpoints across implementations: a committed fixture checkpoint runs the same in candle
//! (perceive-eval), burn (perceive-train) and Python's `safetensors` + numpy; bad files are
//! refused with the tensor at fault named.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use perceive::checkpoint::{
    to_bytes, Architecture, CheckpointError, CheckpointFile, ExpertArchitecture, InputForm,
    Manifest, ModelKind, Normalisation, StoredTensor, FORMAT,
};
use perceive::dataset::Windows;
use perceive_eval::{CandleExpert, EvalError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const JOINTS: usize = 3;
const WIDTH: usize = 5;

fn fixture_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/checkpoints/expert_small/model.safetensors")
}

/// The fixture: a small expert (3 joints, windows of 5, branches 5-4-3, trunk 9-8-3) with
/// seeded weights and non-trivial normalisation.
fn fixture() -> (Manifest, BTreeMap<String, StoredTensor>) {
    let arch = ExpertArchitecture {
        joints: JOINTS,
        width: WIDTH,
        branch: vec![4, 3],
        trunk: vec![8],
        features: 0,
    };
    let mut tensors = perceive_train::network::initial_values(&arch.tensors(), 7);
    // Larger weights than the initialisation so every layer's nonlinearity matters.
    for t in tensors.values_mut() {
        t.values.iter_mut().for_each(|v| *v *= 2.5);
    }
    let manifest = Manifest {
        format: FORMAT.into(),
        kind: ModelKind::Expert,
        architecture: Architecture::Expert(arch),
        input_form: InputForm::Potentiometer,
        window_before: 2,
        window_after: 2,
        joint_names: vec!["shoulder".into(), "elbow".into(), "wrist".into()],
        feature_names: Vec::new(),
        normalisation: Normalisation {
            input_mean: (0..JOINTS * WIDTH)
                .map(|i| 2.5 + 0.1 * (i / WIDTH) as f64)
                .collect(),
            input_std: (0..JOINTS * WIDTH)
                .map(|i| 0.4 + 0.05 * (i / WIDTH) as f64)
                .collect(),
            target_mean: vec![0.1, -0.2, 0.05],
            target_std: vec![0.7, 1.3, 0.4],
            feature_mean: Vec::new(),
            feature_std: Vec::new(),
        },
        datasets: Vec::new(),
        experts: Vec::new(),
        git_revision: "fixture".into(),
        software_version: "fixture".into(),
        seed: 7,
        epochs: 0,
        metrics: BTreeMap::new(),
    };
    (manifest, tensors)
}

fn probes(rows: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    (0..rows * JOINTS * WIDTH)
        .map(|_| rng.random_range(1.0..4.0))
        .collect()
}

/// The committed file is what the fixture definition serialises to (regenerate with
/// `PERCEIVE_REGENERATE_FIXTURES=1`).
#[test]
fn committed_fixture_is_current() {
    let (m, t) = fixture();
    let bytes = to_bytes(&m, &t).unwrap();
    if std::env::var("PERCEIVE_REGENERATE_FIXTURES").is_ok() {
        std::fs::write(fixture_path(), &bytes).unwrap();
    }
    let committed = std::fs::read(fixture_path()).unwrap();
    assert!(
        committed == bytes,
        "fixture checkpoint is stale: regenerate it"
    );
}

#[test]
fn candle_and_burn_agree_on_the_fixture() {
    let path = fixture_path();
    let candle = CandleExpert::load(&path).unwrap();
    let rows = 64;
    let inputs = probes(rows);
    let c = candle.predict_batch(&inputs, &[]).unwrap();
    let device = burn::tensor::Device::flex();
    let (net, file) = perceive_train::checkpoint::load_expert(&path, &device).unwrap();
    let windows = Windows {
        before: 2,
        after: 2,
        joints: JOINTS,
        inputs: inputs.clone(),
        targets: vec![0.0; rows * JOINTS],
        centers: (0..rows).collect(),
    };
    let all: Vec<usize> = (0..rows).collect();
    let b = perceive_train::expert::predict_windows(
        &net,
        &file.manifest.normalisation,
        &windows,
        &[],
        &all,
        &device,
    );
    let max = c
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(max < 1e-5, "candle vs burn max |diff| {max}");
    // The outputs vary with the input (not a constant network).
    let spread = c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - c.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(spread > 0.1, "spread {spread}");
    // One window at a time gives the same as the batch.
    let one = candle.predict(&inputs[..JOINTS * WIDTH], &[]).unwrap();
    assert!(one.iter().zip(&c).all(|(x, y)| (x - y).abs() < 1e-5));
}

fn python() -> Option<String> {
    match std::env::var("PERCEIVE_PYTHON") {
        Ok(p) => Some(p),
        Err(_) => {
            assert!(
                std::env::var("PERCEIVE_REQUIRE_PYTHON").is_err(),
                "PERCEIVE_PYTHON must name a Python with safetensors and numpy"
            );
            eprintln!("PERCEIVE_PYTHON not set: `make test` provides the Python clients");
            None
        }
    }
}

/// Python's `safetensors` + numpy rebuild the network from the file alone (its manifest) and
/// reproduce candle's outputs.
#[test]
fn python_numpy_reproduces_the_forward_pass() {
    let Some(python) = python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rows = 16;
    let inputs = probes(rows);
    let probe = dir.path().join("probe.json");
    std::fs::write(&probe, serde_json::to_string(&inputs).unwrap()).unwrap();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/clients/checkpoint_forward.py");
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(fixture_path())
        .arg(&probe)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let numpy: Vec<f64> = serde_json::from_slice(&out.stdout).unwrap();
    let candle = CandleExpert::load(&fixture_path())
        .unwrap()
        .predict_batch(&inputs, &[])
        .unwrap();
    assert_eq!(numpy.len(), candle.len());
    let max = numpy
        .iter()
        .zip(&candle)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(max < 1e-5, "numpy vs candle max |diff| {max}");
}

fn write_variant(
    dir: &Path,
    edit: impl FnOnce(&mut Manifest, &mut BTreeMap<String, StoredTensor>),
) -> PathBuf {
    let (mut m, mut t) = fixture();
    edit(&mut m, &mut t);
    let p = dir.join("model.safetensors");
    std::fs::write(&p, to_bytes(&m, &t).unwrap()).unwrap();
    p
}

#[test]
fn bad_checkpoints_are_refused_naming_the_tensor() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_variant(dir.path(), |_, t| {
        t.remove("trunk.1.bias");
    });
    let e = CandleExpert::load(&p).err().unwrap();
    assert!(
        matches!(&e, EvalError::Checkpoint(CheckpointError::MissingTensor { tensor, .. }) if tensor == "trunk.1.bias"),
        "{e}"
    );
    assert!(e.to_string().contains("trunk.1.bias"), "{e}");

    let p = write_variant(dir.path(), |_, t| {
        let w = t.get_mut("branch.0.weight").unwrap();
        w.shape = vec![JOINTS, 4, WIDTH];
    });
    let e = CandleExpert::load(&p).err().unwrap().to_string();
    assert!(
        e.contains("branch.0.weight") && e.contains("[3, 5, 4]"),
        "{e}"
    );

    let p = write_variant(dir.path(), |_, t| {
        t.get_mut("trunk.0.weight").unwrap().values[5] = f32::NAN;
    });
    let e = CandleExpert::load(&p).err().unwrap().to_string();
    assert!(
        e.contains("trunk.0.weight") && e.contains("non-finite"),
        "{e}"
    );

    let p = write_variant(dir.path(), |_, t| {
        t.insert(
            "trunk.9.weight".into(),
            StoredTensor {
                shape: vec![1],
                values: vec![0.0],
            },
        );
    });
    let e = CandleExpert::load(&p).err().unwrap().to_string();
    assert!(
        e.contains("trunk.9.weight") && e.contains("not part"),
        "{e}"
    );

    let p = write_variant(dir.path(), |m, _| {
        m.joint_names.pop();
    });
    let e = CandleExpert::load(&p).err().unwrap().to_string();
    assert!(e.contains("joints"), "{e}");

    // Truncated and corrupted files.
    let good = std::fs::read(fixture_path()).unwrap();
    let p = dir.path().join("model.safetensors");
    std::fs::write(&p, &good[..good.len() / 2]).unwrap();
    let e = CandleExpert::load(&p).err().unwrap().to_string();
    assert!(e.contains("not a readable safetensors file"), "{e}");
    let mut bad = good.clone();
    bad[10] = b'!';
    std::fs::write(&p, &bad).unwrap();
    assert!(CandleExpert::load(&p).is_err());
    std::fs::write(&p, b"").unwrap();
    assert!(CandleExpert::load(&p).is_err());
    let e = CandleExpert::load(&dir.path().join("absent"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("absent"), "{e}");
}

#[test]
fn joint_names_and_inputs_are_checked() {
    let file = CheckpointFile::open(&fixture_path()).unwrap();
    let names: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
    let e = file
        .check_joints(Path::new("x"), &names)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("3 joints") && e.contains("2 joints"), "{e}");
    let candle = CandleExpert::load(&fixture_path()).unwrap();
    assert!(candle.predict(&[1.0; 7], &[]).is_err());
    let mut w = probes(1);
    w[3] = f64::NAN;
    assert!(candle.predict(&w, &[]).is_err());
}

/// A gating checkpoint over two experts runs the same in candle and burn: weights and mixture.
#[test]
fn candle_and_burn_agree_on_a_gate() {
    use perceive::checkpoint::{ExpertRef, GateOutput, GatingArchitecture};
    let dir = tempfile::tempdir().unwrap();
    let mut refs = Vec::new();
    for (k, seed) in [7u64, 8].iter().enumerate() {
        let (mut m, _) = fixture();
        let arch = m.expert().unwrap().clone();
        let mut t = perceive_train::network::initial_values(&arch.tensors(), *seed);
        t.values_mut()
            .for_each(|x| x.values.iter_mut().for_each(|v| *v *= 2.0));
        m.seed = *seed;
        let d = dir.path().join(format!("expert{k}"));
        std::fs::create_dir_all(&d).unwrap();
        let bytes = to_bytes(&m, &t).unwrap();
        std::fs::write(d.join("model.safetensors"), &bytes).unwrap();
        refs.push(ExpertRef {
            dir: format!("../expert{k}"),
            sha256: perceive::checkpoint::sha256_hex(&bytes),
        });
    }
    for output in [GateOutput::Softmax, GateOutput::Linear] {
        let arch = GatingArchitecture {
            features: 2,
            hidden: vec![6],
            experts: 2,
            output,
        };
        let (base, _) = fixture();
        let mut t = perceive_train::network::initial_values(&arch.tensors(), 11);
        t.values_mut()
            .for_each(|x| x.values.iter_mut().for_each(|v| *v *= 3.0));
        let m = Manifest {
            kind: ModelKind::Gating,
            architecture: Architecture::Gating(arch),
            feature_names: vec!["rod_length_m".into(), "rod_radius_m".into()],
            normalisation: Normalisation {
                input_mean: Vec::new(),
                input_std: Vec::new(),
                feature_mean: vec![0.2, 0.02],
                feature_std: vec![0.05, 0.005],
                ..base.normalisation.clone()
            },
            experts: refs.clone(),
            ..base
        };
        let gate_dir = dir.path().join("gate");
        std::fs::create_dir_all(&gate_dir).unwrap();
        std::fs::write(
            gate_dir.join("model.safetensors"),
            to_bytes(&m, &t).unwrap(),
        )
        .unwrap();
        let candle = perceive_eval::CandleGating::load(&gate_dir).unwrap();
        let device = burn::tensor::Device::flex();
        let (gate, _) = perceive_train::checkpoint::load_gating(&gate_dir, &device).unwrap();
        let window = probes(1);
        for features in [[0.23, 0.025], [0.12, 0.01], [0.3, 0.03]] {
            let w = candle.weights(&features).unwrap();
            let fx: Vec<f32> = features
                .iter()
                .zip([0.2, 0.02].iter().zip([0.05, 0.005]))
                .map(|(f, (m, s))| ((f - m) / s) as f32)
                .collect();
            let bw = gate
                .weights(
                    burn::tensor::Tensor::from_data(
                        burn::tensor::TensorData::new(fx, [1, 2]),
                        &device,
                    ),
                    output,
                )
                .into_data();
            let bw = bw.as_slice::<f32>().unwrap();
            for (a, b) in w.iter().zip(bw) {
                assert!(
                    (a - *b as f64).abs() < 1e-5,
                    "{output:?}: candle {w:?} burn {bw:?}"
                );
            }
            if output == GateOutput::Softmax {
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-5);
            }
            // The mixture is Σ w_e p_e of the experts' own predictions.
            let p = candle.predict(&window, &features).unwrap();
            let e0 = candle.experts[0].predict(&window, &[]).unwrap();
            let e1 = candle.experts[1].predict(&window, &[]).unwrap();
            for c in 0..JOINTS {
                let expected = w[0] * e0[c] + w[1] * e1[c];
                assert!((p[c] - expected).abs() < 1e-9);
            }
        }
    }
    // An expert edited after the gate was trained is refused.
    let e0 = dir.path().join("expert0/model.safetensors");
    let mut bytes = std::fs::read(&e0).unwrap();
    let n = bytes.len();
    bytes[n - 1] ^= 0x01;
    std::fs::write(&e0, &bytes).unwrap();
    let e = perceive_eval::CandleGating::load(&dir.path().join("gate"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("changed since the gate was trained"), "{e}");
}
