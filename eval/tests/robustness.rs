//! perceive-eval's readers against bad input: the suite files of the corrupt-input corpus, and
//! inputs its fuzzers found (its fuzz harnesses run in fuzz/harness's smoke).

use std::path::Path;

#[test]
fn every_corrupt_suite_is_a_clear_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/corrupt");
    let (files, failures) = perceive_test_support::check_corrupt(&dir, &["suite"], |_, path| {
        perceive_eval::suite::Suite::load(path)
            .err()
            .map(|e| format!("{e:#}"))
    });
    assert!(files >= 3, "{files} files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_endless_suite_is_refused_at_the_bound() {
    let error = format!(
        "{:#}",
        perceive_eval::suite::Suite::load(Path::new("/dev/zero")).expect_err("accepted")
    );
    assert!(
        error.contains("/dev/zero") && error.contains("larger than 256 MiB"),
        "{error}"
    );
}

#[test]
fn a_part_whose_measures_overflow_merges_without_a_test_of_them() {
    // Found by the structure-aware suite_part fuzzer: the learned controller's two measures are
    // −10³⁰⁸, whose sum overflows, and statrs panicked on the NaN t of the test against the
    // target. The merge now reports that controller without a sample or a test.
    use perceive_eval::suite::{assemble, SuitePart, PART_FORMAT};
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus/suite_part/regression_overflowing_mean_statrs_nan_panic.json");
    let (shard, mut part) =
        perceive::shard::read_part::<SuitePart>(&path, PART_FORMAT).expect("a readable part");
    // It also gives one visual feature, which the merge now refuses first (the test below).
    part.experiments[0].meta.features.clear();
    let (_, _, experiments) = assemble(&[("regression".into(), shard, part)]).expect("merged");
    let controllers = &experiments[0].controllers;
    assert!(controllers[0].sample.is_some(), "PID's measures are finite");
    assert!(controllers[0].against_target.is_some());
    assert!(controllers[1].sample.is_none() && controllers[1].against_target.is_none());
    assert!(experiments[0].learned_vs_pid.is_none());
}

#[test]
fn parts_that_the_report_could_not_draw_are_clear_errors_and_the_rest_is_written() {
    // Three more of the structure-aware suite_part fuzzer's inputs, once its harness went on to
    // write the merged report as `perceive-eval merge` does.
    use perceive_eval::report::{write, SuiteReport};
    use perceive_eval::suite::{assemble, SuitePart, PART_FORMAT};
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/suite_part");
    let merged = |name: &str| {
        let (shard, part) =
            perceive::shard::read_part::<SuitePart>(&corpus.join(name), PART_FORMAT)
                .expect("a readable part");
        assemble(&[(name.into(), shard, part)]).and_then(|(suite, protocol, experiments)| {
            SuiteReport::decide(suite, protocol, experiments)
        })
    };
    // One visual feature, where the report printed two: the merge refuses it.
    let one = merged("regression_one_visual_feature_report_index_panic.json")
        .err()
        .map(|e| format!("{e:#}"))
        .expect("refused");
    assert!(one.contains("1 visual features"), "{one}");
    // Keyframes at ±10³⁰⁸ m: the arm strip's axes overflowed and plotters never finished.
    let dir = tempfile::tempdir().expect("scratch directory");
    let huge = merged("regression_huge_strip_coordinates_plot_hang.json").expect("merged");
    let error = format!("{:#}", write(dir.path(), &huge).expect_err("not drawable"));
    assert!(error.contains("wider than a chart's axis"), "{error}");
    // A strip with fewer keyframe times than keyframes: the panels with both are drawn.
    let dir = tempfile::tempdir().expect("scratch directory");
    let short = merged("regression_fewer_strip_times_than_keyframes_panic.json").expect("merged");
    write(dir.path(), &short).expect("written");
    assert!(dir.path().join("report.md").is_file() && dir.path().join("results.json").is_file());
}
