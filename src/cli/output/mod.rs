//! Running `fk` and `ik` and formatting their results (text, or JSON).

use super::args::{
    parse_branches, parse_list, parse_number, FkArgs, IkArgs, ImportUrdfArgs, SingularArgs,
    SweepArgs, UrdfArgs,
};
use super::CliError;

mod plan_run;

pub use plan_run::plan;
use redres::robot::Limits;
use redres::{ik, jacobian, wrap_to_pi, Joints, Pose};
use serde::Serialize;
use std::fmt::Write as _;

fn to_json<T: Serialize>(v: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(v).map_err(|e| CliError::Usage(format!("JSON output failed: {e}")))
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A pose in the JSON: position (mm), rotation matrix (rows), roll-pitch-yaw (rad).
#[derive(Serialize)]
struct PoseJson {
    position: [f64; 3],
    rotation: Vec<Vec<f64>>,
    rpy: [f64; 3],
}

impl PoseJson {
    fn of(pose: &Pose) -> Self {
        let p = pose.position();
        let e = pose.rpy();
        PoseJson {
            position: [p.x, p.y, p.z],
            rotation: rows(pose.rotation()),
            rpy: [e.roll, e.pitch, e.yaw],
        }
    }
}

/// The JSON of `redres fk`: the TCP in the world (`position`, `rotation`, `rpy`), the
/// wrist W (frame 7) in the world, and the model's φ, branch and singularity measures
/// (at W).
#[derive(Serialize)]
struct FkJson {
    position: [f64; 3],
    rotation: Vec<Vec<f64>>,
    rpy: [f64; 3],
    /// Frame 7 (origin W) in the world.
    wrist: PoseJson,
    /// `null` when W is on the joint-1 axis (φ undefined there).
    phi: Option<f64>,
    branch: Option<[i8; 3]>,
    manipulability: f64,
    singular_index: f64,
    sigma_min: f64,
    /// The geometric Jacobian at W in the world (rows ω, v; columns the robot's joints).
    jacobian: Vec<Vec<f64>>,
    /// The same at the TCP: v_tcp = v_W + ω × (p_tcp − p_W).
    jacobian_tcp: Vec<Vec<f64>>,
    /// Singularity conditions 1-4 that hold within the classification tolerance.
    conditions: redres::singularity::ConditionSet,
}

pub fn fk(a: &FkArgs) -> Result<String, CliError> {
    let robot = a.common.robot()?;
    let arm = robot.arm();
    let q = Joints::from_slice(&parse_list("joints", &a.joints)?)?;
    let f = robot.fk(&q);
    let pose = f.tcp;
    let theta = robot.to_model(&q);
    let rec = ik::recover(arm, &theta).ok();
    let j = robot.jacobian_wrist(&q);
    // The closed form: exact 0 on the singular set, where √det(JJᵀ) is round-off (~1e-3).
    let w = jacobian::manipulability_closed_form(arm, &theta);
    let p = pose.position();
    let e = pose.rpy();
    let out = FkJson {
        position: [p.x, p.y, p.z],
        rotation: rows(pose.rotation()),
        rpy: [e.roll, e.pitch, e.yaw],
        wrist: PoseJson::of(&f.wrist),
        phi: rec.map(|r| r.phi),
        branch: rec.map(|r| r.branch.to_ints()),
        manipulability: w,
        singular_index: jacobian::singular_index(w),
        // σ_min at W: the base rotation and joint directions do not change it.
        sigma_min: jacobian::sigma_min_of(&j),
        jacobian: rows(&j),
        jacobian_tcp: rows(&robot.jacobian_tcp(&q)),
        conditions: redres::singularity::classify(arm, &theta).conditions,
    };
    if a.common.json {
        return to_json(&out);
    }
    let mut s = String::new();
    let _ = writeln!(s, "position (mm)      {:.6} {:.6} {:.6}", p.x, p.y, p.z);
    let _ = writeln!(
        s,
        "rpy (rad)          {:.6} {:.6} {:.6}",
        e.roll, e.pitch, e.yaw
    );
    if f.wrist != f.tcp {
        let w = f.wrist.position();
        let _ = writeln!(s, "wrist W (mm)       {:.6} {:.6} {:.6}", w.x, w.y, w.z);
    }
    match rec {
        Some(r) => {
            let _ = writeln!(s, "phi (rad)          {:.6}", r.phi);
            let _ = writeln!(s, "branch             {}", r.branch);
        }
        None => {
            let _ = writeln!(s, "phi, branch        undefined (W on the joint-1 axis)");
        }
    }
    let _ = writeln!(s, "manipulability     {:.6} mm^3", out.manipulability);
    let _ = writeln!(s, "singular index     {:.6e}", out.singular_index);
    let _ = writeln!(s, "sigma_min          {:.6e}", out.sigma_min);
    let _ = write!(s, "conditions         {:?}", out.conditions.numbers());
    Ok(s)
}

#[derive(Serialize)]
#[serde(untagged)]
enum SolutionJson {
    Ok {
        branch: [i8; 3],
        /// The robot's joints: per joint the 2π-representative within the limits nearest
        /// the seed (default 0).
        joints: [f64; 7],
        wrist_aligned: bool,
        within_limits: bool,
        /// The first joint (1-based) with no representative within its limits.
        #[serde(skip_serializing_if = "Option::is_none")]
        outside_limits_joint: Option<usize>,
    },
    Err {
        branch: [i8; 3],
        error: String,
    },
}

#[derive(Serialize)]
struct IkJson {
    phi: f64,
    phi_range: Vec<[f64; 2]>,
    solutions: Vec<SolutionJson>,
}

/// `redres ik`: the output, and the error to exit with when no requested branch has a
/// solution (the output still lists each branch's error).
pub fn ik(a: &IkArgs) -> Result<(String, Option<CliError>), CliError> {
    let robot = a.common.robot()?;
    let pose = Pose::from_slice(&parse_list("pose", &a.pose)?)?;
    let phi = parse_number("phi", &a.phi)?;
    if !phi.is_finite() {
        return Err(redres::KinematicsError::NonFiniteScalar {
            what: "phi",
            value: phi,
        }
        .into());
    }
    let branches = parse_branches(&a.branch)?;
    let seed = match &a.seed {
        Some(text) => Some(Joints::from_slice(&parse_list("seed", text)?)?),
        None => None,
    };
    // --theta7-ref is the robot's θ7; the model's problem takes the model's.
    let theta7_ref = robot.joint_maps()[6].to_model(parse_number("theta7-ref", &a.theta7_ref)?);
    let prob = robot
        .ik_problem(&pose)
        .map_err(redres::Error::from)?
        .with_theta7_reference(theta7_ref)?;
    let mut failures = Vec::new();
    let solutions: Vec<SolutionJson> = branches
        .iter()
        .map(|b| match prob.solve(phi, *b) {
            Ok(s) => {
                let u = robot.user_solution(&s, seed.as_ref());
                SolutionJson::Ok {
                    branch: b.to_ints(),
                    joints: u.joints.to_array(),
                    wrist_aligned: u.wrist_aligned,
                    within_limits: u.within_limits(),
                    outside_limits_joint: match u.limits {
                        Limits::Within => None,
                        Limits::Outside { joint } => Some(joint),
                    },
                }
            }
            Err(e) => {
                let error = e.to_string();
                failures.push(e);
                SolutionJson::Err {
                    branch: b.to_ints(),
                    error,
                }
            }
        })
        .collect();
    let out = IkJson {
        phi: wrap_to_pi(phi),
        phi_range: prob.feasible().intervals(),
        solutions,
    };
    let fail = if failures.len() == branches.len() {
        failures.into_iter().next().map(CliError::from)
    } else {
        None
    };
    if a.common.json {
        return Ok((to_json(&out)?, fail));
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "phi = {:.6} rad, feasible phi: {}",
        out.phi,
        prob.feasible()
    );
    for sol in &out.solutions {
        match sol {
            SolutionJson::Ok {
                branch,
                joints,
                wrist_aligned,
                outside_limits_joint,
                ..
            } => {
                let q: Vec<String> = joints.iter().map(|v| format!("{v:+.6}")).collect();
                let mut flag = if *wrist_aligned {
                    "  (wrist aligned: theta7 = reference)".to_string()
                } else {
                    String::new()
                };
                if let Some(j) = outside_limits_joint {
                    let _ = write!(flag, "  (outside the limits: joint {j})");
                }
                let _ = writeln!(
                    s,
                    "{:+},{:+},{:+}  {}{flag}",
                    branch[0],
                    branch[1],
                    branch[2],
                    q.join(" ")
                );
            }
            SolutionJson::Err { branch, error } => {
                let _ = writeln!(
                    s,
                    "{:+},{:+},{:+}  error: {error}",
                    branch[0], branch[1], branch[2]
                );
            }
        }
    }
    Ok((s.trim_end().to_string(), fail))
}

pub fn singular(a: &SingularArgs) -> Result<String, CliError> {
    let robot = a.common.robot()?;
    let pose = Pose::from_slice(&parse_list("pose", &a.pose)?)?;
    // The singular φ of the model for the wrist pose of this TCP pose.
    let set = redres::singularity::predict(robot.arm(), &robot.wrist_pose(&pose))?;
    if a.common.json {
        return to_json(&set);
    }
    let mut s = String::new();
    if !set.pose_conditions.is_empty() {
        let c: Vec<u8> = set.pose_conditions.iter().map(|k| k.number()).collect();
        let _ = writeln!(s, "singular for every phi: conditions {c:?}");
    }
    if set.singular_phis.is_empty() && set.pose_conditions.is_empty() {
        let _ = writeln!(s, "no singular phi for this pose");
    }
    for p in &set.singular_phis {
        let b: Vec<String> = p.branches.iter().map(|b| b.to_string()).collect();
        let _ = writeln!(
            s,
            "phi = {:+.6} rad  condition {} (type {})  branches {}",
            p.phi,
            p.condition.number(),
            p.singularity_type().as_str(),
            b.join(" ")
        );
    }
    Ok(s.trim_end().to_string())
}

/// `redres urdf`: the URDF text (or, with `--json`, `{"urdf": text, "joints": [names]}`).
/// With `--robot`, the robot's URDF (base, tool, joint conventions, limits).
pub fn urdf(a: &UrdfArgs) -> Result<String, CliError> {
    let (text, tip) = if a.common.robot.is_some() {
        let robot = a.common.robot()?;
        (redres::urdf::robot_to_urdf(&robot), redres::urdf::TOOL_LINK)
    } else {
        (redres::urdf::to_urdf(&a.arm()?), redres::urdf::TIP_LINK)
    };
    if a.common.json {
        return to_json(&serde_json::json!({
            "urdf": text,
            "joints": redres::urdf::JOINT_NAMES,
            "tip_link": tip,
        }));
    }
    Ok(text.trim_end().to_string())
}

/// `redres import-urdf`: the robot TOML of the URDF's chain.
pub fn import_urdf(a: &ImportUrdfArgs) -> Result<String, CliError> {
    let text = std::fs::read_to_string(&a.file).map_err(|source| redres::Error::Io {
        path: a.file.clone(),
        source,
    })?;
    let toml = redres::urdf_import::import_urdf_toml_in(
        &text,
        a.base_link.as_deref(),
        a.tip_link.as_deref(),
        a.file.parent(),
    )
    .map_err(|e| CliError::Lib(redres::Error::from(e)))?;
    Ok(toml.trim_end().to_string())
}

/// `redres sweep`: plans, `sweep.csv`, `<weight>_sweep.png/.svg` (one set, all or nothing).
pub fn sweep(a: &SweepArgs) -> Result<String, CliError> {
    use redres::plot::{LineChart, Series};
    let (name, list) = a.weight.split_once('=').ok_or_else(|| {
        CliError::Usage(format!(
            "--weight {}: expected NAME=v1,v2,… (e.g. travel=0,1e-3)",
            a.weight
        ))
    })?;
    let values = parse_list("weight", list)?;
    let p = redres::config::load(&a.config)?;
    let s = redres::sweep::run(&p, name, &values)?;
    let mut chart = LineChart::new(
        format!("Trade-off over weights.{name}: mean ω against joint travel"),
        "joint travel Σ|Δθ| (rad)",
        "mean ω (mm³)",
    );
    for (i, pt) in s.points.iter().enumerate() {
        let v = pt.value.unwrap_or(f64::NAN);
        chart = chart.with_series(
            Series::points(
                format!("position, {name} = {v}"),
                vec![(pt.travel, pt.omega_mean)],
            )
            .with_color(redres::plot::palette(i))
            .with_width(6),
        );
    }
    chart = chart.with_series(
        Series::points(
            "velocity baseline (reference)",
            vec![(s.baseline.travel, s.baseline.omega_mean)],
        )
        .with_color(plotters::style::RGBColor(0, 0, 0))
        .with_width(8),
    );
    // Margins: no point on the frame (the legend is a strip below the chart).
    let all: Vec<(f64, f64)> = s
        .points
        .iter()
        .chain(std::iter::once(&s.baseline))
        .map(|p| (p.travel, p.omega_mean))
        .collect();
    let (x0, x1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let (dx, dy) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
    chart = chart
        .with_x_range(x0 - 0.08 * dx, x1 + 0.08 * dx)
        .with_y_range(y0 - 0.08 * dy, y1 + 0.08 * dy);
    let png = {
        let (rgb, w, h) = redres::plot::render_rgb(&chart)?;
        redres::plot::encode_png(&rgb, w, h)?
    };
    let svg = redres::plot::render_svg(&chart)?;
    let stem = format!("{name}_sweep");
    let files = vec![
        ("sweep.csv".to_string(), redres::sweep::csv(&s).into_bytes()),
        (format!("{stem}.png"), png),
        (format!("{stem}.svg"), svg.into_bytes()),
    ];
    let written = redres::output::write_set(&a.out, &files, &[])?;
    let mut out = redres::sweep::csv(&s);
    for w in written {
        let _ = writeln!(out, "wrote {}", w.display());
    }
    Ok(out.trim_end().to_string())
}
