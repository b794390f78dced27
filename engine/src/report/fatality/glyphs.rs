//! Text for the fatality map's pictures: a plotters text style that an SVG backend writes as
//! `<text>` (the viewer's DejaVu Sans or sans-serif draws it) and that a bitmap backend draws
//! with the glyphs of the DejaVu Sans shipped in `engine/assets/fonts` (its licence beside it),
//! rasterised by ab_glyph. Both measure text with that font, so the two pictures lay out alike,
//! and no system font library is needed. Anchoring follows plotters' SVG backend: a baseline
//! 0.76 em below the top of a line and 0.24 em above its bottom.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::style::{FontFamily, FontTransform, text_anchor::Pos};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle};

static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The family an SVG names; a viewer without DejaVu Sans uses its sans-serif.
pub const FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the shipped font parses"))
}

/// ab_glyph scales by the height from descent to ascent; this is the scale of an em of `px`.
fn scale(px: f64) -> PxScale {
    let f = font();
    let em = f.units_per_em().unwrap_or(2048.0);
    PxScale::from((px as f32) * f.height_unscaled() / em)
}

/// The width in pixels of `text` set at `px` pixels an em.
pub fn width(text: &str, px: f64) -> f64 {
    let f = font().as_scaled(scale(px));
    let mut last = None;
    let mut x = 0.0f32;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(prev) = last {
            x += f.kern(prev, id);
        }
        x += f.h_advance(id);
        last = Some(id);
    }
    f64::from(x)
}

/// A line of text: its size (pixels an em), colour, anchor and whether it reads upwards.
#[derive(Clone, Copy)]
pub struct Label {
    pub px: f64,
    pub color: BackendColor,
    pub anchor: Pos,
    pub upwards: bool,
}

#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("the font has no outline for a glyph")]
pub struct NoGlyph;

impl BackendTextStyle for Label {
    type FontError = NoGlyph;

    fn color(&self) -> BackendColor {
        self.color
    }

    /// plotters' SVG backend writes `font-size` as the size over 1.24.
    fn size(&self) -> f64 {
        self.px * 1.24
    }

    fn transform(&self) -> FontTransform {
        if self.upwards {
            FontTransform::Rotate270
        } else {
            FontTransform::None
        }
    }

    fn anchor(&self) -> Pos {
        self.anchor
    }

    fn family(&self) -> FontFamily<'_> {
        FontFamily::Name(FAMILY)
    }

    fn layout_box(&self, text: &str) -> Result<((i32, i32), (i32, i32)), NoGlyph> {
        let w = width(text, self.px).round() as i32;
        Ok((
            (0, -(0.76 * self.px).round() as i32),
            (w, (0.24 * self.px).round() as i32),
        ))
    }

    /// Each glyph's coverage as the colour's opacity, the baseline at `pos`.
    fn draw<E, DrawFunc: FnMut(i32, i32, BackendColor) -> Result<(), E>>(
        &self,
        text: &str,
        pos: BackendCoord,
        mut draw: DrawFunc,
    ) -> Result<Result<(), E>, NoGlyph> {
        let f = font();
        let scaled = f.as_scaled(scale(self.px));
        let mut x = pos.0 as f32;
        let mut last = None;
        let mut result = Ok(());
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(prev) = last {
                x += scaled.kern(prev, id);
            }
            let glyph = id.with_scale_and_position(scale(self.px), point(x, pos.1 as f32));
            x += scaled.h_advance(id);
            last = Some(id);
            let Some(outlined) = f.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outlined.px_bounds();
            outlined.draw(|gx, gy, coverage| {
                if result.is_ok() && coverage > 0.0 {
                    let color = BackendColor {
                        alpha: self.color.alpha * f64::from(coverage.min(1.0)),
                        rgb: self.color.rgb,
                    };
                    result = draw(
                        bounds.min.x as i32 + gx as i32,
                        bounds.min.y as i32 + gy as i32,
                        color,
                    );
                }
            });
        }
        Ok(result)
    }
}
