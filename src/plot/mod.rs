//! PNG figures: membership functions with their FOU shaded and control surfaces (THESIS.md
//! Figs 3.12-3.13 and 3.23). Pure rendering: callers hand in the models and a path.

use crate::fuzzy::{Fls, Variable};
use plotters::prelude::*;
use std::cell::RefCell;
use std::path::Path;
use std::sync::Once;
use thiserror::Error;

/// A figure could not be drawn or written.
#[derive(Debug, Error)]
#[error("cannot write plot {path}: {message}")]
pub struct PlotError {
    /// The PNG being written.
    pub path: String,
    /// What the drawing backend reported.
    pub message: String,
}

static FONT: Once = Once::new();

/// The bundled DejaVu Sans (assets/fonts, Bitstream Vera licence): plots need no system fonts.
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // The bundled file is a valid font; a failure here would only lose the labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

fn wrap<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError { path: path.display().to_string(), message: e.to_string() }
}

/// Draw one variable's terms into `area`: FOU shaded, UMF solid, LMF thin.
fn draw_variable<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    v: &Variable,
) -> Result<(), String> {
    let [x0, x1] = v.range;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(36)
        .build_cartesian_2d(x0..x1, 0.0..1.15)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(v.name.as_str())
        .y_desc("grade")
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| e.to_string())?;
    let n = 400;
    let xs: Vec<f64> = (0..=n).map(|i| x0 + (x1 - x0) * i as f64 / n as f64).collect();
    for (k, (name, mf)) in v.terms.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let grades: Vec<_> = xs.iter().map(|&x| mf.eval(x)).collect();
        let mut fou: Vec<(f64, f64)> = xs.iter().zip(&grades).map(|(&x, g)| (x, g.hi)).collect();
        fou.extend(xs.iter().zip(&grades).rev().map(|(&x, g)| (x, g.lo)));
        chart.draw_series(std::iter::once(Polygon::new(fou, color.mix(0.25).filled()))).map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(xs.iter().zip(&grades).map(|(&x, g)| (x, g.hi)), color.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        // Term name above its peak, kept inside the plot.
        let label_x = mf.peak().clamp(x0 + 0.04 * (x1 - x0), x1 - 0.04 * (x1 - x0));
        let style =
            TextStyle::from(("sans-serif", 12).into_font()).color(&color).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Bottom,
            ));
        chart
            .draw_series(std::iter::once(Text::new(name.clone(), (label_x, 1.03), style)))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(xs.iter().zip(&grades).map(|(&x, g)| (x, g.lo)), color.stroke_width(1)))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// One PNG per system row: its input and output variables side by side (a row per system).
pub fn membership_functions(path: &Path, systems: &[(&str, &Fls)]) -> Result<(), PlotError> {
    register_font();
    let cols = systems.iter().map(|(_, f)| f.inputs().len() + 1).max().unwrap_or(1);
    let root = BitMapBackend::new(path, (380 * cols as u32, 300 * systems.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(wrap(path))?;
    let rows = root.split_evenly((systems.len(), cols));
    for (r, (label, fls)) in systems.iter().enumerate() {
        let vars = fls.inputs().iter().chain(std::iter::once(fls.output()));
        for (c, v) in vars.enumerate() {
            let kind = if c < fls.inputs().len() { "input" } else { "output" };
            draw_variable(&rows[r * cols + c], &format!("{label}: {kind} {}", v.name), v).map_err(wrap(path))?;
        }
    }
    root.present().map_err(wrap(path))
}

/// Control surfaces `u = F(e, de)` of two-input systems, side by side (THESIS.md Fig 3.23).
pub fn control_surfaces(path: &Path, systems: &[(&str, &Fls)], grid: usize) -> Result<(), PlotError> {
    register_font();
    let root = BitMapBackend::new(path, (560 * systems.len() as u32, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(wrap(path))?;
    let panels = root.split_evenly((1, systems.len()));
    for ((label, fls), area) in systems.iter().zip(&panels) {
        let [e0, e1] = fls.inputs()[0].range;
        let [d0, d1] = fls.inputs()[1].range;
        let [u0, u1] = fls.output().range;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{label}: u over (e, de)"), ("sans-serif", 18))
            .margin(10)
            .build_cartesian_3d(e0..e1, u0..u1, d0..d1)
            .map_err(wrap(path))?;
        chart.with_projection(|mut p| {
            p.pitch = 0.5;
            p.yaw = 0.7;
            p.scale = 0.75;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.1))
            .max_light_lines(3)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(wrap(path))?;
        let ws = RefCell::new(fls.workspace());
        let f = |e: f64, de: f64| fls.eval(&[e, de], &mut ws.borrow_mut()).map_or(f64::NAN, |o| o.y);
        let steps = |a: f64, b: f64| (0..grid).map(move |i| a + (b - a) * i as f64 / (grid - 1) as f64);
        chart
            .draw_series(
                SurfaceSeries::xoz(steps(e0, e1), steps(d0, d1), f)
                    .style_func(&|&y| ViridisRGB::get_color_normalized(y, u0, u1).mix(0.9).filled()),
            )
            .map_err(wrap(path))?;
    }
    root.present().map_err(wrap(path))
}

/// One panel of a time-series figure: a title, a y label and one line per labelled run.
pub struct Panel<'a> {
    /// Panel title.
    pub title: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// (label, points) per run.
    pub series: Vec<(&'a str, Vec<(f64, f64)>)>,
}

/// Stacked time-series panels sharing the time axis (the thesis's figure layout: stator voltage,
/// P, Q, DC link, rotor current).
pub fn time_series(path: &Path, panels: &[Panel<'_>]) -> Result<(), PlotError> {
    register_font();
    let root = BitMapBackend::new(path, (1000, 220 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(wrap(path))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        let points = panel.series.iter().flat_map(|s| s.1.iter());
        let (mut t0, mut t1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for &(t, y) in points {
            t0 = t0.min(t);
            t1 = t1.max(t);
            if y.is_finite() {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if t0 >= t1 {
            continue;
        }
        let pad = ((y1 - y0) * 0.08).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title, ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(26)
            .y_label_area_size(50)
            .build_cartesian_2d(t0..t1, (y0 - pad)..(y1 + pad))
            .map_err(wrap(path))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(wrap(path))?;
        for (k, (label, pts)) in panel.series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))
                .map_err(wrap(path))?
                .label(*label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(wrap(path))?;
    }
    root.present().map_err(wrap(path))
}
