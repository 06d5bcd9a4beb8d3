//! `ambidex dynamics`: the mass matrix, bias and gravity of a URDF at a configuration, the
//! inverse dynamics at an acceleration and the forward dynamics at joint efforts, as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::dynamics::{bias, crba, forward_dynamics, gravity, rnea, DynamicsData};
use ambidex::model::{model_from_urdf_file, UrdfModel};
use clap::Args;
use nalgebra::{DVector, Vector3};
use serde_json::json;

use super::fk::joint_values;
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
    let LoadedState {
        urdf,
        q,
        v,
        gravity: g,
    } = state;
    let model = &urdf.model;
    let mut data = DynamicsData::new(model);
    crba(model, &mut data, &q)?;
    let m = data.mass_matrix.clone();
    bias(model, &mut data, &q, &v, &g)?;
    gravity(model, &mut data, &q, &g)?;
    let mut doc = json!({
        "joints": urdf.joint_names(),
        "mass_matrix": urdf.matrix_to_file_order(&m),
        "bias": urdf.to_file_order(&data.bias),
        "gravity": urdf.to_file_order(&data.gravity),
    });
    if let Some(a) = a {
        rnea(model, &mut data, &q, &v, &a, &g)?;
        doc["tau"] = json!(urdf.to_file_order(&data.tau));
    }
    if let Some(tau) = tau {
        forward_dynamics(model, &mut data, &q, &v, &tau, &g)?;
        doc["acceleration"] = json!(urdf.to_file_order(&data.ddq));
    }
    println!("{}", serde_json::to_string(&doc).map_err(CliError::input)?);
    Ok(ExitCode::SUCCESS)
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
