//! `perceive-train oculomotor-fit`: the gradient fit lowers the error, writes the same bytes
//! twice, and refuses bad input with a message that names it.

use std::process::Command;

use perceive::oculomotor::{InfomaxParams, MainSequence};
use perceive_train::oculomotor::{fit, write_report, GradientFitSettings};

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_perceive-train"))
}

#[test]
fn the_gradient_fit_lowers_the_error_and_repeats_its_bytes() {
    let trials = MainSequence::default().trials(&[10.0, 30.0]).unwrap();
    let settings = GradientFitSettings {
        steps: 6,
        ..GradientFitSettings::with_pattern_evaluations(20)
    };
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for run in ["a", "b"] {
        let r = fit(
            &InfomaxParams::default(),
            &trials,
            "test",
            &settings,
            &|| {},
        )
        .unwrap();
        assert!(
            r.gradient_error < 0.9 * r.initial_error,
            "{} → {}",
            r.initial_error,
            r.gradient_error
        );
        assert_eq!(r.gradient_steps.len(), 6);
        assert!(r.pattern.fitted_error < r.initial_error);
        let out = dir.path().join(run);
        write_report(&out, &r).unwrap();
        outputs.push(out);
    }
    for file in ["results.json", "report.md", "fitted.toml", "error.svg"] {
        let a = std::fs::read(outputs[0].join(file)).unwrap();
        let b = std::fs::read(outputs[1].join(file)).unwrap();
        assert!(!a.is_empty() && a == b, "{file} differs between runs");
    }
    // the fitted parameters load back as the core's
    let text = std::fs::read_to_string(outputs[0].join("fitted.toml")).unwrap();
    let p: InfomaxParams = toml::from_str(&text).unwrap();
    assert!(p.validate().is_ok());
}

#[test]
fn bad_input_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let params = dir.path().join("odd_rho.toml");
    std::fs::write(&params, "rho = 3\n").unwrap();
    let garbage = dir.path().join("saccades.csv");
    std::fs::write(&garbage, "trial,time_s,position_deg\na,0.0,zero\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--parameters".into(), "beta,kappa".into()], "kappa"),
        (vec!["--amplitudes".into(), "10,0".into()], "amplitudes"),
        (vec!["--params".into(), params.display().to_string()], "rho"),
        (
            vec![
                "--params".into(),
                dir.path().join("none.toml").display().to_string(),
            ],
            "none.toml",
        ),
        (
            vec!["--recordings".into(), garbage.display().to_string()],
            "saccades.csv",
        ),
        (vec!["--learning-rate=-0.1".into()], "learning_rate"),
    ];
    for (args, needle) in cases {
        let o = binary()
            .arg("oculomotor-fit")
            .args(&args)
            .arg("--steps")
            .arg("1")
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} was accepted");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left an output directory");
    }
}
