//! Colours, fonts and the drawing helpers every figure shares: markers, the SVG canvas.

use crate::report::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const VEHICLE_COLORS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// Motor colours, as in the step-response figure.
pub(super) const MOTOR_COLORS: [RGBColor; 4] = [
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
];

pub(super) const OBSTACLE_FILL: RGBColor = RGBColor(0x8a, 0x93, 0xa0);
pub(crate) const OBSTACLE_EDGE: RGBColor = RGBColor(0x2b, 0x2f, 0x36);
pub(crate) const DARK: RGBColor = RGBColor(0x33, 0x33, 0x33);
pub(super) const PANE: RGBColor = RGBColor(0xf4, 0xf5, 0xf7);
pub(super) const GRID: RGBColor = RGBColor(0xd8, 0xdb, 0xe0);
pub(crate) const FONT: &str = "sans-serif";

pub(super) fn vehicle_color(i: usize) -> RGBColor {
    VEHICLE_COLORS[i % VEHICLE_COLORS.len()]
}

pub(crate) fn e2s<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::draw(e)
}

/// Rough width (px) of `text` in DejaVu Sans (the usual `sans-serif`) at `size` px.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

pub(crate) fn label_style(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK).pos(Pos::new(h, v))
}

/// A legend sample or a marker.
#[derive(Clone, Copy)]
pub(super) enum Mark {
    Line(RGBColor, bool),
    Start(RGBColor),
    End(RGBColor),
    Target,
    Swatch(RGBColor),
}

pub(super) fn draw_mark<CT: CoordTranslate>(
    area: &DrawingArea<SVGBackend<'_>, CT>,
    at: CT::From,
    mark: Mark,
) -> Result<(), PlotError> {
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

pub(crate) fn render(
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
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
