//! The motion planner of Section III-A: closed-loop inverse kinematics of the extended
//! fingers (26) with a weighted pseudo-inverse, prioritized secondary tasks by the augmented
//! projection method (28)-(29), constraint costs (30)-(31), the two-layer task supervisor
//! (32)-(37) and smooth transitions (38), all composed in (39).

mod clik;
pub mod constraints;
mod kernels;
mod main_task_qr;
mod plan;
mod row_space;
pub mod tasks;
mod trajectory;
mod transition;

pub use clik::{
    MainTaskSingularity, Planner, PlannerError, PlannerState, PlannerWorkspace, PriorityScheme,
    StackEvent, StepReport, SupervisorSettings, RANK_TOLERANCE, SINGULAR_RATIO,
};
pub use main_task_qr::MainTaskQr;
pub use plan::{
    check_plan_fits, log_step_hazards, plan, plan_columns, PlanRecord, PlanRow, MAX_PLAN_VALUES,
};
pub use row_space::RowSpace;
pub use trajectory::{desired_placement, ObjectTrajectory};
pub use transition::{TaskStatus, TransitionProfile};
