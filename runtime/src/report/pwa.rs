//! The regions of a PWA form drawn over two chosen entries of (x, u), the others fixed: each
//! region's slice filled in its own colour and labelled by its mode (or by its number, with
//! the mode in the legend, when the mode is long).

use super::mission::style::{e2s, label_style, render, text_width, DARK, FONT, OBSTACLE_EDGE};
use super::mission::ticks::fmt_axis;
use crate::report::PlotError;
use compiler::pwa::slice::{area, polygons};
use compiler::pwa::Pwa;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct SlicePlot {
    /// The two entries of `[x; u]` on the horizontal and vertical axis.
    pub axes: [usize; 2],
    /// A value for every entry of `[x; u]` (those of the axes are ignored).
    pub at: Vec<f64>,
    /// Ranges of the two axes.
    pub range: [(f64, f64); 2],
    /// A line under the title: which values the other entries have.
    pub note: String,
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Longest mode written inside a region; longer ones go to the legend only.
const INLINE_LABEL: usize = 22;
/// Most legend entries.
const LEGEND_ROWS: usize = 30;

/// The binaries whose values differ among the regions drawn (what tells them apart here), as
/// `name = value` text of region `r`; the whole mode when they all agree.
fn short_mode(pwa: &Pwa, varying: &[usize], r: usize) -> String {
    let region = &pwa.regions[r];
    if varying.is_empty() {
        return pwa.mode_text(region);
    }
    varying
        .iter()
        .map(|&k| {
            format!(
                "{} = {}",
                pwa.binary_name(pwa.binaries[k]),
                u8::from(region.mode[k])
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The SVG text of the slice, or why it cannot be drawn (bad axes or ranges, nothing of any
/// region in the slice).
pub fn pwa_slice_svg(pwa: &Pwa, plot: &SlicePlot) -> Result<String, PlotError> {
    let nw = pwa.nx + pwa.nu;
    let [a0, a1] = plot.axes;
    if a0 >= nw || a1 >= nw || a0 == a1 || plot.at.len() != nw {
        return Err(PlotError::SameAxes);
    }
    let [(x0, x1), (y0, y1)] = plot.range;
    if ![x0, x1, y0, y1].iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
        return Err(PlotError::AxisRange);
    }
    let polys = polygons(pwa, plot.axes, &plot.at, plot.range);
    if polys.is_empty() {
        return Err(PlotError::EmptySlice);
    }
    let first = &pwa.regions[polys[0].region].mode;
    let varying: Vec<usize> = (0..pwa.binaries.len())
        .filter(|&k| {
            polys
                .iter()
                .any(|p| pwa.regions[p.region].mode[k] != first[k])
        })
        .collect();
    let names: Vec<&String> = pwa.names.x.iter().chain(&pwa.names.u).collect();
    let title = format!(
        "{}: PWA regions over {} and {}",
        pwa.name, names[a0], names[a1]
    );
    let legend_w = 300u32;
    let (w, h) = (1000u32 + legend_w, 860u32);
    render((w, h), &title, |root| {
        let (area_main, side) = root.split_horizontally(w - legend_w);
        let (note_area, plot_area) = area_main.split_vertically(28);
        note_area
            .draw(&Text::new(
                plot.note.clone(),
                (20, 6),
                (FONT, 15).into_font().color(&DARK),
            ))
            .map_err(e2s)?;
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .x_desc(names[a0].as_str())
            .y_desc(names[a1].as_str())
            .x_label_formatter(&fmt_axis)
            .y_label_formatter(&fmt_axis)
            .light_line_style(WHITE.mix(0.0))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()
            .map_err(e2s)?;
        let box_area = (x1 - x0) * (y1 - y0);
        for (k, p) in polys.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let mut closed = p.points.clone();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    closed.clone(),
                    color.mix(0.45).filled(),
                )))
                .map_err(e2s)?;
            closed.push(p.points[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    closed,
                    OBSTACLE_EDGE.stroke_width(1),
                )))
                .map_err(e2s)?;
            let n = p.points.len() as f64;
            let c = (
                p.points.iter().map(|q| q.0).sum::<f64>() / n,
                p.points.iter().map(|q| q.1).sum::<f64>() / n,
            );
            let mode = short_mode(pwa, &varying, p.region);
            let label = if mode.len() <= INLINE_LABEL && area(&p.points) > 0.02 * box_area {
                mode
            } else {
                format!("R{}", p.region + 1)
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    c,
                    label_style(14.0, HPos::Center, VPos::Center),
                )))
                .map_err(e2s)?;
        }
        legend(&side, pwa, &polys, &varying)
    })
}

fn legend(
    side: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    pwa: &Pwa,
    polys: &[compiler::pwa::slice::Polygon],
    varying: &[usize],
) -> Result<(), PlotError> {
    let max_chars = 38usize;
    let mut y = 60;
    side.draw(&Text::new(
        format!(
            "{} of {} regions in this slice",
            polys.len(),
            pwa.regions.len()
        ),
        (10, y - 30),
        (FONT, 15).into_font().color(&DARK),
    ))
    .map_err(e2s)?;
    for (k, p) in polys.iter().enumerate().take(LEGEND_ROWS) {
        let color = PALETTE[k % PALETTE.len()];
        side.draw(&Rectangle::new(
            [(10, y - 8), (34, y + 8)],
            color.mix(0.45).filled(),
        ))
        .map_err(e2s)?;
        side.draw(&Rectangle::new(
            [(10, y - 8), (34, y + 8)],
            OBSTACLE_EDGE.stroke_width(1),
        ))
        .map_err(e2s)?;
        let mut text = format!("R{}: {}", p.region + 1, short_mode(pwa, varying, p.region));
        if text.chars().count() > max_chars {
            text = text.chars().take(max_chars - 3).collect::<String>() + "...";
        }
        debug_assert!(text_width(&text, 13.0) < 300.0);
        side.draw(&Text::new(
            text,
            (42, y),
            label_style(13.0, HPos::Left, VPos::Center),
        ))
        .map_err(e2s)?;
        y += 24;
    }
    // what every region drawn has in common
    let common: Vec<String> = (0..pwa.binaries.len())
        .filter(|k| !varying.contains(k))
        .map(|k| {
            let v = pwa.regions[polys[0].region].mode[k];
            format!("{} = {}", pwa.binary_name(pwa.binaries[k]), u8::from(v))
        })
        .collect();
    if !varying.is_empty() && !common.is_empty() {
        y += 10;
        side.draw(&Text::new(
            "all of them:".to_string(),
            (10, y),
            (FONT, 13).into_font().color(&DARK),
        ))
        .map_err(e2s)?;
        for c in common.iter().take(LEGEND_ROWS) {
            y += 20;
            side.draw(&Text::new(
                c.clone(),
                (20, y),
                (FONT, 13).into_font().color(&DARK),
            ))
            .map_err(e2s)?;
        }
        y += 24;
    }
    if polys.len() > LEGEND_ROWS {
        side.draw(&Text::new(
            format!("... and {} more", polys.len() - LEGEND_ROWS),
            (10, y),
            (FONT, 13).into_font().color(&DARK),
        ))
        .map_err(e2s)?;
    }
    Ok(())
}
