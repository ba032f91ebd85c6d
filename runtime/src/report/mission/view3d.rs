//! The perspective 3-D figure: the flown paths, their shadows and the obstacles in a box seen
//! from above the start side, drawn with the painter's algorithm.

use super::decimate::{first_finite, last_finite, path};
use super::geometry::{dot, finite3, scene_bounds, solid, unit, Solid};
use super::legend::{legend_column, path_legend};
use super::style::{
    draw_mark, e2s, label_style, render, text_width, vehicle_color, Mark, GRID, OBSTACLE_EDGE,
    OBSTACLE_FILL, PANE,
};
use super::ticks::{fmt_tick, nice_step, ticks};
use super::{check_ts, has_positions, MissionPlot};
use crate::report::PlotError;
use crate::scenario::Vec3;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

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

/// The scene box with round tick limits: per axis the lowest and highest tick and the tick
/// step (x and y share one step).
#[derive(Clone, Copy)]
struct SceneBox {
    lo: Vec3,
    hi: Vec3,
    step: Vec3,
}

impl SceneBox {
    /// The box around the per-axis `(lo, hi)` bounds of the scene.
    fn new(bounds: &[(f64, f64); 3]) -> Result<SceneBox, PlotError> {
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
            return Err(PlotError::CoordinatesTooLarge);
        }
        Ok(SceneBox { lo, hi, step })
    }

    fn spans(&self) -> Vec3 {
        [0, 1, 2].map(|c| self.hi[c] - self.lo[c])
    }

    /// The ticks of the x, y and z axes.
    fn ticks(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let SceneBox { lo, hi, step } = *self;
        (
            ticks(lo[0], hi[0], step[0]),
            ticks(lo[1], hi[1], step[1]),
            ticks(lo[2], hi[2], step[2]),
        )
    }

    /// The x and y of the planes away from (`xb`, `yb`) and towards (`xf`, `yf`) the camera
    /// looking along `cam`: `(xb, xf, yb, yf)`.
    fn sides(&self, cam: &Vec3) -> (f64, f64, f64, f64) {
        let SceneBox { lo, hi, .. } = *self;
        let xb = if cam[0] > 0.0 { lo[0] } else { hi[0] };
        let xf = if cam[0] > 0.0 { hi[0] } else { lo[0] };
        let yb = if cam[1] > 0.0 { lo[1] } else { hi[1] };
        let yf = if cam[1] > 0.0 { hi[1] } else { lo[1] };
        (xb, xf, yb, yf)
    }

    /// The back panes seen from `cam`: the floor and the two walls away from the camera.
    fn back_panes(&self, cam: &Vec3) -> [[Vec3; 4]; 3] {
        let SceneBox { lo, hi, .. } = *self;
        let (xb, _, yb, _) = self.sides(cam);
        let (z0, z1) = (lo[2], hi[2]);
        [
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
        ]
    }
}

/// The camera on the box (scale and offsets not yet fitted to the canvas) and the z stretch.
fn camera(p: &MissionPlot, bx: &SceneBox) -> (View, f64) {
    let SceneBox { lo, hi, .. } = *bx;
    let spans = bx.spans();
    let hmax = spans[0].max(spans[1]);
    let sz = (0.25 * hmax / spans[2]).clamp(1.0, 1.5);
    let half = hmax.max(spans[2] * sz) / 2.0;
    let az = azimuth(p).to_radians();
    let el = ELEVATION.to_radians();
    let cam = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
    let view = View {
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
    (view, sz)
}

/// The projected extent `(x0, x1, y0, y1)` of the box's corners, before fitting.
fn extent(view: &View, bx: &SceneBox) -> (f64, f64, f64, f64) {
    let SceneBox { lo, hi, .. } = *bx;
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        })
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in &corners {
        let (x, y, _) = view.eye(c);
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    (x0, x1, y0, y1)
}

/// The flown paths in a perspective 3-D view: each vehicle's path with its start (hollow circle)
/// and end (filled circle) and its shadow on the floor, the target, and the obstacles with
/// translucent shaded faces and dark edges (hidden edges dashed), in a box with x, y, z ticks in metres.
/// x and y share one scale; z is stretched (at most 1.5 times, noted under the legend) only when
/// the scene is very flat.
pub fn trajectories_3d_svg(p: &MissionPlot) -> Result<String, PlotError> {
    check_ts(p)?;
    if !has_positions(p) {
        return Err(PlotError::NoFinitePosition);
    }
    let solids: Vec<Solid> = p.obstacles.iter().filter_map(solid).collect();
    let bounds = scene_bounds(p, &solids).ok_or(PlotError::NothingToPlot)?;
    let bx = SceneBox::new(&bounds)?;
    let (mut view, sz) = camera(p, &bx);

    // fit the box into the area, leaving room for tick and axis labels; the canvas height
    // follows the box's projected aspect
    let (x0, x1, y0, y1) = extent(&view, &bx);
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

        draw_box(&area, &view, &bx)?;
        draw_axes(&area, &view, &bx)?;

        // path shadows on the floor
        let z0 = bx.lo[2];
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

        draw_items(&area, &scene_items(&view, &solids, &paths))?;
        draw_markers(&area, &view, p, z0)?;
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

/// The back panes filled, their grid lines at the ticks, and their frames.
fn draw_box(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    view: &View,
    bx: &SceneBox,
) -> Result<(), PlotError> {
    let SceneBox { lo, hi, .. } = *bx;
    let (xb, _, yb, _) = bx.sides(&view.cam);
    let (z0, z1) = (lo[2], hi[2]);
    let panes = bx.back_panes(&view.cam);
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
    let (tx, ty, tz) = bx.ticks();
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
    Ok(())
}

/// Ticks and axis labels on three outer edges of the box.
fn draw_axes(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    view: &View,
    bx: &SceneBox,
) -> Result<(), PlotError> {
    let SceneBox { lo, hi, step } = *bx;
    let (xb, xf, _, yf) = bx.sides(&view.cam);
    let (z0, z1) = (lo[2], hi[2]);
    let (tx, ty, tz) = bx.ticks();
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
        let d = reach.max(20.0) + 8.0 + nx.abs() * text_width(name, 17.0) / 2.0 + ny.abs() * 10.0;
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
    Ok(())
}

/// The obstacles' faces and edges and the paths in pieces, each with its depth and its rank at
/// equal depth (faces, then edges, then paths), farthest first.
fn scene_items(view: &View, solids: &[Solid], paths: &[Vec<Vec3>]) -> Vec<(f64, u8, Item)> {
    let light = unit(&[-0.35, -0.55, 0.75]);
    let mut items: Vec<(f64, u8, Item)> = Vec::new();
    for s in solids {
        let front: Vec<bool> = s
            .faces
            .iter()
            .map(|f| view.facing(&f.normal, &s.verts[f.idx[0]]))
            .collect();
        let mut face_depth = Vec::with_capacity(s.faces.len());
        for (f, is_front) in s.faces.iter().zip(&front) {
            let d =
                f.idx.iter().map(|&i| view.depth(&s.verts[i])).sum::<f64>() / f.idx.len() as f64;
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
    items
}

/// The painter's algorithm: `items` in order.
fn draw_items(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    items: &[(f64, u8, Item)],
) -> Result<(), PlotError> {
    for (_, _, it) in items {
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
    Ok(())
}

/// The markers on top: the target with its drop line to the floor `z0`, and every vehicle's
/// start and end.
fn draw_markers(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    view: &View,
    p: &MissionPlot,
    z0: f64,
) -> Result<(), PlotError> {
    if finite3(&p.target) {
        let t = p.target;
        area.draw(&DashedPathElement::new(
            vec![view.px(&t), view.px(&[t[0], t[1], z0])],
            4,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(e2s)?;
        draw_mark(area, view.px(&t), Mark::Target)?;
    }
    for (i, v) in p.vehicles.iter().enumerate() {
        if let Some(s) = first_finite(&v.positions) {
            draw_mark(area, view.px(&s), Mark::Start(vehicle_color(i)))?;
        }
        if let Some(e) = last_finite(&v.positions) {
            draw_mark(area, view.px(&e), Mark::End(vehicle_color(i)))?;
        }
    }
    Ok(())
}
