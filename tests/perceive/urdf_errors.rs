//! Malformed robot descriptions get a clear error naming what and where, never a panic.

use perceive::dynamics::load_urdf_file;

use super::common::repo_path;

/// (fixture, fragments the message must contain)
const CASES: &[(&str, &[&str])] = &[
    (
        "unknown_joint_type",
        &["\"slide\"", "\"arm\"", "\"slider\""],
    ),
    ("prismatic_joint", &["\"rail\"", "\"arm\"", "prismatic"]),
    ("negative_mass", &["\"arm\"", "negative"]),
    (
        "not_positive_definite",
        &["\"arm\"", "not positive definite"],
    ),
    ("triangle_inequality", &["\"arm\"", "triangle inequality"]),
    (
        "undefined_link",
        &["\"shoulder\"", "\"forearm\"", "not defined"],
    ),
    ("two_roots", &["more than one root", "stray"]),
    ("nan_origin", &["\"arm\"", "NaN"]),
    ("zero_axis", &["\"shoulder\"", "axis"]),
    ("inverted_limits", &["\"shoulder\"", "limits"]),
    ("duplicate_link", &["\"arm\""]),
    ("bad_number", &["bad_number.urdf", "malformed URDF"]),
    ("not_xml", &["not_xml.urdf", "malformed URDF"]),
    ("truncated", &["truncated.urdf", "malformed URDF"]),
];

#[test]
fn every_malformed_urdf_names_the_problem() {
    for (name, fragments) in CASES {
        let path = repo_path(&format!("tests/fixtures/urdf/{name}.urdf"));
        let err = match load_urdf_file(&path) {
            Ok(_) => panic!("{name}: loaded without error"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains(&format!("{name}.urdf")),
            "{name}: {err:?} lacks the file"
        );
        for fragment in *fragments {
            assert!(err.contains(fragment), "{name}: {err:?} lacks {fragment:?}");
        }
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = load_urdf_file("/nonexistent/robot.urdf")
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/robot.urdf"), "{err}");
}

#[test]
fn fixed_links_merge_into_the_moving_body() {
    // The grasp frame is fixed to the hand: it adds no DoF but is a frame.
    let model = super::common::human_arm();
    assert_eq!(model.dof(), 7);
    assert_eq!(model.frames.len(), 9);
    let grasp = &model.frames[model.frame_index("grasp").unwrap()];
    assert_eq!(grasp.body, model.joint_index("wrist_deviation"));
    // Ice ellipsoids: upper arm 4/3 π 0.056² 0.163 917 kg.
    let upper = model.joints[model.joint_index("shoulder_rotation").unwrap()]
        .inertia
        .mass;
    let expected = 4.0 / 3.0 * std::f64::consts::PI * 0.056 * 0.056 * 0.163 * 917.0;
    assert!((upper - expected).abs() < 1e-6, "{upper} vs {expected}");
}
