//! A small RGB canvas for the pictures of the studies (heat maps): filled rectangles,
//! lines, text in an 8×8 bitmap font (`font8x8`, scaled), a perceptual colour map, PNG
//! output (`png`, already in the dependency tree through Rerun). Hand-made because a
//! plotting library would add a font renderer and its dependencies for a few pictures.

use font8x8::UnicodeFonts as _;

use crate::error::{Error, Result};

/// An RGB image, row-major, top row first.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    pixels: Vec<[u8; 3]>,
}

/// Text colour and axis colour.
pub const INK: [u8; 3] = [20, 20, 20];
/// Background.
pub const PAPER: [u8; 3] = [255, 255, 255];
/// The mark of a failed cell.
pub const FAIL: [u8; 3] = [200, 0, 0];

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![PAPER; width * height],
        }
    }

    /// The pixel at (x, y), None outside.
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    /// Sets a pixel (ignored outside).
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = c;
        }
    }

    /// Fills the rectangle [x0, x1) × [y0, y1).
    pub fn fill(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0..y1 {
            for x in x0..x1 {
                self.set(x, y, c);
            }
        }
    }

    /// A line from (x0, y0) to (x1, y1), `w` pixels wide (Bresenham, thickened).
    pub fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, w: i64, c: [u8; 3]) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).max(1);
        for i in 0..=n {
            let x = x0 + (x1 - x0) * i / n;
            let y = y0 + (y1 - y0) * i / n;
            self.fill(x - w / 2, y - w / 2, x - w / 2 + w, y - w / 2 + w, c);
        }
    }

    /// Text with its top left at (x, y), each font pixel `scale` pixels; returns its
    /// width.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: [u8; 3]) -> i64 {
        let mut cx = x;
        for ch in s.chars() {
            let glyph = font8x8::BASIC_FONTS
                .get(ch)
                .or_else(|| font8x8::LATIN_FONTS.get(ch))
                .or_else(|| font8x8::GREEK_FONTS.get(ch))
                .unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        self.fill(
                            cx + col * scale,
                            y + row as i64 * scale,
                            cx + (col + 1) * scale,
                            y + (row as i64 + 1) * scale,
                            c,
                        );
                    }
                }
            }
            cx += 8 * scale;
        }
        cx - x
    }

    /// The width of `s` in pixels at `scale`.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        s.chars().count() as i64 * 8 * scale
    }

    /// The RGB bytes, row-major.
    pub fn rgb(&self) -> Vec<u8> {
        self.pixels.iter().flatten().copied().collect()
    }

    /// The image as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc
                .write_header()
                .map_err(|e| Error::Param(format!("PNG: {e}")))?;
            w.write_image_data(&self.rgb())
                .map_err(|e| Error::Param(format!("PNG: {e}")))?;
        }
        Ok(out)
    }
}

/// A perceptual colour map (viridis, by its five anchor colours, linear between them)
/// at `t` ∈ [0, 1]: dark blue (fast) to yellow (slow).
pub fn viridis(t: f64) -> [u8; 3] {
    const ANCHORS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (ANCHORS[i][k] + (ANCHORS[i + 1][k] - ANCHORS[i][k]) * f).round() as u8;
    }
    c
}

/// A short label of an axis tick: whole numbers and values of 100 or more without
/// decimals, 2 decimals from 1, 3 below.
pub fn tick(v: f64) -> String {
    if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// The layout of a picture of equal panels in rows (px): the panel's size, the left and
/// top margins and the gaps between panels (which hold the axis labels).
#[derive(Debug, Clone, Copy)]
pub struct PanelGrid {
    /// Panel width.
    pub w: i64,
    /// Panel height.
    pub h: i64,
    /// Left margin.
    pub left: i64,
    /// Top margin (the picture's title and the first row's panel titles).
    pub top: i64,
    /// Horizontal gap after each panel.
    pub gap_x: i64,
    /// Vertical gap after each row.
    pub gap_y: i64,
}

impl PanelGrid {
    /// The picture's size for `rows` rows of `per_row` panels, `extra_w` wider (a colour
    /// bar).
    pub fn size(&self, per_row: usize, rows: usize, extra_w: i64) -> (usize, usize) {
        (
            (self.left + per_row as i64 * (self.w + self.gap_x) + extra_w) as usize,
            (self.top + rows as i64 * (self.h + self.gap_y)) as usize,
        )
    }

    /// The top-left corner of panel `k` when rows hold `per_row` panels.
    pub fn origin(&self, k: usize, per_row: usize) -> (i64, i64) {
        let per_row = per_row.max(1);
        (
            self.left + (k % per_row) as i64 * (self.w + self.gap_x),
            self.top + (k / per_row) as i64 * (self.h + self.gap_y),
        )
    }

    /// The font scale of a panel title: 2, or 1 for a title wider than the panel and its
    /// gap in the large font.
    pub fn title_scale(&self, title: &str) -> i64 {
        if Canvas::text_width(title, 2) > self.w + self.gap_x - 10 {
            1
        } else {
            2
        }
    }

    /// The panel's axes at `(x0, y0)`: the x axis along its bottom, the y axis along
    /// its left side.
    pub fn axes(&self, c: &mut Canvas, x0: i64, y0: i64) {
        c.line(x0, y0 + self.h, x0 + self.w, y0 + self.h, 2, INK);
        c.line(x0, y0, x0, y0 + self.h, 2, INK);
    }
}
