//! Legends: a centred strip of entries under a title, or a framed column beside a plot.

use super::geometry::finite3;
use super::style::{
    draw_mark, e2s, label_style, text_width, vehicle_color, Mark, DARK, OBSTACLE_FILL,
};
use super::MissionPlot;
use crate::report::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

pub(super) const LEGEND_FONT: f64 = 15.0;

/// Entries laid out in centred rows across `width` px: `(x, row)` of each sample mark.
pub(super) fn legend_rows(entries: &[(String, Mark)], width: f64) -> (Vec<(f64, usize)>, usize) {
    let item_w = |l: &str| 34.0 + text_width(l, LEGEND_FONT) + 22.0;
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut x = 0.0;
    for (i, (l, _)) in entries.iter().enumerate() {
        let w = item_w(l);
        if x + w > width - 20.0 && !rows.last().is_some_and(|r| r.is_empty()) {
            rows.push(Vec::new());
            x = 0.0;
        }
        if let Some(r) = rows.last_mut() {
            r.push(i);
        }
        x += w;
    }
    let mut pos = vec![(0.0, 0); entries.len()];
    for (ri, r) in rows.iter().enumerate() {
        let total: f64 = r.iter().map(|&i| item_w(&entries[i].0)).sum::<f64>() - 22.0;
        let mut x = ((width - total) / 2.0).max(8.0);
        for &i in r {
            pos[i] = (x + 13.0, ri);
            x += item_w(&entries[i].0);
        }
    }
    (pos, rows.len())
}

pub(super) const LEGEND_ROW: i32 = 26;

/// Height (px) of a legend strip of `entries` across `width` px.
pub(super) fn legend_strip_height(entries: &[(String, Mark)], width: u32) -> u32 {
    let (_, n) = legend_rows(entries, width as f64);
    (n as i32 * LEGEND_ROW + 10) as u32
}

pub(super) fn legend_strip(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Mark)],
) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let (pos, _) = legend_rows(entries, w as f64);
    for ((label, mark), (x, row)) in entries.iter().zip(pos) {
        let y = 5 + LEGEND_ROW / 2 + row as i32 * LEGEND_ROW;
        let x = x.round() as i32;
        draw_mark(area, (x, y), *mark)?;
        area.draw(&Text::new(
            label.clone(),
            (x + 21, y),
            label_style(LEGEND_FONT, HPos::Left, VPos::Center),
        ))
        .map_err(e2s)?;
    }
    Ok(())
}

/// A framed legend column at the top of `area`; `notes` are plain lines below it.
pub(super) fn legend_column(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Mark)],
    notes: &[String],
) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let w = w as i32;
    let row = 28;
    let h = entries.len() as i32 * row + 12;
    let (x0, y0) = (6, 40);
    area.draw(&Rectangle::new(
        [(x0, y0), (w - 10, y0 + h)],
        BLACK.mix(0.3).stroke_width(1),
    ))
    .map_err(e2s)?;
    for (i, (label, mark)) in entries.iter().enumerate() {
        let y = y0 + 6 + row / 2 + i as i32 * row;
        draw_mark(area, (x0 + 24, y), *mark)?;
        area.draw(&Text::new(
            label.clone(),
            (x0 + 46, y),
            label_style(LEGEND_FONT, HPos::Left, VPos::Center),
        ))
        .map_err(e2s)?;
    }
    for (i, n) in notes.iter().enumerate() {
        area.draw(&Text::new(
            n.clone(),
            (x0 + 4, y0 + h + 22 + 20 * i as i32),
            label_style(13.0, HPos::Left, VPos::Center),
        ))
        .map_err(e2s)?;
    }
    Ok(())
}

/// The path legend entries shared by the 3-D and the top view.
pub(super) fn path_legend(p: &MissionPlot, with_obstacles: bool) -> Vec<(String, Mark)> {
    let mut e: Vec<(String, Mark)> = p
        .vehicles
        .iter()
        .enumerate()
        .map(|(i, v)| (v.name.clone(), Mark::Line(vehicle_color(i), false)))
        .collect();
    e.push(("start".into(), Mark::Start(DARK)));
    e.push(("end".into(), Mark::End(DARK)));
    if finite3(&p.target) {
        e.push(("target".into(), Mark::Target));
    }
    if with_obstacles {
        e.push(("obstacle".into(), Mark::Swatch(OBSTACLE_FILL)));
    }
    e
}
