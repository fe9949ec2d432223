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

#[test]
fn instructions_comments_namespaces_and_references_leave_the_model_as_it_is() {
    use perceive::dynamics::load_urdf_str;
    let plain = std::fs::read_to_string(repo_path("robots/pneumatic_arm.urdf")).expect("the arm");
    let expected = load_urdf_str(&plain).expect("the arm loads");
    // What ROS tools leave in a URDF: a xacro namespace and attributes of it, a stylesheet
    // instruction, a character reference, comments and CDATA (a DTD is refused). The first instruction holds a tag, which
    // urdf-rs's XML layer read as an element and then panicked writing out.
    let decorated = plain
        .replacen(
            "<robot name=\"pneumatic_arm\">",
            "<?xml-stylesheet href=\"<a x:b=''/>\"?>\n\
             <robot name=\"pneumatic&#95;arm\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\" xacro:note=\"x\">\n\
             <!-- a comment --><?ignore <link name='ghost'/> ?>",
            1,
        )
        .replacen("<inertial>", "<inertial><![CDATA[ ]]>", 1);
    assert_ne!(decorated, plain);
    assert_eq!(
        load_urdf_str(&decorated).expect("the decorated arm loads"),
        expected
    );
    // The regression input itself: an error, not a panic.
    let found = repo_path("fuzz/corpus/urdf/regression_processing_instruction_rustyxml_panic.urdf");
    let text = std::fs::read_to_string(found).expect("the regression input");
    assert!(load_urdf_str(&text).is_err());
}

#[test]
fn a_continuous_joint_is_a_degree_of_freedom_without_limits() {
    let arm = std::fs::read_to_string(repo_path("robots/human_arm_7dof.urdf")).expect("the arm");
    let revolute = perceive::dynamics::load_urdf_str(&arm).expect("the arm loads");
    let text = arm.replacen(
        "<joint name=\"wrist_deviation\" type=\"revolute\">",
        "<joint name=\"wrist_deviation\" type=\"continuous\">",
        1,
    );
    assert_ne!(text, arm);
    let continuous = perceive::dynamics::load_urdf_str(&text).expect("a continuous wrist loads");
    assert_eq!(continuous.dof(), revolute.dof());
    let wrist = continuous
        .joint_index("wrist_deviation")
        .expect("the wrist");
    assert_eq!(continuous.joints[wrist].limits, None);
    assert!(revolute.joints[wrist].limits.is_some());
    assert_eq!(
        continuous.joints[wrist].inertia,
        revolute.joints[wrist].inertia
    );
}
