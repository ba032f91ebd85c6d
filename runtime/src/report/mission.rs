//! The figures of a closed-loop mission as SVG text: the flown paths in a perspective 3-D view
//! with the obstacles, the same seen from above, the positions with their references against
//! time, and the motor voltages against time with their limits.
//!
//! Every line is decimated to at most [`MAX_POINTS`] points (the 3-D and top views keep every
//! k-th sample and the last, the time series keep the lowest and highest value of each bucket),
//! so a 300 s mission of 4,200 samples per vehicle gives files of a few hundred kB. Non-finite
//! samples are skipped. Sample `k` of every series is at time `k ts`.

use crate::mission::scenario::{Polytope, Vec3};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The most points drawn per line.
pub const MAX_POINTS: usize = 1500;

/// The recorded series of one vehicle, indexed by sample `k` (time `k ts`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VehicleSeries {
    /// Name shown in the legends, e.g. `"leader"`.
    pub name: String,
    /// Flown positions `(x, y, z)` (m).
    pub positions: Vec<Vec3>,
    /// Position references given to the lower layer (m); may be one shorter than `positions`.
    pub references: Vec<Vec3>,
    /// Motor voltages `V1..V4` (V); may be one shorter than `positions`.
    pub voltages: Vec<[f64; 4]>,
}

/// Everything the mission figures show.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionPlot {
    /// Title of every figure, e.g. `"decentralized hybrid MPC"`.
    pub title: String,
    /// Sample time (s): sample `k` is at time `k ts`.
    pub ts: f64,
    /// The vehicles, each drawn in its own colour in every figure.
    pub vehicles: Vec<VehicleSeries>,
    /// The true obstacle shapes (any bounded 3-D polytope).
    pub obstacles: Vec<Polytope>,
    /// The leader's target (m).
    pub target: Vec3,
    /// Lowest and highest motor voltage (V), drawn dashed.
    pub v_limits: (f64, f64),
}

const VEHICLE_COLORS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// Motor colours, as in the step-response figure.
const MOTOR_COLORS: [RGBColor; 4] = [
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
];

const OBSTACLE_FILL: RGBColor = RGBColor(0x8a, 0x93, 0xa0);
const OBSTACLE_EDGE: RGBColor = RGBColor(0x2b, 0x2f, 0x36);
const DARK: RGBColor = RGBColor(0x33, 0x33, 0x33);
const PANE: RGBColor = RGBColor(0xf4, 0xf5, 0xf7);
const GRID: RGBColor = RGBColor(0xd8, 0xdb, 0xe0);
const FONT: &str = "sans-serif";

fn vehicle_color(i: usize) -> RGBColor {
    VEHICLE_COLORS[i % VEHICLE_COLORS.len()]
}

fn finite3(p: &Vec3) -> bool {
    p.iter().all(|v| v.is_finite())
}

fn e2s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Rough width (px) of `text` in DejaVu Sans (the usual `sans-serif`) at `size` px.
fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

fn check_ts(p: &MissionPlot) -> Result<(), String> {
    if p.ts.is_finite() && p.ts > 0.0 {
        Ok(())
    } else {
        Err(format!("sample time {} is not a positive number", p.ts))
    }
}

fn has_positions(p: &MissionPlot) -> bool {
    p.vehicles.iter().any(|v| v.positions.iter().any(finite3))
}

// ---------------------------------------------------------------------------------------------
// Decimation

/// Every k-th point and the last, at most `max` points.
fn decimate_stride<T: Copy>(pts: &[T], max: usize) -> Vec<T> {
    let max = max.max(2);
    if pts.len() <= max {
        return pts.to_vec();
    }
    let k = pts.len().div_ceil(max - 1);
    let last = pts.len() - 1;
    let mut idx: Vec<usize> = (0..pts.len()).step_by(k).collect();
    if idx.last() != Some(&last) {
        idx.push(last);
    }
    idx.into_iter().map(|i| pts[i]).collect()
}

/// The first and last point and, per bucket, the lowest and highest value in index order: at
/// most `max` points with the extremes kept.
fn decimate_minmax(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let max = max.max(4);
    if pts.len() <= max {
        return pts.to_vec();
    }
    let buckets = (max - 2) / 2;
    let inner = &pts[1..pts.len() - 1];
    let size = inner.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    out.push(pts[0]);
    for chunk in inner.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, q) in chunk.iter().enumerate() {
            if q.1 < chunk[lo].1 {
                lo = i;
            }
            if q.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

/// `(k ts, v_k)` for the finite values, decimated.
fn time_series(values: impl Iterator<Item = f64>, ts: f64) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = values
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, v)| (k as f64 * ts, v))
        .collect();
    decimate_minmax(&pts, MAX_POINTS)
}

/// The finite positions, decimated.
fn path(positions: &[Vec3]) -> Vec<Vec3> {
    let pts: Vec<Vec3> = positions.iter().copied().filter(finite3).collect();
    decimate_stride(&pts, MAX_POINTS)
}

fn first_finite(positions: &[Vec3]) -> Option<Vec3> {
    positions.iter().copied().find(finite3)
}

fn last_finite(positions: &[Vec3]) -> Option<Vec3> {
    positions.iter().rev().copied().find(finite3)
}

// ---------------------------------------------------------------------------------------------
// Geometry

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: &Vec3) -> Vec3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0; 3]
    }
}

/// One face of a solid: its vertices in cyclic order and its outward unit normal.
struct Face {
    idx: Vec<usize>,
    normal: Vec3,
}

/// A bounded polytope as vertices, faces and edges (vertex pairs on two common faces).
struct Solid {
    verts: Vec<Vec3>,
    faces: Vec<Face>,
    /// `(vertex, vertex, face, face)`.
    edges: Vec<(usize, usize, usize, usize)>,
}

fn solid(p: &Polytope) -> Option<Solid> {
    if p.a.len() != p.b.len() || p.a.len() < 4 {
        return None;
    }
    if !p.a.iter().all(finite3) || !p.b.iter().all(|b| b.is_finite()) {
        return None;
    }
    let verts = p.vertices();
    if verts.len() < 4 {
        return None;
    }
    let scale = 1.0
        + verts
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()));
    let mut faces: Vec<Face> = Vec::new();
    for (row, b) in p.a.iter().zip(&p.b) {
        let norm = dot(row, row).sqrt();
        if norm <= 0.0 {
            continue;
        }
        let tol = 1e-7 * scale * norm;
        let mut idx: Vec<usize> = (0..verts.len())
            .filter(|&i| (dot(row, &verts[i]) - b).abs() <= tol)
            .collect();
        if idx.len() < 3 {
            continue;
        }
        let n = unit(row);
        let mut m = [0.0; 3];
        for &i in &idx {
            for c in 0..3 {
                m[c] += verts[i][c] / idx.len() as f64;
            }
        }
        let e = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
            [1.0, 0.0, 0.0]
        } else if n[1].abs() <= n[2].abs() {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        let u = unit(&cross(&n, &e));
        let w = cross(&n, &u);
        let angle = |i: usize| {
            let d = [verts[i][0] - m[0], verts[i][1] - m[1], verts[i][2] - m[2]];
            dot(&d, &w).atan2(dot(&d, &u))
        };
        idx.sort_by(|&i, &j| angle(i).total_cmp(&angle(j)));
        let mut key = idx.clone();
        key.sort_unstable();
        if faces.iter().any(|f| {
            let mut k2 = f.idx.clone();
            k2.sort_unstable();
            k2 == key
        }) {
            continue; // a repeated or redundant row
        }
        faces.push(Face { idx, normal: n });
    }
    if faces.len() < 4 {
        return None;
    }
    let mut edges = Vec::new();
    for i in 0..verts.len() {
        for j in i + 1..verts.len() {
            let shared: Vec<usize> = (0..faces.len())
                .filter(|&f| faces[f].idx.contains(&i) && faces[f].idx.contains(&j))
                .collect();
            if shared.len() >= 2 {
                edges.push((i, j, shared[0], shared[1]));
            }
        }
    }
    Some(Solid {
        verts,
        faces,
        edges,
    })
}

/// Convex hull of points in the plane (counter-clockwise, no repeated first point).
fn convex_hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

// ---------------------------------------------------------------------------------------------
// Ticks and ranges

fn nice_step(span: f64, target: f64) -> f64 {
    let raw = (span / target).max(1e-9);
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    let mut d = 0;
    while d < 6 {
        let s = step * 10f64.powi(d as i32);
        if (s - s.round()).abs() < 1e-6 * s.abs().max(1.0) {
            break;
        }
        d += 1;
    }
    let s = format!("{:.*}", d, v);
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// An axis label without trailing zeros: `35`, `2.5`, `-0.25`.
fn fmt_axis(v: &f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let a = (lo / step - 1e-9).ceil() as i64;
    let b = (hi / step + 1e-9).floor() as i64;
    (a..=b.min(a.saturating_add(40)))
        .map(|i| i as f64 * step)
        .collect()
}

/// `(lo, hi)` of the finite values and `extra`, padded by 6 %.
fn range(values: impl Iterator<Item = f64>, extra: &[f64]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.chain(extra.iter().copied()) {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-3);
    (lo - pad, hi + pad)
}

/// Per axis `(lo, hi)` of the positions, the target and the obstacle vertices.
fn scene_bounds(p: &MissionPlot, solids: &[Solid]) -> Option<[(f64, f64); 3]> {
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    let mut any = false;
    let mut add = |q: &Vec3| {
        if finite3(q) {
            any = true;
            for c in 0..3 {
                b[c].0 = b[c].0.min(q[c]);
                b[c].1 = b[c].1.max(q[c]);
            }
        }
    };
    for v in &p.vehicles {
        v.positions.iter().for_each(&mut add);
    }
    add(&p.target);
    for s in solids {
        s.verts.iter().for_each(&mut add);
    }
    if !any {
        return None;
    }
    Some(b)
}

// ---------------------------------------------------------------------------------------------
// Markers and legends

/// A legend sample or a marker.
#[derive(Clone, Copy)]
enum Mark {
    Line(RGBColor, bool),
    Start(RGBColor),
    End(RGBColor),
    Target,
    Swatch(RGBColor),
}

fn draw_mark<CT: CoordTranslate>(
    area: &DrawingArea<SVGBackend<'_>, CT>,
    at: CT::From,
    mark: Mark,
) -> Result<(), String> {
    let r = match mark {
        Mark::Line(c, false) => area.draw(
            &(EmptyElement::at(at) + PathElement::new(vec![(-13, 0), (13, 0)], c.stroke_width(2))),
        ),
        Mark::Line(c, true) => area.draw(
            &(EmptyElement::at(at)
                + PathElement::new(vec![(-13, 0), (-7, 0)], c.stroke_width(2))
                + PathElement::new(vec![(-3, 0), (3, 0)], c.stroke_width(2))
                + PathElement::new(vec![(7, 0), (13, 0)], c.stroke_width(2))),
        ),
        Mark::Start(c) => area.draw(
            &(EmptyElement::at(at)
                + Circle::new((0, 0), 6, WHITE.filled())
                + Circle::new((0, 0), 6, c.stroke_width(2))),
        ),
        Mark::End(c) => area.draw(
            &(EmptyElement::at(at)
                + Circle::new((0, 0), 6, c.filled())
                + Circle::new((0, 0), 6, BLACK.mix(0.7).stroke_width(1))),
        ),
        Mark::Target => area.draw(
            &(EmptyElement::at(at)
                + Circle::new((0, 0), 10, BLACK.stroke_width(2))
                + PathElement::new(vec![(-14, 0), (-5, 0)], BLACK.stroke_width(2))
                + PathElement::new(vec![(5, 0), (14, 0)], BLACK.stroke_width(2))
                + PathElement::new(vec![(0, -14), (0, -5)], BLACK.stroke_width(2))
                + PathElement::new(vec![(0, 5), (0, 14)], BLACK.stroke_width(2))),
        ),
        Mark::Swatch(c) => area.draw(
            &(EmptyElement::at(at)
                + Rectangle::new([(-12, -8), (12, 8)], c.mix(0.45).filled())
                + Rectangle::new([(-12, -8), (12, 8)], OBSTACLE_EDGE.stroke_width(1))),
        ),
    };
    r.map_err(e2s)
}

const LEGEND_FONT: f64 = 15.0;

fn label_style(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK).pos(Pos::new(h, v))
}

/// Entries laid out in centred rows across `width` px: `(x, row)` of each sample mark.
fn legend_rows(entries: &[(String, Mark)], width: f64) -> (Vec<(f64, usize)>, usize) {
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

const LEGEND_ROW: i32 = 26;

/// Height (px) of a legend strip of `entries` across `width` px.
fn legend_strip_height(entries: &[(String, Mark)], width: u32) -> u32 {
    let (_, n) = legend_rows(entries, width as f64);
    (n as i32 * LEGEND_ROW + 10) as u32
}

fn legend_strip(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Mark)],
) -> Result<(), String> {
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
fn legend_column(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Mark)],
    notes: &[String],
) -> Result<(), String> {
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
fn path_legend(p: &MissionPlot, with_obstacles: bool) -> Vec<(String, Mark)> {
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

fn render(
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(e2s)?;
        let root = root.titled(title, (FONT, 22)).map_err(e2s)?;
        draw(&root)?;
        root.present().map_err(e2s)?;
    }
    Ok(svg)
}

// ---------------------------------------------------------------------------------------------
// The 3-D view

/// A perspective camera looking at the centre of the scene box.
struct View {
    center: Vec3,
    inv: Vec3,
    cam: Vec3,
    right: Vec3,
    up: Vec3,
    dist: f64,
    scale: f64,
    ox: f64,
    oy: f64,
}

impl View {
    fn norm(&self, p: &Vec3) -> Vec3 {
        [0, 1, 2].map(|c| (p[c] - self.center[c]) * self.inv[c])
    }

    /// Screen coordinates (before fitting) and the distance along the view axis.
    fn eye(&self, p: &Vec3) -> (f64, f64, f64) {
        let q = self.norm(p);
        let d = self.dist - dot(&q, &self.cam);
        let f = self.dist / d.max(1e-6);
        (dot(&q, &self.right) * f, dot(&q, &self.up) * f, d)
    }

    fn depth(&self, p: &Vec3) -> f64 {
        self.eye(p).2
    }

    fn pxf(&self, p: &Vec3) -> (f64, f64) {
        let (x, y, _) = self.eye(p);
        (self.ox + self.scale * x, self.oy - self.scale * y)
    }

    fn px(&self, p: &Vec3) -> (i32, i32) {
        let (x, y) = self.pxf(p);
        (x.round() as i32, y.round() as i32)
    }

    /// True when the face with outward normal `n` (world) through `q` faces the camera.
    fn facing(&self, n: &Vec3, q: &Vec3) -> bool {
        // normals transform with the inverse scaling
        let nn = [0, 1, 2].map(|c| n[c] / self.inv[c]);
        let qn = self.norm(q);
        let c = self.cam.map(|x| x * self.dist);
        dot(&nn, &[c[0] - qn[0], c[1] - qn[1], c[2] - qn[2]]) > 0.0
    }
}

/// What the painter's algorithm draws, farthest first.
enum Item {
    Face(Vec<(i32, i32)>, RGBAColor),
    Edge((i32, i32), (i32, i32), bool),
    Path(Vec<(i32, i32)>, RGBColor),
}

/// The camera azimuth (deg): looking across the start-to-target direction, a little from the
/// start side, so obstacles spread along it are seen side by side.
fn azimuth(p: &MissionPlot) -> f64 {
    let starts: Vec<Vec3> = p
        .vehicles
        .iter()
        .filter_map(|v| first_finite(&v.positions))
        .collect();
    if starts.is_empty() || !finite3(&p.target) {
        return -60.0;
    }
    let n = starts.len() as f64;
    let dx = p.target[0] - starts.iter().map(|s| s[0]).sum::<f64>() / n;
    let dy = p.target[1] - starts.iter().map(|s| s[1]).sum::<f64>() / n;
    if dx.hypot(dy) < 1e-9 {
        return -60.0;
    }
    dy.atan2(dx).to_degrees() - 110.0
}

const ELEVATION: f64 = 28.0;

/// The flown paths in a perspective 3-D view: each vehicle's path with its start (hollow circle)
/// and end (filled circle) and its shadow on the floor, the target, and the obstacles with
/// translucent shaded faces and dark edges (hidden edges dashed), in a box with x, y, z [m] ticks.
/// x and y share one scale; z is stretched (at most 1.5 times, noted under the legend) only when
/// the scene is very flat.
pub fn trajectories_3d_svg(p: &MissionPlot) -> Result<String, String> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err("nothing to plot: no vehicle has a finite position".into());
    }
    let solids: Vec<Solid> = p.obstacles.iter().filter_map(solid).collect();
    let bounds = scene_bounds(p, &solids).ok_or("nothing to plot")?;
    // box with round tick limits
    let hspan = (bounds[0].1 - bounds[0].0)
        .max(bounds[1].1 - bounds[1].0)
        .max(1.0);
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut step = [0.0; 3];
    for c in 0..3 {
        let (mut a, mut b) = bounds[c];
        if b - a < 1e-6 * hspan.max(1.0) {
            a -= 0.5;
            b += 0.5;
        }
        let span = b - a;
        step[c] = nice_step(if c < 2 { hspan } else { span }, 6.0);
        lo[c] = (a / step[c]).floor() * step[c];
        hi[c] = (b / step[c]).ceil() * step[c];
        if hi[c] - lo[c] < step[c] {
            hi[c] = lo[c] + step[c];
        }
    }
    let spans = [0, 1, 2].map(|c| hi[c] - lo[c]);
    if !spans.iter().chain(&step).all(|v| v.is_finite() && *v > 0.0) {
        return Err("coordinates too large to plot".into());
    }
    let hmax = spans[0].max(spans[1]);
    let sz = (0.25 * hmax / spans[2]).clamp(1.0, 1.5);
    let half = hmax.max(spans[2] * sz) / 2.0;
    let az = azimuth(p).to_radians();
    let el = ELEVATION.to_radians();
    let cam = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
    let mut view = View {
        center: [0, 1, 2].map(|c| (lo[c] + hi[c]) / 2.0),
        inv: [1.0 / half, 1.0 / half, sz / half],
        cam,
        right: [-az.sin(), az.cos(), 0.0],
        up: [-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos()],
        dist: 6.0,
        scale: 1.0,
        ox: 0.0,
        oy: 0.0,
    };
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        })
        .collect();

    // fit the box into the area, leaving room for tick and axis labels; the canvas height
    // follows the box's projected aspect
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in &corners {
        let (x, y, _) = view.eye(c);
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (ml, mr, mt, mb) = (105.0, 70.0, 20.0, 80.0);
    let legend = path_legend(p, !solids.is_empty());
    let legend_w = 210u32;
    let w = 1150u32;
    let fit_w = (w - legend_w) as f64 - ml - mr;
    let h = (40.0 + mt + mb + fit_w * (y1 - y0) / (x1 - x0)).clamp(560.0, 1000.0) as u32;
    let title = format!("{}: flown paths (3-D)", p.title);
    render((w, h), &title, |root| {
        let (area, side) = root.split_horizontally(w - legend_w);
        let (aw, ah) = area.dim_in_pixel();
        view.scale = ((aw as f64 - ml - mr) / (x1 - x0)).min((ah as f64 - mt - mb) / (y1 - y0));
        view.ox = ml + (aw as f64 - ml - mr - view.scale * (x1 - x0)) / 2.0 - view.scale * x0;
        view.oy = mt + (ah as f64 - mt - mb - view.scale * (y1 - y0)) / 2.0 + view.scale * y1;

        // back panes: floor and the two walls away from the camera
        let xb = if cam[0] > 0.0 { lo[0] } else { hi[0] };
        let xf = if cam[0] > 0.0 { hi[0] } else { lo[0] };
        let yb = if cam[1] > 0.0 { lo[1] } else { hi[1] };
        let yf = if cam[1] > 0.0 { hi[1] } else { lo[1] };
        let (z0, z1) = (lo[2], hi[2]);
        let panes: [[Vec3; 4]; 3] = [
            [
                [lo[0], lo[1], z0],
                [hi[0], lo[1], z0],
                [hi[0], hi[1], z0],
                [lo[0], hi[1], z0],
            ],
            [
                [xb, lo[1], z0],
                [xb, hi[1], z0],
                [xb, hi[1], z1],
                [xb, lo[1], z1],
            ],
            [
                [lo[0], yb, z0],
                [hi[0], yb, z0],
                [hi[0], yb, z1],
                [lo[0], yb, z1],
            ],
        ];
        for pane in &panes {
            let pts: Vec<(i32, i32)> = pane.iter().map(|q| view.px(q)).collect();
            area.draw(&Polygon::new(pts.clone(), PANE.filled()))
                .map_err(e2s)?;
        }
        let line = |a: Vec3, b: Vec3, style: ShapeStyle| {
            area.draw(&PathElement::new(vec![view.px(&a), view.px(&b)], style))
                .map_err(e2s)
        };
        let grid = GRID.stroke_width(1);
        let (tx, ty, tz) = (
            ticks(lo[0], hi[0], step[0]),
            ticks(lo[1], hi[1], step[1]),
            ticks(lo[2], hi[2], step[2]),
        );
        for &x in &tx {
            line([x, lo[1], z0], [x, hi[1], z0], grid)?;
            line([x, yb, z0], [x, yb, z1], grid)?;
        }
        for &y in &ty {
            line([lo[0], y, z0], [hi[0], y, z0], grid)?;
            line([xb, y, z0], [xb, y, z1], grid)?;
        }
        for &z in &tz {
            line([xb, lo[1], z], [xb, hi[1], z], grid)?;
            line([lo[0], yb, z], [hi[0], yb, z], grid)?;
        }
        let frame = BLACK.mix(0.45).stroke_width(1);
        for pane in &panes {
            let mut pts: Vec<(i32, i32)> = pane.iter().map(|q| view.px(q)).collect();
            pts.push(pts[0]);
            area.draw(&PathElement::new(pts, frame)).map_err(e2s)?;
        }

        // ticks and axis labels on three outer edges
        let center = view.pxf(&view.center);
        let mut placed: Vec<[f64; 4]> = Vec::new();
        let axes: [(usize, Vec3, Vec3, &Vec<f64>, &str); 3] = [
            (0, [lo[0], yf, z0], [hi[0], yf, z0], &tx, "x [m]"),
            (1, [xf, lo[1], z0], [xf, hi[1], z0], &ty, "y [m]"),
            (2, [xb, yf, z0], [xb, yf, z1], &tz, "z [m]"),
        ];
        for (c, a, b, tks, name) in axes {
            let (pa, pb) = (view.pxf(&a), view.pxf(&b));
            let (ex, ey) = (pb.0 - pa.0, pb.1 - pa.1);
            let el = ex.hypot(ey).max(1e-9);
            let (mut nx, mut ny) = (-ey / el, ex / el);
            let mid = ((pa.0 + pb.0) / 2.0, (pa.1 + pb.1) / 2.0);
            if nx * (mid.0 - center.0) + ny * (mid.1 - center.1) < 0.0 {
                nx = -nx;
                ny = -ny;
            }
            let font = 14.0;
            let mut reach: f64 = 0.0;
            for &t in tks.iter() {
                let mut q = a;
                q[c] = t;
                let (x, y) = view.pxf(&q);
                let s = fmt_tick(t, step[c]);
                let d = 9.0 + nx.abs() * text_width(&s, font) / 2.0 + ny.abs() * font / 2.0;
                reach = reach.max(d + nx.abs() * text_width(&s, font) / 2.0);
                area.draw(&PathElement::new(
                    vec![
                        (x.round() as i32, y.round() as i32),
                        ((x + 5.0 * nx).round() as i32, (y + 5.0 * ny).round() as i32),
                    ],
                    BLACK.stroke_width(1),
                ))
                .map_err(e2s)?;
                // a label that would overlap one already placed (at a shared corner) is left out
                let (lx, ly) = (x + d * nx, y + d * ny);
                let hw = text_width(&s, font) / 2.0 + 2.0;
                let rect = [lx - hw, ly - font / 2.0, lx + hw, ly + font / 2.0];
                if placed
                    .iter()
                    .any(|r| rect[0] < r[2] && r[0] < rect[2] && rect[1] < r[3] && r[1] < rect[3])
                {
                    continue;
                }
                placed.push(rect);
                area.draw(&Text::new(
                    s,
                    (lx.round() as i32, ly.round() as i32),
                    label_style(font, HPos::Center, VPos::Center),
                ))
                .map_err(e2s)?;
            }
            let d =
                reach.max(20.0) + 8.0 + nx.abs() * text_width(name, 17.0) / 2.0 + ny.abs() * 10.0;
            area.draw(&Text::new(
                name.to_string(),
                (
                    (mid.0 + d * nx).round() as i32,
                    (mid.1 + d * ny).round() as i32,
                ),
                label_style(17.0, HPos::Center, VPos::Center),
            ))
            .map_err(e2s)?;
        }

        // path shadows on the floor
        let paths: Vec<Vec<Vec3>> = p.vehicles.iter().map(|v| path(&v.positions)).collect();
        for (i, pts) in paths.iter().enumerate() {
            if pts.len() < 2 {
                continue;
            }
            let shadow: Vec<(i32, i32)> = pts.iter().map(|q| view.px(&[q[0], q[1], z0])).collect();
            area.draw(&PathElement::new(
                shadow,
                vehicle_color(i).mix(0.22).stroke_width(2),
            ))
            .map_err(e2s)?;
        }

        // the scene, farthest first
        let light = unit(&[-0.35, -0.55, 0.75]);
        let mut items: Vec<(f64, u8, Item)> = Vec::new();
        for s in &solids {
            let front: Vec<bool> = s
                .faces
                .iter()
                .map(|f| view.facing(&f.normal, &s.verts[f.idx[0]]))
                .collect();
            let mut face_depth = Vec::with_capacity(s.faces.len());
            for (f, is_front) in s.faces.iter().zip(&front) {
                let d = f.idx.iter().map(|&i| view.depth(&s.verts[i])).sum::<f64>()
                    / f.idx.len() as f64;
                face_depth.push(d);
                let shade = 0.55 + 0.45 * dot(&f.normal, &light).max(-1.0);
                let col = RGBColor(
                    (OBSTACLE_FILL.0 as f64 * shade).min(255.0) as u8,
                    (OBSTACLE_FILL.1 as f64 * shade).min(255.0) as u8,
                    (OBSTACLE_FILL.2 as f64 * shade).min(255.0) as u8,
                );
                let alpha = if *is_front { 0.42 } else { 0.22 };
                let pts = f.idx.iter().map(|&i| view.px(&s.verts[i])).collect();
                items.push((d, 0, Item::Face(pts, col.mix(alpha))));
            }
            for &(i, j, f1, f2) in &s.edges {
                let hidden = !front[f1] && !front[f2];
                let d = face_depth[f1].min(face_depth[f2]) - 1e-6;
                items.push((
                    d,
                    1,
                    Item::Edge(view.px(&s.verts[i]), view.px(&s.verts[j]), hidden),
                ));
            }
        }
        for (i, pts) in paths.iter().enumerate() {
            if pts.len() < 2 {
                continue;
            }
            for chunk in pts.windows(9).step_by(8).chain(
                // the tail that `windows(9).step_by(8)` leaves out
                std::iter::once(&pts[((pts.len() - 1) / 8 * 8).min(pts.len() - 2)..]),
            ) {
                if chunk.len() < 2 {
                    continue;
                }
                let d = chunk.iter().map(|q| view.depth(q)).sum::<f64>() / chunk.len() as f64;
                let pix = chunk.iter().map(|q| view.px(q)).collect();
                items.push((d, 2, Item::Path(pix, vehicle_color(i))));
            }
        }
        items.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for (_, _, it) in &items {
            match it {
                Item::Face(pts, c) => area
                    .draw(&Polygon::new(pts.clone(), c.filled()))
                    .map_err(e2s)?,
                Item::Edge(a, b, true) => area
                    .draw(&DashedPathElement::new(
                        vec![*a, *b],
                        4,
                        4,
                        OBSTACLE_EDGE.mix(0.55).stroke_width(1),
                    ))
                    .map_err(e2s)?,
                Item::Edge(a, b, false) => area
                    .draw(&PathElement::new(
                        vec![*a, *b],
                        OBSTACLE_EDGE.stroke_width(2),
                    ))
                    .map_err(e2s)?,
                Item::Path(pts, c) => area
                    .draw(&PathElement::new(pts.clone(), c.stroke_width(3)))
                    .map_err(e2s)?,
            }
        }

        // markers on top
        if finite3(&p.target) {
            let t = p.target;
            area.draw(&DashedPathElement::new(
                vec![view.px(&t), view.px(&[t[0], t[1], z0])],
                4,
                4,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(e2s)?;
            draw_mark(&area, view.px(&t), Mark::Target)?;
        }
        for (i, v) in p.vehicles.iter().enumerate() {
            if let Some(s) = first_finite(&v.positions) {
                draw_mark(&area, view.px(&s), Mark::Start(vehicle_color(i)))?;
            }
            if let Some(e) = last_finite(&v.positions) {
                draw_mark(&area, view.px(&e), Mark::End(vehicle_color(i)))?;
            }
        }
        let mut notes = vec![
            "faint lines on the floor:".to_string(),
            "the paths seen from above".to_string(),
        ];
        if sz > 1.0 + 1e-9 {
            notes.push(format!("z stretched {sz:.2} times"));
        }
        legend_column(&side, &legend, &notes)
    })
}

// ---------------------------------------------------------------------------------------------
// The top view

/// The x-y plane seen from above at equal scale: obstacle footprints (convex hulls of the
/// projected vertices, labelled O1, O2, ...) filled translucent, the flown paths with their
/// starts and ends, the target, and a legend beside the plot.
pub fn top_view_svg(p: &MissionPlot) -> Result<String, String> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err("nothing to plot: no vehicle has a finite position".into());
    }
    let solids: Vec<Solid> = p.obstacles.iter().filter_map(solid).collect();
    let bounds = scene_bounds(p, &solids).ok_or("nothing to plot")?;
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
            return Err("coordinates too large to plot".into());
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

// ---------------------------------------------------------------------------------------------
// Time series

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
) -> Result<(), String> {
    let (lo, hi) = range(lines.iter().flat_map(|s| s.0.iter().map(|p| p.1)), limits);
    if !(lo.is_finite() && hi.is_finite() && t_end.is_finite()) {
        return Err("values too large to plot".into());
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
pub fn positions_svg(p: &MissionPlot) -> Result<String, String> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err("nothing to plot: no vehicle has a finite position".into());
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
pub fn voltages_svg(p: &MissionPlot) -> Result<String, String> {
    check_ts(p)?;
    if !p
        .vehicles
        .iter()
        .any(|v| v.voltages.iter().flatten().any(|u| u.is_finite()))
    {
        return Err("nothing to plot: no vehicle has a finite voltage".into());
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::Scenario;

    /// Catmull-Rom through `wp` at parameter `s` in [0, 1].
    fn spline(wp: &[Vec3], s: f64) -> Vec3 {
        let n = wp.len() - 1;
        let u = (s.clamp(0.0, 1.0) * n as f64).min(n as f64 - 1e-12);
        let i = u.floor() as usize;
        let t = u - i as f64;
        let p0 = wp[i.saturating_sub(1)];
        let p1 = wp[i];
        let p2 = wp[(i + 1).min(n)];
        let p3 = wp[(i + 2).min(n)];
        [0, 1, 2].map(|c| {
            0.5 * (2.0 * p1[c]
                + (-p0[c] + p2[c]) * t
                + (2.0 * p0[c] - 5.0 * p1[c] + 4.0 * p2[c] - p3[c]) * t * t
                + (-p0[c] + 3.0 * p1[c] - 3.0 * p2[c] + p3[c]) * t * t * t)
        })
    }

    /// Three vehicles weaving past the reference mission's four tetrahedra, 4,200 samples each.
    fn synthetic() -> MissionPlot {
        let sc = Scenario::default();
        let obstacles: Vec<Polytope> = (0..sc.obstacles.len())
            .filter_map(|i| sc.obstacle_polytope(i, &sc.obstacles[i].position))
            .collect();
        let target = sc.mission.target;
        let ts = sc.lower.ts;
        let n = 4200;
        let leader_wp = vec![
            [0.0, 0.0, 0.0],
            [0.5, 0.0, 1.5],
            [5.0, -1.5, 2.0],
            [13.0, 2.0, 2.5],
            [18.0, 9.5, 3.0],
            [25.0, 13.5, 3.5],
            [31.5, 20.5, 4.5],
            [34.0, 31.0, 5.5],
            target,
        ];
        let mut vehicles = Vec::new();
        for (j, name) in ["leader", "follower 1", "follower 2"].iter().enumerate() {
            let (start, off, delay) = if j == 0 {
                ([0.0; 3], [0.0; 3], 0.0)
            } else {
                (
                    sc.mission.follower_starts[j - 1],
                    sc.mission.follower_offsets[j - 1],
                    sc.mission.takeoff_delays[j - 1],
                )
            };
            let side = [2.2 * j as f64, -2.2 * j as f64, -0.4 * j as f64];
            let mut wp = vec![start, [start[0], start[1], 1.5]];
            for q in &leader_wp[2..leader_wp.len() - 1] {
                wp.push([q[0] + side[0], q[1] + side[1], (q[2] + side[2]).max(0.5)]);
            }
            wp.push([target[0] - off[0], target[1] - off[1], target[2] - off[2]]);
            let mut pos = Vec::with_capacity(n);
            let mut refs = Vec::with_capacity(n);
            let mut volt = Vec::with_capacity(n);
            let mut x = start;
            let mut held = start;
            for k in 0..n {
                let t = k as f64 * ts;
                let s = ((t - delay) / 240.0).clamp(0.0, 1.0);
                let s = s * s * (3.0 - 2.0 * s);
                if k % 21 == 0 {
                    held = spline(&wp, s);
                }
                pos.push(x);
                refs.push(held);
                let mut u = [0.0; 4];
                for (m, um) in u.iter_mut().enumerate() {
                    *um = 5.6
                        + 0.8 * (held[2] - x[2])
                        + 0.4 * (0.3 * t + m as f64).sin()
                        + 0.15 * ((k % 21) as f64 / 21.0 - 0.5) * (m as f64 - 1.5);
                }
                volt.push(u);
                for c in 0..3 {
                    x[c] += 0.06 * (held[c] - x[c]);
                }
            }
            vehicles.push(VehicleSeries {
                name: name.to_string(),
                positions: pos,
                references: refs,
                voltages: volt,
            });
        }
        MissionPlot {
            title: "decentralized hybrid MPC".into(),
            ts,
            vehicles,
            obstacles,
            target,
            v_limits: (sc.lower.v_min, sc.lower.v_max),
        }
    }

    fn all(p: &MissionPlot) -> [Result<String, String>; 4] {
        [
            trajectories_3d_svg(p),
            top_view_svg(p),
            positions_svg(p),
            voltages_svg(p),
        ]
    }

    fn is_svg(s: &str) -> bool {
        s.starts_with("<svg") || s.starts_with("<?xml")
    }

    /// Checks that all four figures are SVG; with `HYSC_FIGURE_DIR` set, writes them there.
    fn all_svg(p: &MissionPlot, prefix: &str) {
        let names = ["3d", "top", "positions", "voltages"];
        for (r, name) in all(p).into_iter().zip(names) {
            let svg = r.unwrap();
            assert!(is_svg(&svg), "{prefix}_{name} is not SVG");
            assert!(
                svg.len() < 1_000_000,
                "{prefix}_{name} is {} bytes",
                svg.len()
            );
            if let Some(d) = std::env::var_os("HYSC_FIGURE_DIR") {
                let path = std::path::Path::new(&d).join(format!("{prefix}_{name}.svg"));
                std::fs::write(path, &svg).unwrap();
            }
        }
    }

    #[test]
    fn decimation_keeps_ends_extremes_and_the_bound() {
        let pts: Vec<(f64, f64)> = (0..4200)
            .map(|k| (k as f64, ((k * 7919) % 1000) as f64))
            .collect();
        let d = decimate_minmax(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS);
        assert_eq!(d[0], pts[0]);
        assert_eq!(d[d.len() - 1], pts[4199]);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!(d.iter().any(|p| p.1 == max));
        for n in [0, 1, 2, 3, 1500, 1501, 2999, 4200] {
            let v: Vec<usize> = (0..n).collect();
            let s = decimate_stride(&v, MAX_POINTS);
            assert!(s.len() <= MAX_POINTS);
            assert_eq!(s.last(), v.last());
            let q: Vec<(f64, f64)> = (0..n).map(|k| (k as f64, 0.0)).collect();
            assert!(decimate_minmax(&q, MAX_POINTS).len() <= MAX_POINTS);
        }
    }

    #[test]
    fn solids_have_the_faces_and_edges_of_their_polytope() {
        let t = Scenario::default().tetrahedron.polytope();
        let s = solid(&t).unwrap();
        assert_eq!((s.verts.len(), s.faces.len(), s.edges.len()), (4, 4, 6));
        let cube = Polytope {
            a: vec![
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
                [0.0, 0.0, 1.0], // repeated row
            ],
            b: vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        };
        let s = solid(&cube).unwrap();
        assert_eq!((s.verts.len(), s.faces.len(), s.edges.len()), (8, 6, 12));
        assert!(s.faces.iter().all(|f| f.idx.len() == 4));
        let half_space = Polytope {
            a: vec![[0.0, 0.0, 1.0]],
            b: vec![1.0],
        };
        assert!(solid(&half_space).is_none());
        let bad = Polytope {
            a: t.a.clone(),
            b: vec![0.0],
        };
        assert!(solid(&bad).is_none());
        let hull = convex_hull(&[(0.0, 0.0), (1.0, 0.0), (0.5, 0.2), (1.0, 1.0), (0.0, 1.0)]);
        assert_eq!(hull.len(), 4);
    }

    #[test]
    fn mission_figures_are_svg_with_their_content_and_small() {
        let p = synthetic();
        all_svg(&p, "mission");
        for svg in all(&p) {
            let svg = svg.unwrap();
            assert!(svg.contains("decentralized hybrid MPC"));
            assert!(svg.contains("<polyline"));
        }
        let svg3 = trajectories_3d_svg(&p).unwrap();
        // 4 tetrahedra x 4 faces, plus the three back panes
        assert!(svg3.matches("<polygon").count() >= 16 + 3);
        for l in [
            "x [m]",
            "y [m]",
            "z [m]",
            "leader",
            "follower 2",
            "target",
            "obstacle",
        ] {
            assert!(svg3.contains(l), "3-D view lacks {l}");
        }
        let top = top_view_svg(&p).unwrap();
        assert!(top.matches("<polygon").count() >= 4);
        for l in ["x [m]", "y [m]", "O4", "follower 1"] {
            assert!(top.contains(l), "top view lacks {l}");
        }
        let pos = positions_svg(&p).unwrap();
        for l in ["time t [s]", "x [m]", "z [m]", "reference", "leader"] {
            assert!(pos.contains(l), "positions lack {l}");
        }
        let volt = voltages_svg(&p).unwrap();
        for l in [
            "time t [s]",
            "motor voltage [V]",
            "V4",
            "voltage limits",
            "follower 2",
        ] {
            assert!(volt.contains(l), "voltages lack {l}");
        }
    }

    #[test]
    fn edge_cases_do_not_panic() {
        let full = synthetic();
        // no obstacles, one vehicle
        let mut p = full.clone();
        p.obstacles.clear();
        p.vehicles.truncate(1);
        all_svg(&p, "edge_one_vehicle");
        // NaN entries, a degenerate and an unbounded obstacle, a NaN target
        let mut p = full.clone();
        p.target = [f64::NAN; 3];
        p.obstacles.push(Polytope {
            a: vec![[0.0, 0.0, 1.0]],
            b: vec![1.0],
        });
        p.obstacles.push(Polytope {
            a: vec![[f64::NAN; 3]; 4],
            b: vec![0.0; 4],
        });
        for v in &mut p.vehicles {
            for k in (0..v.positions.len()).step_by(7) {
                v.positions[k][k % 3] = f64::NAN;
            }
            v.references.pop();
            v.voltages.pop();
            v.voltages[10] = [f64::NAN; 4];
        }
        p.v_limits = (f64::NAN, 11.1);
        all_svg(&p, "edge_nan");
        // a single sample, standing still
        let mut p = full.clone();
        for v in &mut p.vehicles {
            v.positions.truncate(1);
            v.references.clear();
            v.voltages.truncate(1);
        }
        all_svg(&p, "edge_one_sample");
        // huge coordinates: drawn or refused, not a panic
        let mut p = full.clone();
        p.vehicles[0].positions[5] = [1e300, -1e300, 1e300];
        p.vehicles[0].references[5] = [-1e308, 1e308, 0.0];
        p.vehicles[0].voltages[5] = [1e308, -1e308, 0.0, 0.0];
        let _ = all(&p);
        p.vehicles[1].positions[5] = [1e30, 1e30, 1e30];
        let _ = all(&p);
        // empty series, no vehicles, bad sample time: errors, not panics
        let mut p = full.clone();
        for v in &mut p.vehicles {
            *v = VehicleSeries::default();
        }
        assert!(all(&p).iter().all(|r| r.is_err()));
        p.vehicles.clear();
        assert!(all(&p).iter().all(|r| r.is_err()));
        let mut p = full;
        p.ts = 0.0;
        assert!(all(&p).iter().all(|r| r.is_err()));
        // one vehicle with positions and NaN-only voltages: voltages is an error, the rest draw
        p.ts = 0.1;
        p.vehicles.truncate(1);
        p.vehicles[0].voltages = vec![[f64::NAN; 4]; 3];
        let r = all(&p);
        assert!(r[3].is_err());
        assert!(r[..3].iter().all(|r| r.is_ok()));
    }
}
