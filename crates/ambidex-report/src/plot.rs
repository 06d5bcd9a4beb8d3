//! One time-history panel drawn with plotters onto any backend (PNG or SVG): curves, dashed
//! reference lines, the stack changes as vertical marks, axis labels and a legend.

use ambidex::planner::StackEvent;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::style::{FONT, INSERTION_COLOR, REMOVAL_COLOR};

/// A y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic; values at or below the floor are drawn at the floor.
    Log,
}

/// One curve, ready to draw.
#[derive(Debug, Clone)]
pub(crate) struct CurveData {
    /// Its legend entry.
    pub label: String,
    /// Its colour.
    pub color: RGBColor,
    /// Dashed (references) or solid.
    pub dashed: bool,
    /// (t, value) samples, finite.
    pub points: Vec<(f64, f64)>,
}

/// One panel, ready to draw.
#[derive(Debug, Clone)]
pub(crate) struct PanelData<'a> {
    /// The chart's caption.
    pub title: String,
    /// The x axis label.
    pub x_label: String,
    /// The y axis label (with its unit).
    pub y_label: String,
    /// The curves.
    pub curves: Vec<CurveData>,
    /// The y axis.
    pub scale: Scale,
    /// A fixed y range instead of the data's.
    pub y_fixed: Option<(f64, f64)>,
    /// The stack changes to mark.
    pub events: &'a [StackEvent],
}

/// The x range of the panel's data.
fn x_range(panel: &PanelData) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panel.curves.iter().flat_map(|c| &c.points) {
        lo = lo.min(p.0);
        hi = hi.max(p.0);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    (lo, hi)
}

/// The y range of the panel's data: on a linear axis with a 5 % margin; on a log axis, in
/// decades (log10), from a floor at most 16 decades under the peak to a third of a decade above.
fn y_range(panel: &PanelData) -> (f64, f64) {
    if let Some(r) = panel.y_fixed {
        return r;
    }
    let values = || {
        panel
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1))
    };
    match panel.scale {
        Scale::Linear => {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in values() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !(lo.is_finite() && hi.is_finite()) {
                return (-1.0, 1.0);
            }
            let span = hi - lo;
            let pad = if span > 0.0 {
                0.05 * span
            } else {
                (0.1 * hi.abs()).max(1e-12)
            };
            (lo - pad, hi + pad)
        }
        Scale::Log => {
            let peak = values().fold(0.0_f64, f64::max);
            if peak <= 0.0 {
                return (-18.0, 0.0);
            }
            let min_pos = values().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
            let floor = min_pos.max(peak * 1e-16).log10();
            (floor - 0.3, peak.log10() + 0.3)
        }
    }
}

/// Tick labels: plain decimals in a readable range, else scientific.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    if v == 0.0 || v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let a = v.abs().max(span.abs());
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (2.0 - span.abs().max(1e-300).log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A tick label of a log axis drawn in decades: `1e-6` on whole decades, else the value.
fn decade_label(d: f64) -> String {
    if (d - d.round()).abs() < 1e-9 {
        format!("1e{}", d.round() as i64)
    } else {
        format!("{:.1e}", 10f64.powf(d))
    }
}

/// The legend's column right of the plot (px).
const LEGEND_WIDTH: u32 = 190;

/// Draws `panel` on `root` (already filled with the background). `raster` draws every curve
/// segment on its own: plotters' bitmap backend joins wide polylines with unbounded miters,
/// which turn sample-to-sample noise into spikes across the chart.
pub(crate) fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panel: &PanelData,
    raster: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (x0, x1) = x_range(panel);
    let (y0, y1) = y_range(panel);
    let log = panel.scale == Scale::Log;
    // On a log axis the chart's y is log10 of the value, clamped to the floor.
    let to_y = |v: f64| -> f64 {
        let y = if log { v.max(1e-300).log10() } else { v };
        y.clamp(y0, y1)
    };
    let x_span = x1 - x0;
    let y_span = y1 - y0;
    let x_fmt = move |v: &f64| tick_label(*v, x_span);
    let y_fmt = move |v: &f64| {
        if log {
            decade_label(*v)
        } else {
            tick_label(*v, y_span)
        }
    };
    // The legend gets its own column right of the chart, so it never hides a curve.
    let (width, _) = root.dim_in_pixel();
    let (plot_area, legend_area) = root.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let mut legend: Vec<(String, ShapeStyle, bool)> = Vec::new();
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(&panel.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(92)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let y_desc = if log {
        format!("{}, log scale", panel.y_label)
    } else {
        panel.y_label.clone()
    };
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&y_desc)
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 13))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(err)?;

    // Stack changes first, behind the curves; one legend entry per kind.
    for (removed, color, label) in [
        (true, REMOVAL_COLOR, "task removed"),
        (false, INSERTION_COLOR, "task reinserted"),
    ] {
        let mut labelled = false;
        for e in panel.events.iter().filter(|e| e.removed == removed) {
            if !(x0..=x1).contains(&e.t) {
                continue;
            }
            let line =
                DashedLineSeries::new(vec![(e.t, y0), (e.t, y1)], 6, 4, color.stroke_width(1));
            chart.draw_series(line).map_err(err)?;
            if !labelled {
                legend.push((label.to_string(), color.stroke_width(2), true));
                labelled = true;
            }
        }
    }

    for c in &panel.curves {
        let color = c.color;
        let style = color.stroke_width(2);
        let points: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, to_y(p.1))).collect();
        if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 10, 6, style))
                .map_err(err)?;
        } else if raster {
            let segments = points
                .windows(2)
                .map(move |w| PathElement::new(vec![w[0], w[1]], style));
            chart.draw_series(segments).map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(err)?;
        }
        legend.push((c.label.clone(), style, c.dashed));
    }
    draw_legend(&legend_area, &legend).map_err(err)?;
    Ok(())
}

/// The legend column: one swatch (solid or dashed) and label per entry, from the top.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, ShapeStyle, bool)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = (FONT, 14).into_font().color(&BLACK);
    for (k, (label, style, dashed)) in entries.iter().enumerate() {
        let y = 56 + 22 * k as i32;
        let swatch = vec![(4, y), (30, y)];
        if *dashed {
            area.draw(&DashedPathElement::new(swatch, 5, 3, *style))?;
        } else {
            area.draw(&PathElement::new(swatch, *style))?;
        }
        area.draw(&Text::new(label.clone(), (36, y - 8), font.clone()))?;
    }
    Ok(())
}

/// Keeps at most about `max_points` of `points` (t increasing): per bucket of consecutive
/// samples its first, smallest, largest and last one, in time order, so peaks survive.
pub(crate) fn reduce(points: Vec<(f64, f64)>, max_points: usize) -> Vec<(f64, f64)> {
    let buckets = (max_points / 4).max(1);
    if points.len() <= max_points.max(4) {
        return points;
    }
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(4 * buckets + 1);
    for chunk in points.chunks(size) {
        let mut idx = [0, 0, 0, chunk.len() - 1];
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[idx[1]].1 {
                idx[1] = k;
            }
            if p.1 > chunk[idx[2]].1 {
                idx[2] = k;
            }
        }
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(chunk[k]);
                last = k;
            }
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn reduce_keeps_the_peak_and_the_ends() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|k| (k as f64, if k == 4321 { 9.0 } else { (k as f64).sin() }))
            .collect();
        let r = reduce(pts, 400);
        assert!(r.len() <= 404, "{}", r.len());
        assert!(r.contains(&(4321.0, 9.0)));
        assert_eq!(r.first().unwrap().0, 0.0);
        assert_eq!(r.last().unwrap().0, 9999.0);
        assert!(r.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.5, 4.0), "0.5");
        assert_eq!(tick_label(2.0, 4.0), "2");
        assert_eq!(tick_label(0.0, 1.0), "0");
        assert_eq!(tick_label(-1.4e-20, 6e-4), "0");
        assert_eq!(tick_label(2.5e-5, 1e-4), "2.5e-5");
        assert_eq!(tick_label(1.75, 0.5), "1.75");
    }
}
