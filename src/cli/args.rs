//! Command-line arguments (clap derive).

use super::CliError;
use clap::{Args, Parser, Subcommand};
use redres::robot::Robot;
use redres::{Branch, Geometry};

const AFTER_HELP: &str = "\
Conventions: millimetres and radians; pose = x,y,z,roll,pitch,yaw with R = Rz(yaw)·Ry(pitch)·Rx(roll);
φ is the signed angle from SW to SA about k = (p_y, −p_x, 0)/r; a branch is GK1,GK2,GK3 (each ±1).
Your robot: --robot FILE (a TOML [robot] table: geometry, base, tool, joint_offsets, joint_directions,
limits) makes poses the TCP in the world and joints yours (θ_model = direction·θ_user + offset);
`redres import-urdf arm.urdf > robot.toml` writes one from a URDF.

Examples:
  redres ik --pose 30,0,10,0.2,0.3,0.5 --phi 0.5 --branch all --json
  redres fk --joints 0,3,-3,1.43,0.04,1.79,0.47 --json
  redres ik --pose=-30,-10,10,0,0,0 --phi=-0.5 --branch 1,-1,1
  redres import-urdf arm.urdf > robot.toml && redres fk --robot robot.toml --joints 0,1,0,1,0,1,0 --json";

/// Kinematics and redundancy resolution of the 7-DOF arm of Shi et al. (Sensors 2021).
#[derive(Debug, Parser)]
#[command(name = "redres", version, about, after_help = AFTER_HELP)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Forward kinematics: joints → pose, φ, branch, Jacobian, ω, λ, σ_min.
    #[command(after_help = "Example:\n  redres fk --joints 0.1,0.2,0.3,0.4,0.5,0.6,0.7 --json")]
    Fk(FkArgs),
    /// Closed-form inverse kinematics: pose + φ (+ branch) → joints.
    #[command(
        after_help = "Examples:\n  redres ik --pose 30,0,10,0.2,0.3,0.5 --phi 0.5 --branch all --json\n  redres ik --pose 1,0,0,0,1,0,0,0,1,40,10,10 --phi -0.3 --branch 1,1,-1"
    )]
    Ik(IkArgs),
    /// Singular redundancy angles of a pose, per branch, with the condition behind each.
    #[command(
        after_help = "Examples:\n  redres singular --pose 30,0,10,0.2,0.3,0.5 --json\n  redres singular --pose 1,0,0,0,1,0,0,0,1,40,10,10\n\nConditions (docs/CONVENTIONS.md, \"Singular conditions\"): 1 s6=0 & s3=0, 2 s6=0 & s5=0 (type I, avoidable by φ);\n3 W on the joint-1 axis, 4 S, A, E, W collinear (type II)."
    )]
    Singular(SingularArgs),
    /// Resolve φ along a trajectory from a TOML config; write trajectory.csv, summary.json, figures.
    #[command(
        after_help = "Examples:\n  redres plan configs/case3.toml\n  redres plan configs/case1.toml --out /tmp/case1\n\nThe config's sections and every key are documented in configs/case3.toml."
    )]
    Plan(PlanArgs),
    /// One plan per value of a weight: sweep.csv and a trade-off figure (mean ω vs joint travel).
    #[command(
        after_help = "Example:\n  redres sweep configs/case3.toml --weight travel=0,5e-4,1e-3,2e-3,5e-3 --out out/sweep\n\nThe velocity method on the same config is drawn as a reference point."
    )]
    Sweep(SweepArgs),
    /// Export the arm as a URDF robot description (metres; joint i is θi; link `tip` = frame 7 at W).
    #[command(
        after_help = "Examples:\n  redres urdf > arm.urdf\n  redres urdf --geometry 10,20,30,20 --limits=-3,3,-1.5,1.5,-3,3,-2,2,-3,3,-2,2,-3,3 > arm.urdf\n  redres urdf --robot robot.toml > robot.urdf\n\nJoint origins follow the modified D-H table: xyz = RotX(α_{i-1})·(a_{i-1}, 0, d_i), rpy = (α_{i-1}, 0, 0),\naxis z (TransZ(d_i) commutes with RotZ(θ_i), so no extra fixed offsets). Without --robot: the model arm,\nrevolute joints limited to ±π (or --limits). With --robot: base_link -base_joint-> link0 ... link7 -> tip\n-tool_joint-> tool (the TCP); joint i has the axis ±z of its direction and its offset in the origin, the\nuser's limits (any finite range), and a joint without a limit is `continuous` - so the URDF follows the\ncontinuous joints of trajectory.csv, and `redres import-urdf` reads it back as the same robot."
    )]
    Urdf(UrdfArgs),
    /// Import a URDF chain with this arm's topology and print it as a robot TOML ([robot] table).
    #[command(
        name = "import-urdf",
        after_help = "Examples:\n  redres import-urdf arm.urdf > robot.toml\n  redres import-urdf arm.urdf --base-link base_link --tip-link tool0 > robot.toml\n  redres fk --robot robot.toml --joints 0,1,0,1,0,1,0\n\nThe chain runs from --base-link (default: the root link) to --tip-link (default: the single leaf);\nits 7 revolute/continuous joints must have the structure of the model's D-H table at the zero\nconfiguration: axis 1 ⟂ 2 meeting at S; 2 ∥ 3 ∥ 4 with S and the feet on axes 3, 4 in one plane P\nperpendicular to them; axis 5 in P meeting axis 4 at a right angle; axes 5, 6, 7 meeting at W with\n5 ⟂ 6 ⟂ 7. Whatever the link frames are, the import finds geometry (d1..d4), base, tool,\njoint_offsets, joint_directions and limits (`continuous` for a continuous joint), then checks FK of\nthe URDF against the imported robot on 1000 random joint vectors (≤ 1e-6 mm, 1e-9 rad) or refuses.\nA chain that breaks the topology gets one line naming the first joint pair and by how much."
    )]
    ImportUrdf(ImportUrdfArgs),
    /// Write DIR/view.html: an offline page showing the arm of a plan output DIR moving.
    #[command(
        after_help = "Example:\n  redres plan configs/case3.toml --out out/case3 && redres view out/case3\n\nReads DIR/trajectory.csv and DIR/summary.json; the page embeds its data and loads no URL."
    )]
    View(ViewArgs),
}

/// `redres import-urdf`.
#[derive(Debug, Args)]
pub struct ImportUrdfArgs {
    /// The URDF file.
    pub file: std::path::PathBuf,
    /// The link the chain starts from (the world; default: the URDF's root link).
    #[arg(long, value_name = "NAME")]
    pub base_link: Option<String>,
    /// The link the chain ends at (the TCP; default: the single leaf link).
    #[arg(long, value_name = "NAME")]
    pub tip_link: Option<String>,
}

/// `redres view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A `redres plan` output directory (with trajectory.csv and summary.json).
    pub dir: std::path::PathBuf,
}

/// `redres urdf`.
#[derive(Debug, Args)]
pub struct UrdfArgs {
    /// Joint limits in rad as 14 numbers min1,max1,...,min7,max7 (default: −π,π for every joint).
    /// With --robot the limits are the robot file's.
    #[arg(
        long,
        value_name = "MIN1,MAX1,..,MIN7,MAX7",
        allow_hyphen_values = true,
        conflicts_with = "robot"
    )]
    pub limits: Option<String>,
    #[command(flatten)]
    pub common: Common,
}

impl UrdfArgs {
    /// The arm with the given geometry and limits.
    pub fn arm(&self) -> Result<redres::Arm, CliError> {
        let arm = self.common.arm()?;
        let Some(text) = &self.limits else {
            return Ok(arm);
        };
        let v = parse_list("limits", text)?;
        if v.len() != 14 {
            return Err(redres::KinematicsError::WrongCount {
                what: "limits",
                expected: "14 (min1,max1,...,min7,max7)",
                got: v.len(),
            }
            .into());
        }
        let mut lim = [redres::JointLimit::FREE; 7];
        for (j, l) in lim.iter_mut().enumerate() {
            *l = redres::JointLimit::new(j + 1, v[2 * j], v[2 * j + 1])?;
        }
        Ok(arm.with_limits(lim))
    }
}

/// `redres singular`.
#[derive(Debug, Args)]
pub struct SingularArgs {
    /// Pose: x,y,z,roll,pitch,yaw (mm, rad) or 12 numbers: row-major 3×3 rotation, then x,y,z.
    #[arg(long, value_name = "X,Y,Z,R,P,Y", allow_hyphen_values = true)]
    pub pose: String,
    #[command(flatten)]
    pub common: Common,
}

/// `redres plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The TOML config (see configs/case1.toml, configs/case3.toml).
    pub config: std::path::PathBuf,
    /// Output directory (overrides [output].dir).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Do not draw figures (overrides [output].figures).
    #[arg(long)]
    pub no_figures: bool,
    /// Also draw {name}_arm.gif, the arm moving along the path (overrides [output].animation).
    #[arg(long)]
    pub animation: bool,
    /// Put each stage's wall time in summary.json (overrides [output].timings; the file is
    /// then no longer the same bytes for the same config).
    #[arg(long)]
    pub timings: bool,
    /// Link lengths d1,d2,d3,d4 in mm (overrides [robot].geometry).
    #[arg(long, value_name = "D1,D2,D3,D4", allow_hyphen_values = true)]
    pub geometry: Option<String>,
    /// A robot file whose [robot] table replaces the config's (a plan config works too).
    #[arg(long, value_name = "FILE", conflicts_with = "geometry")]
    pub robot: Option<std::path::PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `redres sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The TOML config.
    pub config: std::path::PathBuf,
    /// NAME=v1,v2,… with NAME one of manipulability, travel, theta2_hold, smoothness.
    #[arg(long, value_name = "NAME=V1,V2,..")]
    pub weight: String,
    /// Output directory for sweep.csv and the figure.
    #[arg(long)]
    pub out: std::path::PathBuf,
}

/// Options every subcommand takes.
#[derive(Debug, Args)]
pub struct Common {
    /// Link lengths d1,d2,d3,d4 in mm [default: 10,20,30,20, the paper's arm].
    #[arg(long, value_name = "D1,D2,D3,D4", allow_hyphen_values = true)]
    pub geometry: Option<String>,
    /// A robot file: a TOML [robot] table with geometry, base (frame 0 in the world), tool
    /// (the TCP in frame 7), joint_offsets, joint_directions and limits (a plan config works
    /// too). Poses are then the TCP in the world and joints the robot's.
    #[arg(long, value_name = "FILE", conflicts_with = "geometry")]
    pub robot: Option<std::path::PathBuf>,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

impl Common {
    /// The robot these options describe: the robot file's, or the model arm with
    /// `--geometry` (the paper's by default) and identity frames.
    pub fn robot(&self) -> Result<Robot, CliError> {
        match (&self.robot, &self.geometry) {
            (Some(path), _) => Ok(redres::config::load_robot(path)?),
            (None, Some(g)) => Ok(Robot::new(Geometry::from_slice(&parse_list(
                "geometry", g,
            )?)?)),
            (None, None) => Ok(Robot::paper()),
        }
    }

    /// The model arm with `--geometry` (no robot file).
    pub fn arm(&self) -> Result<redres::Arm, CliError> {
        Ok(self.robot()?.arm().clone())
    }
}

/// `redres fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// Seven joint angles θ1..θ7 in rad, comma-separated.
    #[arg(long, value_name = "Q1,..,Q7", allow_hyphen_values = true)]
    pub joints: String,
    #[command(flatten)]
    pub common: Common,
}

/// `redres ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    /// Pose: x,y,z,roll,pitch,yaw (mm, rad) or 12 numbers: row-major 3×3 rotation, then x,y,z.
    #[arg(long, value_name = "X,Y,Z,R,P,Y", allow_hyphen_values = true)]
    pub pose: String,
    /// Redundancy angle φ in rad.
    #[arg(long, allow_hyphen_values = true)]
    pub phi: String,
    /// Branch GK1,GK2,GK3 (each 1 or -1), or `all` for the 8 branches.
    #[arg(
        long,
        default_value = "all",
        value_name = "G1,G2,G3|all",
        allow_hyphen_values = true
    )]
    pub branch: String,
    /// θ7 (rad) to use when the wrist is aligned (s6 = 0) and only θ5 ∓ θ7 is fixed.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub theta7_ref: String,
    /// Seven joint angles (rad): per solution and joint, the 2π-representative within the
    /// limits nearest these is returned [default: nearest 0]; a joint with none is reported
    /// as `within_limits: false` with the joint named.
    #[arg(long, value_name = "Q1,..,Q7", allow_hyphen_values = true)]
    pub seed: Option<String>,
    #[command(flatten)]
    pub common: Common,
}

/// Parse a comma-separated list of numbers; non-numbers are an error naming the item.
pub fn parse_list(what: &'static str, s: &str) -> Result<Vec<f64>, CliError> {
    s.split(',')
        .enumerate()
        .map(|(i, t)| {
            t.trim().parse::<f64>().map_err(|_| {
                CliError::Usage(format!(
                    "--{what}: item {} ({:?}) is not a number",
                    i + 1,
                    t.trim()
                ))
            })
        })
        .collect()
}

/// Parse one number.
pub fn parse_number(what: &'static str, s: &str) -> Result<f64, CliError> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| CliError::Usage(format!("--{what}: {:?} is not a number", s.trim())))
}

/// Parse `--branch`: `all` or three ±1.
pub fn parse_branches(s: &str) -> Result<Vec<Branch>, CliError> {
    if s.trim().eq_ignore_ascii_case("all") {
        return Ok(Branch::ALL.to_vec());
    }
    let bad = || {
        CliError::Usage(format!(
            "--branch: {s:?} is not `all` or three signs like 1,-1,1"
        ))
    };
    let v: Vec<i64> = s
        .split(',')
        .map(|t| t.trim().trim_start_matches('+').parse::<i64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    let arr: [i64; 3] = v.try_into().map_err(|_| bad())?;
    Ok(vec![Branch::from_ints(arr).ok_or_else(bad)?])
}

/// Clap's error message folded into one line: its first paragraph, lines joined.
pub fn one_line_clap_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let first: Vec<&str> = text
        .trim_start()
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let joined = first.join(" ");
    let msg = joined.trim_start_matches("error: ");
    format!("{msg} (see redres --help)")
}
