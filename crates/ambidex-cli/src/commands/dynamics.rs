//! `ambidex dynamics`: the mass matrix, bias and gravity of a URDF at a configuration, the
//! inverse dynamics at an acceleration and the forward dynamics at joint efforts, as JSON.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ambidex::dynamics::{bias, crba, forward_dynamics, gravity, rnea, DynamicsData, DynamicsError};
use ambidex::model::{model_from_urdf_file, UrdfModel};
use clap::Args;
use nalgebra::{DVector, Vector3};
use serde_json::json;

use super::finite::{on_urdf, require_finite};
use super::fk::joint_values;
use super::say;
use crate::cli_error::CliError;
use crate::parse;

/// Arguments of `ambidex dynamics`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints {\"joints\": [...], \"mass_matrix\": [[...]], \"bias\": [...], \"gravity\": [...]}: \
M(q), b = C(q, v) v + g(q) and g(q) of M q'' + C q' + g = tau, joints in URDF file order; \
with --a also \"tau\": [...], the inverse dynamics M a + b; with --tau also \"acceleration\": \
[...], the forward dynamics M^-1 (tau - b). --armature adds each joint's \
reflected actuator inertia to M's diagonal (and armature * a to tau), as Pinocchio's and \
MuJoCo's armature do; URDF has no field for it.\n\n\
Example:\n  ambidex dynamics --urdf two_gripper.urdf --q -0.5,1.2,0,0,0,0,0,0,0,0,0,0,0,0 \
--v 0.1,0,0,0,0,0,0,0,0,0,0,0,0,-0.3 --gravity 0,-9.81,0"
)]
pub struct DynamicsArgs {
    #[command(flatten)]
    robot: RobotState,
    /// Joint accelerations (rad/s² or m/s²), same order as --q: also prints the inverse
    /// dynamics tau = M(q) a + C(q, v) v + g(q).
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Joint efforts (N m or N), same order as --q: also prints the forward dynamics
    /// q̈ = M(q)⁻¹ (tau − C(q, v) v − g(q)).
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
}

/// A robot and its state, as `dynamics` and `simulate` take them.
#[derive(Debug, Args)]
pub(super) struct RobotState {
    /// The robot's URDF file.
    #[arg(long)]
    urdf: PathBuf,
    /// Joint positions (rad or m), comma separated, in the order the movable joints appear in
    /// the URDF file.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Joint velocities (rad/s or m/s), same order as --q.
    #[arg(long, allow_hyphen_values = true)]
    v: String,
    /// Gravity vector (m/s²) in the URDF's root link frame.
    #[arg(long, allow_hyphen_values = true, default_value = "0,0,-9.81")]
    gravity: String,
    /// Joint armatures (kg m², or kg for a prismatic joint; each >= 0), same order as --q.
    #[arg(long, allow_hyphen_values = true)]
    armature: Option<String>,
}

/// The robot (with its armature) and the state, every value checked; q and v in model order.
pub(super) struct LoadedState {
    /// The URDF file (errors name it).
    pub file: PathBuf,
    pub urdf: UrdfModel,
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub gravity: Vector3<f64>,
}

impl RobotState {
    /// Reads the URDF, q, v and gravity, and sets the armature.
    pub(super) fn load(&self) -> Result<LoadedState, CliError> {
        let urdf = model_from_urdf_file(&self.urdf)?;
        let q = joint_values(&urdf, "q", &self.q)?;
        let v = joint_values(&urdf, "v", &self.v)?;
        let gravity = gravity_vector(&self.gravity)?;
        let urdf = match &self.armature {
            Some(text) => with_armature(&urdf, text)?,
            None => urdf,
        };
        Ok(LoadedState {
            file: self.urdf.clone(),
            urdf,
            q,
            v,
            gravity,
        })
    }
}

impl LoadedState {
    /// The per-joint option `--name` (file order) in model order, if given.
    pub(super) fn values(
        &self,
        name: &str,
        text: Option<&String>,
    ) -> Result<Option<DVector<f64>>, CliError> {
        text.map(|t| joint_values(&self.urdf, name, t)).transpose()
    }
}

/// Runs `ambidex dynamics`.
pub fn run(args: &DynamicsArgs) -> Result<ExitCode, CliError> {
    let state = args.robot.load()?;
    let (a, tau) = (
        state.values("a", args.a.as_ref())?,
        state.values("tau", args.tau.as_ref())?,
    );
    let mut data = DynamicsData::new(&state.urdf.model);
    let (m, b) = mass_matrix_and_bias(&state, &mut data)?;
    let LoadedState {
        file,
        urdf,
        q,
        v,
        gravity: g,
    } = state;
    let model = &urdf.model;
    let urdf_error = |e: DynamicsError| on_urdf(&file, e);
    gravity(model, &mut data, &q, &g).map_err(urdf_error)?;
    let g_q = urdf.to_file_order(&data.gravity);
    check_joints(&file, &urdf, "gravity torques g(q)", &g_q, "--q, --gravity")?;
    let mut doc = json!({
        "joints": urdf.joint_names(),
        "mass_matrix": m,
        "bias": b,
        "gravity": g_q,
    });
    if let Some(a) = a {
        rnea(model, &mut data, &q, &v, &a, &g).map_err(urdf_error)?;
        let tau = urdf.to_file_order(&data.tau);
        check_joints(
            &file,
            &urdf,
            "inverse dynamics tau = M a + b",
            &tau,
            "--q, --v, --a, --gravity, --armature",
        )?;
        doc["tau"] = json!(tau);
    }
    if let Some(tau) = tau {
        forward_dynamics(model, &mut data, &q, &v, &tau, &g).map_err(urdf_error)?;
        let acceleration = urdf.to_file_order(&data.ddq);
        check_joints(
            &file,
            &urdf,
            "forward dynamics acceleration M^-1 (tau - b)",
            &acceleration,
            "--q, --v, --tau, --gravity, --armature (or a nearly singular mass matrix)",
        )?;
        doc["acceleration"] = json!(acceleration);
    }
    say!("{}", serde_json::to_string(&doc).map_err(CliError::input)?)?;
    Ok(ExitCode::SUCCESS)
}

/// M(q) and b = C(q, v) v + g(q) of the state, file order, every entry checked finite (an
/// error naming the URDF file otherwise); `data` is left holding them.
pub(super) fn mass_matrix_and_bias(
    state: &LoadedState,
    data: &mut DynamicsData,
) -> Result<(Vec<Vec<f64>>, Vec<f64>), CliError> {
    let LoadedState {
        file,
        urdf,
        q,
        v,
        gravity: g,
    } = state;
    let model = &urdf.model;
    crba(model, data, q).map_err(|e| on_urdf(file, e))?;
    let m = urdf.matrix_to_file_order(&data.mass_matrix);
    let names = urdf.joint_names();
    let n = names.len().max(1);
    require_finite(
        file,
        "mass matrix M(q)",
        m.iter().flatten(),
        |k| format!("M[{}][{}]", names[k / n], names[k % n]),
        &format!("--q, --armature {INPUTS_FROM_URDF}"),
    )?;
    bias(model, data, q, v, g).map_err(|e| on_urdf(file, e))?;
    let b = urdf.to_file_order(&data.bias);
    check_joints(
        file,
        urdf,
        "bias C(q, v) v + g(q)",
        &b,
        "--q, --v, --gravity",
    )?;
    Ok((m, b))
}

/// The URDF's part of every result's inputs.
const INPUTS_FROM_URDF: &str = "and the URDF's masses, inertias and joint origins";

/// Checks that the per-joint `quantity` (file order) is finite; `options` are the command-line
/// inputs it comes from.
fn check_joints(
    file: &Path,
    urdf: &UrdfModel,
    quantity: &str,
    values: &[f64],
    options: &str,
) -> Result<(), CliError> {
    let names = urdf.joint_names();
    require_finite(
        file,
        quantity,
        values,
        |k| format!("the entry of joint '{}'", names[k]),
        &format!("{options} {INPUTS_FROM_URDF}"),
    )
}

/// The `--gravity` vector.
fn gravity_vector(text: &str) -> Result<Vector3<f64>, CliError> {
    match parse::numbers("gravity", text).map_err(CliError::input)?[..] {
        [x, y, z] => Ok(Vector3::new(x, y, z)),
        ref other => Err(CliError::input(anyhow::anyhow!(
            "--gravity has {} values, expected 3 (gx,gy,gz in m/s^2), e.g. --gravity=0,0,-9.81",
            other.len()
        ))),
    }
}

/// The URDF's model with each joint's armature set from `--armature` (URDF file order).
fn with_armature(urdf: &UrdfModel, text: &str) -> Result<UrdfModel, CliError> {
    let armature = joint_values(urdf, "armature", text)?;
    urdf.with_armature(&armature)
        .map_err(|e| CliError::input(anyhow::anyhow!("--armature: {e}")))
}
