//! `ambidex dynamics`: the mass matrix, bias and gravity of a URDF at a configuration, as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::dynamics::{bias, crba, gravity, DynamicsData};
use ambidex::model::{model_from_urdf_file, UrdfModel};
use clap::Args;
use nalgebra::{DMatrix, DVector, Vector3};
use serde_json::json;

use super::fk::{joint_names, q_from_file_order};
use crate::cli_error::CliError;
use crate::parse;

/// Arguments of `ambidex dynamics`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints {\"joints\": [...], \"mass_matrix\": [[...]], \"bias\": [...], \"gravity\": [...]}: \
M(q), b = C(q, v) v + g(q) and g(q) of M q'' + C q' + g = tau, joints in URDF file order.\n\n\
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
}

/// Runs `ambidex dynamics`.
pub fn run(args: &DynamicsArgs) -> Result<ExitCode, CliError> {
    let urdf = model_from_urdf_file(&args.urdf)?;
    let q = q_from_file_order(
        &urdf,
        &parse::numbers("q", &args.q).map_err(CliError::input)?,
    )?;
    let v = v_from_file_order(
        &urdf,
        &parse::numbers("v", &args.v).map_err(CliError::input)?,
    )?;
    let g = match parse::numbers("gravity", &args.gravity).map_err(CliError::input)?[..] {
        [x, y, z] => Vector3::new(x, y, z),
        ref other => {
            return Err(CliError::input(anyhow::anyhow!(
                "--gravity has {} values, expected 3 (gx,gy,gz in m/s^2), e.g. --gravity=0,0,-9.81",
                other.len()
            )))
        }
    };
    let model = &urdf.model;
    let mut data = DynamicsData::new(model);
    crba(model, &mut data, &q)?;
    let m = data.mass_matrix.clone();
    bias(model, &mut data, &q, &v, &g)?;
    gravity(model, &mut data, &q, &g)?;
    let doc = json!({
        "joints": joint_names(&urdf),
        "mass_matrix": matrix_in_file_order(&urdf, &m),
        "bias": vector_in_file_order(&urdf, &data.bias),
        "gravity": vector_in_file_order(&urdf, &data.gravity),
    });
    println!("{}", serde_json::to_string(&doc).map_err(CliError::input)?);
    Ok(ExitCode::SUCCESS)
}

/// Joint velocities in model order from values given in URDF file order.
fn v_from_file_order(urdf: &UrdfModel, values: &[f64]) -> Result<DVector<f64>, CliError> {
    let n = urdf.model.nq();
    if values.len() != n {
        return Err(CliError::input(anyhow::anyhow!(
            "--v has {} values, the URDF has {n} movable joints ({})",
            values.len(),
            joint_names(urdf).join(", ")
        )));
    }
    let mut v = DVector::zeros(n);
    for (k, id) in urdf.file_order.iter().enumerate() {
        v[id.0] = values[k];
    }
    Ok(v)
}

fn vector_in_file_order(urdf: &UrdfModel, x: &DVector<f64>) -> Vec<f64> {
    urdf.file_order.iter().map(|id| x[id.0]).collect()
}

fn matrix_in_file_order(urdf: &UrdfModel, m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    urdf.file_order
        .iter()
        .map(|r| urdf.file_order.iter().map(|c| m[(r.0, c.0)]).collect())
        .collect()
}
