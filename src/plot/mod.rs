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
