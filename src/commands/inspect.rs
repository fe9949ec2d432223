//! `perceive inspect robot FILE.urdf`: the kinematic tree, link masses, total mass, degrees of
//! freedom and number of base inertial parameters of a robot description.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use perceive::dynamics::{base_parameters, load_urdf_file, Model, PARAMETERS_PER_LINK};

/// Arguments of `perceive inspect`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct InspectArgs {
    /// A recording (.mcap) to describe.
    pub file: Option<PathBuf>,
    /// Skip and count unusable /joint_states samples instead of stopping at the first.
    #[arg(long)]
    pub skip_bad_samples: bool,
    /// What kind of file.
    #[command(subcommand)]
    pub what: Option<InspectWhat>,
}

/// The kinds of file `inspect` describes.
#[derive(Debug, Subcommand)]
pub enum InspectWhat {
    /// A robot description (URDF).
    Robot {
        /// The URDF file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Runs the subcommand.
pub fn run(args: InspectArgs) -> Result<()> {
    let what = match (args.what, args.file) {
        (Some(w), _) => w,
        (None, Some(file)) => return inspect_recording(&file, args.skip_bad_samples),
        (None, None) => {
            anyhow::bail!("give a recording (perceive inspect FILE.mcap) or `robot FILE.urdf`")
        }
    };
    match what {
        InspectWhat::Robot { file, json } => {
            let model = load_urdf_file(&file)
                .with_context(|| format!("loading robot {}", file.display()))?;
            let base = base_parameters(&model, 64, 0)
                .with_context(|| format!("base parameters of {}", file.display()))?;
            if json {
                println!("{}", robot_json(&model, base.count()));
            } else {
                print!("{}", robot_report(&model, base.count()));
            }
            Ok(())
        }
    }
}

/// Topics, schemas, counts, rates, duration, metadata and per-joint ranges of a recording.
fn inspect_recording(path: &std::path::Path, skip_bad_samples: bool) -> Result<()> {
    let options = perceive::dataset::ReadOptions { skip_bad_samples };
    let rec = perceive::dataset::Recording::read_with(path, options)
        .with_context(|| format!("reading recording {}", path.display()))?;
    let mut out = String::new();
    let duration = rec.duration_secs();
    let _ = writeln!(out, "recording {}", path.display());
    let _ = writeln!(out, "duration: {duration:.2} s");
    let _ = writeln!(out, "topics:");
    for (topic, count) in &rec.counts {
        // The rate over the topic's own span (camera frames cover only the hold).
        let span = rec
            .time_spans
            .get(topic)
            .map_or(0.0, |(first, last)| (last - first) as f64 * 1e-9);
        let rate = if span > 0.0 {
            (*count as f64 - 1.0) / span
        } else {
            0.0
        };
        let schema = rec.schemas.get(topic).map(String::as_str).unwrap_or("?");
        let _ = writeln!(
            out,
            "  {topic:<22} {count:>8} msgs {rate:>8.2} Hz  {schema}"
        );
    }
    for (reason, count) in &rec.skipped {
        let _ = writeln!(out, "skipped: {count} /joint_states messages ({reason})");
    }
    let _ = writeln!(out, "metadata:");
    for (k, v) in &rec.metadata {
        let _ = writeln!(out, "  {k} = {v}");
    }
    for (t, o) in &rec.objects {
        let _ = writeln!(
            out,
            "object at {:.2} s: rod {} ({:.4} m × r {:.4} m, {:.3} kg), {}",
            *t as f64 * 1e-9,
            o.label,
            o.length_m,
            o.radius_m,
            o.mass_kg,
            if o.measured {
                "measured by the camera"
            } else {
                "as presented"
            }
        );
    }
    out.push_str(&joint_ranges(&rec));
    print!("{out}");
    Ok(())
}

/// Each joint's range of readings and of pressure differences in a recording.
fn joint_ranges(rec: &perceive::dataset::Recording) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "joints (potentiometer V min / max, pressure difference V min / max):"
    );
    for (j, name) in rec.joint_names.iter().enumerate() {
        let range = |rows: &Vec<Vec<f64>>| {
            rows.iter()
                .filter_map(|r| r.get(j))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                })
        };
        let (qa, qb) = range(&rec.position);
        let (ea, eb) = range(&rec.effort);
        let _ = writeln!(
            out,
            "  {name:<20} {qa:>7.3} {qb:>7.3}   {ea:>7.3} {eb:>7.3}"
        );
    }
    out
}

fn robot_json(model: &Model, base_count: usize) -> serde_json::Value {
    serde_json::json!({
        "name": model.name,
        "root": model.root,
        "dof": model.dof(),
        "total_mass_kg": model.total_mass(),
        "moving_mass_kg": model.moving_mass(),
        "inertial_parameters": model.dof() * PARAMETERS_PER_LINK,
        "base_parameters": base_count,
        "joints": model.joints.iter().map(|j| serde_json::json!({
            "name": j.name,
            "link": j.link,
            "parent": j.parent.map(|p| model.joints[p].name.clone()),
            "axis": j.axis.vector().as_slice(),
            "limits": j.limits.map(|(lo, hi)| [lo, hi]),
            "damping": j.damping,
            "body_mass_kg": j.inertia.mass,
        })).collect::<Vec<_>>(),
        "links": model.frames.iter().map(|f| serde_json::json!({
            "name": f.name,
            "mass_kg": f.link_mass,
            "moves_with": f.body.map(|b| model.joints[b].name.clone()),
        })).collect::<Vec<_>>(),
    })
}

/// The text report: a tree of links and joints, then the totals.
pub fn robot_report(model: &Model, base_count: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "robot {:?}", model.name);
    let _ = writeln!(
        out,
        "kinematic tree (link [mass]  <- joint type axis range):"
    );
    let _ = writeln!(
        out,
        "{} [{:.3} kg]  (fixed base)",
        model.root, model.frames[0].link_mass
    );
    let mut depth: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    depth.insert(model.root.as_str(), 0);
    for frame in model.frames.iter().skip(1) {
        let parent = frame.parent_link.as_deref().unwrap_or(model.root.as_str());
        let joint_name = frame.joint.as_deref().unwrap_or("?");
        let label = match frame.body.map(|b| &model.joints[b]) {
            Some(j) if j.link == frame.name => {
                let range = match j.limits {
                    Some((lo, hi)) => format!("[{lo:.3}, {hi:.3}] rad"),
                    None => "continuous".into(),
                };
                let a = j.axis.vector();
                format!(
                    "<- {joint_name}: revolute, axis ({:.3}, {:.3}, {:.3}), {range}, η {} N·m·s/rad",
                    a.x, a.y, a.z, j.damping
                )
            }
            _ => format!("<- {joint_name}: fixed"),
        };
        let d = depth.get(parent).copied().unwrap_or(0) + 1;
        depth.insert(frame.name.as_str(), d);
        let _ = writeln!(
            out,
            "{}{} [{:.3} kg]  {label}",
            "  ".repeat(d),
            frame.name,
            frame.link_mass
        );
    }
    let _ = writeln!(out, "degrees of freedom: {}", model.dof());
    let _ = writeln!(out, "links: {}", model.frames.len());
    let _ = writeln!(out, "total mass: {:.4} kg", model.total_mass());
    let _ = writeln!(out, "moving mass: {:.4} kg", model.moving_mass());
    let _ = writeln!(
        out,
        "inertial parameters: {} ({} per link: m, m·b, Vec6[I], η)",
        model.dof() * PARAMETERS_PER_LINK,
        PARAMETERS_PER_LINK
    );
    let _ = writeln!(out, "base parameters: {base_count}");
    out
}
