//! The fatality map drawn, as SVG or PNG by one routine over plotters' backends: each 2-D cell
//! a rectangle at its true bounds (non-uniform partitions drawn as they are) in the viridis
//! scale from 0 to 1 (plotters' colour map: dark violet at 0, yellow at 1, ordered in
//! lightness), with a colour bar; cells with no live state light grey; the Top Event's cells
//! hatched and outlined; the staircase contour at the level as a red line on a white halo; the
//! axes labelled with the variables' names and units; a title naming the configuration, the Top
//! Event and the horizon, and a line saying what each cell shows.

use std::path::Path;

use plotters::backend::{BitMapBackend, SVGBackend};
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
use plotters::style::{Color, RGBColor, ShapeStyle};
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{BackendColor, DrawingBackend, DrawingErrorKind};

use super::glyphs::{Label, width};
use super::{Contour, DEFAULT_LEVEL, FatalityError, FatalityMap, SaveError};
use crate::format::fmt_number;

/// A picture's file type, by the file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PictureFormat {
    Svg,
    Png,
}

impl PictureFormat {
    /// `.svg` or `.png` (any case); anything else is refused, naming both.
    pub fn from_path(path: &Path) -> Result<Self, FatalityError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(PictureFormat::Svg),
            Some("png") => Ok(PictureFormat::Png),
            _ => Err(FatalityError::UnknownPicture {
                path: path.display().to_string(),
            }),
        }
    }
}

/// How a picture is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureOptions {
    /// Pixels (an SVG's user units); 320 to 8000.
    pub width: u32,
    pub height: u32,
    /// The contour's level, in `(0, 1)`.
    pub level: f64,
    /// The part of the x axis to show (the whole axis when `None`).
    pub x_range: Option<(f64, f64)>,
    /// The part of the y axis to show (ignored for a strip).
    pub y_range: Option<(f64, f64)>,
}

impl Default for PictureOptions {
    fn default() -> Self {
        PictureOptions {
            width: 960,
            height: 640,
            level: DEFAULT_LEVEL,
            x_range: None,
            y_range: None,
        }
    }
}

const GREY: RGBColor = RGBColor(221, 221, 221);
const INK: RGBColor = RGBColor(30, 30, 30);
const RED: RGBColor = RGBColor(215, 25, 28);
const WHITE: RGBColor = RGBColor(255, 255, 255);

/// The colour of a value in `[0, 1]`.
pub fn colour_of(value: f64) -> RGBColor {
    ViridisRGB.get_color(value.clamp(0.0, 1.0) as f32)
}

/// The map as an SVG document.
pub fn render_svg(map: &FatalityMap, options: &PictureOptions) -> Result<String, FatalityError> {
    let (contour, view) = prepare(map, options)?;
    let mut text = String::new();
    {
        let mut backend = SVGBackend::with_string(&mut text, (options.width, options.height));
        draw(&mut backend, map, &contour, &view).map_err(drawing)?;
        backend.present().map_err(drawing)?;
    }
    Ok(text)
}

/// The map as a PNG file's bytes (8-bit RGB).
pub fn render_png(map: &FatalityMap, options: &PictureOptions) -> Result<Vec<u8>, FatalityError> {
    let (contour, view) = prepare(map, options)?;
    let (w, h) = (options.width, options.height);
    let mut pixels = vec![255u8; w as usize * h as usize * 3];
    {
        let mut backend = BitMapBackend::with_buffer(&mut pixels, (w, h));
        draw(&mut backend, map, &contour, &view).map_err(drawing)?;
        backend.present().map_err(drawing)?;
    }
    let mut out = Vec::new();
    let encoded = (|| {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&pixels)?;
        writer.finish()
    })();
    encoded.map_err(|e| FatalityError::Drawing(e.to_string()))?;
    Ok(out)
}

/// Writes the picture `path`'s extension names, atomically (`fsutil::write_atomic`): drawn
/// whole first, so a refusal or a failure leaves nothing behind.
pub fn write_picture(
    map: &FatalityMap,
    path: &Path,
    options: &PictureOptions,
) -> Result<(), SaveError> {
    let bytes = match PictureFormat::from_path(path)? {
        PictureFormat::Svg => render_svg(map, options)?.into_bytes(),
        PictureFormat::Png => render_png(map, options)?,
    };
    crate::fsutil::write_atomic(path, &bytes).map_err(|source| SaveError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn drawing<E: std::error::Error + Send + Sync>(e: DrawingErrorKind<E>) -> FatalityError {
    FatalityError::Drawing(e.to_string())
}

/// What is shown: the contour and the ranges of the two axes.
struct View {
    contour_level: f64,
    x: (f64, f64),
    y: (f64, f64),
    size: (u32, u32),
}

fn prepare(map: &FatalityMap, options: &PictureOptions) -> Result<(Contour, View), FatalityError> {
    let (w, h) = (options.width, options.height);
    if !(320..=8000).contains(&w) || !(320..=8000).contains(&h) {
        return Err(FatalityError::BadSize(w, h));
    }
    let contour = map.contour(options.level)?;
    let range = |asked: Option<(f64, f64)>, edges: &[f64], name: &str| match asked {
        None => Ok((edges[0], edges[edges.len() - 1])),
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
        Some((lo, hi)) => Err(FatalityError::BadRange {
            axis: name.to_string(),
            lo,
            hi,
        }),
    };
    let x = range(options.x_range, &map.x.edges, &map.x.name)?;
    let y = match &map.y {
        Some(a) => range(options.y_range, &a.edges, &a.name)?,
        None => (0.0, 1.0),
    };
    Ok((
        contour,
        View {
            contour_level: options.level,
            x,
            y,
            size: (w, h),
        },
    ))
}

/// The plot's rectangle in pixels and the values at its sides.
struct Frame {
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left)
    }

    fn py(&self, y: f64) -> f64 {
        self.bottom - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top)
    }

    /// A pixel column, within the plot.
    fn col(&self, x: f64) -> i32 {
        self.px(x).clamp(self.left, self.right).round() as i32
    }

    fn row(&self, y: f64) -> i32 {
        self.py(y).clamp(self.top, self.bottom).round() as i32
    }
}

fn solid(c: RGBColor, width: f64) -> ShapeStyle {
    ShapeStyle {
        color: c.to_rgba(),
        filled: false,
        stroke_width: width.round().max(1.0) as u32,
    }
}

fn fill(c: RGBColor) -> ShapeStyle {
    ShapeStyle {
        color: c.to_rgba(),
        filled: true,
        stroke_width: 1,
    }
}

fn label(px: f64, h: HPos, v: VPos) -> Label {
    Label {
        px,
        color: BackendColor {
            alpha: 1.0,
            rgb: (INK.0, INK.1, INK.2),
        },
        anchor: Pos::new(h, v),
        upwards: false,
    }
}

/// Round numbers from `lo` to `hi`, about `target` of them: steps of 1, 2 or 5 × 10^k.
fn ticks(lo: f64, hi: f64, target: usize) -> Vec<(f64, String)> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 {
        return Vec::new();
    }
    let raw = span / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * magnitude);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // `+ 0.0` turns a negative zero into zero, which prints without a sign.
            (v, format!("{:.decimals$}", v + 0.0))
        })
        .collect()
}

/// Words wrapped into lines no wider than `max` pixels.
fn wrap(text: &str, px: f64, max: f64) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && width(&candidate, px) > max {
            lines.push(std::mem::take(&mut line));
            line = word.to_string();
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

fn subscript(n: usize) -> String {
    n.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

type Drawn<B> = Result<(), DrawingErrorKind<<B as DrawingBackend>::ErrorType>>;

fn draw<B: DrawingBackend>(
    b: &mut B,
    map: &FatalityMap,
    contour: &Contour,
    view: &View,
) -> Drawn<B> {
    let (w, h) = (f64::from(view.size.0), f64::from(view.size.1));
    let s = (w / 960.0).min(h / 640.0).clamp(0.5, 4.0);
    let (title_px, sub_px, tick_px, axis_px, legend_px) =
        (17.0 * s, 12.5 * s, 12.0 * s, 14.0 * s, 12.0 * s);
    b.draw_rect(
        (0, 0),
        (view.size.0 as i32, view.size.1 as i32),
        &fill(WHITE),
        true,
    )?;

    // The words, first: the title and the line that says what a cell shows.
    let (nx, ny) = map.size();
    let most = map.cells.iter().map(|c| c.states).max().unwrap_or(0);
    let cells = match &map.y {
        Some(_) => format!("{nx} × {ny} cells"),
        None => format!("{nx} cells"),
    };
    let holds = if most <= 1 {
        "Each cell holds at most one chain state of this configuration, so nothing is collapsed."
            .to_string()
    } else {
        let what = if map.collapsed.is_empty() {
            String::new()
        } else {
            format!(", over {}", map.collapsed.join(", "))
        };
        format!(
            "Each cell shows the maximum of R over the up to {most} chain states it holds{what}."
        )
    };
    let title = format!(
        "{}: P({} within {}, no further component change)",
        map.config_name,
        map.event_name,
        map.horizon_text()
    );
    let what = format!(
        "Fatality map R{} over {cells}. {holds} Contour R = {} along cell edges (exact for the cells, not interpolated).",
        subscript(map.steps),
        fmt_number(view.contour_level),
    );
    let text_width = w - 40.0 * s;
    let title_lines = wrap(&title, title_px, text_width);
    let what_lines = wrap(&what, sub_px, text_width);
    let mut y = 12.0 * s;
    for line in &title_lines {
        b.draw_text(
            line,
            &label(title_px, HPos::Left, VPos::Top),
            ((20.0 * s) as i32, y as i32),
        )?;
        y += title_px * 1.3;
    }
    y += 2.0 * s;
    for line in &what_lines {
        b.draw_text(
            line,
            &label(sub_px, HPos::Left, VPos::Top),
            ((20.0 * s) as i32, y as i32),
        )?;
        y += sub_px * 1.3;
    }
    let header = y + 12.0 * s;

    // The frame: room for the y ticks and label on the left, the colour bar on the right, the
    // x ticks, label and the legend below.
    let y_ticks_probe = match &map.y {
        Some(_) => ticks(view.y.0, view.y.1, 8),
        None => Vec::new(),
    };
    let y_tick_width = y_ticks_probe
        .iter()
        .map(|(_, t)| width(t, tick_px))
        .fold(0.0, f64::max);
    let left = 16.0 * s + axis_px * 1.2 + 8.0 * s + y_tick_width + 8.0 * s;
    let bar_gap = 22.0 * s;
    let bar_width = 18.0 * s;
    let right_room = bar_gap + bar_width + 8.0 * s + width("0.75", tick_px) + 16.0 * s;
    let below =
        8.0 * s + tick_px * 1.2 + 10.0 * s + axis_px * 1.3 + 12.0 * s + legend_px * 1.6 + 10.0 * s;
    let mut top = header;
    let mut bottom = h - below;
    if map.y.is_none() {
        // A strip: a band, with the axis and legend under it, in the middle of the room.
        let band = (bottom - top).min(110.0 * s);
        top += ((bottom - top) - band) / 2.0;
        bottom = top + band;
    }
    let frame = Frame {
        left,
        right: w - right_room,
        top,
        bottom,
        x: view.x,
        y: view.y,
    };

    // The cells, row by row, runs of one colour drawn as one rectangle.
    let ye = map.y_edges();
    let xs: Vec<i32> = map.x.edges.iter().map(|&e| frame.col(e)).collect();
    let ys: Vec<i32> = ye.iter().map(|&e| frame.row(e)).collect();
    let colour = |i: usize, j: usize| map.cell(i, j).value.map_or(GREY, colour_of);
    for j in 0..ny {
        let (y0, y1) = (ys[j + 1], ys[j]);
        if y1 <= y0 {
            continue;
        }
        let mut i = 0;
        while i < nx {
            let c = colour(i, j);
            let mut k = i;
            while k + 1 < nx && colour(k + 1, j) == c {
                k += 1;
            }
            if xs[k + 1] > xs[i] {
                b.draw_rect((xs[i], y0), (xs[k + 1], y1), &fill(c), true)?;
            }
            i = k + 1;
        }
    }

    // The Top Event's cells: hatched (lines at 45°, one pattern across the plot) and outlined.
    let spacing = (7.0 * s).round().max(3.0) as i32;
    let hatch = ShapeStyle {
        color: INK.mix(0.55),
        filled: false,
        stroke_width: 1,
    };
    let mut any_event = false;
    for j in 0..ny {
        let (y0, y1) = (ys[j + 1], ys[j]);
        let mut i = 0;
        while i < nx {
            if !map.cell(i, j).event.is_inside() {
                i += 1;
                continue;
            }
            let mut k = i;
            while k + 1 < nx && map.cell(k + 1, j).event.is_inside() {
                k += 1;
            }
            let (x0, x1) = (xs[i], xs[k + 1]);
            if x1 > x0 && y1 > y0 {
                any_event = true;
                let first = (x0 + y0).div_euclid(spacing) * spacing;
                let mut c = first;
                while c <= x1 + y1 {
                    let xa = x0.max(c - y1);
                    let xb = x1.min(c - y0);
                    if xa < xb {
                        b.draw_line((xa, c - xa), (xb, c - xb), &hatch)?;
                    }
                    c += spacing;
                }
            }
            i = k + 1;
        }
    }
    let outline = solid(INK, 1.2 * s);
    for seg in map.edges_between(|i, j| Some(map.cell(i, j).event.is_inside())) {
        for piece in clip(&frame, &[seg.from, seg.to]) {
            b.draw_path(piece, &outline)?;
        }
    }

    // The contour, on a white halo so that it reads on every colour.
    let pieces: Vec<Vec<(i32, i32)>> = contour
        .polylines
        .iter()
        .flat_map(|line| {
            let points: Vec<[f64; 2]> =
                line.iter().map(|&[i, j]| [map.x.edges[i], ye[j]]).collect();
            clip(&frame, &points)
        })
        .collect();
    for piece in &pieces {
        b.draw_path(piece.iter().copied(), &solid(WHITE, 4.5 * s))?;
    }
    for piece in &pieces {
        b.draw_path(piece.iter().copied(), &solid(RED, 2.5 * s))?;
    }

    // The frame, the ticks and the axes' names.
    let (l, r, t, bt) = (
        frame.left.round() as i32,
        frame.right.round() as i32,
        frame.top.round() as i32,
        frame.bottom.round() as i32,
    );
    b.draw_rect((l, t), (r, bt), &solid(INK, 1.0), false)?;
    let tick_len = (5.0 * s).round() as i32;
    let x_target = ((frame.right - frame.left) / (80.0 * s)).clamp(2.0, 12.0) as usize;
    for (v, text) in ticks(view.x.0, view.x.1, x_target) {
        let x = frame.px(v).round() as i32;
        b.draw_line((x, bt), (x, bt + tick_len), &solid(INK, 1.0))?;
        b.draw_text(
            &text,
            &label(tick_px, HPos::Center, VPos::Top),
            (x, bt + tick_len + (3.0 * s) as i32),
        )?;
    }
    let x_label_y = frame.bottom + 8.0 * s + tick_px * 1.2 + 8.0 * s;
    b.draw_text(
        &map.x.title(),
        &label(axis_px, HPos::Center, VPos::Top),
        (((frame.left + frame.right) / 2.0) as i32, x_label_y as i32),
    )?;
    if let Some(axis) = &map.y {
        let y_target = ((frame.bottom - frame.top) / (45.0 * s)).clamp(2.0, 10.0) as usize;
        for (v, text) in ticks(view.y.0, view.y.1, y_target) {
            let y = frame.py(v).round() as i32;
            b.draw_line((l - tick_len, y), (l, y), &solid(INK, 1.0))?;
            b.draw_text(
                &text,
                &label(tick_px, HPos::Right, VPos::Center),
                (l - tick_len - (3.0 * s) as i32, y),
            )?;
        }
        let mut upwards = label(axis_px, HPos::Center, VPos::Top);
        upwards.upwards = true;
        b.draw_text(
            &axis.title(),
            &upwards,
            ((14.0 * s) as i32, ((frame.top + frame.bottom) / 2.0) as i32),
        )?;
    }

    // The colour bar, from 0 at the bottom to 1 at the top, with the level marked.
    let bar_left = (frame.right + bar_gap).round() as i32;
    let bar_right = (frame.right + bar_gap + bar_width).round() as i32;
    let bar = |v: f64| (frame.bottom - v * (frame.bottom - frame.top)).round() as i32;
    let bands = 128;
    for k in 0..bands {
        let (v0, v1) = (k as f64 / bands as f64, (k + 1) as f64 / bands as f64);
        let c = colour_of((v0 + v1) / 2.0);
        b.draw_rect((bar_left, bar(v1)), (bar_right, bar(v0)), &fill(c), true)?;
    }
    b.draw_rect(
        (bar_left, bar(1.0)),
        (bar_right, bar(0.0)),
        &solid(INK, 1.0),
        false,
    )?;
    for k in 0..=4 {
        let v = k as f64 / 4.0;
        let y = bar(v);
        b.draw_line((bar_right, y), (bar_right + tick_len, y), &solid(INK, 1.0))?;
        b.draw_text(
            &fmt_number(v),
            &label(tick_px, HPos::Left, VPos::Center),
            (bar_right + tick_len + (3.0 * s) as i32, y),
        )?;
    }
    let level_y = bar(view.contour_level);
    b.draw_line(
        (bar_left - tick_len, level_y),
        (bar_right, level_y),
        &solid(WHITE, 4.5 * s),
    )?;
    b.draw_line(
        (bar_left - tick_len, level_y),
        (bar_right, level_y),
        &solid(RED, 2.5 * s),
    )?;
    b.draw_text(
        "R",
        &label(axis_px, HPos::Center, VPos::Bottom),
        ((bar_left + bar_right) / 2, bar(1.0) - (6.0 * s) as i32),
    )?;

    // The legend, under the x axis's name: only what the picture shows.
    let no_state = map
        .cells
        .iter()
        .any(|c| c.value.is_none() && !c.event.is_inside());
    let mut items: Vec<(&str, String)> = Vec::new();
    if no_state {
        items.push(("grey", "no live state".to_string()));
    }
    if any_event {
        items.push(("event", format!("in the Top Event ({})", map.event_name)));
    }
    if !pieces.is_empty() {
        items.push(("contour", format!("R = {}", fmt_number(view.contour_level))));
    }
    let swatch = 16.0 * s;
    let gap = 22.0 * s;
    let total: f64 = items
        .iter()
        .map(|(_, t)| swatch + 6.0 * s + width(t, legend_px))
        .sum::<f64>()
        + gap * items.len().saturating_sub(1) as f64;
    let mut x = (frame.left + frame.right) / 2.0 - total / 2.0;
    let legend_y = x_label_y + axis_px * 1.3 + 12.0 * s;
    for (kind, text) in &items {
        let (x0, y0) = (x.round() as i32, legend_y.round() as i32);
        let (x1, y1) = (
            (x + swatch).round() as i32,
            (legend_y + swatch * 0.75).round() as i32,
        );
        match *kind {
            "grey" => b.draw_rect((x0, y0), (x1, y1), &fill(GREY), true)?,
            "event" => {
                b.draw_rect((x0, y0), (x1, y1), &fill(GREY), true)?;
                let mut c = (x0 + y0).div_euclid(spacing) * spacing + spacing;
                while c <= x1 + y1 {
                    let xa = x0.max(c - y1);
                    let xb = x1.min(c - y0);
                    if xa < xb {
                        b.draw_line((xa, c - xa), (xb, c - xb), &hatch)?;
                    }
                    c += spacing;
                }
            }
            _ => {
                let ym = (y0 + y1) / 2;
                b.draw_line((x0, ym), (x1, ym), &solid(WHITE, 4.5 * s))?;
                b.draw_line((x0, ym), (x1, ym), &solid(RED, 2.5 * s))?;
            }
        }
        if *kind != "contour" {
            b.draw_rect((x0, y0), (x1, y1), &solid(INK, 1.0), false)?;
        }
        b.draw_text(
            text,
            &label(legend_px, HPos::Left, VPos::Center),
            ((x + swatch + 6.0 * s) as i32, (y0 + y1) / 2),
        )?;
        x += swatch + 6.0 * s + width(text, legend_px) + gap;
    }
    Ok(())
}

/// A polyline of axis-parallel segments (in the variables' units) within the shown ranges, in
/// pixels: a segment that leaves the ranges is cut at their edge and ends its piece.
fn clip(frame: &Frame, points: &[[f64; 2]]) -> Vec<Vec<(i32, i32)>> {
    let (xl, xh) = (frame.x.0.min(frame.x.1), frame.x.0.max(frame.x.1));
    let (yl, yh) = (frame.y.0.min(frame.y.1), frame.y.0.max(frame.y.1));
    let mut pieces = Vec::new();
    let mut piece: Vec<(i32, i32)> = Vec::new();
    let pixel = |p: [f64; 2]| (frame.px(p[0]).round() as i32, frame.py(p[1]).round() as i32);
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let cut = |p: [f64; 2]| [p[0].clamp(xl, xh), p[1].clamp(yl, yh)];
        let inside = if a[0] == b[0] {
            a[0] >= xl && a[0] <= xh && a[1].max(b[1]) >= yl && a[1].min(b[1]) <= yh
        } else {
            a[1] >= yl && a[1] <= yh && a[0].max(b[0]) >= xl && a[0].min(b[0]) <= xh
        };
        if !inside {
            if piece.len() > 1 {
                pieces.push(std::mem::take(&mut piece));
            }
            piece.clear();
            continue;
        }
        let (ca, cb) = (pixel(cut(a)), pixel(cut(b)));
        if piece.last() != Some(&ca) {
            if piece.len() > 1 {
                pieces.push(std::mem::take(&mut piece));
            }
            piece = vec![ca];
        }
        piece.push(cb);
        if cut(b) != b {
            pieces.push(std::mem::take(&mut piece));
        }
    }
    if piece.len() > 1 {
        pieces.push(piece);
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fatality_ticks_are_round_numbers_within_the_range() {
        let t: Vec<String> = ticks(0.0, 600.0, 8).into_iter().map(|(_, s)| s).collect();
        assert_eq!(t, ["0", "100", "200", "300", "400", "500", "600"]);
        let t: Vec<String> = ticks(0.0, 1.0, 5).into_iter().map(|(_, s)| s).collect();
        assert_eq!(t, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t: Vec<String> = ticks(-3.0, 3.0, 6).into_iter().map(|(_, s)| s).collect();
        assert_eq!(t, ["-3", "-2", "-1", "0", "1", "2", "3"]);
    }

    #[test]
    fn fatality_the_picture_type_is_the_extension() {
        assert_eq!(
            PictureFormat::from_path(Path::new("a.SVG")).unwrap(),
            PictureFormat::Svg
        );
        assert_eq!(
            PictureFormat::from_path(Path::new("a.png")).unwrap(),
            PictureFormat::Png
        );
        let e = PictureFormat::from_path(Path::new("a.jpg"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(".svg") && e.contains(".png") && e.contains("a.jpg"),
            "{e}"
        );
    }
}
