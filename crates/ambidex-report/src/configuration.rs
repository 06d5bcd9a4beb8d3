//! Fig. 10: the initial and the final configuration of the system, drawn to scale (mm) from
//! the scene drawings of [`crate::scene_frames`], as PNG and SVG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::Figure;
use crate::geometry::{SceneFrames, Snapshot};
use crate::plot::tick_label;
use crate::style::{ensure_font, finger_color, FigureStyle, FONT};
use crate::ReportError;

/// Force arrows: millimetres drawn per newton.
pub const FORCE_SCALE_MM_PER_N: f64 = 10.0;
/// Contact normals: drawn length (mm).
pub const NORMAL_LENGTH_MM: f64 = 12.0;

const LINK: RGBColor = RGBColor(90, 90, 90);
const OBJECT_FILL: RGBColor = RGBColor(226, 196, 150);
const OBJECT_EDGE: RGBColor = RGBColor(150, 110, 60);
const NORMAL: RGBColor = RGBColor(110, 110, 110);

fn mm(p: [f64; 2]) -> (f64, f64) {
    (p[0] * 1e3, p[1] * 1e3)
}

/// A polyline or polygon in chart coordinates (mm).
type Points = Vec<(f64, f64)>;

/// An arrow from `a` along `d` (mm), as its shaft and head.
fn arrow(a: (f64, f64), d: (f64, f64)) -> (Points, Points) {
    let len = (d.0 * d.0 + d.1 * d.1).sqrt();
    let b = (a.0 + d.0, a.1 + d.1);
    if len < 1e-9 {
        return (vec![a, b], vec![]);
    }
    let (ux, uy) = (d.0 / len, d.1 / len);
    let head = 3.0_f64.min(0.5 * len);
    let base = (b.0 - ux * head, b.1 - uy * head);
    let w = 0.45 * head;
    (
        vec![a, base],
        vec![
            b,
            (base.0 - uy * w, base.1 + ux * w),
            (base.0 + uy * w, base.1 - ux * w),
        ],
    )
}

/// The view (mm) that holds the first and the last drawing, with a margin, and the image
/// height that keeps one millimetre as wide as it is tall.
fn view(frames: &SceneFrames, width: u32) -> ([f64; 4], u32) {
    let b = frames.bounds();
    let margin = 12.0;
    let v = [
        b[0] * 1e3 - margin,
        b[1] * 1e3 - margin,
        b[2] * 1e3 + margin,
        b[3] * 1e3 + margin,
    ];
    let plot_w = width as f64 - 70.0 - 24.0;
    let plot_h = plot_w * (v[3] - v[1]) / (v[2] - v[0]);
    let height = (plot_h + 50.0 + 44.0 + 24.0).clamp(300.0, 1400.0) as u32;
    (v, height)
}

/// Draws one configuration: links, joints, the object, pads, normals, forces and, when
/// `trails` is set, the contact points' paths over the whole run.
fn draw_configuration<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frames: &SceneFrames,
    snap: &Snapshot,
    title: &str,
    v: [f64; 4],
    trails: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(v[0]..v[2], v[1]..v[3])
        .map_err(err)?;
    let fmt = |v: &f64| tick_label(*v, 100.0);
    chart
        .configure_mesh()
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 13))
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(220, 220, 220))
        .draw()
        .map_err(err)?;

    let object: Vec<(f64, f64)> = snap.object.iter().map(|p| mm(*p)).collect();
    chart
        .draw_series(std::iter::once(Polygon::new(
            object.clone(),
            OBJECT_FILL.filled(),
        )))
        .map_err(err)?
        .label("object")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], OBJECT_FILL.filled()));
    let mut edge = object;
    if let Some(first) = edge.first().copied() {
        edge.push(first);
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            edge,
            OBJECT_EDGE.stroke_width(2),
        )))
        .map_err(err)?;

    if trails {
        for (i, _) in frames.topology.fingers.iter().enumerate() {
            let path: Vec<(f64, f64)> = frames
                .snapshots
                .iter()
                .filter_map(|s| s.contacts.get(i))
                .filter(|c| c.touching)
                .map(|c| mm(c.contact))
                .collect();
            let color = finger_color(i + 1).mix(0.45);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    path,
                    color.stroke_width(5),
                )))
                .map_err(err)?;
        }
    }

    let links = frames.topology.links.iter().map(|[a, b]| {
        PathElement::new(
            vec![mm(snap.points[*a]), mm(snap.points[*b])],
            LINK.stroke_width(5),
        )
    });
    chart
        .draw_series(links)
        .map_err(err)?
        .label("links")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LINK.stroke_width(5)));
    let bases = frames.topology.bases.iter().map(|&j| {
        let (x, y) = mm(snap.points[j]);
        Rectangle::new(
            [(x - 5.0, y - 5.0), (x + 5.0, y + 5.0)],
            RGBColor(60, 60, 60).filled(),
        )
    });
    chart.draw_series(bases).map_err(err)?;

    for (i, c) in snap.contacts.iter().enumerate() {
        let color = finger_color(i + 1);
        let (tip, contact) = (mm(c.tip), mm(c.contact));
        // The pad, faded when it does not touch.
        let pad = if c.touching {
            color.stroke_width(4)
        } else {
            color.mix(0.3).stroke_width(4)
        };
        chart
            .draw_series(std::iter::once(PathElement::new(vec![tip, contact], pad)))
            .map_err(err)?
            .label(format!("finger {} pad", i + 1))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(4))
            });
        if c.touching {
            let n = (
                c.normal[0] * NORMAL_LENGTH_MM,
                c.normal[1] * NORMAL_LENGTH_MM,
            );
            let (shaft, head) = arrow(contact, n);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    shaft,
                    NORMAL.stroke_width(1),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Polygon::new(head, NORMAL.filled())))
                .map_err(err)?;
            if let Some(f) = c.force {
                let len = f.abs() * FORCE_SCALE_MM_PER_N;
                let d = (-c.normal[0] * len, -c.normal[1] * len);
                let (shaft, head) = arrow(contact, d);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        shaft,
                        color.stroke_width(2),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Polygon::new(head, color.filled())))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(std::iter::once(Circle::new(tip, 4, color.filled())))
            .map_err(err)?;
        let label = (tip.0 + 3.0, tip.1 + 9.0);
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{}", i + 1),
                label,
                (FONT, 15).into_font().color(&color),
            )))
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![],
            NORMAL.stroke_width(1),
        )))
        .map_err(err)?
        .label("contact normal")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], NORMAL.stroke_width(1)));
    if snap.contacts.iter().any(|c| c.force.is_some()) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![],
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label(format!("normal force ({FORCE_SCALE_MM_PER_N} mm/N)"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    let joints = frames.topology.joints.iter().flat_map(|&j| {
        let p = mm(snap.points[j]);
        [
            Circle::new(p, 5, WHITE.filled()),
            Circle::new(p, 5, BLACK.stroke_width(1)),
        ]
    });
    chart.draw_series(joints).map_err(err)?;

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(150, 150, 150))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Writes Fig. 10 as `fig10a_initial` (the first drawing) and `fig10b_final` (the last, with
/// the contact points' paths), PNG and SVG, into `out_dir`.
pub fn write_configurations(
    frames: &SceneFrames,
    out_dir: &Path,
    style: &FigureStyle,
) -> Result<Vec<Figure>, ReportError> {
    ensure_font()?;
    std::fs::create_dir_all(out_dir).map_err(|e| ReportError::io(out_dir, e))?;
    let (Some(first), Some(last)) = (frames.snapshots.first(), frames.snapshots.last()) else {
        return Err(ReportError::EmptySeries {
            needed_for: "Fig. 10".into(),
        });
    };
    let (v, height) = view(frames, style.width);
    let source = if frames.q_source == "q_sim" {
        "simulated"
    } else {
        "planned"
    };
    let panels = [
        ("fig10a_initial", format!("Fig. 10(a): initial configuration, t = {:.2} s", first.t), first, false,
         "Initial configuration: tips 1 and 2 hold the box on one line; tips 3 and 4 touch it anywhere."),
        ("fig10b_final", format!("Fig. 10(b): final configuration, t = {:.2} s", last.t), last, true,
         "Final configuration, with the paths of the contact points. Claim: tips 3 and 4 lie on one line on opposite sides of the box, symmetric to tips 1 and 2 about its centre."),
    ];
    let mut out = Vec::new();
    for (name, title, snap, trails, caption) in panels {
        let png = out_dir.join(format!("{name}.png"));
        let svg = out_dir.join(format!("{name}.svg"));
        {
            let root = BitMapBackend::new(&png, (style.width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| ReportError::draw(name, e))?;
            draw_configuration(&root, frames, snap, &title, v, trails)
                .map_err(|e| ReportError::draw(name, e))?;
            root.present().map_err(|e| ReportError::draw(name, e))?;
        }
        {
            let root = SVGBackend::new(&svg, (style.width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| ReportError::draw(name, e))?;
            draw_configuration(&root, frames, snap, &title, v, trails)
                .map_err(|e| ReportError::draw(name, e))?;
            root.present().map_err(|e| ReportError::draw(name, e))?;
        }
        out.push(Figure {
            name: name.to_string(),
            paper_figure: "Fig. 10".into(),
            title,
            caption: format!(
                "{caption} Joints from the {source} history ({}_*).",
                frames.q_source
            ),
            png,
            svg,
        });
    }
    Ok(out)
}
