//! `ambidex fk`: forward kinematics and Jacobians of URDF frames, as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use ambidex::kinematics::{forward_kinematics, frame_jacobian, KinematicsData};
use ambidex::model::{model_from_urdf_file, FrameId, UrdfModel};
use clap::Args;
use nalgebra::{DVector, Matrix6xX};
use serde_json::{json, Map, Value};

use super::finite::{on_urdf, require_finite};
use super::say;
use crate::cli_error::CliError;
use crate::parse;

/// Arguments of `ambidex fk`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  ambidex fk --urdf two_gripper.urdf --q -0.5,1.2,0,0,0,0,0,0,0,0,0,0,0,0 --frame L_tipA"
)]
pub struct FkArgs {
    /// The robot's URDF file.
    #[arg(long)]
    urdf: PathBuf,
    /// Joint positions (rad or m), comma separated, in the order the movable joints appear in
    /// the URDF file.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// A frame (URDF link name) to report; repeat for several. Default: every link.
    #[arg(long)]
    frame: Vec<String>,
}

/// The per-joint values of option `--<option>` (positions, velocities, ...), comma separated in
/// URDF file order, in model order.
pub fn joint_values(urdf: &UrdfModel, option: &str, text: &str) -> Result<DVector<f64>, CliError> {
    let values = parse::numbers(option, text).map_err(CliError::input)?;
    urdf.to_model_order(&values).ok_or_else(|| {
        CliError::input(anyhow::anyhow!(
            "--{option} has {} values, the URDF has {} movable joints ({})",
            values.len(),
            urdf.model.nq(),
            urdf.joint_names().join(", ")
        ))
    })
}

/// Runs `ambidex fk`.
pub fn run(args: &FkArgs) -> Result<ExitCode, CliError> {
    let urdf = model_from_urdf_file(&args.urdf)?;
    let q = joint_values(&urdf, "q", &args.q)?;
    let model = &urdf.model;
    let frames: Vec<FrameId> = if args.frame.is_empty() {
        (0..model.frames.len()).map(FrameId).collect()
    } else {
        args.frame
            .iter()
            .map(|name| model.frame_id(name))
            .collect::<Result<_, _>>()?
    };
    let mut data = KinematicsData::new(model);
    forward_kinematics(model, &mut data, &q).map_err(|e| on_urdf(&args.urdf, e))?;
    let mut jac = Matrix6xX::zeros(model.nq());
    let mut out = Map::new();
    let joints = urdf.joint_names();
    let n = joints.len().max(1);
    for f in frames {
        frame_jacobian(model, &data, f, &mut jac);
        let placement = &data.frame_placements[f.0];
        let r = placement.rotation.matrix();
        // Columns back to URDF file order.
        let rows: Vec<Vec<f64>> = (0..6)
            .map(|row| urdf.file_order.iter().map(|id| jac[(row, id.0)]).collect())
            .collect();
        let name = &model.frame(f).name;
        let inputs = "--q and the URDF's joint origins";
        let position = placement.translation.vector.as_slice();
        require_finite(
            &args.urdf,
            &format!("position of frame '{name}'"),
            position,
            |k| ["x", "y", "z"][k].to_string(),
            inputs,
        )?;
        require_finite(
            &args.urdf,
            &format!("rotation of frame '{name}'"),
            r.iter(),
            |k| format!("entry ({}, {})", k % 3, k / 3),
            inputs,
        )?;
        require_finite(
            &args.urdf,
            &format!("Jacobian of frame '{name}'"),
            rows.iter().flatten(),
            |k| {
                format!(
                    "row {}, joint '{}'",
                    ["vx", "vy", "vz", "wx", "wy", "wz"][k / n],
                    joints[k % n]
                )
            },
            inputs,
        )?;
        out.insert(
            model.frame(f).name.clone(),
            json!({
                "position": position,
                "rotation": (0..3).map(|i| (0..3).map(|j| r[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
                "jacobian": rows,
            }),
        );
    }
    let doc = json!({ "joints": joints, "frames": Value::Object(out) });
    say!("{}", serde_json::to_string(&doc).map_err(CliError::input)?)?;
    Ok(ExitCode::SUCCESS)
}
