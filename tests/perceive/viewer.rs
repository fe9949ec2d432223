//! `perceive sim --rerun-save` (feature `rerun`): the run goes to an `.rrd` file that the Rerun
//! viewer opens, with the camera's images in it; a path that cannot be written is an error.

use std::process::Command;

fn sim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_perceive"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("sim")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_run_saves_to_an_rrd_file() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("run.rrd");
    let out = dir.path().join("report");
    let o = sim(&[
        "--scenario",
        "scenarios/mounoud_bower.toml",
        "--object",
        "3",
        "--rerun-save",
        rrd.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&rrd).unwrap();
    assert_eq!(&bytes[..4], b"RRF2", "an RRD stream header");
    // 12 s of the arm at 100 Hz and the camera's frames (colour, depth, cloud)
    assert!(bytes.len() > 2_000_000, "{} bytes", bytes.len());
    assert!(out.join("summary.md").is_file());
}

#[test]
fn an_unwritable_rrd_path_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = sim(&[
        "--scenario",
        "scenarios/mounoud_bower.toml",
        "--rerun-save",
        "/nonexistent/dir/run.rrd",
        "-o",
        dir.path().join("r").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(stderr.contains("/nonexistent/dir/run.rrd"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
