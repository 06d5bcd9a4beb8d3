//! Colours, sizes and the bundled font.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle, RGBColor};

use crate::ReportError;

/// The font family name the figures use (registered from the bundled DejaVu Sans).
pub(crate) const FONT: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font with plotters once per process (its `ab_glyph` text needs no
/// system library).
pub(crate) fn ensure_font() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    ok.then_some(()).ok_or(ReportError::Font)
}

/// The paper's finger colours (Fig. 5 caption): 1 blue, 2 red, 3 green, 4 black; further
/// fingers cycle through orange, purple, cyan, brown.
pub const FINGER_COLORS: [RGBColor; 8] = [
    RGBColor(0, 0, 255),
    RGBColor(220, 0, 0),
    RGBColor(0, 160, 0),
    RGBColor(0, 0, 0),
    RGBColor(255, 140, 0),
    RGBColor(140, 0, 200),
    RGBColor(0, 170, 200),
    RGBColor(140, 80, 20),
];

/// The colour of finger `i` (1-based).
pub fn finger_color(i: usize) -> RGBColor {
    FINGER_COLORS[(i.max(1) - 1) % FINGER_COLORS.len()]
}

/// CSS hex of a colour.
pub(crate) fn css(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// Stack-change marks on the time axis: removals orange, insertions purple (no finger uses them
/// among the first four).
pub(crate) const REMOVAL_COLOR: RGBColor = RGBColor(255, 140, 0);
/// See [`REMOVAL_COLOR`].
pub(crate) const INSERTION_COLOR: RGBColor = RGBColor(150, 60, 220);

/// How the figures look and the references they draw.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureStyle {
    /// Image width (px, and SVG user units).
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The desired manipulability w_di per finger, drawn dashed in Fig. 6(f) (the paper's
    /// 1.80, 1.30, 1.80, 1.30).
    pub desired_manipulability: Vec<f64>,
    /// The supervisor's thresholds (C̄, C̲) of (32)-(37), drawn dashed over C_Σ (the paper
    /// gives none: the case study's reconstruction chose 0.002 and 0.0002).
    pub supervisor_thresholds: (f64, f64),
    /// Logarithmic y axis for the quantities that converge to zero over many decades: the
    /// planner's object pose errors (Fig. 5) and the moment residual ε_m (Fig. 6(d)). The
    /// closed-loop errors (Fig. 7) stay linear: their claim is a constant offset, read best on a
    /// linear axis; signed quantities (force errors, torques) are always linear.
    pub log_scale_errors: bool,
    /// At most this many points per curve are drawn: longer histories are reduced per time
    /// bucket to their first, smallest, largest and last sample, which keeps every peak.
    pub max_points: usize,
}

impl Default for FigureStyle {
    /// The paper's references, 1000 x 560 px, log scale on.
    fn default() -> Self {
        Self {
            width: 1000,
            height: 560,
            desired_manipulability: vec![1.80, 1.30, 1.80, 1.30],
            supervisor_thresholds: (0.002, 0.0002),
            log_scale_errors: true,
            max_points: 4000,
        }
    }
}
