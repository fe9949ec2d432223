//! Training runs end to end on short simulated recordings: reproducible bytes, resuming after a
//! pause gives the uninterrupted run's checkpoint, a diverging run keeps its last good
//! checkpoint, and the gate learns to pick the expert of the held rod.

use std::collections::BTreeMap;
use std::path::Path;

use perceive::checkpoint::{CheckpointFile, WEIGHTS_FILE};
use perceive::dataset::DatasetWriter;
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[path = "support/record.rs"]
mod support;
use support::{experts_of, record, repo, small_config_text};

fn small_config() -> RunConfig {
    toml::from_str(&small_config_text(4)).unwrap()
}

#[test]
fn expert_runs_are_reproducible_and_resumable() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("obj1.mcap");
    record(&data, "1", 60.0, 1);
    let config = small_config();
    let a = dir.path().join("a");
    let r = perceive_train::expert::train_expert(
        &config,
        std::slice::from_ref(&data),
        &a,
        Session::default(),
        false,
    )
    .unwrap();
    assert_eq!(r.epochs, 4);
    // It learns: better than predicting the mean on held-out time blocks, and the physics
    // baseline was fitted on the same windows.
    assert!(r.network.overall_r > 0.3, "r = {}", r.network.overall_r);
    let physics = r.physics.as_ref().unwrap();
    assert!(physics.overall_r > 0.3, "physics r = {}", physics.overall_r);
    for f in [
        "model.safetensors",
        "config.toml",
        "train.log",
        "report.md",
        "loss.svg",
        "metrics.json",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
    assert!(
        !a.join("resume").exists(),
        "a finished run leaves no resume state"
    );
    let file = CheckpointFile::open(&a).unwrap();
    assert_eq!(file.manifest.epochs, r.best_epoch + 1);
    assert!(file.manifest.metrics["pearson_r"] > 0.3);

    // Same command, same bytes.
    let b = dir.path().join("b");
    perceive_train::expert::train_expert(
        &config,
        std::slice::from_ref(&data),
        &b,
        Session::default(),
        false,
    )
    .unwrap();
    let weights = |d: &Path| std::fs::read(d.join(WEIGHTS_FILE)).unwrap();
    assert!(weights(&a) == weights(&b), "two identical runs differ");

    // Paused after 2 epochs, then resumed: the uninterrupted run's checkpoint.
    let c = dir.path().join("c");
    let pause = Session {
        resume: false,
        pause_after: Some(2),
    };
    perceive_train::expert::train_expert(&config, std::slice::from_ref(&data), &c, pause, false)
        .unwrap();
    assert!(c.join("resume/state.json").is_file());
    let resume = Session {
        resume: true,
        pause_after: None,
    };
    perceive_train::expert::train_expert(&config, std::slice::from_ref(&data), &c, resume, false)
        .unwrap();
    assert!(
        weights(&a) == weights(&c),
        "resumed run differs from the uninterrupted one"
    );
    let log = std::fs::read_to_string(c.join("train.log")).unwrap();
    assert!(
        log.contains("paused after epoch 2") && log.contains("resumed after epoch 2"),
        "{log}"
    );

    // A diverging continuation stops, says so, and keeps the last good checkpoint.
    let d = dir.path().join("d");
    perceive_train::expert::train_expert(&config, std::slice::from_ref(&data), &d, pause, false)
        .unwrap();
    let good = weights(&d);
    let mut wild = config.clone();
    wild.training.learning_rate = 1e30;
    wild.training.schedule = perceive_train::config::Schedule::Constant;
    wild.training.clip_norm = 0.0;
    let e = perceive_train::expert::train_expert(&wild, &[data], &d, resume, false)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("diverged") && e.contains("kept the checkpoint of epoch"),
        "{e}"
    );
    assert!(weights(&d) == good, "the good checkpoint was overwritten");
    CheckpointFile::open(&d).unwrap();
}

#[test]
fn gate_picks_the_expert_of_the_held_rod() {
    let dir = tempfile::tempdir().unwrap();
    let config = small_config();
    let (experts, datasets) = experts_of(dir.path(), &["1", "3"], 40.0, &config);
    let mut gate_config = config.clone();
    gate_config.training.epochs = 6;
    gate_config.training.learning_rate = 1e-2;
    let out = dir.path().join("gate");
    let r = perceive_train::gating::train_gating(
        &gate_config,
        &experts,
        &datasets,
        &out,
        Session::default(),
    )
    .unwrap();
    // Each rod's windows weight its own expert most.
    assert!(
        r.per_dataset[0].mean_weights[0] > r.per_dataset[0].mean_weights[1],
        "{:?}",
        r.per_dataset
    );
    assert!(
        r.per_dataset[1].mean_weights[1] > r.per_dataset[1].mean_weights[0],
        "{:?}",
        r.per_dataset
    );
    let file = CheckpointFile::open(&out).unwrap();
    assert_eq!(file.manifest.experts.len(), 2);
    // The gate checkpoint runs in candle-free evaluation too, on a recording it never saw.
    let held_out = dir.path().join("obj2.mcap");
    record(&held_out, "2", 15.0, 9);
    let e = perceive_train::gating::evaluate(&out, &held_out).unwrap();
    assert_eq!(e.mean_weights.len(), 2);
    assert!(e.metrics.overall_r > 0.2, "{:?}", e.metrics);
    // Held out by construction: the gate's and its experts' training recordings are in
    // sample, by digest, and the held-out table of the report lists only the others.
    assert!(!e.in_sample);
    let seen = perceive_train::gating::evaluate(&out, &datasets[1]).unwrap();
    assert!(seen.in_sample);
    let copy = dir.path().join("renamed.mcap");
    std::fs::copy(&datasets[0], &copy).unwrap();
    let renamed = perceive_train::gating::evaluate(&experts[0], &copy).unwrap();
    assert!(
        renamed.in_sample,
        "a renamed copy is still the expert's own data"
    );
    let report = dir.path().join("evaluation");
    std::fs::create_dir_all(&report).unwrap();
    let results = vec![(out.clone(), e), (out.clone(), seen)];
    perceive_train::report::write_evaluation(&report, &results).unwrap();
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    let (held, rest) = md.split_once("## In sample").expect("an in-sample section");
    assert!(
        held.contains("obj2.mcap") && !held.contains("obj3.mcap"),
        "{md}"
    );
    assert!(
        rest.contains("obj3.mcap") && rest.contains("in sample"),
        "{md}"
    );
}

#[test]
fn bad_configs_and_datasets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[training]\nepochs = 0\n").unwrap();
    let e = format!("{:#}", RunConfig::load(&cfg).err().unwrap());
    assert!(e.contains("epochs") && e.contains("bad.toml"), "{e}");
    std::fs::write(&cfg, "[training]\nlearning_rat = 1.0\n").unwrap();
    let e = format!("{:#}", RunConfig::load(&cfg).err().unwrap());
    assert!(e.contains("learning_rat"), "{e}");
    let missing = dir.path().join("missing.mcap");
    let e = perceive_train::expert::train_expert(
        &small_config(),
        &[missing],
        &dir.path().join("o"),
        Session::default(),
        false,
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("missing.mcap"), "{e:#}");
    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"not an mcap file at all").unwrap();
    let e = perceive_train::expert::train_expert(
        &small_config(),
        &[garbage],
        &dir.path().join("o"),
        Session::default(),
        false,
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("garbage.mcap"), "{e:#}");
    assert!(!dir.path().join("o").join(WEIGHTS_FILE).exists());
}

/// A bag in the common public form (JointState positions in rad, velocities, torques as
/// efforts; accelerations by differences) trains with `input_form = "position_velocity_acceleration"`:
/// rigid-body torques of the 7-DoF human arm along smooth motions are learned.
#[test]
fn position_velocity_effort_bags_train_the_same_way() {
    use perceive::dynamics::{load_urdf_file, rnea};
    let dir = tempfile::tempdir().unwrap();
    let model = load_urdf_file(repo("robots/human_arm_7dof.urdf")).unwrap();
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let n = model.dof();
    let path = dir.path().join("arm.mcap");
    let mut writer = DatasetWriter::create(&path, BTreeMap::new()).unwrap();
    let mut data = model.data();
    let dt = 0.01;
    for k in 0..6000 {
        let t = k as f64 * dt;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            // Two incommensurate sines per joint.
            let (w1, w2) = (0.7 + 0.13 * j as f64, 1.9 + 0.07 * j as f64);
            q[j] = 0.6 * (w1 * t).sin() + 0.3 * (w2 * t + j as f64).sin();
            qd[j] = 0.6 * w1 * (w1 * t).cos() + 0.3 * w2 * (w2 * t + j as f64).cos();
            qdd[j] = -0.6 * w1 * w1 * (w1 * t).sin() - 0.3 * w2 * w2 * (w2 * t + j as f64).sin();
        }
        let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
        writer
            .joint_states(
                perceive::dataset::topics::JOINT_STATES,
                &perceive::dataset::messages::JointState {
                    stamp_ns: (t * 1e9).round() as u64,
                    name: names.clone(),
                    position: q,
                    velocity: qd,
                    effort: tau.as_slice().to_vec(),
                },
            )
            .unwrap();
    }
    writer.finish().unwrap();
    let mut config = small_config();
    config.physics = None;
    config.data.input_form = perceive::checkpoint::InputForm::PositionVelocityAcceleration;
    config.network.trunk = vec![64];
    config.training.epochs = 60;
    config.training.batch = 64;
    config.training.learning_rate = 3e-3;
    let out = dir.path().join("run");
    let r = perceive_train::expert::train_expert(
        &config,
        std::slice::from_ref(&path),
        &out,
        Session::default(),
        false,
    )
    .unwrap();
    // Shoulder torques (gravity-dominated) are fitted closely; the mean over joints well.
    assert!(r.network.overall_r > 0.8, "r = {:?}", r.network);
    assert!(
        r.network.pearson_r[0] > 0.95 && r.network.pearson_r[1] > 0.9,
        "{:?}",
        r.network
    );
    let file = CheckpointFile::open(&out).unwrap();
    assert_eq!(
        file.manifest.input_form,
        perceive::checkpoint::InputForm::PositionVelocityAcceleration
    );
    assert_eq!(file.manifest.expert().unwrap().width, 3);
}

/// Trains an expert on `data` into `out` in one session; the error as its whole chain.
fn train_session(
    config: &RunConfig,
    data: &Path,
    out: &Path,
    resume: bool,
    pause_after: Option<usize>,
) -> Result<(), String> {
    let session = Session {
        resume,
        pause_after,
    };
    perceive_train::expert::train_expert(config, &[data.to_path_buf()], out, session, false)
        .map(|_| ())
        .map_err(|e| format!("{e:#}"))
}

/// A folder holding 20 s of recording (`obj1.mcap`) and the small configuration without the
/// physics model.
fn twenty_seconds_without_physics() -> (tempfile::TempDir, std::path::PathBuf, RunConfig) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("obj1.mcap");
    record(&data, "1", 20.0, 1);
    let mut config = small_config();
    config.physics = None;
    (dir, data, config)
}

/// Resuming with another architecture, or from damaged state, is an error, not a panic.
#[test]
fn resume_state_is_checked() {
    let (dir, data, config) = twenty_seconds_without_physics();
    let out = dir.path().join("run");
    let run = |c: &RunConfig, resume: bool, pause_after: Option<usize>| {
        train_session(c, &data, &out, resume, pause_after)
    };
    run(&config, false, Some(1)).unwrap();
    let mut other = config.clone();
    other.network.trunk = vec![16];
    let e = run(&other, true, None).err().unwrap();
    assert!(e.contains("trunk.0"), "{e}");
    // The state of epoch 1 names its own weights file.
    std::fs::write(out.join("resume/model-1.safetensors"), b"damaged").unwrap();
    let e = run(&config, true, None).err().unwrap();
    assert!(e.contains("resume/model-1.safetensors"), "{e}");
}

/// A finished run killed while it removes its resume state leaves the weights and optimiser
/// files without `state.json` (which goes first): `--resume` then trains afresh to the same
/// model instead of looking for the removed files, and clears the leftovers.
#[test]
fn leftovers_of_removed_resume_state_are_not_resumed_from() {
    let (dir, data, mut config) = twenty_seconds_without_physics();
    config.training.epochs = 2;
    let run = |out: &Path, resume: bool| train_session(&config, &data, out, resume, None);
    let whole = dir.path().join("whole");
    run(&whole, false).unwrap();
    assert!(!whole.join("resume").exists());

    let killed = dir.path().join("killed");
    run(&killed, false).unwrap();
    let resume = killed.join("resume");
    std::fs::create_dir_all(&resume).unwrap();
    std::fs::write(resume.join("model-2.safetensors"), b"half removed").unwrap();
    std::fs::write(resume.join("optimizer-2.bpk"), b"half removed").unwrap();
    run(&killed, true).unwrap();
    assert!(!resume.exists(), "the leftovers were not removed");
    assert_eq!(
        std::fs::read(killed.join(WEIGHTS_FILE)).unwrap(),
        std::fs::read(whole.join(WEIGHTS_FILE)).unwrap(),
        "training afresh over the leftovers gave another model"
    );
}

/// `perceive-train emi`: the fit through the differentiable EMI layer lowers its surrogate
/// loss on real fixations, writes settings the core reads, is repeatable, and refuses bad input.
#[test]
fn emi_fit_lowers_its_loss_and_writes_core_settings() {
    let dir = tempfile::tempdir().unwrap();
    let config = perceive_train::emi::EmiFitConfig {
        epochs: 6,
        max_side: 96,
        ..Default::default()
    };
    let nus = repo("tests/fixtures/saliency-nus-scene");
    let run = |out: &Path| perceive_train::emi::fit(&nus, None, &config, out).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let report = run(&a);
    run(&b);
    assert_eq!(report.images, 8);
    let (first, last) = (report.loss[0], *report.loss.last().unwrap());
    assert!(last < first, "loss {first} → {last}");
    for f in ["metrics.json", "emi.toml", "report.md", "loss.svg"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between runs"
        );
    }
    let text = std::fs::read_to_string(a.join("emi.toml")).unwrap();
    let settings: perceive::saliency::EmiSettings = toml::from_str(&text).unwrap();
    settings.validate().unwrap();
    assert_ne!(settings.eta_w, 100.0, "the fit moved η_w");
    assert!(report.metrics.iter().any(|(k, _, _)| k == "2afc"));

    // bad input: a config out of range names the field and the file; a dataset of maps only
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "eta_theta = 0.0\n").unwrap();
    let e = perceive_train::emi::EmiFitConfig::load(&bad).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("bad.toml") && msg.contains("eta_theta"),
        "{msg}"
    );
    let maps_only = dir.path().join("maps");
    std::fs::create_dir_all(maps_only.join("stimuli")).unwrap();
    std::fs::create_dir_all(maps_only.join("fixation_maps")).unwrap();
    let mit = repo("tests/fixtures/saliency-mit1003");
    for sub in ["stimuli", "fixation_maps"] {
        std::fs::copy(
            mit.join(sub).join("i1000274881.jpg"),
            maps_only.join(sub).join("i1000274881.jpg"),
        )
        .unwrap();
    }
    let e = perceive_train::emi::fit(&maps_only, None, &config, &dir.path().join("c")).unwrap_err();
    assert!(
        format!("{e:#}").contains("no stimulus has fixation points"),
        "{e:#}"
    );
}

/// Seed 5.2.2: on enough data the network fits the pressure differences better than the
/// parametric physics model fitted on the same windows (the seed: r 0.97 against 0.91).
#[test]
fn the_network_fits_better_than_the_physics_model() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("obj3.mcap");
    record(&data, "3", 300.0, 3);
    let mut config: RunConfig = toml::from_str(&small_config_text(20)).unwrap();
    config.network.branch = vec![10, 5];
    config.network.trunk = vec![240, 70];
    config.data.block_seconds = 5.0;
    config.training.batch = 256;
    config.training.patience = 6;
    let r = perceive_train::expert::train_expert(
        &config,
        std::slice::from_ref(&data),
        &dir.path().join("expert"),
        Session::default(),
        false,
    )
    .unwrap();
    let physics = r.physics.as_ref().unwrap().overall_r;
    eprintln!(
        "network r {:.3}, physics r {physics:.3}",
        r.network.overall_r
    );
    assert!(
        r.network.overall_r > physics,
        "network r {} against the physics model's {physics}",
        r.network.overall_r
    );
}
