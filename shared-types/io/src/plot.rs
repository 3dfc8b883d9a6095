//! tracking.png: the book's figures for a run — desired vs actual outputs, tracking errors,
//! control inputs, and the controller's internal state (weight norms or estimates).

use crate::recorder::{Layout, PlotPoint};
use plotters::prelude::*;
use std::path::Path;

/// Errors of plotting (plotters reports backend errors as boxed trait objects).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {file}: {message}")]
pub struct PlotError {
    pub file: String,
    pub message: String,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Draws the four panels into `path`.
pub fn draw_tracking(
    path: &Path,
    title: &str,
    layout: &Layout,
    points: &[PlotPoint],
) -> Result<(), PlotError> {
    let wrap = |e: &dyn std::fmt::Display| PlotError {
        file: path.display().to_string(),
        message: e.to_string(),
    };
    let root = BitMapBackend::new(path, (1200, 1400)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| wrap(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| wrap(&e))?;
    let panels = root.split_evenly((4, 1));
    let n_y = layout.output_names.len();
    let n_u = layout.input_names.len();
    let n_c = layout.controller_state_names.len();

    let mut series_y: Vec<Series> = Vec::new();
    for i in 0..n_y {
        let name = layout.output_names[i];
        series_y.push((
            format!("{name} desired"),
            points.iter().map(|p| (p.t, p.yd[i])).collect(),
            true,
            i,
        ));
        series_y.push((
            name.to_string(),
            points.iter().map(|p| (p.t, p.y[i])).collect(),
            false,
            i,
        ));
    }
    let series_e: Vec<Series> = (0..n_y)
        .map(|i| {
            (
                format!("e_{}", layout.output_names[i]),
                points.iter().map(|p| (p.t, p.yd[i] - p.y[i])).collect(),
                false,
                i,
            )
        })
        .collect();
    let series_u: Vec<Series> = (0..n_u)
        .map(|i| {
            (
                layout.input_names[i].to_string(),
                points.iter().map(|p| (p.t, p.u[i])).collect(),
                false,
                i,
            )
        })
        .collect();
    let mut series_c: Vec<Series> = (0..n_c)
        .map(|i| {
            (
                layout.controller_state_names[i].to_string(),
                points
                    .iter()
                    .map(|p| (p.t, p.controller_state[i]))
                    .collect(),
                false,
                i,
            )
        })
        .collect();
    series_c.push((
        "|r|".to_string(),
        points.iter().map(|p| (p.t, p.r_norm)).collect(),
        true,
        n_c,
    ));

    let specs = [
        ("outputs: desired (dashed) and actual", series_y),
        ("tracking errors e = y_d - y", series_e),
        ("control inputs", series_u),
        ("controller state and |r|", series_c),
    ];
    for (area, (caption, series)) in panels.iter().zip(specs.iter()) {
        draw_panel(area, caption, series).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// One panel of a book-figure layout: the outputs it shows (indices into the layout's output
/// names), or the control inputs.
#[derive(Debug, Clone, Copy)]
pub enum FigurePanel {
    /// Outputs `indices` on one axis.
    Outputs(&'static str, &'static [usize]),
    /// Outputs `indices` with their desired values (dashed) on one axis.
    Tracked(&'static str, &'static [usize]),
    /// Every control input.
    Inputs(&'static str),
}

/// The panels of the book's figure for the open-loop plants whose figures are not tracking
/// plots (§5.2: tip motion and modes, Figs. 5.2.1–5.2.3; motor and load speed, Figs. 5.2.6,
/// 5.2.7; Ex 5.1.1's position and force, Fig. 5.1.5), by plant kind; `None`: the four tracking panels of [`draw_tracking`].
pub fn book_figure(plant_kind: &str) -> Option<&'static [FigurePanel]> {
    match plant_kind {
        "flexible_link" => Some(&[
            FigurePanel::Outputs(
                "tip angle y = q_r + q_f1 + q_f2 and rigid angle q_r (rad)",
                &[0, 1],
            ),
            FigurePanel::Outputs("first flexible mode q_f1", &[2]),
            FigurePanel::Outputs("second flexible mode q_f2", &[3]),
            FigurePanel::Inputs("hub torque tau (N m)"),
        ]),
        "constrained_arm" => Some(&[
            FigurePanel::Tracked("(a) q1_d (dashed) and q1 (rad)", &[0]),
            FigurePanel::Tracked("(b) lambda_d (dashed) and lambda", &[1]),
            FigurePanel::Inputs("torques tau (N m)"),
        ]),
        "dc_motor" => Some(&[
            FigurePanel::Outputs(
                "load speed omega_l and motor speed omega_m (rad/s)",
                &[0, 1],
            ),
            FigurePanel::Inputs("armature voltage u (V)"),
        ]),
        _ => None,
    }
}

/// Draws the panels of a book figure ([`book_figure`]) into `path`: the actual signals, and
/// the desired ones in [`FigurePanel::Tracked`] panels.
pub fn draw_figure(
    path: &Path,
    title: &str,
    panels: &[FigurePanel],
    layout: &Layout,
    points: &[PlotPoint],
) -> Result<(), PlotError> {
    let wrap = |e: &dyn std::fmt::Display| PlotError {
        file: path.display().to_string(),
        message: e.to_string(),
    };
    let height = 350 * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (1200, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| wrap(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| wrap(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let (caption, series): (&str, Vec<Series>) = match panel {
            FigurePanel::Outputs(caption, indices) => (
                caption,
                indices
                    .iter()
                    .filter(|&&i| i < layout.output_names.len())
                    .enumerate()
                    .map(|(colour, &i)| {
                        (
                            layout.output_names[i].to_string(),
                            points.iter().map(|p| (p.t, p.y[i])).collect(),
                            false,
                            colour,
                        )
                    })
                    .collect(),
            ),
            FigurePanel::Tracked(caption, indices) => (
                caption,
                indices
                    .iter()
                    .filter(|&&i| i < layout.output_names.len())
                    .enumerate()
                    .flat_map(|(colour, &i)| {
                        let name = layout.output_names[i];
                        [
                            (
                                format!("{name} desired"),
                                points.iter().map(|p| (p.t, p.yd[i])).collect(),
                                true,
                                colour,
                            ),
                            (
                                name.to_string(),
                                points.iter().map(|p| (p.t, p.y[i])).collect(),
                                false,
                                colour,
                            ),
                        ]
                    })
                    .collect(),
            ),
            FigurePanel::Inputs(caption) => (
                caption,
                (0..layout.input_names.len())
                    .map(|i| {
                        (
                            layout.input_names[i].to_string(),
                            points.iter().map(|p| (p.t, p.u[i])).collect(),
                            false,
                            i,
                        )
                    })
                    .collect(),
            ),
        };
        draw_panel(area, caption, &series).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// Largest magnitude an axis reaches: data beyond it is drawn clipped at the border. Ranges near
/// f64::MAX overflow in plotters' key-point computation (which then never ends).
pub const AXIS_LIMIT: f64 = 1e100;

/// A drawable axis range for data in `lo..=hi`, padded by `pad` of its width on each side:
/// always finite, `lo < hi`, magnitudes at most [`AXIS_LIMIT`], and at least 1e-9 of its own
/// magnitude (and 1e-12) wide, so plotters can place its key points. Data that is empty
/// (`lo > hi`) or non-finite gives -1..1.
pub fn axis_range(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (-1.0, 1.0);
    }
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let width = hi - lo;
    let padded = (width * pad).min(AXIS_LIMIT);
    let (mut lo, mut hi) = (lo - padded, hi + padded);
    let min_width = (lo.abs().max(hi.abs()) * 1e-9).max(1e-12);
    if hi - lo < min_width {
        let mid = lo / 2.0 + hi / 2.0;
        lo = mid - min_width;
        hi = mid + min_width;
    }
    (lo, hi)
}

/// An axis label for `v` on an axis `span` wide: two significant digits of the span, no
/// trailing noise, and never `-0` (a tick at −1e-17 reads `0`).
pub fn tick_label(v: f64, span: f64) -> String {
    let decimals = if span.is_finite() && span > 0.0 {
        (2 - span.log10().floor() as i32).clamp(0, 10) as usize
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".to_owned()
    } else {
        s
    }
}

/// (label, points, dashed, colour index).
type Series = (String, Vec<(f64, f64)>, bool, usize);

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    series: &[Series],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (mut t0, mut t1, mut lo, mut hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, pts, _, _) in series {
        for &(t, v) in pts {
            if v.is_finite() {
                t0 = t0.min(t);
                t1 = t1.max(t);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    let (t0, t1) = axis_range(t0, t1, 0.0);
    let (lo, hi) = axis_range(lo, hi, 0.05);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    let (x_span, y_span) = (t1 - t0, hi - lo);
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .x_label_formatter(&|v| tick_label(*v, x_span))
        .y_label_formatter(&|v| tick_label(*v, y_span))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for (name, pts, dashed, color_idx) in series.iter() {
        let color = COLORS[*color_idx % COLORS.len()];
        let finite: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(finite, 6, 4, color.stroke_width(2)))?
                .label(name.as_str())
                // the legend shows the dash too, so "desired" reads as the dashed curve
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (7, 0)], color.stroke_width(2))
                        + PathElement::new(vec![(12, 0), (20, 0)], color.stroke_width(2))
                });
        } else {
            chart
                .draw_series(LineSeries::new(finite, color.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Loads the plot's font in a background thread (fontconfig's first lookup costs tens of ms):
/// call it at start, so the outputs of a run that ends on a fault are not delayed by it.
/// Fire and forget; the font cache it fills is process-wide.
pub fn warm_up_fonts() {
    let _ = std::thread::Builder::new()
        .name("font-warm-up".into())
        .spawn(|| {
            let _ = ("sans-serif", 12).into_font().box_size("0");
        });
}

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    #[test]
    fn ticks_never_read_minus_zero_and_follow_the_span() {
        assert_eq!(tick_label(-1e-17, 2.0), "0");
        assert_eq!(tick_label(-0.0, 0.5), "0");
        assert_eq!(tick_label(-0.5, 2.0), "-0.50");
        assert_eq!(tick_label(12_000.0, 1e4), "12000");
        assert_eq!(tick_label(0.0125, 0.01), "0.0125");
        assert_eq!(tick_label(3.0, f64::NAN), "3.00");
    }
}
