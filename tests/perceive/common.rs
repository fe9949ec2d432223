//! Shared helpers: models, random states, and random URDF trees.

use perceive::dynamics::{load_urdf_file, load_urdf_str, Model};
use proptest::prelude::*;

pub fn repo_path(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn human_arm() -> Model {
    load_urdf_file(repo_path("robots/human_arm_7dof.urdf")).expect("the committed URDF loads")
}

/// A random state (q, qd, qdd) for an `n`-DoF model.
pub fn state(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-3.0f64..3.0, n),
        prop::collection::vec(-2.0f64..2.0, n),
        prop::collection::vec(-5.0f64..5.0, n),
    )
}

/// URDF text of a random tree of `parents.len()` revolute joints (joint i hangs from link
/// `parents[i]`, 0 = base), with general axes, rotated origins, offset inertias, a fixed
/// child link with mass on some links, and damping.
pub fn random_tree_urdf(spec: &TreeSpec) -> String {
    let mut s = String::from("<robot name=\"random\">\n<link name=\"l0\"/>\n");
    for (i, j) in spec.joints.iter().enumerate() {
        let k = i + 1;
        let [ixx, iyy, izz] = j.principal;
        s += &format!(
            "<link name=\"l{k}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><mass value=\"{}\"/>\
             <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/></inertial></link>\n",
            j.com[0], j.com[1], j.com[2], j.inertia_rpy[0], j.inertia_rpy[1], j.inertia_rpy[2], j.mass
        );
        s += &format!(
            "<joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{k}\"/>\
             <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"5\"/><dynamics damping=\"{}\"/></joint>\n",
            j.parent, j.xyz[0], j.xyz[1], j.xyz[2], j.rpy[0], j.rpy[1], j.rpy[2],
            j.axis[0], j.axis[1], j.axis[2], j.damping
        );
        if j.fixed_child {
            s += &format!(
                "<link name=\"f{k}\"><inertial><origin xyz=\"0.05 0 0.02\"/><mass value=\"0.3\"/>\
                 <inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.002\" iyz=\"0\" izz=\"0.0025\"/></inertial></link>\n\
                 <joint name=\"fixed{k}\" type=\"fixed\"><parent link=\"l{k}\"/><child link=\"f{k}\"/>\
                 <origin xyz=\"0.1 0.02 -0.03\" rpy=\"0.2 0.1 -0.3\"/></joint>\n"
            );
        }
    }
    s + "</robot>\n"
}

#[derive(Debug, Clone)]
pub struct JointSpec {
    pub parent: usize,
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    pub axis: [f64; 3],
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia_rpy: [f64; 3],
    pub principal: [f64; 3],
    pub damping: f64,
    pub fixed_child: bool,
}

#[derive(Debug, Clone)]
pub struct TreeSpec {
    pub joints: Vec<JointSpec>,
}

fn v3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

pub fn tree_spec() -> impl Strategy<Value = TreeSpec> {
    (2usize..9)
        .prop_flat_map(|n| {
            let joints: Vec<_> = (0..n)
                .map(|i| {
                    (
                        0..=i,
                        v3(0.3),
                        v3(1.5),
                        v3(1.0).prop_filter("axis", |a| {
                            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) > 0.05
                        }),
                        0.1f64..3.0,
                        v3(0.2),
                        v3(1.5),
                        // principal moments obeying the triangle inequality
                        (0.01f64..0.1, 0.01f64..0.1, 0.0f64..1.0),
                        0.0f64..0.5,
                        any::<bool>(),
                    )
                })
                .collect();
            joints
        })
        .prop_map(|joints| TreeSpec {
            joints: joints
                .into_iter()
                .map(
                    |(
                        parent,
                        xyz,
                        rpy,
                        axis,
                        mass,
                        com,
                        inertia_rpy,
                        (a, b, t),
                        damping,
                        fixed,
                    )| {
                        let lo = (a - b).abs();
                        let c = lo + t * (a + b - lo);
                        JointSpec {
                            parent,
                            xyz,
                            rpy,
                            axis,
                            mass,
                            com,
                            inertia_rpy,
                            principal: [a, b, c.max(1e-4)],
                            damping,
                            fixed_child: fixed,
                        }
                    },
                )
                .collect(),
        })
}

pub fn tree_model(spec: &TreeSpec) -> Model {
    load_urdf_str(&random_tree_urdf(spec)).expect("generated URDF is valid")
}

/// Largest absolute entry difference.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The fenced example of `docs/cluster.md` whose comment line (after the shebang) starts with
/// `# NAME`.
pub fn cluster_example(name: &str) -> String {
    let doc = std::fs::read_to_string(repo_path("docs/cluster.md")).unwrap();
    doc.split("```")
        .skip(1)
        .step_by(2)
        .filter_map(|b| b.split_once('\n').map(|(_, body)| body))
        .find(|body| {
            body.lines()
                .nth(1)
                .is_some_and(|l| l.starts_with(&format!("# {name}")))
        })
        .unwrap_or_else(|| panic!("docs/cluster.md has no {name}"))
        .to_string()
}

/// The number of tasks of a Slurm script's `#SBATCH --array=0-M` line (counted from 0, as
/// shards are).
pub fn slurm_tasks(script: &str) -> usize {
    script
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array=0-"))
        .expect("an array counted from 0")
        .parse::<usize>()
        .unwrap()
        + 1
}

/// Runs a cluster example with bash in the repository, with `perceive` on PATH and `env` set,
/// as the job runner would; fails the test when it fails.
pub fn run_cluster_script(script: &str, env: &[(&str, String)]) {
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_perceive"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg(script)
        .current_dir(repo_path(""))
        .env("PATH", path)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{script}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
