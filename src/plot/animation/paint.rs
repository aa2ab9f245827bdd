//! Colours and the small drawing helpers the frames share (text, thick polylines).

use super::*;

pub(super) fn grey(v: u8) -> RGBColor {
    RGBColor(v, v, v)
}

pub(super) const ORANGE: RGBColor = RGBColor(213, 94, 0);

pub(super) const SINGULAR: RGBColor = RGBColor(220, 20, 60);

pub(super) const AXIS_COLOURS: [RGBColor; 3] = [
    RGBColor(198, 40, 40),
    RGBColor(46, 125, 50),
    RGBColor(21, 101, 192),
];

pub(super) fn text(area: &Area, s: &str, px: u32, at: Px) -> std::result::Result<(), String> {
    area.draw(&Text::new(s.to_string(), at, text_style(px)))
        .map_err(draw_err)
}

pub(super) fn text_pos(
    area: &Area,
    s: &str,
    px: u32,
    at: Px,
    pos: Pos,
) -> std::result::Result<(), String> {
    area.draw(&Text::new(
        s.to_string(),
        at,
        text_style(px).pos(pos).color(&BLACK),
    ))
    .map_err(draw_err)
}

/// A polyline. Thick ones are drawn segment by segment, skipping zero-length segments:
/// plotters' joins of a thick polyline spike at a repeated point or a 180° turn.
pub(super) fn path(
    area: &Area,
    pts: Vec<Px>,
    style: ShapeStyle,
) -> std::result::Result<(), String> {
    if style.stroke_width <= 1 {
        return area.draw(&PathElement::new(pts, style)).map_err(draw_err);
    }
    for seg in pts.windows(2) {
        if seg[0] != seg[1] {
            area.draw(&PathElement::new(vec![seg[0], seg[1]], style))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}
