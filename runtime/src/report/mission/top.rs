//! The top view: the x-y plane seen from above at equal scale.

use super::decimate::{first_finite, last_finite, path};
use super::geometry::{convex_hull, finite3, scene_bounds, solid, Solid};
use super::legend::{legend_column, path_legend};
use super::style::{
    draw_mark, e2s, label_style, render, vehicle_color, Mark, FONT, OBSTACLE_EDGE, OBSTACLE_FILL,
};
use super::ticks::fmt_axis;
use super::{check_ts, has_positions, MissionPlot};
use crate::report::PlotError;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// The x-y plane seen from above at equal scale: obstacle footprints (convex hulls of the
/// projected vertices, labelled O1, O2, ...) filled translucent, the flown paths with their
/// starts and ends, the target, and a legend beside the plot.
pub fn top_view_svg(p: &MissionPlot) -> Result<String, PlotError> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err(PlotError::NoFinitePosition);
    }
    let solids: Vec<Solid> = p.obstacles.iter().filter_map(solid).collect();
    let bounds = scene_bounds(p, &solids).ok_or(PlotError::NothingToPlot)?;
    let legend = path_legend(p, !solids.is_empty());
    let legend_w = 200u32;
    let (w, h) = (1040u32, 880u32);
    let title = format!("{}: flown paths seen from above", p.title);
    render((w, h), &title, |root| {
        let (area, side) = root.split_horizontally(w - legend_w);
        let build = |xr: (f64, f64), yr: (f64, f64)| {
            ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(64)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(e2s)
        };
        let (pw, ph) = build((0.0, 1.0), (0.0, 1.0))?
            .plotting_area()
            .dim_in_pixel();
        let (pw, ph) = (pw.max(1) as f64, ph.max(1) as f64);
        let mut xr = bounds[0];
        let mut yr = bounds[1];
        let span = (xr.1 - xr.0).max(yr.1 - yr.0).max(1.0);
        let pad = 0.05 * span;
        xr = (xr.0 - pad, xr.1 + pad);
        yr = (yr.0 - pad, yr.1 + pad);
        let upp = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        xr = (cx - upp * pw / 2.0, cx + upp * pw / 2.0);
        yr = (cy - upp * ph / 2.0, cy + upp * ph / 2.0);
        if ![xr.0, xr.1, yr.0, yr.1].iter().all(|v| v.is_finite()) || upp.is_nan() || upp <= 0.0 {
            return Err(PlotError::CoordinatesTooLarge);
        }
        let mut chart = build(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&fmt_axis)
            .y_label_formatter(&fmt_axis)
            .light_line_style(WHITE.mix(0.0))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()
            .map_err(e2s)?;
        for (k, s) in solids.iter().enumerate() {
            let hull = convex_hull(&s.verts.iter().map(|v| (v[0], v[1])).collect::<Vec<_>>());
            if hull.len() < 3 {
                continue;
            }
            chart
                .draw_series(std::iter::once(Polygon::new(
                    hull.clone(),
                    OBSTACLE_FILL.mix(0.4).filled(),
                )))
                .map_err(e2s)?;
            let mut closed = hull.clone();
            closed.push(hull[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    closed,
                    OBSTACLE_EDGE.stroke_width(1),
                )))
                .map_err(e2s)?;
            let n = hull.len() as f64;
            let c = (
                hull.iter().map(|q| q.0).sum::<f64>() / n,
                hull.iter().map(|q| q.1).sum::<f64>() / n,
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("O{}", k + 1),
                    c,
                    label_style(14.0, HPos::Center, VPos::Center),
                )))
                .map_err(e2s)?;
        }
        for (i, v) in p.vehicles.iter().enumerate() {
            let pts: Vec<(f64, f64)> = path(&v.positions).iter().map(|q| (q[0], q[1])).collect();
            chart
                .draw_series(LineSeries::new(pts, vehicle_color(i).stroke_width(2)))
                .map_err(e2s)?;
        }
        let plot = chart.plotting_area();
        if finite3(&p.target) {
            draw_mark(plot, (p.target[0], p.target[1]), Mark::Target)?;
        }
        for (i, v) in p.vehicles.iter().enumerate() {
            if let Some(s) = first_finite(&v.positions) {
                draw_mark(plot, (s[0], s[1]), Mark::Start(vehicle_color(i)))?;
            }
            if let Some(e) = last_finite(&v.positions) {
                draw_mark(plot, (e[0], e[1]), Mark::End(vehicle_color(i)))?;
            }
        }
        legend_column(&side, &legend, &[])
    })
}
