//! Chapter 4's simulations reproduce the seed's qualitative findings: learning shrinks the drop
//! and the decoy is over-lifted (Simulations I, II), both densities are learned from compound
//! objects, the right grasp is chosen for hammering and for tapping (III, IV), acceleration noise
//! erodes the learning effect more than torque noise (4.4.5); the command repeats byte for byte
//! and names bad configuration entries.

use std::process::Command;

use super::common::{cluster_example, run_cluster_script, slurm_tasks};

use perceive::affordance::grasp::Grasp;
use perceive::affordance::sensitivity::{NoisySignal, Sensitivity};
use perceive::affordance::{AffordanceConfig, Lab};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn lab(config: &AffordanceConfig) -> Lab {
    let mut config = config.clone();
    config.arm.urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(&config.arm.urdf);
    config.lab().unwrap()
}

#[test]
fn simulation_one_learns_from_the_rods_and_lifts_the_decoy() {
    let config = AffordanceConfig::default();
    let s = config
        .sim1
        .run(&lab(&config), &mut ChaCha8Rng::seed_from_u64(1))
        .unwrap();
    let k = config.sim1.lengths.len();
    let drops: Vec<f64> = s.trials[..k].iter().map(|t| t.displacement).collect();
    // every training rod drops, and by less each time although each is heavier
    assert!(drops.iter().all(|d| *d < 0.0), "{drops:?}");
    assert!(
        drops.windows(2).all(|w| w[1].abs() < w[0].abs()),
        "{drops:?}"
    );
    assert!(s.trials[..k]
        .windows(2)
        .all(|w| w[1].true_mass > w[0].true_mass));
    // the belief moves toward the true density and narrows (Figure 4.3)
    let truth = config.sim1.material.density;
    let error = |b: usize| (s.beliefs[b].mean[0] - truth).abs();
    assert!((1..=k).all(|b| error(b) < error(b - 1)));
    assert!(error(k) < 0.2 * error(0), "{:?}", s.beliefs[k]);
    assert!((1..=k).all(|b| s.beliefs[b].sd[0] < s.beliefs[b - 1].sd[0]));
    // the decoy is lifted, far above the last rod's displacement (Figure 4.4)
    let decoy = s.trials[k].displacement;
    assert!(decoy > 0.03 && decoy > 3.0 * drops[k - 1].abs(), "{decoy}");
}

#[test]
fn simulation_two_learns_both_densities_and_over_lifts_the_decoy() {
    let config = AffordanceConfig::default();
    let s = config
        .sim2
        .run(&lab(&config), &mut ChaCha8Rng::seed_from_u64(1))
        .unwrap();
    let trained = 2 * config.sim2.repeats;
    let belief = &s.beliefs[trained];
    for (i, truth) in s.true_densities.iter().enumerate() {
        let relative = (belief.mean[i] - truth).abs() / truth;
        assert!(relative < 0.25, "{}: {belief:?}", s.materials[i]);
        assert!(belief.sd[i] < 0.1 * s.beliefs[0].sd[i]);
    }
    // every object is a compound of both materials
    for o in config.sim2.objects().unwrap() {
        let colours: std::collections::BTreeSet<[u8; 3]> =
            o.parts.iter().map(|p| p.colour).collect();
        assert_eq!(colours.len(), 2);
    }
    // equal masses, and the decoy's lift exceeds the last training object's displacement
    assert!(s
        .trials
        .iter()
        .all(|t| (t.true_mass - s.trials[0].true_mass).abs() < 1e-9));
    let decoy = s.trials[trained].displacement;
    assert!(decoy > 0.0 && decoy > 1.5 * s.trials[trained - 1].displacement.abs());
    // and is smaller than Simulation I's decoy response, as in the seed
    let s1 = config
        .sim1
        .run(&lab(&config), &mut ChaCha8Rng::seed_from_u64(1))
        .unwrap();
    assert!(decoy < s1.trials.last().unwrap().displacement);
}

#[test]
fn the_grasp_is_chosen_for_the_task_after_training_alone() {
    let config = AffordanceConfig::default();
    let r = config
        .grasp
        .run(&lab(&config), &config.sim2, |i| {
            ChaCha8Rng::seed_from_u64(100 + i as u64)
        })
        .unwrap();
    let (hammer, tap) = (&r.tasks[0], &r.tasks[1]);
    assert_eq!(hammer.correct, Grasp::WoodEnd);
    assert_eq!(tap.correct, Grasp::SteelEnd);
    let (low, high) = (&hammer.curves[0].1, &hammer.curves[1].1);
    // the prior was solved to make hammering a coin toss
    assert!((low[0].p_correct - 0.5).abs() < 1e-6);
    // the fast learner is right after one trial; the slow one gets there
    assert!(high[1].p_correct > 0.9, "{high:?}");
    assert!(low.last().unwrap().p_correct > 0.85, "{low:?}");
    assert!(low.last().unwrap().p_correct > low[0].p_correct);
    // tapping starts elsewhere from the same prior and ends right at both rates
    assert!((tap.curves[0].1[0].p_correct - 0.5).abs() > 0.05);
    for (_, c) in &tap.curves {
        assert!(
            c.last().unwrap().p_correct > c[0].p_correct.max(0.9),
            "{c:?}"
        );
    }
}

#[test]
fn sampled_densities_are_seeded_and_still_learn() {
    let config = AffordanceConfig {
        density_choice: perceive::affordance::DensityChoice::Sample,
        ..AffordanceConfig::default()
    };
    let lab = lab(&config);
    let run = |seed| {
        config
            .sim1
            .run(&lab, &mut ChaCha8Rng::seed_from_u64(seed))
            .unwrap()
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert_eq!(a, b);
    assert_ne!(a.trials[0].believed_mass, c.trials[0].believed_mass);
    // the belief still closes on the truth, and the decoy is still lifted
    let truth = config.sim1.material.density;
    let k = config.sim1.lengths.len();
    assert!((a.beliefs[k].mean[0] - truth).abs() < 0.3 * (a.beliefs[0].mean[0] - truth).abs());
    assert!(a.trials[k].displacement > 0.0);
}

#[test]
fn acceleration_noise_erodes_learning_more_than_torque_noise() {
    let config = AffordanceConfig::default();
    let analysis = Sensitivity {
        levels: vec![0.0, 10.0],
        seeds: 2,
    };
    let r = analysis
        .run(&lab(&config), &config.sim1, 3, &|| {})
        .unwrap();
    let curve = |s: NoisySignal| r.curves.iter().find(|c| c.signal == s).unwrap();
    let (acc, tau) = (curve(NoisySignal::Acceleration), curve(NoisySignal::Torque));
    assert!(acc.mean[0] == 1.0 && tau.mean[0] == 1.0);
    assert!(acc.mean[1] < 0.3, "{acc:?}");
    assert!(tau.mean[1] > 0.8, "{tau:?}");
    assert!(r.reference_evidence > 0.1);
    // every signal has a curve that starts at the noiseless run's index
    assert_eq!(r.curves.len(), 4);
    assert!(r
        .curves
        .iter()
        .all(|c| c.mean[0] == 1.0 && c.index[1].len() == 2));
}

fn perceive(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run perceive")
}

#[test]
fn the_command_repeats_byte_for_byte_and_writes_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let o = perceive(&[
            "affordance",
            "sim1",
            "--seed",
            "4",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in [
        "results.json",
        "report.md",
        "belief.svg",
        "displacement.svg",
        "decoy.svg",
    ] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty() && x == y, "{f} differs");
    }
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(
        report.contains("**yes**") && !report.contains("NaN"),
        "{report}"
    );
    let other = dir.path().join("c");
    let o = perceive(&[
        "affordance",
        "sim1",
        "--seed",
        "5",
        "-o",
        other.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_ne!(
        std::fs::read(a.join("results.json")).unwrap(),
        std::fs::read(other.join("results.json")).unwrap(),
        "the seed must reach the sensor noise"
    );
}

#[test]
fn bad_configurations_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("[sim1]\neta = -1.0\n", vec!["sim1.eta", "positive"]),
        ("[simulation]\ndt = 0.003\ncontrol_period = 0.01\n", vec!["simulation.control_period"]),
        ("[sim1]\nlenghts = [0.1]\n", vec!["lenghts", ":2:1"]),
        ("[arm]\nurdf = \"robots/missing.urdf\"\n", vec!["robots/missing.urdf"]),
        ("[arm.posture]\nelbow = 0.1\n", vec!["arm.posture", "elbow"]),
        ("[grasp.hammering]\nname = \"h\"\nimpulse = 0.0\nduration = 0.3\nalpha = 1.0\nraise = { elbow_flexion = -0.5 }\n", vec!["grasp.hammering.impulse"]),
        ("[noise]\ngeometry = nan\n", vec!["noise.geometry"]),
        ("[sim2.steel]\nname = \"s\"\ncolour = [150, 105, 61]\ndensity = 7850.0\n", vec!["sim2.wood.colour", "cannot tell"]),
    ];
    for (i, (text, fragments)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let sub = if i == 5 { "sim3" } else { "sim1" };
        let o = perceive(&[
            "affordance",
            sub,
            "--config",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && !err.contains("panicked"), "{err}");
        for f in fragments {
            assert!(err.contains(f), "case {i}: missing {f:?} in {err}");
        }
        assert!(!out.join("results.json").exists(), "case {i} wrote results");
    }
    let o = perceive(&[
        "affordance",
        "sim2",
        "--config",
        "no/such.toml",
        "-o",
        "/tmp/x",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("no/such.toml"), "{err}");
}

/// Every file in `dir` by name.
fn files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_sensitivity_sweep_as_three_shards_merges_into_the_whole_runs_report() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("small.toml");
    std::fs::write(&config, "[sensitivity]\nlevels = [0.0, 10.0]\nseeds = 2\n").unwrap();
    let config = config.to_str().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let ok = |o: std::process::Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let sweep = [
        "affordance",
        "sensitivity",
        "--config",
        config,
        "--seed",
        "3",
    ];
    ok(perceive(&[&sweep[..], &["-o", &path("whole")]].concat()));
    for k in 0..3 {
        let shard = format!("{k}/3");
        ok(perceive(
            &[&sweep[..], &["--shard", &shard, "-o", &path("parts")]].concat(),
        ));
    }
    ok(perceive(&[
        "affordance",
        "merge",
        &path("parts"),
        "-o",
        &path("merged"),
    ]));
    let (whole, merged) = (
        files(&dir.path().join("whole")),
        files(&dir.path().join("merged")),
    );
    assert_eq!(
        whole.keys().collect::<Vec<_>>(),
        merged.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &whole {
        assert!(merged[name] == *bytes, "{name} differs");
    }
    // A missing shard, and a shard of another sweep, are named.
    let refused = |args: &[&str], expected: &str| {
        let o = perceive(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(expected) && !err.contains("panicked"),
            "{err}"
        );
    };
    let part = |k: usize| path(&format!("parts/part-{k}-of-3.json"));
    refused(
        &["affordance", "merge", &part(0), &part(2), "-o", &path("m")],
        "shard 1/3 is missing",
    );
    ok(perceive(&[
        "affordance",
        "sensitivity",
        "--config",
        config,
        "--seed",
        "4",
        "--shard",
        "1/3",
        "-o",
        &path("other"),
    ]));
    refused(
        &[
            "affordance",
            "merge",
            &part(0),
            &path("other/part-1-of-3.json"),
            &part(2),
            "-o",
            &path("m"),
        ],
        "another analysis",
    );
    assert!(!dir.path().join("m").exists());
}

#[test]
fn the_slurm_example_of_the_sweep_runs_its_shards_and_merge() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("small.toml");
    std::fs::write(&config, "[sensitivity]\nlevels = [0.0, 10.0]\nseeds = 1\n").unwrap();
    let at = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let shards = cluster_example("sensitivity-shards.sbatch");
    let tasks = slurm_tasks(&shards);
    for task in 0..tasks {
        run_cluster_script(
            &shards,
            &[
                ("SLURM_ARRAY_TASK_ID", task.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", tasks.to_string()),
                ("CONFIG", at("small.toml")),
                ("SEED", "3".into()),
                ("PARTS", at("parts")),
            ],
        );
    }
    run_cluster_script(
        &cluster_example("sensitivity-merge.sbatch"),
        &[("PARTS", at("parts")), ("REPORT", at("merged"))],
    );
    let whole = perceive(&[
        "affordance",
        "sensitivity",
        "--config",
        &at("small.toml"),
        "--seed",
        "3",
        "-o",
        &at("whole"),
    ]);
    assert!(whole.status.success());
    assert!(files(&dir.path().join("whole")) == files(&dir.path().join("merged")));
}
