//! Test recordings of the simulated arm, shared by perceive-train's and perceive-eval's tests.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use perceive::dataset::DatasetWriter;
use perceive::experiment::scenario::run_scenario_observed;
use perceive::experiment::Scenario;
use perceive::robot::Robot;
use perceive::sim::{parse_object, ArmConfig, PneumaticArm};

/// A path in the repository.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// A small expert run configuration (TOML) of `epochs` epochs, seed 5, with the physics
/// baseline of the pneumatic arm.
#[allow(dead_code)] // perceive-eval's tests share this file without it
pub fn small_config_text(epochs: usize) -> String {
    format!(
        r#"[data]
block_seconds = 3.0
[network]
branch = [6, 3]
trunk = [32]
[training]
epochs = {epochs}
batch = 128
patience = 0
seed = 5
[physics]
robot = "{}"
"#,
        repo("robots/pneumatic_arm.toml").display()
    )
}

/// Records `seconds` of the free-holding scenario with `object` into `path` (no camera).
pub fn record(path: &Path, object: &str, seconds: f64, seed: u64) {
    let mut scenario = Scenario::load(&repo("scenarios/free_holding_120s.toml")).expect("scenario");
    scenario.duration_secs = seconds;
    let config = ArmConfig::load(&repo("robots/pneumatic_arm.toml")).expect("arm");
    let mut arm = PneumaticArm::new(config, seed).expect("arm");
    let names = arm.joint_names().to_vec();
    let mut writer = DatasetWriter::create(path, BTreeMap::new()).expect("writer");
    run_scenario_observed::<anyhow::Error>(
        &mut arm,
        &scenario,
        parse_object(object).expect("rod"),
        seed,
        |_| {},
        |step| {
            Ok(perceive::experiment::record::record_step(
                &mut writer,
                &names,
                step,
            )?)
        },
    )
    .expect("record");
    writer.finish().expect("finish");
}

/// Records `seconds` with each of `rods` in `dir` and trains one expert per recording with
/// `config`: (expert directories, recordings), in the order of `rods`.
#[allow(dead_code)] // not every test file trains experts
pub fn experts_of(
    dir: &Path,
    rods: &[&str],
    seconds: f64,
    config: &perceive_train::config::RunConfig,
) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let mut experts = Vec::new();
    let mut datasets = Vec::new();
    for (k, rod) in rods.iter().enumerate() {
        let data = dir.join(format!("obj{rod}.mcap"));
        record(&data, rod, seconds, k as u64 + 1);
        let out = dir.join(format!("expert{rod}"));
        perceive_train::expert::train_expert(
            config,
            std::slice::from_ref(&data),
            &out,
            perceive_train::fit::Session::default(),
            false,
        )
        .expect("expert");
        experts.push(out);
        datasets.push(data);
    }
    (experts, datasets)
}
