//! The step-response figure of one vehicle: positions with their setpoints, attitude angles and
//! motor voltages against time, each panel with labelled axes and units and its limits dashed.

use super::mission::ticks::range;
use crate::mpc::linear::Trace;
use crate::plant::quadcopter::idx;
use crate::report::PlotError;
use plotters::prelude::*;

/// Limits drawn as dashed lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepPlotLimits {
    /// Pitch and roll limit (rad).
    pub angle_max: f64,
    /// Lowest voltage (V).
    pub v_min: f64,
    /// Highest voltage (V).
    pub v_max: f64,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
];

/// One panel: `series` are (label, points, colour index, dashed).
type Series = (String, Vec<(f64, f64)>, usize, bool);

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    t_end: f64,
    y_label: &str,
    series: &[Series],
    limits: &[f64],
    with_x_label: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = range(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)), limits);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(if with_x_label { 44 } else { 26 })
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(PlotError::draw)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label)
        .light_line_style(WHITE.mix(0.0))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17));
    if with_x_label {
        mesh.x_desc("time t [s]");
    }
    mesh.draw().map_err(PlotError::draw)?;
    for l in limits {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, *l), (t_end, *l)],
                6,
                4,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(PlotError::draw)?;
    }
    for (label, pts, c, dashed) in series {
        let color = COLORS[*c % COLORS.len()];
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    5,
                    3,
                    color.stroke_width(1),
                ))
                .map_err(PlotError::draw)?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color));
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(PlotError::draw)?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 15))
        .border_style(BLACK.mix(0.3))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(PlotError::draw)?;
    Ok(())
}

/// The step-response figure of `tr` as SVG text.
pub fn step_response_svg(
    tr: &Trace,
    title: &str,
    lim: &StepPlotLimits,
) -> Result<String, PlotError> {
    if tr.is_empty() {
        return Err(PlotError::NoSamples);
    }
    let ts = tr.ts;
    let n = tr.len();
    let t_end = n as f64 * ts;
    let t = |k: usize| k as f64 * ts;
    let mut pos: Vec<Series> = Vec::new();
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        let p = tr
            .states
            .iter()
            .enumerate()
            .map(|(k, s)| (t(k), s[idx::X + a]))
            .collect();
        pos.push((format!("{name} [m]"), p, a, false));
        // setpoints are held over each sample: draw them as steps
        let mut r = Vec::with_capacity(2 * n);
        for (k, rf) in tr.references.iter().enumerate() {
            r.push((t(k), rf[a]));
            r.push((t(k + 1), rf[a]));
        }
        pos.push((format!("{name}_d [m]"), r, a, true));
    }
    let deg = 180.0 / std::f64::consts::PI;
    let mut ang: Vec<Series> = Vec::new();
    for (i, (name, j)) in [
        ("pitch theta", idx::THETA),
        ("roll phi", idx::PHI),
        ("yaw psi", idx::PSI),
    ]
    .iter()
    .enumerate()
    {
        let p = tr
            .states
            .iter()
            .enumerate()
            .map(|(k, s)| (t(k), s[*j] * deg))
            .collect();
        ang.push((format!("{name} [deg]"), p, i, false));
    }
    let mut volt: Vec<Series> = Vec::new();
    for m in 0..4 {
        let mut p = Vec::with_capacity(2 * n);
        for (k, v) in tr.voltages.iter().enumerate() {
            p.push((t(k), v[m]));
            p.push((t(k + 1), v[m]));
        }
        volt.push((format!("V{} [V]", m + 1), p, m, false));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 960)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::draw)?;
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(PlotError::draw)?;
        let areas = root.split_evenly((3, 1));
        let a = lim.angle_max * deg;
        panel(&areas[0], t_end, "position [m]", &pos, &[], false)?;
        panel(&areas[1], t_end, "angle [deg]", &ang, &[-a, a], false)?;
        panel(
            &areas[2],
            t_end,
            "motor voltage [V]",
            &volt,
            &[lim.v_min, lim.v_max],
            true,
        )?;
        root.present().map_err(PlotError::draw)?;
    }
    Ok(svg)
}

/// Why [`step_experiment`] could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The axis (the value) is not 0, 1 or 2.
    #[error("axis {0} is not 0 (x), 1 (y) or 2 (z)")]
    Axis(usize),
    /// A NaN or infinite step size, or a duration outside (0, 1e5] s.
    #[error("step size must be finite and the duration in (0, 1e5] s")]
    Range,
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The controller could not be built.
    #[error(transparent)]
    Controller(#[from] crate::mpc::linear::LmpcError),
}

/// The step experiment of `hysc step`: hover at `start`, then the setpoint moves by `size` m on
/// `axis` (0 = x, 1 = y, 2 = z) at t = 0 and is held for `seconds`.
pub fn step_experiment(
    sc: &crate::scenario::Scenario,
    start: [f64; 3],
    axis: usize,
    size: f64,
    seconds: f64,
) -> Result<Trace, StepError> {
    if axis > 2 {
        return Err(StepError::Axis(axis));
    }
    if !(size.is_finite() && seconds.is_finite() && seconds > 0.0 && seconds <= 1e5) {
        return Err(StepError::Range);
    }
    sc.validate()?;
    let mut cl = crate::mpc::linear::ClosedLoop::new(&sc.vehicle, &sc.lower, start)?;
    let mut target = start;
    target[axis] += size;
    let n = (seconds / sc.lower.ts).round().max(1.0) as usize;
    Ok(crate::mpc::linear::run_closed_loop(&mut cl, n, |_| target))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn step_figure_has_labelled_panels_and_all_series() {
        let sc = Scenario::default();
        let tr = step_experiment(&sc, [0.0, 0.0, 1.0], 0, 1.0, 3.0).unwrap();
        assert_eq!(tr.len(), 42);
        let lim = StepPlotLimits {
            angle_max: sc.lower.angle_max,
            v_min: sc.lower.v_min,
            v_max: sc.lower.v_max,
        };
        let svg = step_response_svg(&tr, "x step 1 m", &lim).unwrap();
        assert!(svg.starts_with("<svg"));
        for label in [
            "time t [s]",
            "position [m]",
            "angle [deg]",
            "motor voltage [V]",
            "x step 1 m",
            "x_d [m]",
            "V4 [V]",
            "pitch theta [deg]",
        ] {
            assert!(svg.contains(label), "missing {label}");
        }
        // 3 positions + 3 setpoints + 3 angles + 4 voltages + 4 limit lines, plus legend marks
        assert!(svg.matches("<polyline").count() >= 17);
        assert!(step_experiment(&sc, [0.0; 3], 3, 1.0, 1.0).is_err());
        assert!(step_response_svg(&Trace::default(), "", &lim).is_err());
    }
}
