//! `perceive oculomotor saccades`: the infomax eye's saccades are written repeatably, speed up
//! with amplitude and saturate below the main sequence's ceiling; bad parameters are named.

use std::process::Command;

fn perceive(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run perceive")
}

/// Runs `perceive` and asserts success, showing stderr otherwise.
fn ok(args: &[&str]) {
    let o = perceive(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `perceive`, asserts failure without a panic, and that stderr names every fragment.
fn fails_naming(args: &[&str], fragments: &[&str]) {
    let o = perceive(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !err.contains("panicked"), "{err}");
    for f in fragments {
        assert!(err.contains(f), "missing {f:?} in {err}");
    }
}

/// Writes the first saccade of `model_dir`'s results as a recording (trial `name`) to `path`.
fn write_recording(model_dir: &std::path::Path, name: &str, path: &std::path::Path) {
    let v = results(model_dir);
    let mut csv = String::from("trial,time_s,position_deg\n");
    let (t, p) = (
        v[0]["time_ms"].as_array().unwrap(),
        v[0]["position"].as_array().unwrap(),
    );
    for (t, p) in t.iter().zip(p) {
        csv.push_str(&format!(
            "{name},{},{}\n",
            t.as_f64().unwrap() / 1e3,
            p.as_f64().unwrap()
        ));
    }
    std::fs::write(path, csv).unwrap();
}

/// One number of every saccade in `dir`'s `results.json`.
fn column(dir: &std::path::Path, key: &str) -> Vec<f64> {
    results(dir)
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[key].as_f64().unwrap())
        .collect()
}

/// `results.json` of an output directory.
fn results(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap()
}

#[test]
fn saccades_follow_the_main_sequence_and_repeat() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        ok(&[
            "oculomotor",
            "saccades",
            "--amplitudes",
            "10,40",
            "-o",
            out.to_str().unwrap(),
        ]);
    }
    for f in ["results.json", "report.md", "velocity.svg", "position.svg"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let v = results(&a);
    let peak = |i: usize| v[i]["peak_velocity"].as_f64().unwrap();
    let duration = |i: usize| v[i]["duration_ms"].as_f64().unwrap();
    assert!(peak(1) > peak(0), "{} {}", peak(0), peak(1));
    assert!((peak(1) - 500.0).abs() < 100.0, "40°: {}", peak(1));
    assert!(duration(1) > 1.5 * duration(0));
    for i in 0..2 {
        let amplitude = v[i]["amplitude"].as_f64().unwrap();
        let end = v[i]["end_position"].as_f64().unwrap();
        assert!(
            (end - amplitude).abs() < 0.05 * amplitude,
            "{amplitude}: {end}"
        );
    }
}

#[test]
fn recordings_are_compared_by_velocity_error() {
    // the model's own 10° saccade, written as a recording, is matched by the model
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("model");
    ok(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "10",
        "-o",
        first.to_str().unwrap(),
    ]);
    let recording = dir.path().join("rec.csv");
    write_recording(&first, "m10", &recording);
    let second = dir.path().join("compared");
    ok(&[
        "oculomotor",
        "saccades",
        "--recordings",
        recording.to_str().unwrap(),
        "-o",
        second.to_str().unwrap(),
    ]);
    let v = results(&second);
    assert_eq!(v[0]["measured"][0], "m10");
    let rse = v[0]["measured"][1].as_f64().unwrap();
    assert!(rse < 60.0, "RSE {rse} deg/s over ~100 samples");
    let report = std::fs::read_to_string(second.join("report.md")).unwrap();
    assert!(report.contains("velocity RSE"));
    // a broken recording names its line
    std::fs::write(
        &recording,
        "trial,time_s,position_deg\na,0,1\na,0.001,oops\n",
    )
    .unwrap();
    fails_naming(
        &[
            "oculomotor",
            "saccades",
            "--recordings",
            recording.to_str().unwrap(),
            "-o",
            second.to_str().unwrap(),
        ],
        &["rec.csv", "line 3"],
    );
}

#[test]
fn fit_lowers_the_error_on_recordings_and_writes_usable_parameters() {
    // recordings made by the model with a larger control cost, fitted from the defaults
    let dir = tempfile::tempdir().unwrap();
    let truth = dir.path().join("truth.toml");
    std::fs::write(&truth, "q = 0.0004\n").unwrap();
    let made = dir.path().join("made");
    ok(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "20",
        "--params",
        truth.to_str().unwrap(),
        "-o",
        made.to_str().unwrap(),
    ]);
    let recording = dir.path().join("rec.csv");
    write_recording(&made, "s20", &recording);
    let out = dir.path().join("fit");
    ok(&[
        "oculomotor",
        "fit",
        "--recordings",
        recording.to_str().unwrap(),
        "--max-evaluations",
        "40",
        "-o",
        out.to_str().unwrap(),
    ]);
    let r = results(&out);
    let (before, after) = (
        r["initial_error"].as_f64().unwrap(),
        r["fitted_error"].as_f64().unwrap(),
    );
    assert!(after < 0.5 * before, "{before} → {after}");
    let fitted = out.join("fitted.toml");
    ok(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "20",
        "--params",
        fitted.to_str().unwrap(),
        "-o",
        dir.path().join("again").to_str().unwrap(),
    ]);
}

#[test]
fn without_recordings_the_fit_targets_the_published_main_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    ok(&[
        "oculomotor",
        "fit",
        "--amplitudes",
        "10,40",
        "--max-evaluations",
        "30",
        "-o",
        out.to_str().unwrap(),
    ]);
    let r = results(&out);
    let (before, after) = (
        r["initial_error"].as_f64().unwrap(),
        r["fitted_error"].as_f64().unwrap(),
    );
    assert!(after < 0.8 * before, "{before} → {after}");
    let trials = r["per_trial"].as_array().unwrap();
    assert_eq!(trials[0][0], "main sequence 10°");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("published main sequence"), "{report}");
    // saccades without recordings are scored against the same profiles
    let sac = dir.path().join("sac");
    ok(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "10",
        "-o",
        sac.to_str().unwrap(),
    ]);
    let v = results(&sac);
    assert_eq!(v[0]["measured"][0], "main sequence 10°");
    assert!(v[0]["measured"][1].as_f64().unwrap() > 0.0);
    fails_naming(
        &[
            "oculomotor",
            "fit",
            "--amplitudes",
            "0",
            "-o",
            out.to_str().unwrap(),
        ],
        &["amplitudes"],
    );
}

#[test]
fn a_saturating_drive_fits_the_main_sequence_better_and_skews_the_large_saccades() {
    let dir = tempfile::tempdir().unwrap();
    let fit = |params: Option<&str>, parameters: &str, out: &std::path::Path| {
        let mut args = vec![
            "oculomotor",
            "fit",
            "--parameters",
            parameters,
            "-o",
            out.to_str().unwrap(),
        ];
        if let Some(p) = params {
            args.extend(["--params", p]);
        }
        ok(&args);
        results(out)["fitted_error"].as_f64().unwrap()
    };
    let (free, limited) = (dir.path().join("free"), dir.path().join("limited"));
    let free_error = fit(None, "beta,gamma,q,snr", &free);
    let limited_error = fit(
        Some("robots/eye_burst_limit.toml"),
        "beta,gamma,q,snr,drive_limit",
        &limited,
    );
    assert!(
        limited_error < 0.75 * free_error,
        "{limited_error} vs {free_error}"
    );
    let fitted = std::fs::read_to_string(limited.join("fitted.toml")).unwrap();
    assert!(fitted.contains("drive_limit"), "{fitted}");
    let report = std::fs::read_to_string(limited.join("report.md")).unwrap();
    assert!(report.contains("drive limit (°)"), "{report}");
    // the fitted eye: the share falls from 20° to 50°, the peak saturates near 500 °/s
    let sac = dir.path().join("sac");
    ok(&[
        "oculomotor",
        "saccades",
        "--params",
        limited.join("fitted.toml").to_str().unwrap(),
        "-o",
        sac.to_str().unwrap(),
    ]);
    let column = |key: &str| column(&sac, key);
    let (share, peak) = (column("acceleration_share"), column("peak_velocity"));
    assert!(
        share[2..].windows(2).all(|w| w[1] < w[0]) && share[5] < share[1] - 0.05,
        "{share:?}"
    );
    assert!(
        peak[4..].iter().all(|p| (p - 500.0).abs() < 100.0),
        "{peak:?}"
    );
    let report = std::fs::read_to_string(sac.join("report.md")).unwrap();
    assert!(
        report.contains("drive limit |u| ≤") && report.contains("The acceleration share falls"),
        "{report}"
    );
    // the reach does not model the limit and says so
    let refused = eye_hand_refusal(&limited.join("fitted.toml"));
    assert!(refused.contains("drive_limit"), "{refused}");
    // nor do the earlier models of `compare`
    fails_naming(
        &[
            "oculomotor",
            "compare",
            "--params",
            "robots/eye_burst_limit.toml",
            "-o",
            dir.path().join("compare").to_str().unwrap(),
        ],
        &["drive_limit", "like for like"],
    );
    assert!(!dir.path().join("compare").exists());
}

/// What `perceive oculomotor eye-hand` says to parameters with a drive limit.
fn eye_hand_refusal(params: &std::path::Path) -> String {
    let o = perceive(&[
        "oculomotor",
        "eye-hand",
        "--params",
        params.to_str().unwrap(),
        "-o",
        params.with_extension("eye_hand").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_three_models_are_cross_validated_per_held_out_amplitude() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("compare");
    let args = [
        "oculomotor",
        "compare",
        "--amplitudes",
        "10,30,50",
        "--max-evaluations",
        "10",
        "-o",
        out.to_str().unwrap(),
    ];
    ok(&args);
    let r = results(&out);
    let folds = r["folds"].as_array().unwrap();
    assert_eq!(folds.len(), 3);
    for f in folds {
        let models = f["models"].as_array().unwrap();
        assert_eq!(models.len(), 3);
        for m in models {
            assert!(m["rse"].as_f64().unwrap() > 0.0);
            assert!(!m["velocity"].as_array().unwrap().is_empty());
        }
    }
    let summaries = r["summaries"].as_array().unwrap();
    assert_eq!(summaries[1]["model"], "minimum_variance");
    assert!(summaries[1]["against_infomax"]["p"].as_f64().is_some());
    for f in [
        "report.md",
        "infomax.svg",
        "minimum_variance.svg",
        "internal_model.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // the same command, the same bytes
    let first = std::fs::read(out.join("results.json")).unwrap();
    ok(&args);
    assert_eq!(first, std::fs::read(out.join("results.json")).unwrap());
    fails_naming(
        &[
            "oculomotor",
            "compare",
            "--amplitudes",
            "10,20",
            "-o",
            out.to_str().unwrap(),
        ],
        &["at least 3 trials"],
    );
}

#[test]
fn pursuit_catches_up_only_from_an_offset() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    ok(&["oculomotor", "pursuit", "-o", out.to_str().unwrap()]);
    let v = results(&out);
    assert_eq!(v[0]["offset"], 0.0);
    assert_eq!(v[0]["catch_up_saccade"], false);
    assert_eq!(v[1]["offset"], 5.0);
    assert_eq!(v[1]["catch_up_saccade"], true);
    // both end up pursuing at the target's speed
    for run in v.as_array().unwrap() {
        let speed = run["target_velocity"].as_f64().unwrap();
        let vel: Vec<f64> = run["velocity"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let mid = &vel[200..350];
        let mean = mid.iter().sum::<f64>() / mid.len() as f64;
        assert!((mean - speed).abs() < 0.15 * speed, "{speed}: {mean}");
    }
}

#[test]
fn the_eye_undershoots_more_when_the_hand_is_rewarded() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eh");
    ok(&["oculomotor", "eye-hand", "-o", out.to_str().unwrap()]);
    let v = results(&out);
    assert_eq!(v[0]["condition"], "eye_and_hand");
    let hand = v[0]["hand_end"].as_f64().unwrap();
    assert!((hand - 25.0).abs() < 1.0, "{hand}");
    let (with_hand, alone) = (
        v[0]["eye_undershoot"].as_f64().unwrap(),
        v[1]["eye_undershoot"].as_f64().unwrap(),
    );
    assert!(
        with_hand > alone && alone.abs() < 1.0,
        "{with_hand} vs {alone}"
    );
    assert!(out.join("position.svg").exists() && out.join("report.md").exists());
}

#[test]
fn bad_parameters_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("eye.toml");
    std::fs::write(&params, "rho = 3\n").unwrap();
    let out = dir.path().join("out");
    fails_naming(
        &[
            "oculomotor",
            "saccades",
            "--params",
            params.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &["eye.toml", "rho"],
    );
    assert!(!out.exists());
    let o = perceive(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "-5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
}

#[test]
fn saccade_segments_can_be_given_per_amplitude() {
    let dir = tempfile::tempdir().unwrap();
    let run = |segments: Option<&str>, out: &std::path::Path| {
        let mut args = vec![
            "oculomotor",
            "saccades",
            "--amplitudes",
            "10,20",
            "-o",
            out.to_str().unwrap(),
        ];
        if let Some(s) = segments {
            args.extend(["--segments-ms", s]);
        }
        ok(&args);
        results(out)
    };
    // the published segments given explicitly solve the same saccades
    let published = run(None, &dir.path().join("published"));
    let given = run(Some("43,65"), &dir.path().join("given"));
    assert_eq!(published, given);
    let report = std::fs::read_to_string(dir.path().join("given").join("report.md")).unwrap();
    assert!(report.contains("as given per amplitude"), "{report}");
    // a longer segment makes a slower, longer 10° saccade
    let longer = run(Some("80,65"), &dir.path().join("longer"));
    let value = |v: &serde_json::Value, key: &str| v[0][key].as_f64().unwrap();
    assert_eq!(value(&longer, "segment_ms"), 80.0);
    // a repeated amplitude keeps its own segment
    let repeated = dir.path().join("repeated");
    ok(&[
        "oculomotor",
        "saccades",
        "--amplitudes",
        "10,10",
        "--segments-ms",
        "40,80",
        "-o",
        repeated.to_str().unwrap(),
    ]);
    assert_eq!(column(&repeated, "segment_ms"), vec![40.0, 80.0]);
    assert!(value(&longer, "duration_ms") > value(&published, "duration_ms") + 15.0);
    assert!(value(&longer, "peak_velocity") < value(&published, "peak_velocity"));
    let out = dir.path().join("bad");
    for (segments, named) in [
        ("43", "1 segments for 2 amplitudes"),
        ("43,-5", "the 20° saccade's segment -5 ms"),
        ("43,NaN", "the 20° saccade's segment NaN ms"),
    ] {
        fails_naming(
            &[
                "oculomotor",
                "saccades",
                "--amplitudes",
                "10,20",
                "--segments-ms",
                segments,
                "-o",
                out.to_str().unwrap(),
            ],
            &["--segments-ms", named],
        );
    }
    assert!(!out.exists());
}

#[test]
fn with_fitted_segments_small_saccades_are_symmetric_and_large_ones_skew() {
    // seed 3.3.1 and Figure 3.3: T fitted per amplitude; the information term makes the skew
    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("fit");
    ok(&[
        "oculomotor",
        "fit",
        "--params",
        "robots/eye_main_sequence.toml",
        "--fit-durations",
        "--max-evaluations",
        "400",
        "-o",
        fit.to_str().unwrap(),
    ]);
    let error = results(&fit)["fitted_error"].as_f64().unwrap();
    assert!(error < 1000.0, "summed RSE {error}");
    let segments = fit.join("segments.toml");
    let text = std::fs::read_to_string(&segments).unwrap();
    assert!(
        text.contains("amplitudes = [5.0, 10.0, 20.0, 30.0, 40.0, 50.0]"),
        "{text}"
    );
    let sac = dir.path().join("sac");
    ok(&[
        "oculomotor",
        "saccades",
        "--params",
        fit.join("fitted.toml").to_str().unwrap(),
        "--segments",
        segments.to_str().unwrap(),
        "-o",
        sac.to_str().unwrap(),
    ]);
    let column = |key: &str| column(&sac, key);
    let (share, peak, without) = (
        column("acceleration_share"),
        column("peak_velocity"),
        column("share_without_information"),
    );
    // symmetric when small, skewed when large, never rising by more than rounding
    assert!(share[0] > 0.42 && share[1] > 0.42, "{share:?}");
    assert!(share[5] < 0.33, "{share:?}");
    assert!(share.windows(2).all(|w| w[1] < w[0] + 0.01), "{share:?}");
    assert!(
        peak[3..].iter().all(|p| (p - 500.0).abs() < 100.0),
        "{peak:?}"
    );
    // planned without observations, the same eye's share rises with amplitude
    assert!(
        without.windows(2).all(|w| w[1] > w[0] - 0.01) && without[5] > 0.5,
        "{without:?}"
    );
    let report = std::fs::read_to_string(sac.join("report.md")).unwrap();
    assert!(report.contains("as fitted per amplitude"), "{report}");
    // an amplitude the file does not have is named, with the file
    fails_naming(
        &[
            "oculomotor",
            "saccades",
            "--amplitudes",
            "15",
            "--segments",
            segments.to_str().unwrap(),
            "-o",
            dir.path().join("bad").to_str().unwrap(),
        ],
        &["segments.toml", "no segment for the 15° saccade"],
    );
    assert!(!dir.path().join("bad").exists());
}
