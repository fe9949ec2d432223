//! Builds a [`Model`] from a URDF description (parsed by `urdf-rs`).
//!
//! Revolute and continuous joints become degrees of freedom; fixed joints merge their child link
//! into the moving body above them (its inertia is added, its frame is kept). Every other joint
//! type is refused with an error that names the joint and its child link. Each link's inertia is
//! checked for physical consistency before it is used.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::consistency::{check_link_inertia, InertiaViolation};
use super::model::{Frame, Joint, Model, STANDARD_GRAVITY};
use super::spatial::{rotation_from_rpy, JointAxis, RigidInertia, Transform};
use super::DynamicsError;

const SUPPORTED: &[&str] = &["revolute", "continuous", "fixed"];

/// Reads and builds a model from a URDF file.
pub fn load_urdf_file(path: impl AsRef<Path>) -> Result<Model, DynamicsError> {
    let path = path.as_ref();
    let text = crate::io::read_text(path).map_err(|e| DynamicsError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    load_urdf_str(&text).map_err(|e| match e {
        DynamicsError::Urdf { message, .. } => DynamicsError::Urdf {
            source_name: path.display().to_string(),
            message,
        },
        other => DynamicsError::InFile {
            path: path.display().to_string(),
            source: Box::new(other),
        },
    })
}

/// Builds a model from URDF text.
pub fn load_urdf_str(text: &str) -> Result<Model, DynamicsError> {
    // The XML is checked by roxmltree first: urdf-rs's XML layer (RustyXML) panics on some
    // malformed namespace declarations (found by fuzzing), and roxmltree's errors give the
    // line and column.
    let doc = roxmltree::Document::parse(text).map_err(|e| DynamicsError::Urdf {
        source_name: "<string>".into(),
        message: format!("not well-formed XML: {e}"),
    })?;
    // urdf-rs refuses unknown joint types with a serde message that does not say which joint;
    // look for them first so the error can name the joint and its link.
    if let Some(err) = find_unknown_joint_type(&doc) {
        return Err(err);
    }
    // urdf-rs reads the document as roxmltree understood it, written again as plain XML:
    // RustyXML parses some well-formed documents differently (a processing instruction holding
    // `<`, found by fuzzing) and then panics writing them out in urdf-rs's sorting step.
    let robot = urdf_rs::read_from_string(&plain_xml(&doc)).map_err(|e| DynamicsError::Urdf {
        source_name: "<string>".into(),
        message: e.to_string(),
    })?;
    build_model(&robot)
}

/// The elements, attributes and text of `doc`, written as XML with nothing else: no
/// declaration, processing instruction or comment, references expanded, CDATA as text, and
/// each namespace declared on the element that brings it into scope.
fn plain_xml(doc: &roxmltree::Document) -> String {
    use escape_xml as escape;
    fn qualified(node: roxmltree::Node, uri: Option<&str>, name: &str, out: &mut String) {
        if let Some(prefix) = uri.and_then(|uri| node.lookup_prefix(uri)) {
            out.push_str(prefix);
            out.push(':');
        }
        out.push_str(name);
    }
    fn element(node: roxmltree::Node, out: &mut String) {
        let mut name = String::new();
        qualified(
            node,
            node.tag_name().namespace(),
            node.tag_name().name(),
            &mut name,
        );
        out.push('<');
        out.push_str(&name);
        let inherited: Vec<_> = node
            .parent_element()
            .map(|p| p.namespaces().collect())
            .unwrap_or_default();
        for ns in node.namespaces().filter(|ns| !inherited.contains(ns)) {
            match ns.name() {
                Some("xml") => continue,
                Some(prefix) => {
                    out.push_str(" xmlns:");
                    out.push_str(prefix);
                }
                None => out.push_str(" xmlns"),
            }
            out.push_str("=\"");
            escape(ns.uri(), out);
            out.push('"');
        }
        for attribute in node.attributes() {
            out.push(' ');
            qualified(node, attribute.namespace(), attribute.name(), out);
            out.push_str("=\"");
            escape(attribute.value(), out);
            out.push('"');
        }
        out.push('>');
        for child in node.children() {
            if child.is_element() {
                element(child, out);
            } else if let Some(text) = child.text().filter(|_| child.is_text()) {
                escape(text, out);
            }
        }
        out.push_str("</");
        out.push_str(&name);
        out.push('>');
    }
    let mut out = String::with_capacity(doc.input_text().len());
    element(doc.root_element(), &mut out);
    out
}

/// Appends `text` with the characters XML gives a meaning (`&`, `<`, `>`, `"`) escaped, for text
/// and double-quoted attribute values (also the URDF fuzz mutator's writer).
pub fn escape_xml(text: &str, out: &mut String) {
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
}

fn find_unknown_joint_type(doc: &roxmltree::Document) -> Option<DynamicsError> {
    for node in doc.descendants().filter(|n| n.has_tag_name("joint")) {
        // Only direct children of <robot> are joints (transmissions also hold <joint> tags).
        if node.parent().map(|p| p.has_tag_name("robot")) != Some(true) {
            continue;
        }
        let kind = node.attribute("type").unwrap_or("");
        let known = SUPPORTED
            .iter()
            .chain(["prismatic", "floating", "planar", "spherical"].iter());
        if known.clone().all(|k| *k != kind) {
            let child = node
                .children()
                .find(|c| c.has_tag_name("child"))
                .and_then(|c| c.attribute("link"))
                .unwrap_or("?");
            return Some(DynamicsError::UnsupportedJoint {
                joint: node.attribute("name").unwrap_or("?").to_string(),
                link: child.to_string(),
                kind: kind.to_string(),
            });
        }
    }
    None
}

fn pose(p: &urdf_rs::Pose) -> Transform {
    Transform {
        rotation: rotation_from_rpy(p.rpy[0], p.rpy[1], p.rpy[2]),
        translation: Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    }
}

fn check_finite(link: &str, what: &'static str, values: &[f64]) -> Result<(), DynamicsError> {
    if values.iter().any(|v| !v.is_finite()) {
        return Err(DynamicsError::InvalidLink {
            link: link.to_string(),
            reason: format!("{what} has a NaN or infinite value: {values:?}"),
        });
    }
    Ok(())
}

/// Checks that the link's inertial values are finite and its mass not negative. The fixed
/// root link gets only this check: its inertia never enters the dynamics (it may be empty),
/// but its mass is reported.
fn check_inertial_values(link: &urdf_rs::Link) -> Result<(), DynamicsError> {
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    check_finite(&link.name, "mass", &[inertial.mass.value])?;
    check_finite(
        &link.name,
        "inertia",
        &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    )?;
    check_finite(&link.name, "inertial origin xyz", &inertial.origin.xyz.0)?;
    check_finite(&link.name, "inertial origin rpy", &inertial.origin.rpy.0)?;
    if inertial.mass.value < 0.0 {
        return Err(DynamicsError::InvalidLink {
            link: link.name.clone(),
            reason: format!("mass {} is negative", inertial.mass.value),
        });
    }
    Ok(())
}

/// The link's inertia in the link frame, checked for physical consistency.
fn link_inertia(link: &urdf_rs::Link) -> Result<RigidInertia, DynamicsError> {
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    check_inertial_values(link)?;
    let about_com = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let frame = pose(&inertial.origin);
    let rotated = frame.rotation * about_com * frame.rotation.transpose();
    let mass = inertial.mass.value;
    if let Some(violation) = check_link_inertia(mass, &rotated) {
        return Err(DynamicsError::InconsistentInertia {
            link: link.name.clone(),
            violation,
        });
    }
    Ok(RigidInertia::from_com(mass, frame.translation, rotated))
}

/// Builds the model from a parsed URDF.
pub fn build_model<'r>(robot: &'r urdf_rs::Robot) -> Result<Model, DynamicsError> {
    // Ordered maps, not hashed ones: the same document takes the same path through the lookups
    // every time (with std's randomly seeded hashing, libFuzzer counted a few edges more or
    // fewer on each replay of one corpus).
    let mut links: BTreeMap<&'r str, &'r urdf_rs::Link> = BTreeMap::new();
    for link in &robot.links {
        if links.insert(link.name.as_str(), link).is_some() {
            return Err(DynamicsError::InvalidLink {
                link: link.name.clone(),
                reason: "the link is defined twice".into(),
            });
        }
    }
    let mut parent_of: BTreeMap<&str, &str> = BTreeMap::new();
    let mut children: BTreeMap<&'r str, Vec<&'r urdf_rs::Joint>> = BTreeMap::new();
    for joint in &robot.joints {
        let (parent, child) = (joint.parent.link.as_str(), joint.child.link.as_str());
        for (role, name) in [("parent", parent), ("child", child)] {
            if !links.contains_key(name) {
                return Err(DynamicsError::InvalidJoint {
                    joint: joint.name.clone(),
                    reason: format!("its {role} link {name:?} is not defined"),
                });
            }
        }
        if parent_of.insert(child, parent).is_some() {
            return Err(DynamicsError::InvalidLink {
                link: child.to_string(),
                reason: "the link is the child of more than one joint".into(),
            });
        }
        children.entry(parent).or_default().push(joint);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_of.contains_key(n))
        .collect();
    let root = match roots.as_slice() {
        [one] => *one,
        [] => {
            return Err(DynamicsError::Urdf {
                source_name: robot.name.clone(),
                message: "no root link: the joints form a cycle or there are no links".into(),
            })
        }
        many => {
            return Err(DynamicsError::Urdf {
                source_name: robot.name.clone(),
                message: format!("more than one root link: {many:?}"),
            })
        }
    };

    let mut model = Model {
        name: robot.name.clone(),
        root: root.to_string(),
        joints: Vec::new(),
        frames: Vec::new(),
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
    };
    // Pre-order depth-first walk over joints, children in document order (as Pinocchio's
    // parser), so joint indices are topological. Each entry: the joint, the body its parent
    // link moves with, and the parent link's placement in that body.
    let root_link = links[root];
    check_inertial_values(root_link)?;
    model.frames.push(Frame {
        name: root.to_string(),
        joint: None,
        parent_link: None,
        body: None,
        body_from_frame: Transform::identity(),
        link_mass: root_link.inertial.mass.value,
    });
    let mut stack: Vec<(&'r urdf_rs::Joint, Option<usize>, Transform)> = Vec::new();
    let push_children = |stack: &mut Vec<(&'r urdf_rs::Joint, Option<usize>, Transform)>,
                         link: &str,
                         body: Option<usize>,
                         body_from_link: Transform| {
        if let Some(joints) = children.get(link) {
            for joint in joints.iter().rev() {
                stack.push((joint, body, body_from_link));
            }
        }
    };
    push_children(&mut stack, root, None, Transform::identity());
    while let Some((joint, body, body_from_link)) = stack.pop() {
        let child = links[joint.child.link.as_str()];
        check_finite(&child.name, "joint origin xyz", &joint.origin.xyz.0)?;
        check_finite(&child.name, "joint origin rpy", &joint.origin.rpy.0)?;
        let body_from_joint = body_from_link.compose(&pose(&joint.origin));
        let inertia = link_inertia(child)?;
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                if let Some(b) = body {
                    let merged = model.joints[b]
                        .inertia
                        .add(&inertia.to_parent(&body_from_joint));
                    model.joints[b].inertia = merged;
                }
                model.frames.push(Frame {
                    name: child.name.clone(),
                    joint: Some(joint.name.clone()),
                    parent_link: Some(joint.parent.link.clone()),
                    body,
                    body_from_frame: body_from_joint,
                    link_mass: inertia.mass,
                });
                push_children(&mut stack, &child.name, body, body_from_joint);
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let index = model.joints.len();
                model
                    .joints
                    .push(revolute_joint(joint, body, body_from_joint, inertia)?);
                model.frames.push(Frame {
                    name: child.name.clone(),
                    joint: Some(joint.name.clone()),
                    parent_link: Some(joint.parent.link.clone()),
                    body: Some(index),
                    body_from_frame: Transform::identity(),
                    link_mass: inertia.mass,
                });
                push_children(&mut stack, &child.name, Some(index), Transform::identity());
            }
            ref other => {
                return Err(DynamicsError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    link: child.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
    }
    if model.frames.len() != robot.links.len() {
        let reached: BTreeSet<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
        let missing = robot
            .links
            .iter()
            .find(|l| !reached.contains(l.name.as_str()))
            .map(|l| l.name.clone())
            .unwrap_or_default();
        return Err(DynamicsError::InvalidLink {
            link: missing,
            reason: "the link is not reachable from the root (the joints form a cycle)".into(),
        });
    }
    Ok(model)
}

fn revolute_joint(
    joint: &urdf_rs::Joint,
    parent: Option<usize>,
    parent_from_joint: Transform,
    inertia: RigidInertia,
) -> Result<Joint, DynamicsError> {
    let xyz = joint.axis.xyz.0;
    let axis = Vector3::new(xyz[0], xyz[1], xyz[2]);
    let norm = axis.norm();
    if !norm.is_finite() || norm < 1e-9 {
        return Err(DynamicsError::InvalidJoint {
            joint: joint.name.clone(),
            reason: format!("axis {xyz:?} is not a direction"),
        });
    }
    let limits = match joint.joint_type {
        urdf_rs::JointType::Revolute => {
            let (lo, hi) = (joint.limit.lower, joint.limit.upper);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(DynamicsError::InvalidJoint {
                    joint: joint.name.clone(),
                    reason: format!("limits [{lo}, {hi}] are not an interval"),
                });
            }
            Some((lo, hi))
        }
        _ => None,
    };
    let damping = joint.dynamics.as_ref().map(|d| d.damping).unwrap_or(0.0);
    if !damping.is_finite() || damping < 0.0 {
        return Err(DynamicsError::InvalidJoint {
            joint: joint.name.clone(),
            reason: format!("damping {damping} must be finite and non-negative"),
        });
    }
    Ok(Joint {
        name: joint.name.clone(),
        link: joint.child.link.clone(),
        parent,
        placement_is_translation: parent_from_joint.rotation == Matrix3::identity(),
        parent_from_joint,
        axis: JointAxis::from_unit(axis / norm),
        inertia,
        damping,
        limits,
    })
}

/// Re-exported so callers of [`load_urdf_str`] can match on the violation.
pub type LinkInertiaViolation = InertiaViolation;
