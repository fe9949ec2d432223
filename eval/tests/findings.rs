//! The findings' decision rules on fixed samples whose answer is known (one that holds, one
//! that does not, one at the edge), for every rule of the suite's protocol; then the seed's
//! Experiments 1-4 on a reduced count (experts of rods 1 and 3 trained on short simulated
//! recordings, a gate over them): the suite runs end to end and decides every finding of its
//! protocol. Whether a finding holds is reported by the suite (✓ or ✗) and never fails a test.

use perceive::sim::ArmConfig;
use perceive_eval::protocol::{Expect, FindingRule, Protocol, Quantity, RuleTest, Side};
use perceive_eval::suite::{run_grasp, run_tracking, GraspExperiment, Suite, TrackingExperiment};
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[path = "../../train/tests/support/record.rs"]
mod support;
use support::{experts_of, record, repo};

fn suite_protocol() -> Protocol {
    let suite = Suite::load(&repo("eval/suites/mounoud_bower.toml")).expect("the suite");
    suite.protocol
}

fn rule(id: &str) -> FindingRule {
    suite_protocol()
        .findings
        .into_iter()
        .find(|f| f.id == id)
        .unwrap_or_else(|| panic!("the suite's protocol has a finding {id:?}"))
}

/// The rule's verdict on PID's and the learned controller's measures, uncorrected (one test).
fn verdict(rule: &FindingRule, pid: &[f64], learned: &[f64]) -> bool {
    let effect = rule.test_on(pid, learned, Some(1.4));
    rule.decide(effect.as_ref(), effect.map(|e| e.test.p), 0.05)
}

/// Ten trials about `base`: noise that both controllers' trial k share (the same seed), plus
/// `own` times a pattern of the controller's own (`pattern` 0 for PID, 1 for the learned one).
fn trials_of(base: f64, own: f64, pattern: usize) -> Vec<f64> {
    let shared = [
        0.03, -0.02, 0.01, -0.04, 0.02, 0.0, -0.01, 0.03, -0.03, 0.01,
    ];
    let mine = [1.0, -1.0, 0.5, -0.5, 0.0, 0.7, -0.7, 0.2, -0.2, 0.0];
    (0..10)
        .map(|k| base + shared[k] + own * mine[(k + 3 * pattern) % 10])
        .collect()
}

/// PID's trials.
fn pid_trials(base: f64, own: f64) -> Vec<f64> {
    trials_of(base, own, 0)
}

/// The learned controller's trials.
fn trials(base: f64, own: f64) -> Vec<f64> {
    trials_of(base, own, 1)
}

#[test]
fn the_protocol_fixes_a_rule_for_every_finding() {
    let p = suite_protocol();
    let ids: Vec<&str> = p.findings.iter().map(|f| f.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "tracking",
            "anticipation_rod_3",
            "novel_rod_4",
            "decoy_lifted_higher",
            "decoy_over_lifted",
            "decoy_pid_sags",
            "network_fits_better"
        ]
    );
    assert_eq!(p.alpha, 0.05);
    assert_eq!(p.pipelines_needed(3), 2);
    assert_eq!(p.pipelines_needed(10), 7);
}

#[test]
fn tracking_rule_holds_fails_and_is_undecided_at_the_edge() {
    let r = rule("tracking");
    assert_eq!(
        (r.test, r.of, r.expect),
        (RuleTest::PairedT, Quantity::Measure, Expect::Negative)
    );
    let pid = pid_trials(0.010, 0.0002);
    assert!(verdict(&r, &pid, &trials(0.004, 0.0002)), "lower ρ holds");
    assert!(
        !verdict(&r, &pid, &trials(0.016, 0.0002)),
        "higher ρ does not"
    );
    // At the edge: lower on average but within the trial-to-trial spread of the differences.
    assert!(
        !verdict(&r, &pid, &trials(0.00995, 0.0002)),
        "not significant"
    );
    // Welch's unpaired test misses a small lowering that the pairing shows.
    let (pid, learned) = (pid_trials(0.010, 0.00001), trials(0.0099, 0.00001));
    assert!(verdict(&r, &pid, &learned));
    let sample = |v: &[f64]| perceive_eval::stats::Sample::of(v).expect("a sample");
    let welch = perceive_eval::stats::welch(&sample(&learned), &sample(&pid)).expect("spread");
    assert!(welch.p > 0.5, "{welch:?}");
}

#[test]
fn closer_to_target_rules_read_the_distance_not_the_sign() {
    for id in ["anticipation_rod_3", "novel_rod_4"] {
        let r = rule(id);
        assert_eq!(r.of, Quantity::DistanceToTarget);
        let pid = pid_trials(1.18, 0.005);
        assert!(
            verdict(&r, &pid, &trials(1.36, 0.005)),
            "{id}: nearer 1.4 holds"
        );
        assert!(
            !verdict(&r, &pid, &trials(1.10, 0.005)),
            "{id}: farther does not"
        );
        // Overshooting by as much as PID sags is no nearer: |1.62 − 1.4| = |1.18 − 1.4|.
        assert!(
            !verdict(&r, &pid, &trials(1.62, 0.005)),
            "{id}: as far above"
        );
        assert!(
            verdict(&r, &pid, &trials(1.55, 0.005)),
            "{id}: nearer, from above"
        );
    }
}

#[test]
fn decoy_rules_each_have_their_own_test() {
    let higher = rule("decoy_lifted_higher");
    let over = rule("decoy_over_lifted");
    let sags = rule("decoy_pid_sags");
    assert_eq!(
        (over.test, over.controller),
        (RuleTest::OneSampleT, Side::Learned)
    );
    assert_eq!(
        (sags.test, sags.controller),
        (RuleTest::OneSampleT, Side::Pid)
    );
    let (pid, vdnn) = (pid_trials(1.30, 0.005), trials(1.49, 0.005));
    assert!(
        verdict(&higher, &pid, &vdnn) && verdict(&over, &pid, &vdnn) && verdict(&sags, &pid, &vdnn)
    );
    // PID at the target on average: it does not sag, and VDNN level with it is not higher.
    let level = pid_trials(1.40, 0.005);
    assert!(!verdict(&sags, &level, &vdnn));
    assert!(!verdict(&higher, &level, &trials(1.40, 0.005)));
    // VDNN a little above 1.4 but not significantly: no over-lift.
    let barely: Vec<f64> = trials(1.40, 0.005).iter().map(|v| v + 0.002).collect();
    assert!(!verdict(&over, &pid, &barely));
}

#[test]
fn the_correction_can_undo_a_finding_that_holds_alone() {
    let r = rule("tracking");
    let pid = pid_trials(0.010, 0.0005);
    let learned = trials(0.0096, 0.0005);
    let effect = r.test_on(&pid, &learned, None).expect("a test");
    assert!(
        effect.test.p < 0.05 && effect.test.p > 0.05 / 7.0,
        "p = {}",
        effect.test.p
    );
    assert!(r.decide(Some(&effect), Some(effect.test.p), 0.05));
    let corrected = perceive_eval::stats::holm(&[effect.test.p, 1e-9, 1e-9, 0.5, 0.5, 0.5, 0.5]);
    assert!(
        !r.decide(Some(&effect), Some(corrected[0]), 0.05),
        "{corrected:?}"
    );
    // d_z and its interval come with every test.
    assert!(effect.d_z < 0.0 && effect.ci95[0] < effect.d_z && effect.d_z < effect.ci95[1]);
}

#[test]
fn the_fit_rule_compares_network_and_physics_joint_by_joint() {
    use perceive_eval::report::SuiteReport;
    use perceive_eval::suite::{ExperimentResult, ModelFit};
    let fit = |net: &[f64], phys: &[f64]| ExperimentResult {
        name: "fit".into(),
        table: String::new(),
        object: "3".into(),
        features: Vec::new(),
        measure: String::new(),
        target_volts: None,
        controllers: Vec::new(),
        learned_vs_pid: None,
        gate_weights: None,
        joints: Vec::new(),
        model_fits: vec![ModelFit {
            checkpoint: "expert".into(),
            network_r: None,
            physics_r: None,
            network_r_joints: net.to_vec(),
            physics_r_joints: phys.to_vec(),
        }],
        strip: None,
    };
    let only_fit = Protocol {
        findings: vec![rule("network_fits_better")],
        ..Protocol::default()
    };
    let decide = |net: &[f64], phys: &[f64]| {
        SuiteReport::decide("t".into(), only_fit.clone(), vec![fit(net, phys)])
            .expect("decided")
            .findings[0]
            .clone()
    };
    let better = decide(
        &[0.97, 0.95, 0.96, 0.98, 0.0],
        &[0.91, 0.90, 0.93, 0.92, 0.0],
    );
    assert!(better.holds && better.n == 4, "{better:?}");
    assert_eq!(better.test, "fit_paired_t");
    assert!(!decide(&[0.90, 0.91, 0.92, 0.89], &[0.91, 0.90, 0.93, 0.92]).holds);
    // One joint much better, the others a little worse: not consistently better.
    assert!(!decide(&[0.99, 0.90, 0.91, 0.92], &[0.50, 0.91, 0.92, 0.93]).holds);
}

fn config() -> RunConfig {
    let mut c: RunConfig = toml::from_str(
        &r#"
[data]
block_seconds = 5.0
[training]
epochs = 12
batch = 128
patience = 4
[physics]
robot = "ROBOT"
"#
        .replace(
            "ROBOT",
            &repo("robots/pneumatic_arm.toml").display().to_string(),
        ),
    )
    .expect("config");
    c.training.seed = 3;
    c
}

#[test]
fn the_reduced_suite_decides_every_grasp_finding() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = config();
    let (experts, datasets) = experts_of(dir.path(), &["1", "3"], 90.0, &config);
    let mut gate_config = config.clone();
    gate_config.training.learning_rate = 1e-2;
    let gate = dir.path().join("gate");
    perceive_train::gating::train_gating(
        &gate_config,
        &experts,
        &datasets,
        &gate,
        Session::default(),
    )
    .expect("gate");
    let suite = Suite {
        name: "reduced".into(),
        arm: repo("robots/pneumatic_arm.toml"),
        gating: gate,
        empty_hand_expert: None,
        before_grasp: Default::default(),
        protocol: Default::default(),
        replication: None,
        seed: 11,
        camera_frames: 6,
        grasps: Vec::new(),
        tracking: None,
    };
    let arm = ArmConfig::load(&suite.arm).expect("arm");
    let grasp = |object: &str| GraspExperiment {
        name: format!("rod {object}"),
        table: String::new(),
        scenario: repo("scenarios/mounoud_bower.toml"),
        object: object.into(),
        trials: 3,
        joint: "elbow_flexion".into(),
        window_secs: 0.5,
        target_volts: 1.4,
        features_from: None,
        seed_vdnn: None,
        seed_pid: None,
    };
    let mut experiments = Vec::new();
    for object in ["3", "4", "decoy"] {
        let mut g = grasp(object);
        g.name = match object {
            "3" => "Experiment 2: anticipatory forces",
            "4" => "Experiment 3: novel object",
            _ => "Experiment 4: decoy",
        }
        .into();
        experiments.push(run_grasp(&suite, &arm, &g, &|_| {}).expect("grasp experiment"));
    }
    let mut protocol = suite_protocol();
    protocol.findings.retain(|f| f.id != "tracking");
    let report =
        perceive_eval::report::SuiteReport::decide("reduced".into(), protocol, experiments)
            .expect("findings");
    assert_eq!(report.findings.len(), 6);
    for f in &report.findings {
        // Three trials of quantised readings can have no spread: then no test, and no finding.
        let Some(p) = f.p else {
            assert!(!f.holds && f.test == "one_sample_t", "{f:?}");
            continue;
        };
        let p_holm = f.p_holm.expect("a corrected p");
        assert!(p.is_finite() && p_holm >= p && p_holm <= 1.0, "{f:?}");
        let [lo, hi] = f.ci95.expect("an interval");
        let d = f.effect_size.expect("an effect size");
        assert!(lo <= d && d <= hi, "{f:?}");
    }
    assert!(
        report
            .findings
            .iter()
            .filter(|f| f.test != "one_sample_t")
            .all(|f| f.p.is_some()),
        "{:?}",
        report.findings
    );
    // The cue (the hand's potentiometer) and the load: VDNN learned of the grasp from its own
    // sensor, within a few control periods of the simulator's attaching the rod.
    for e in &report.experiments {
        for t in e.controllers.iter().flat_map(|c| &c.trials) {
            let lag = t.grasp_secs.unwrap() - t.cue_secs.expect("the cue closed");
            assert!(lag.abs() < 0.3, "{}: lag {lag}", e.name);
        }
    }
}

#[test]
fn the_reduced_tracking_experiment_reports_its_findings() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = dir.path().join("obj4.mcap");
    record(&data, "4", 90.0, 4);
    let expert = dir.path().join("expert4");
    perceive_train::expert::train_expert(
        &config(),
        std::slice::from_ref(&data),
        &expert,
        Session::default(),
        false,
    )
    .expect("expert");
    let suite = Suite {
        name: "reduced".into(),
        arm: repo("robots/pneumatic_arm.toml"),
        gating: dir.path().join("no-gate"),
        empty_hand_expert: None,
        before_grasp: Default::default(),
        protocol: Default::default(),
        replication: None,
        seed: 11,
        camera_frames: 0,
        grasps: Vec::new(),
        tracking: None,
    };
    let arm = ArmConfig::load(&suite.arm).expect("arm");
    let tracking = TrackingExperiment {
        name: "tracking".into(),
        table: String::new(),
        scenario: repo("scenarios/free_holding_120s.toml"),
        object: "4".into(),
        expert,
        trials: 2,
        alpha: 0.01,
        max_delay: 50,
        skip_secs: 3.0,
        seed_dnn: None,
        seed_pid: None,
    };
    let e = run_tracking(&suite, &arm, &tracking, &|_| {}).expect("tracking");
    // The report draws the first trials' tracking (Figure 5.11) and lists the expert's fit.
    let out = dir.path().join("report");
    let mut protocol = suite_protocol();
    protocol
        .findings
        .retain(|f| f.id == "tracking" || f.id == "network_fits_better");
    for f in &mut protocol.findings {
        f.experiment = "tracking".into();
    }
    let report = perceive_eval::report::SuiteReport::decide("reduced".into(), protocol, vec![e])
        .expect("findings");
    assert!(
        report.findings.iter().all(|f| f.p.is_some()),
        "{:?}",
        report.findings
    );
    perceive_eval::report::write(&out, &report).expect("report");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let svg = std::fs::read_to_string(out.join("tracking_1_4.svg")).expect("tracking plot");
    assert!(svg.contains("desired") && svg.contains("DNN CT"), "{svg}");
    assert!(md.contains("tracking_1_4.svg"), "{md}");
    assert!(
        md.contains("The models' fit") && md.contains("p (Holm)"),
        "{md}"
    );
    let trace = &report.experiments[0].controllers[1].trials[0].tracking_trace;
    assert_eq!(trace.len(), 2000, "20 s at 100 Hz");
    assert!(report.experiments[0].controllers[1].trials[1]
        .tracking_trace
        .is_empty());
}
