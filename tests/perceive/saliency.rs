//! `perceive saliency`: maps, evaluation on the real NUS and MIT1003 fixtures (SUN fitted on
//! the MIT stimuli, scored on the NUS fixations), the movie figures, determinism, and clear
//! errors for bad images, fixation maps, fixation sets and settings.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use super::common::repo_path;

fn perceive(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run perceive")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fails_naming(o: &Output, fragments: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded; stderr:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    for f in fragments {
        assert!(err.contains(f), "missing {f:?} in:\n{err}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn fit_sun(dir: &Path) -> PathBuf {
    let sun = dir.join("sun.json");
    ok(&perceive(&[
        "saliency",
        "fit-sun",
        "--images",
        "tests/fixtures/saliency-mit1003/stimuli",
        "-o",
        s(&sun),
    ]));
    sun
}

#[test]
fn eval_on_nus_fixations_scores_every_model_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let sun = fit_sun(dir.path());
    let run = |out: &Path| {
        perceive(&[
            "saliency",
            "eval",
            "--dataset",
            "tests/fixtures/saliency-nus-scene",
            "--sun",
            s(&sun),
            "-o",
            s(out),
        ])
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    ok(&run(&a));
    ok(&run(&b));
    for f in [
        "results.json",
        "per_image.csv",
        "report.md",
        "scores.svg",
        "example.png",
    ] {
        let x = std::fs::read(a.join(f)).unwrap();
        assert!(!x.is_empty(), "{f}");
        assert_eq!(
            x,
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between runs"
        );
    }
    let v = movie_results(&a);
    assert_eq!(v["images"], 8);
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 5);
    let mean = |model: &str, metric: &str| {
        models
            .iter()
            .find(|m| m["model"] == model)
            .and_then(|m| m["summary"][metric][0].as_f64())
            .unwrap_or_else(|| panic!("{model} {metric}"))
    };
    // every model predicts real human fixations better than chance; EMI's 2AFC is in the
    // range the seed reports for saliency models (77-82 % on NUSEF)
    for m in ["emi", "itti", "sun", "spectral", "center"] {
        assert!(mean(m, "2afc") > 0.6, "{m}: {}", mean(m, "2afc"));
        assert!(mean(m, "auc_judd") > 0.6, "{m}");
        assert!(mean(m, "nss") > 0.3, "{m}");
    }
    assert!(mean("emi", "2afc") > 0.68, "{}", mean("emi", "2afc"));
    // the shuffled AUC removes the centre bias: the centre model falls to about chance
    assert!(
        (mean("center", "sauc") - 0.5).abs() < 0.08,
        "{}",
        mean("center", "sauc")
    );
    assert!(mean("emi", "sauc") > mean("center", "sauc"));
    // paired tests against EMI, one per other model and metric
    let tests = v["tests"].as_array().unwrap();
    assert!(tests
        .iter()
        .any(|t| t["other"] == "itti" && t["metric"] == "2afc"));
    assert!(tests.iter().all(|t| t["df"] == 7));
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("Paired t-tests") && report.contains("| emi |"));
    // a table per model with every image's scores
    assert!(report.contains("## itti per image") && report.contains("| 007 |"));
}

#[test]
fn eval_on_mit_maps_and_points_and_pysaliency_conventions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mit");
    ok(&perceive(&[
        "saliency",
        "eval",
        "--dataset",
        "tests/fixtures/saliency-mit1003",
        "--model",
        "emi,center",
        "--metrics",
        "pysaliency",
        "-o",
        s(&out),
    ]));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let emi = &v["models"][0];
    assert_eq!(emi["model"], "emi");
    let per = emi["per_image"].as_array().unwrap();
    assert_eq!(per.len(), 5);
    // i210 has fixation points (point metrics); the others only maps (map metrics)
    let i210 = per.iter().find(|p| p["image"] == "i210").unwrap();
    assert!(i210["scores"]["auc_judd"].as_f64().unwrap() > 0.6);
    let other = per.iter().find(|p| p["image"] != "i210").unwrap();
    assert!(other["scores"].get("auc_judd").is_none());
    assert!(other["scores"]["cc"].as_f64().unwrap() > 0.0);
    assert_eq!(v["settings"]["metrics"]["duplicates"], "keep");
}

#[test]
fn map_writes_a_png_of_the_image_size_for_each_model() {
    let dir = tempfile::tempdir().unwrap();
    let sun = fit_sun(dir.path());
    let image = "tests/fixtures/saliency-nus-scene/stimuli/001.jpg";
    for model in ["emi", "itti", "sun", "spectral", "center"] {
        let out = dir.path().join(format!("{model}.png"));
        ok(&perceive(&[
            "saliency",
            "map",
            image,
            "--model",
            model,
            "--sun",
            s(&sun),
            "--heat",
            "-o",
            s(&out),
        ]));
        let (w, h) = image::image_dimensions(&out).unwrap();
        assert_eq!((w, h), (256, 256), "{model}");
    }
}

/// The `results.json` of a `saliency movie` run into `out`.
fn movie_results(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap()
}

/// The mean rating by `model` of `policy` under `condition` in a movie run's results.
fn policy_rating(v: &serde_json::Value, condition: &str, policy: &str, model: &str) -> f64 {
    v["policies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["condition"] == condition && p["policy"] == policy)
        .and_then(|p| p["mean"][model].as_f64())
        .unwrap()
}

/// Figure 2.4 at the default movie and dynamic-EMI settings, on four backgrounds: every model
/// prefers the moving camera when it is sharp; with blur, EMI's per-frame information (the
/// seed's measure) prefers the saccade-like policy while SUN still prefers moving.
#[test]
fn at_the_defaults_emi_prefers_saccades_under_blur_and_sun_the_moving_camera() {
    let dir = tempfile::tempdir().unwrap();
    let sun = fit_sun(dir.path());
    let out = dir.path().join("movies");
    ok(&perceive(&[
        "saliency",
        "movie",
        "--images",
        "tests/fixtures/saliency-nus-scene/stimuli",
        "--count",
        "4",
        "--alpha",
        "1,20",
        "--tau",
        "2",
        "--sun",
        s(&sun),
        "--no-policy-sweep",
        "-o",
        s(&out),
    ]));
    let v = movie_results(&out);
    let ranks = |cond: &str, model: &str| {
        ["fixed", "moving", "saccade"].map(|p| policy_rating(&v, cond, p, model))
    };
    let [f, m, sacc] = ranks("sharp", "emi_gain");
    assert!(
        m > 1.1 * sacc && sacc > f,
        "EMI, sharp: F {f} M {m} S {sacc}"
    );
    let [f, m, sacc] = ranks("blur", "emi_gain");
    assert!(sacc > 1.03 * f && f > m, "EMI, blur: F {f} M {m} S {sacc}");
    for cond in ["sharp", "blur"] {
        let [f, m, sacc] = ranks(cond, "sun");
        assert!(m > 1.03 * sacc.max(f), "SUN, {cond}: F {f} M {m} S {sacc}");
    }
}

#[test]
fn movie_figures_are_written_and_repeatable() {
    let dir = tempfile::tempdir().unwrap();
    let sun_path = fit_sun(dir.path());
    let sun = sun_path.clone();
    let settings = dir.path().join("movie.toml");
    std::fs::write(
        &settings,
        "[movie]\nframes = 10\nfov_width = 64\nfov_height = 48\n\n[dynamic]\ndiffusion = 0.05\n",
    )
    .unwrap();
    let run = |out: &Path| {
        perceive(&[
            "saliency",
            "movie",
            "--images",
            "tests/fixtures/saliency-nus-scene/stimuli",
            "--count",
            "2",
            "--alpha",
            "1,4,20",
            "--tau",
            "2",
            "--sun",
            s(&sun),
            "--settings",
            s(&settings),
            "--sweep-diffusion",
            "0.01",
            "--sweep-policy-speed",
            "12,24",
            "-o",
            s(out),
        ])
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    ok(&run(&a));
    ok(&run(&b));
    for f in ["results.json", "report.md", "fig_2_3b.svg", "fig_2_4.svg"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let v = movie_results(&a);
    let speed = v["speed"].as_array().unwrap();
    assert_eq!(speed.len(), 3);
    // static EMI of the blurred frames falls with speed (blur removes the gradients)
    let emi_static: Vec<f64> = speed
        .iter()
        .map(|p| p["mean"]["emi_static"].as_f64().unwrap())
        .collect();
    assert!(
        emi_static[0] > emi_static[1]
            && emi_static[1] > emi_static[2]
            && emi_static[2] < 0.9 * emi_static[0],
        "{emi_static:?}"
    );
    // a fixed camera gains less new information per frame than a moving sharp one
    assert!(
        policy_rating(&v, "sharp", "moving", "emi_gain")
            > policy_rating(&v, "sharp", "fixed", "emi_gain")
    );
    // SUN's DoE features find faster movies rarer, blur or not
    let sun: Vec<f64> = speed
        .iter()
        .map(|p| p["mean"]["sun"].as_f64().unwrap())
        .collect();
    assert!(sun[2] > sun[0], "{sun:?}");
    // Figure 2.4 again at each swept setting, and its table
    let sweep = v["policy_sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 2);
    assert!(sweep
        .iter()
        .all(|p| p["diffusion"].as_f64() == Some(0.01)
            && p["policies"].as_array().unwrap().len() == 6));
    assert_eq!(sweep[1]["policy_speed"].as_f64(), Some(24.0));
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("Figure 2.4 over the settings the seed leaves open"));
    assert!(report.contains("| 0.01 | 12 |") && report.contains("of 2 |"));
    // without the sweep: Figures 2.3(b) and 2.4 only
    let c = dir.path().join("c");
    ok(&perceive(&[
        "saliency",
        "movie",
        "--images",
        "tests/fixtures/saliency-nus-scene/stimuli",
        "--count",
        "1",
        "--alpha",
        "1,4",
        "--tau",
        "2",
        "--sun",
        s(&sun_path),
        "--settings",
        s(&settings),
        "--no-policy-sweep",
        "-o",
        s(&c),
    ]));
    let v = movie_results(&c);
    assert!(v["policy_sweep"].as_array().unwrap().is_empty());
    assert!(!std::fs::read_to_string(c.join("report.md"))
        .unwrap()
        .contains("over the settings"));
    // a bad sweep value is refused by name, before any output
    let bad = dir.path().join("bad");
    let refused = perceive(&[
        "saliency",
        "movie",
        "--images",
        "tests/fixtures/saliency-nus-scene/stimuli",
        "--sun",
        s(&sun_path),
        "--sweep-policy-speed",
        "0",
        "-o",
        s(&bad),
    ]);
    fails_naming(&refused, &["--sweep-policy-speed"]);
    assert!(!bad.exists());
}

#[test]
fn bad_inputs_fail_with_clear_errors_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // unreadable and zero-size images
    let junk = d.join("junk.jpg");
    std::fs::write(&junk, b"not a jpeg").unwrap();
    let out = d.join("map.png");
    fails_naming(
        &perceive(&["saliency", "map", s(&junk), "-o", s(&out)]),
        &["junk.jpg", "not a readable image"],
    );
    assert!(!out.exists());
    let empty = d.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    fails_naming(
        &perceive(&["saliency", "map", s(&empty), "-o", s(&out)]),
        &["empty.png"],
    );
    fails_naming(
        &perceive(&["saliency", "map", s(&d.join("missing.png")), "-o", s(&out)]),
        &["missing.png"],
    );
    // a dataset whose fixation map has another size than its image
    let ds = d.join("ds");
    std::fs::create_dir_all(ds.join("stimuli")).unwrap();
    std::fs::create_dir_all(ds.join("fixation_maps")).unwrap();
    std::fs::copy(
        repo_path("tests/fixtures/saliency-nus-scene/stimuli/001.jpg"),
        ds.join("stimuli/001.jpg"),
    )
    .unwrap();
    std::fs::copy(
        repo_path("tests/fixtures/saliency-mit1003/fixation_maps/i210.jpg"),
        ds.join("fixation_maps/001.jpg"),
    )
    .unwrap();
    let eval_out = d.join("eval");
    let eval = |dataset: &Path| {
        perceive(&[
            "saliency",
            "eval",
            "--dataset",
            s(dataset),
            "--model",
            "emi",
            "-o",
            s(&eval_out),
        ])
    };
    fails_naming(
        &eval(&ds),
        &["fixation_maps/001.jpg", "1024×675", "256×256"],
    );
    // an empty fixation set
    std::fs::remove_file(ds.join("fixation_maps/001.jpg")).unwrap();
    std::fs::write(ds.join("fixations.csv"), "image,x,y\n").unwrap();
    fails_naming(&eval(&ds), &["fixations.csv", "no fixation rows"]);
    // a stimulus without fixations
    std::fs::write(ds.join("fixations.csv"), "image,x,y\n002,10,10\n").unwrap();
    fails_naming(&eval(&ds), &["001.jpg", "no fixations"]);
    // a bad number
    std::fs::write(ds.join("fixations.csv"), "image,x,y\n001,ten,10\n").unwrap();
    fails_naming(&eval(&ds), &["fixations.csv", "line 2"]);
    assert!(!eval_out.exists());
    // no stimuli folder
    fails_naming(&eval(d), &["stimuli"]);
    // bad EMI settings name the file and the field
    let emi = d.join("emi.toml");
    std::fs::write(&emi, "eta_w = -3.0\n").unwrap();
    fails_naming(
        &perceive(&[
            "saliency",
            "map",
            "tests/fixtures/saliency-nus-scene/stimuli/001.jpg",
            "--emi",
            s(&emi),
            "-o",
            s(&out),
        ]),
        &["emi.toml", "eta_w"],
    );
    std::fs::write(&emi, "eta_doubleu = 3.0\n").unwrap();
    fails_naming(
        &perceive(&[
            "saliency",
            "map",
            "tests/fixtures/saliency-nus-scene/stimuli/001.jpg",
            "--emi",
            s(&emi),
            "-o",
            s(&out),
        ]),
        &["emi.toml", "eta_doubleu"],
    );
    // a SUN file that is not one
    let sun = d.join("sun.json");
    std::fs::write(&sun, "{\"max_side\": 256}").unwrap();
    fails_naming(
        &perceive(&[
            "saliency",
            "map",
            "tests/fixtures/saliency-nus-scene/stimuli/001.jpg",
            "--model",
            "sun",
            "--sun",
            s(&sun),
            "-o",
            s(&out),
        ]),
        &["sun.json", "not a SUN model"],
    );
    // SUN without statistics
    fails_naming(
        &perceive(&[
            "saliency",
            "map",
            "tests/fixtures/saliency-nus-scene/stimuli/001.jpg",
            "--model",
            "sun",
            "-o",
            s(&out),
        ]),
        &["--sun"],
    );
    assert!(!out.exists());
}
