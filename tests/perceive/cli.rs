//! The `perceive` binary: `inspect robot` prints the tree and totals; bad input exits non-zero
//! with one clear message; `identify` writes its report deterministically; a recording killed
//! mid-way leaves no half-written file.

use std::process::Command;

use super::common::{cluster_example, repo_path, run_cluster_script, slurm_tasks};

fn perceive() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_perceive"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn inspect_robot_prints_tree_masses_and_base_parameters() {
    let out = perceive()
        .args(["inspect", "robot", "robots/human_arm_7dof.urdf"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for fragment in [
        "degrees of freedom: 7",
        "upper_arm [1.963 kg]",
        "<- elbow_flexion: revolute",
        "grasp [0.000 kg]  <- grasp_fixed: fixed",
        "total mass: 17.92",
        "base parameters: ",
    ] {
        assert!(text.contains(fragment), "missing {fragment:?} in\n{text}");
    }
    let json = perceive()
        .args(["inspect", "robot", "robots/human_arm_7dof.urdf", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["dof"], 7);
    assert_eq!(v["joints"].as_array().unwrap().len(), 7);
    let base = v["base_parameters"].as_u64().unwrap();
    assert!(base > 7 && base < 77);
}

#[test]
fn inspect_bad_urdf_fails_with_one_message() {
    let path = repo_path("tests/fixtures/urdf/unknown_joint_type.urdf");
    let out = perceive()
        .args(["inspect", "robot"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("error: loading robot"), "{err}");
    assert!(
        err.contains("\"slide\"") && err.contains("\"arm\""),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn identify_writes_the_same_report_twice() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sub: &str| {
        let out_dir = dir.path().join(sub);
        let out = perceive()
            .args([
                "identify",
                "--trials",
                "3",
                "--seconds",
                "1",
                "--seed",
                "5",
                "-o",
            ])
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        for f in ["report.md", "densities.svg", "results.json"] {
            assert!(out_dir.join(f).is_file(), "{f} missing");
        }
        (
            std::fs::read(out_dir.join("results.json")).unwrap(),
            std::fs::read(out_dir.join("densities.svg")).unwrap(),
        )
    };
    assert_eq!(run("a"), run("b"));
    let bad = perceive()
        .args(["identify", "--noise", "-1", "-o"])
        .arg(dir.path().join("c"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(
        !dir.path().join("c").exists(),
        "nothing written on bad input"
    );
}

#[test]
fn tune_writes_a_loadable_arm_with_gains_from_its_grid_and_refuses_held_out_rods() {
    let dir = tempfile::tempdir().unwrap();
    let out = perceive()
        .args([
            "tune",
            "--objects",
            "2",
            "--kp",
            "4,8",
            "--ki",
            "3",
            "--kd",
            "0.3",
            "-o",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tuned = perceive::sim::ArmConfig::load(&dir.path().join("arm.toml")).unwrap();
    let original = perceive::sim::ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).unwrap();
    assert_eq!(tuned.joint.len(), original.joint.len());
    let gains: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("gains.json")).unwrap()).unwrap();
    for (j, r) in tuned.joint.iter().zip(gains.as_array().unwrap()) {
        // Either a grid point or the starting gains, whichever tracked better.
        let kp = j.pid.kp;
        let start = original
            .joint
            .iter()
            .find(|o| o.name == j.name)
            .unwrap()
            .pid;
        assert!(
            kp == 4.0 || kp == 8.0 || j.pid == start,
            "{}: {:?}",
            j.name,
            j.pid
        );
        assert!(r["rho_after"].as_f64().unwrap() <= r["rho_before"].as_f64().unwrap());
    }
    perceive::sim::PneumaticArm::new(tuned, 0).expect("the tuned arm builds");
    let held_out = perceive()
        .args(["tune", "--objects", "decoy", "-o"])
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&held_out.stderr);
    assert!(
        !held_out.status.success() && err.contains("held out"),
        "{err}"
    );
}

#[test]
fn adaptive_tune_follows_its_rule_round_by_round() {
    // The seed's procedure on the Mounoud & Bower trial with one rod, two rounds: each joint's
    // first grids are its gains ÷ 2, × 1, × 2; a best point at a border centres the next
    // round's grids on it, an interior one refines them (ratio √2); the chosen gains are the
    // best point scored, never worse than the start.
    let dir = tempfile::tempdir().unwrap();
    let out = perceive()
        .args([
            "tune",
            "--adaptive",
            "--rounds",
            "2",
            "--scenario",
            &repo_path("scenarios/mounoud_bower.toml")
                .display()
                .to_string(),
            "--objects",
            "1",
            "-o",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let original = perceive::sim::ArmConfig::load(&repo_path("robots/pneumatic_arm.toml")).unwrap();
    let rounds: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("rounds.json")).unwrap()).unwrap();
    let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() < 1e-9 * b.max(1.0);
    for joint in rounds.as_array().unwrap() {
        let name = joint["gains"]["joint"].as_str().unwrap();
        let start = original.joint.iter().find(|o| o.name == name).unwrap().pid;
        let rs = joint["rounds"].as_array().unwrap();
        assert!(
            !rs.is_empty() && rs.len() <= 2,
            "{name}: {} rounds",
            rs.len()
        );
        let first = &rs[0]["grids"];
        for (g, c) in [start.kp, start.ki, start.kd].into_iter().enumerate() {
            assert!(
                close(&first[g][0], c / 2.0)
                    && close(&first[g][1], c)
                    && close(&first[g][2], 2.0 * c),
                "{name}: {first}"
            );
        }
        let step = rs[0]["step"].as_str().unwrap();
        let border = !rs[0]["at_border"].as_array().unwrap().is_empty();
        match (border, step) {
            (true, "shift") => {
                let (next, best) = (&rs[1]["grids"], rs[0]["best"].as_array().unwrap());
                for (g, b) in best.iter().enumerate() {
                    assert!(close(&next[g][1], b.as_f64().unwrap()), "{name}");
                }
            }
            (false, "refine") => {
                let kp = rs[0]["best"][0].as_f64().unwrap();
                assert!(close(&rs[1]["grids"][0][2], kp * 2f64.sqrt()), "{name}");
            }
            other => panic!("{name}: round 1 {other:?}"),
        }
        let last = rs.last().unwrap()["step"].as_str().unwrap();
        assert!(
            matches!(last, "stop" | "kept at the border"),
            "{name}: {last}"
        );
        assert_eq!(
            joint["interior"].as_bool().unwrap(),
            last == "stop",
            "{name}"
        );
        assert!(
            joint["gains"]["rho_after"].as_f64().unwrap()
                <= joint["gains"]["rho_before"].as_f64().unwrap()
        );
    }
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("adaptive search's rounds"), "{md}");
    perceive::sim::ArmConfig::load(&dir.path().join("arm.toml")).expect("the tuned arm loads");
    // --adaptive scales the starting gains and refuses to shard.
    let sharded = perceive()
        .args(["tune", "--adaptive", "--shard", "0/2", "-o"])
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    assert!(!sharded.status.success());
}

#[test]
fn tune_sharded_joint_by_joint_writes_the_whole_searchs_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let grid = [
        "--objects",
        "2",
        "--kp",
        "4,8",
        "--ki",
        "1,3",
        "--kd",
        "0.3",
    ];
    let at = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let ok = |args: &[&str]| {
        let out = perceive().args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    ok(&[&["tune"], &grid[..], &["-o", &at("whole")]].concat());
    let joints = perceive::sim::ArmConfig::load(&repo_path("robots/pneumatic_arm.toml"))
        .unwrap()
        .joint
        .len();
    for j in 0..joints {
        let (joint, parts) = (j.to_string(), at(&format!("parts{j}")));
        let after = at(&format!("stage{}", j.wrapping_sub(1)));
        for k in 0..3 {
            let shard = format!("{k}/3");
            let mut args = vec!["tune"];
            args.extend(grid);
            args.extend(["--joint", &joint, "--shard", &shard, "-o", &parts]);
            if j > 0 {
                args.extend(["--after", &after]);
            }
            ok(&args);
        }
        ok(&["tune-merge", &parts, "-o", &at(&format!("stage{j}"))]);
    }
    let last = dir.path().join(format!("stage{}", joints - 1));
    for f in ["arm.toml", "gains.json", "report.md"] {
        let whole = std::fs::read(dir.path().join("whole").join(f)).unwrap();
        assert!(std::fs::read(last.join(f)).unwrap() == whole, "{f} differs");
    }
    // Refused: a joint out of turn, a stage of another grid, a missing shard.
    let refused = |args: &[&str], expected: &str| {
        let out = perceive().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(expected) && !err.contains("panicked"),
            "{err}"
        );
    };
    let stage0 = at("stage0");
    refused(
        &[
            &["tune"],
            &grid[..],
            &[
                "--joint",
                "3",
                "--shard",
                "0/2",
                "--after",
                &stage0,
                "-o",
                &at("x"),
            ],
        ]
        .concat(),
        "next joint is 1",
    );
    refused(
        &[
            "tune",
            "--objects",
            "2",
            "--kp",
            "5",
            "--ki",
            "1",
            "--kd",
            "0.3",
            "--shard",
            "0/2",
            "--after",
            &stage0,
            "-o",
            &at("x"),
        ],
        "another search",
    );
    refused(
        &["tune-merge", &at("parts0/part-0-of-3.json"), "-o", &at("x")],
        "shard 1/3 is missing",
    );
    assert!(!dir.path().join("x").exists());
}

/// Printing into a closed pipe ends the process quietly (no panic message).
#[cfg(unix)]
#[test]
fn a_closed_pipe_does_not_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["inspect", "robot", "robots/pneumatic_humanoid_38.urdf"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // close the reading end before the tree is printed
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_killed_recording_leaves_no_half_written_file() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let record = |out: &std::path::Path| {
        let mut c = perceive();
        c.args([
            "record",
            "--scenario",
            "scenarios/mounoud_bower.toml",
            "--object",
            "3",
            "--seconds",
            "4",
            "--camera-frames",
            "4",
            "-o",
        ])
        .arg(out);
        c
    };
    let start = std::time::Instant::now();
    let whole = dir.path().join("whole.mcap");
    assert!(record(&whole).status().unwrap().success());
    let took = start.elapsed();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    let mut kills = 0;
    for round in 0..5 {
        let out = dir.path().join(format!("killed/{round}.mcap"));
        let after = took.mul_f64(rng.random_range(0.05..0.95));
        let ended = perceive_test_support::run_killed(&mut record(&out), after).unwrap();
        kills += usize::from(ended.is_none());
        if let Some(status) = ended {
            assert!(status.success() && out.is_file(), "round {round}: {status}");
        }
        let (_, failures) = perceive_test_support::check_outputs(&dir.path().join("killed"));
        assert!(
            failures.is_empty(),
            "round {round}: {}",
            failures.join("\n")
        );
    }
    assert!(kills >= 1, "no recording was killed (one takes {took:?})");
}

#[test]
fn the_slurm_example_of_the_gain_search_tunes_joint_by_joint_to_the_whole_searchs_arm() {
    let doc = std::fs::read_to_string(repo_path("docs/cluster.md")).unwrap();
    let (shards, merge) = (
        cluster_example("tune-shards.sbatch"),
        cluster_example("tune-merge.sbatch"),
    );
    let tasks = slurm_tasks(&shards);
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work").to_str().unwrap().to_string();
    let grid = "--objects 2 --kp 4,8 --ki 3 --kd 0.3";
    let run = |script: &str, env: &[(&str, String)]| {
        let mut all = vec![("WORK", work.clone()), ("GRID", grid.to_string())];
        all.extend(env.iter().cloned());
        run_cluster_script(script, &all);
    };
    let joints = perceive::sim::ArmConfig::load(&repo_path("robots/pneumatic_arm.toml"))
        .unwrap()
        .joint
        .len();
    assert!(
        doc.contains(&format!("for joint in $(seq 0 {})", joints - 1)),
        "the chain covers every joint"
    );
    for joint in 0..joints {
        for task in 0..tasks {
            run(
                &shards,
                &[
                    ("JOINT", joint.to_string()),
                    ("SLURM_ARRAY_TASK_ID", task.to_string()),
                    ("SLURM_ARRAY_TASK_COUNT", tasks.to_string()),
                ],
            );
        }
        run(&merge, &[("JOINT", joint.to_string())]);
    }
    let whole = dir.path().join("whole");
    let out = perceive()
        .arg("tune")
        .args(grid.split(' '))
        .arg("-o")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = dir.path().join(format!("work/stage{}", joints - 1));
    for f in ["arm.toml", "gains.json", "report.md"] {
        assert!(
            std::fs::read(last.join(f)).unwrap() == std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}
