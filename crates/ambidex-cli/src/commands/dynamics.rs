//! `ambidex dynamics`: the mass matrix, bias and gravity of a URDF at a configuration, the
//! inverse dynamics at an acceleration and the forward dynamics at joint efforts, as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::dynamics::{bias, crba, forward_dynamics, gravity, rnea, DynamicsData};
use ambidex::model::{model_from_urdf_file, UrdfModel};
use clap::Args;
use nalgebra::Vector3;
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
    /// Joint accelerations (rad/s² or m/s²), same order as --q: also prints the inverse
    /// dynamics tau = M(q) a + C(q, v) v + g(q).
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Joint efforts (N m or N), same order as --q: also prints the forward dynamics
    /// q̈ = M(q)⁻¹ (tau − C(q, v) v − g(q)).
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
    /// Joint armatures (kg m², or kg for a prismatic joint; each >= 0), same order as --q.
    #[arg(long, allow_hyphen_values = true)]
    armature: Option<String>,
}

/// Runs `ambidex dynamics`.
pub fn run(args: &DynamicsArgs) -> Result<ExitCode, CliError> {
    let urdf = model_from_urdf_file(&args.urdf)?;
    let q = joint_values(&urdf, "q", &args.q)?;
    let v = joint_values(&urdf, "v", &args.v)?;
    let g = gravity_vector(&args.gravity)?;
    let a = match &args.a {
        Some(text) => Some(joint_values(&urdf, "a", text)?),
        None => None,
    };
    let tau = match &args.tau {
        Some(text) => Some(joint_values(&urdf, "tau", text)?),
        None => None,
    };
    let urdf = match &args.armature {
        Some(text) => with_armature(&urdf, text)?,
        None => urdf,
    };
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
pub(super) fn gravity_vector(text: &str) -> Result<Vector3<f64>, CliError> {
    match parse::numbers("gravity", text).map_err(CliError::input)?[..] {
        [x, y, z] => Ok(Vector3::new(x, y, z)),
        ref other => Err(CliError::input(anyhow::anyhow!(
            "--gravity has {} values, expected 3 (gx,gy,gz in m/s^2), e.g. --gravity=0,0,-9.81",
            other.len()
        ))),
    }
}

/// The URDF's model with each joint's armature set from `--armature` (URDF file order).
pub(super) fn with_armature(urdf: &UrdfModel, text: &str) -> Result<UrdfModel, CliError> {
    let armature = joint_values(urdf, "armature", text)?;
    urdf.with_armature(&armature)
        .map_err(|e| CliError::input(anyhow::anyhow!("--armature: {e}")))
}
