//! ambidex-report: the figures, the animation and the offline HTML report of an `ambidex` run,
//! after the case study of Caccavale et al. (2013), Section IV (Figs. 5-10).
//!
//! The library `ambidex` never draws; this crate does. Its input is a run's time history
//! ([`ambidex::record::TimeSeries`], as `ambidex run` writes it to `timeseries.csv`), the
//! planner's stack changes and, for Fig. 10, the scenario's robot and grasp:
//!
//! - [`write_figures`]: Figs. 5-9, one PNG and one SVG per panel (`fig5_position`, ...,
//!   `fig9f_torques`), skipping the panels whose columns the history lacks;
//! - [`write_animation`]: Fig. 10 moving, a self-contained HTML page (inline SVG + script, play
//!   button, time slider, `#t=SECONDS` / `#t=last` fragments);
//! - [`write_configurations`]: Fig. 10's initial and final configurations (PNG and SVG);
//! - [`write_report`]: `report.html`, one offline page with the claims table, the summary, every
//!   figure, the animation and the settings.
//!
//! Text is drawn with the bundled DejaVu Sans (`assets/`, Bitstream Vera licence) through
//! plotters' `ab_glyph` backend: no system font library is needed.

mod animation;
mod configuration;
mod error;
mod figures;
mod geometry;
mod html;
mod input;
mod plot;
mod report;
mod style;

pub use animation::{
    animation_fragment, animation_json, animation_page, write_animation, ANIMATION_FPS,
};
pub use configuration::{write_configurations, FORCE_SCALE_MM_PER_N, NORMAL_LENGTH_MM};
pub use error::ReportError;
pub use figures::{figure_names, write_figures, Figure, FigureSet, SkippedFigure};
pub use geometry::{scene_frames, ContactSnapshot, SceneFrames, SceneGeometry, Snapshot, Topology};
pub use html::{base64, escape};
pub use input::{
    parse_timeseries_csv, read_summary, read_timeseries_csv, stack_events_from_summary,
};
pub use report::{report_html, write_report, ClaimRow, ReportInput};
pub use style::{finger_color, FigureStyle, FINGER_COLORS};
