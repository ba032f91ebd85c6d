//! The time series: positions with their references, and the motor voltages with their limits.

use super::decimate::time_series;
use super::legend::{legend_strip, legend_strip_height};
use super::style::{e2s, render, vehicle_color, Mark, DARK, FONT, MOTOR_COLORS};
use super::ticks::{fmt_axis, range};
use super::{check_ts, has_positions, MissionPlot};
use crate::report::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a time panel: points, colour, dashed.
type Line = (Vec<(f64, f64)>, RGBColor, bool);

fn time_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    t_end: f64,
    caption: Option<&str>,
    y_label: &str,
    lines: &[Line],
    limits: &[f64],
    with_x_label: bool,
) -> Result<(), PlotError> {
    let (lo, hi) = range(lines.iter().flat_map(|s| s.0.iter().map(|p| p.1)), limits);
    if !(lo.is_finite() && hi.is_finite() && t_end.is_finite()) {
        return Err(PlotError::ValuesTooLarge);
    }
    let mut b = ChartBuilder::on(area);
    b.margin(8)
        .x_label_area_size(if with_x_label { 44 } else { 26 })
        .y_label_area_size(70);
    if let Some(c) = caption {
        b.caption(c, (FONT, 17));
    }
    let mut chart = b.build_cartesian_2d(0.0..t_end, lo..hi).map_err(e2s)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label)
        .x_label_formatter(&fmt_axis)
        .y_label_formatter(&fmt_axis)
        .light_line_style(WHITE.mix(0.0))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17));
    if with_x_label {
        mesh.x_desc("time t [s]");
    }
    mesh.draw().map_err(e2s)?;
    for l in limits {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, *l), (t_end, *l)],
                6,
                4,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(e2s)?;
    }
    for (pts, color, dashed) in lines {
        if pts.is_empty() {
            continue;
        }
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    6,
                    4,
                    color.stroke_width(1),
                ))
                .map_err(e2s)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(e2s)?;
        }
    }
    Ok(())
}

/// Time of the last sample of any series (at least one sample time).
fn end_time(p: &MissionPlot) -> f64 {
    let n = p
        .vehicles
        .iter()
        .map(|v| {
            v.positions
                .len()
                .max(v.references.len())
                .max(v.voltages.len())
        })
        .max()
        .unwrap_or(0);
    (n.saturating_sub(1).max(1)) as f64 * p.ts
}

/// Three panels, x, y and z against time: each vehicle's position solid and its reference dashed
/// in the vehicle's colour, with a legend strip under the title.
pub fn positions_svg(p: &MissionPlot) -> Result<String, PlotError> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err(PlotError::NoFinitePosition);
    }
    let t_end = end_time(p);
    let mut legend: Vec<(String, Mark)> = p
        .vehicles
        .iter()
        .enumerate()
        .map(|(i, v)| (v.name.clone(), Mark::Line(vehicle_color(i), false)))
        .collect();
    legend.push(("position".into(), Mark::Line(DARK, false)));
    legend.push(("reference".into(), Mark::Line(DARK, true)));
    let (w, h) = (1000u32, 960u32);
    let title = format!("{}: positions and references", p.title);
    render((w, h), &title, |root| {
        let (top, rest) = root.split_vertically(legend_strip_height(&legend, w));
        legend_strip(&top, &legend)?;
        let panels = rest.split_evenly((3, 1));
        for (c, name) in ["x [m]", "y [m]", "z [m]"].iter().enumerate() {
            let mut lines: Vec<Line> = Vec::new();
            for (i, v) in p.vehicles.iter().enumerate() {
                let col = vehicle_color(i);
                lines.push((
                    time_series(v.positions.iter().map(|q| q[c]), p.ts),
                    col,
                    false,
                ));
                lines.push((
                    time_series(v.references.iter().map(|q| q[c]), p.ts),
                    col,
                    true,
                ));
            }
            time_panel(&panels[c], t_end, None, name, &lines, &[], c == 2)?;
        }
        Ok(())
    })
}

/// One panel per vehicle: its four motor voltages V1..V4 against time with the voltage limits
/// dashed, and a legend strip under the title.
pub fn voltages_svg(p: &MissionPlot) -> Result<String, PlotError> {
    check_ts(p)?;
    if !p
        .vehicles
        .iter()
        .any(|v| v.voltages.iter().flatten().any(|u| u.is_finite()))
    {
        return Err(PlotError::NoFiniteVoltage);
    }
    let t_end = end_time(p);
    let limits: Vec<f64> = [p.v_limits.0, p.v_limits.1]
        .into_iter()
        .filter(|v| v.is_finite())
        .collect();
    let mut legend: Vec<(String, Mark)> = (0..4)
        .map(|m| (format!("V{}", m + 1), Mark::Line(MOTOR_COLORS[m], false)))
        .collect();
    if !limits.is_empty() {
        legend.push((
            "voltage limits".into(),
            Mark::Line(RGBColor(0x66, 0x66, 0x66), true),
        ));
    }
    let n = p.vehicles.len().max(1) as u32;
    let w = 1000u32;
    let strip = legend_strip_height(&legend, w);
    let h = 40 + strip + 280 * n + 20;
    let title = format!("{}: motor voltages", p.title);
    render((w, h), &title, |root| {
        let (top, rest) = root.split_vertically(strip);
        legend_strip(&top, &legend)?;
        let panels = rest.split_evenly((n as usize, 1));
        for (i, (v, area)) in p.vehicles.iter().zip(&panels).enumerate() {
            let lines: Vec<Line> = (0..4)
                .map(|m| {
                    (
                        time_series(v.voltages.iter().map(|u| u[m]), p.ts),
                        MOTOR_COLORS[m],
                        false,
                    )
                })
                .collect();
            let caption = if v.name.is_empty() {
                format!("vehicle {}", i + 1)
            } else {
                v.name.clone()
            };
            time_panel(
                area,
                t_end,
                Some(&caption),
                "motor voltage [V]",
                &lines,
                &limits,
                i + 1 == p.vehicles.len(),
            )?;
        }
        Ok(())
    })
}
