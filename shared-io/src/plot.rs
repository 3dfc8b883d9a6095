//! tracking.png: the book's figures for a run — desired vs actual outputs, tracking errors,
//! control inputs, and the controller's internal state (weight norms or estimates).

use crate::series::{Layout, PlotPoint};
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

/// The time axis of the discrete-time plants of chapters 7–9 (their scenarios sample at h = 1).
const DISCRETE_TIME_LABEL: &str = "t = k h (samples at h = 1)";

/// What the tracking figure of a run shows besides its data.
#[derive(Debug, Clone, Copy)]
pub struct TrackingFigure<'a> {
    /// The time axis' label (`t (s)`; the CSTR's time is dimensionless).
    pub time_label: &'a str,
    /// An open-loop run has no tracking task: only its outputs and inputs are drawn.
    pub open_loop: bool,
}

impl TrackingFigure<'static> {
    /// The figure of a run of `plant_kind` under `controller_kind`.
    pub fn of(plant_kind: &str, controller_kind: &str) -> Self {
        TrackingFigure {
            time_label: match plant_kind {
                // Eqs. 6.3.x use the dimensionless time of the CSTR model (Fig. 6.3.9).
                "cstr" => "t (dimensionless time)",
                "discrete_brunovsky" => DISCRETE_TIME_LABEL,
                _ => "t (s)",
            },
            open_loop: controller_kind == "open_loop",
        }
    }
}

impl Default for TrackingFigure<'static> {
    fn default() -> Self {
        TrackingFigure::of("", "")
    }
}

/// Draws the book's tracking panels into `path`: outputs (desired dashed), tracking errors,
/// control inputs, the controller's state (if it has any) and ‖r‖ on its own axis; an
/// open-loop run only its outputs and inputs. The inputs', state's and ‖r‖'s axes follow the
/// run after its start-up, so a start-up peak does not flatten the rest (the clipped peak is
/// named in the caption; see [`settled_range`]).
pub fn draw_tracking(
    path: &Path,
    title: &str,
    layout: &Layout,
    points: &[PlotPoint],
    figure: TrackingFigure,
) -> Result<(), PlotError> {
    let wrap = |e: &dyn std::fmt::Display| PlotError {
        file: path.display().to_string(),
        message: e.to_string(),
    };
    let n_y = layout.output_names.len();
    let n_u = layout.input_names.len();
    let n_c = layout.controller_state_names.len();
    if !figure.open_loop && n_y >= 3 && n_u == n_y {
        return draw_joint_tracking(path, title, layout, points, figure);
    }

    let mut series_y: Vec<Series> = Vec::new();
    for i in 0..n_y {
        let name = layout.output_names[i];
        if !figure.open_loop {
            series_y.push((
                format!("{name} desired"),
                points.iter().map(|p| (p.t, p.yd[i])).collect(),
                true,
                i,
            ));
        }
        series_y.push((
            name.to_string(),
            points.iter().map(|p| (p.t, p.y[i])).collect(),
            false,
            i,
        ));
    }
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
    let mut specs: Vec<(&str, Vec<Series>, bool)> = Vec::new();
    if figure.open_loop {
        specs.push(("outputs", series_y, false));
        specs.push(("control inputs (open loop)", series_u, false));
    } else {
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
        specs.push(("outputs: desired (dashed) and actual", series_y, false));
        specs.push(("tracking errors e = y_d - y", series_e, false));
        specs.push(("control inputs", series_u, true));
        if n_c > 0 {
            let series_c: Vec<Series> = (0..n_c)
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
            specs.push(("controller state", series_c, true));
        }
        let series_r = vec![(
            "|r|".to_string(),
            points.iter().map(|p| (p.t, p.r_norm)).collect(),
            false,
            0,
        )];
        specs.push(("filtered error |r|", series_r, false));
    }
    let root = BitMapBackend::new(path, (1200, 300 * specs.len() as u32 + 60)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| wrap(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| wrap(&e))?;
    let panels = root.split_evenly((specs.len(), 1));
    for (area, (caption, series, settled)) in panels.iter().zip(specs.iter()) {
        draw_panel(area, caption, series, figure.time_label, *settled).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// The tracking figure of an arm of n ≥ 3 joints: one row per joint with its own axes — q_i
/// desired (dashed) and actual, the error e_i, the torque τ_i — so that a wrist joint's
/// millimetre-scale error is not flattened by the shoulder's; below them the controller's
/// state and ‖r‖.
fn draw_joint_tracking(
    path: &Path,
    title: &str,
    layout: &Layout,
    points: &[PlotPoint],
    figure: TrackingFigure,
) -> Result<(), PlotError> {
    let wrap = |e: &dyn std::fmt::Display| PlotError {
        file: path.display().to_string(),
        message: e.to_string(),
    };
    let n = layout.output_names.len();
    let n_c = layout.controller_state_names.len();
    let series = |name: String, f: &dyn Fn(&PlotPoint) -> f64, dashed: bool, color: usize| {
        (
            name,
            points.iter().map(|p| (p.t, f(p))).collect::<Vec<_>>(),
            dashed,
            color,
        )
    };
    let mut rows: Vec<[(String, Vec<Series>, bool); 3]> = Vec::new();
    for i in 0..n {
        let (y, u) = (layout.output_names[i], layout.input_names[i]);
        rows.push([
            (
                format!("{y}: desired (dashed) and actual"),
                vec![
                    series(format!("{y} desired"), &|p| p.yd[i], true, i),
                    series(y.to_owned(), &|p| p.y[i], false, i),
                ],
                false,
            ),
            (
                format!("e_{y} = {y}_d - {y}"),
                vec![series(format!("e_{y}"), &|p| p.yd[i] - p.y[i], false, i)],
                true,
            ),
            (
                u.to_owned(),
                vec![series(u.to_owned(), &|p| p.u[i], false, i)],
                true,
            ),
        ]);
    }
    let mut bottom: Vec<(&str, Vec<Series>, bool)> = Vec::new();
    if n_c > 0 {
        let s = (0..n_c)
            .map(|i| {
                let name = layout.controller_state_names[i].to_string();
                series(name, &|p| p.controller_state[i], false, i)
            })
            .collect();
        bottom.push(("controller state", s, true));
    }
    bottom.push((
        "filtered error |r|",
        vec![series("|r|".to_owned(), &|p| p.r_norm, false, 0)],
        false,
    ));
    let (row_h, bottom_h) = (230u32, 300u32);
    let grid_h = row_h * n as u32;
    let root = BitMapBackend::new(path, (1800, grid_h + bottom_h * bottom.len() as u32 + 60))
        .into_drawing_area();
    root.fill(&WHITE).map_err(|e| wrap(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| wrap(&e))?;
    let (grid, rest) = root.split_vertically(grid_h);
    let cells = grid.split_evenly((n, 3));
    for (cell, (caption, series, settled)) in cells.iter().zip(rows.iter().flatten()) {
        draw_panel(cell, caption, series, figure.time_label, *settled).map_err(|e| wrap(&e))?;
    }
    let panels = rest.split_evenly((bottom.len(), 1));
    for (area, (caption, series, settled)) in panels.iter().zip(bottom.iter()) {
        draw_panel(area, caption, series, figure.time_label, *settled).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// A value axis that follows the run after its start-up: when the samples before
/// `t0 + min(1 s, 10 % of the run)` reach more than 4× the range of all later samples, the axis
/// spans the later samples only and the clipped start-up peak (value, time) is returned for the
/// caption. Otherwise (or with too few late samples) the full range, and `None`.
pub fn settled_range(series: &[Series]) -> (f64, f64, Option<(f64, f64)>) {
    let finite = || {
        series
            .iter()
            .flat_map(|(_, pts, _, _)| pts.iter())
            .filter(|p| p.1.is_finite())
    };
    let (mut t0, mut t1, mut lo, mut hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(t, v) in finite() {
        t0 = t0.min(t);
        t1 = t1.max(t);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let settle = t0 + (0.1 * (t1 - t0)).min(1.0);
    let (mut llo, mut lhi, mut late) = (f64::MAX, f64::MIN, 0usize);
    for &(_, v) in finite().filter(|p| p.0 >= settle) {
        llo = llo.min(v);
        lhi = lhi.max(v);
        late += 1;
    }
    let (width, late_width) = (hi - lo, lhi - llo);
    if late < 10 || late_width <= 0.0 || width <= 4.0 * late_width {
        return (lo, hi, None);
    }
    let mid = llo / 2.0 + lhi / 2.0;
    let peak = finite()
        .filter(|p| p.0 < settle)
        .max_by(|a, b| (a.1 - mid).abs().total_cmp(&(b.1 - mid).abs()))
        .copied();
    (llo, lhi, peak.map(|(t, v)| (v, t)))
}

/// One panel of a book-figure layout: the outputs it shows (indices into the layout's output
/// names), or the control inputs.
#[derive(Debug, Clone, Copy)]
pub enum FigurePanel {
    /// Outputs `indices` on one axis.
    Outputs(&'static str, &'static [usize]),
    /// Outputs `indices` with their desired values dashed (omitted for a run whose reference
    /// is identically zero, i.e. without a tracking task: the §5.2 open loops).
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
            FigurePanel::Tracked(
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
            FigurePanel::Tracked(caption, indices) => {
                let mut series: Vec<Series> = Vec::new();
                for (colour, &i) in indices
                    .iter()
                    .filter(|&&i| i < layout.output_names.len())
                    .enumerate()
                {
                    let name = layout.output_names[i];
                    series.push((
                        name.to_string(),
                        points.iter().map(|p| (p.t, p.y[i])).collect(),
                        false,
                        colour,
                    ));
                    if points.iter().any(|p| p.yd[i] != 0.0) {
                        series.push((
                            format!("{name} desired"),
                            points.iter().map(|p| (p.t, p.yd[i])).collect(),
                            true,
                            colour,
                        ));
                    }
                }
                (caption, series)
            }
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
        draw_panel(area, caption, &series, "t (s)", false).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// The figure of an identifier run (Table 9.3.1, controller kind `discrete_identifier`): the
/// plant state x (solid) against the identifier's x̂ (dashed) per component, the error
/// x̃ = x − x̂, and the exogenous input. The controller's state values are x̂1, x̂2, x̃1, x̃2, so
/// x = x̂ + x̃ needs no other column.
pub fn draw_identifier(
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
    let state = |i: usize| -> Series {
        (
            format!("x{}", i + 1),
            points
                .iter()
                .map(|p| (p.t, p.controller_state[i] + p.controller_state[i + 2]))
                .collect(),
            false,
            i,
        )
    };
    let estimate = |i: usize| -> Series {
        (
            format!("x_hat{}", i + 1),
            points
                .iter()
                .map(|p| (p.t, p.controller_state[i]))
                .collect(),
            true,
            i + 2,
        )
    };
    let error = |i: usize| -> Series {
        (
            format!("x_tilde{}", i + 1),
            points
                .iter()
                .map(|p| (p.t, p.controller_state[i + 2]))
                .collect(),
            false,
            i,
        )
    };
    let inputs: Vec<Series> = (0..layout.input_names.len())
        .map(|i| {
            (
                layout.input_names[i].to_string(),
                points.iter().map(|p| (p.t, p.u[i])).collect(),
                false,
                i,
            )
        })
        .collect();
    let specs = [
        (
            "x1 (solid) and identifier x_hat1 (dashed)",
            vec![state(0), estimate(0)],
        ),
        (
            "x2 (solid) and identifier x_hat2 (dashed)",
            vec![state(1), estimate(1)],
        ),
        (
            "identification error x_tilde = x - x_hat",
            vec![error(0), error(1)],
        ),
        ("exogenous input u(k)", inputs),
    ];
    for (area, (caption, series)) in panels.iter().zip(specs.iter()) {
        draw_panel(area, caption, series, DISCRETE_TIME_LABEL, false).map_err(|e| wrap(&e))?;
    }
    root.present().map_err(|e| wrap(&e))?;
    Ok(())
}

/// Largest magnitude an axis reaches: data beyond it is drawn clipped at the border. Ranges near
/// f64::MAX overflow in plotters' key-point computation (which then never ends).
pub const AXIS_LIMIT: f64 = 1e100;

/// A drawable axis range for data in `lo..=hi`, padded by `pad` of its width on each side:
/// always finite, `lo < hi`, magnitudes at most [`AXIS_LIMIT`], and at least 1e-9 of its own
/// magnitude (and 1e-12) wide, so plotters can place its key points; constant data gets ±10 %
/// of its value (±1 around 0). Data that is empty (`lo > hi`) or non-finite gives -1..1.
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
        // A constant signal: an axis ±10 % of its value (±1 around 0), so the ticks read
        // distinct values instead of one number repeated.
        let mid = lo / 2.0 + hi / 2.0;
        let half = if mid == 0.0 {
            1.0
        } else {
            (mid.abs() * 0.1).min(AXIS_LIMIT)
        };
        lo = mid - half;
        hi = mid + half;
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
pub type Series = (String, Vec<(f64, f64)>, bool, usize);

/// `v` with at most 4 significant digits, in e-notation only beyond 1e-3..1e6.
pub fn short_number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = if a == 0.0 {
        0
    } else {
        (3 - a.log10().floor() as i32).clamp(0, 6) as usize
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s
    }
}

/// The range of every finite value of `series` (no clipping).
fn full_range(series: &[Series]) -> (f64, f64, Option<(f64, f64)>) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for (_, pts, _, _) in series {
        for &(_, v) in pts {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    (lo, hi, None)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    series: &[Series],
    time_label: &str,
    settled: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (mut t0, mut t1) = (f64::MAX, f64::MIN);
    for (_, pts, _, _) in series {
        for &(t, v) in pts {
            if v.is_finite() {
                t0 = t0.min(t);
                t1 = t1.max(t);
            }
        }
    }
    let (lo, hi, clipped) = if settled {
        settled_range(series)
    } else {
        full_range(series)
    };
    let caption = match clipped {
        Some((v, t)) => format!(
            "{caption} (start-up peak {} at t = {} clipped)",
            short_number(v),
            short_number(t)
        ),
        None => caption.to_owned(),
    };
    let caption = caption.as_str();
    let (t0, t1) = axis_range(t0, t1, 0.0);
    let (lo, hi) = axis_range(lo, hi, if clipped.is_some() { 0.1 } else { 0.05 });
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    let (x_span, y_span) = (t1 - t0, hi - lo);
    chart
        .configure_mesh()
        .x_desc(time_label)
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

/// Loads the plot's font on the calling thread (fontconfig's first lookup and the font files
/// cost tens of milliseconds): call it before a run, on the thread that will draw its figure,
/// so that the outputs of a run that ends on a fault are not delayed by it. plotters keeps its
/// font source and loaded fonts per thread, so a warm-up on another thread would not help.
pub fn warm_up_fonts() {
    let _ = ("sans-serif", 12).into_font().box_size("0");
}

#[cfg(test)]
mod tick_tests {
    use super::{settled_range, short_number, tick_label, Series};

    fn series(points: Vec<(f64, f64)>) -> Vec<Series> {
        vec![("u".to_owned(), points, false, 0)]
    }

    #[test]
    fn a_start_up_peak_is_clipped_and_named_but_a_steady_signal_is_not() {
        // -380 at t = 0, then a ±0.5 sine for 20 s: the axis follows the sine.
        let mut pts = vec![(0.0, -380.0)];
        pts.extend((1..2000).map(|k| (k as f64 * 0.01, 0.5 * (k as f64 * 0.01).sin())));
        let (lo, hi, peak) = settled_range(&series(pts.clone()));
        assert!(lo >= -0.5 && hi <= 0.5, "{lo}..{hi}");
        assert_eq!(peak, Some((-380.0, 0.0)));
        // The same sine alone: its full range, nothing clipped.
        let (lo, hi, peak) = settled_range(&series(pts[1..].to_vec()));
        assert_eq!(peak, None);
        assert!(lo < -0.49 && hi > 0.49);
        // A peak within 4x the late range is not clipped either.
        pts[0].1 = -1.5;
        assert_eq!(settled_range(&series(pts)).2, None);
    }

    #[test]
    fn short_numbers_read_like_a_person_wrote_them() {
        assert_eq!(short_number(-380.0), "-380");
        assert_eq!(short_number(0.0), "0");
        assert_eq!(short_number(0.012345), "0.01235");
        assert_eq!(short_number(2.5e7), "2.50e7");
        assert_eq!(short_number(-1e-5), "-1.00e-5");
    }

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
