//! Heat maps of a study: one panel per quantity over a grid of two axes, a shared
//! colour bar, failed cells crossed out in red.

use super::raster::{Canvas, FAIL, INK, PanelGrid, tick, viridis};

/// One panel: a title and a value per cell, `values[row][col]` with row 0 at the bottom
/// (the y axis's first value); None where the quantity failed (not reached).
#[derive(Debug, Clone)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// `values[iy][ix]`.
    pub values: Vec<Vec<Option<f64>>>,
}

/// What a heat map shows.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// The whole picture's title.
    pub title: String,
    /// The x axis's label (with its unit) and values.
    pub x_label: String,
    /// x values (one per column).
    pub x: Vec<f64>,
    /// The y axis's label (with its unit) and values.
    pub y_label: String,
    /// y values (one per row, bottom up).
    pub y: Vec<f64>,
    /// The colour bar's label (with its unit).
    pub value_label: String,
    /// The panels.
    pub panels: Vec<Panel>,
}

/// The panels' layout (px).
const GRID: PanelGrid = PanelGrid {
    w: 360,
    h: 260,
    left: 90,
    top: 100,
    gap_x: 130,
    gap_y: 110,
};
const PANEL_W: i64 = GRID.w;
const PANEL_H: i64 = GRID.h;
const MARGIN_L: i64 = GRID.left;
const MARGIN_T: i64 = GRID.top;
const GAP_X: i64 = GRID.gap_x;
/// The colour bar's width (px).
const BAR_W: i64 = 24;

/// Draws the heat map (panels in rows of `per_row`); the colour scale runs from 0 to
/// the largest value of all panels.
pub fn draw(map: &HeatMap, per_row: usize) -> Canvas {
    let n = map.panels.len().max(1);
    let per_row = per_row.clamp(1, n);
    let (width, height) = GRID.size(per_row, n.div_ceil(per_row), BAR_W + 120);
    let mut c = Canvas::new(width, height);
    c.text(MARGIN_L, 16, &map.title, 2, INK);
    let vmax = map
        .panels
        .iter()
        .flat_map(|p| p.values.iter().flatten().flatten())
        .copied()
        .fold(0.0, f64::max)
        .max(1e-12);
    let (nx, ny) = (map.x.len().max(1) as i64, map.y.len().max(1) as i64);
    for (k, p) in map.panels.iter().enumerate() {
        let (x0, y0) = GRID.origin(k, per_row);
        // Titles wider than the panel and its gap in the small font.
        let scale = GRID.title_scale(&p.title);
        c.text(x0, y0 - 22 - 10 * scale, &p.title, scale, INK);
        for iy in 0..ny {
            for ix in 0..nx {
                let (cx0, cx1) = (x0 + ix * PANEL_W / nx, x0 + (ix + 1) * PANEL_W / nx);
                // Row 0 at the bottom.
                let (cy1, cy0) = (
                    y0 + PANEL_H - iy * PANEL_H / ny,
                    y0 + PANEL_H - (iy + 1) * PANEL_H / ny,
                );
                let v = p
                    .values
                    .get(iy as usize)
                    .and_then(|r| r.get(ix as usize))
                    .copied()
                    .flatten();
                match v {
                    Some(v) => c.fill(cx0, cy0, cx1, cy1, viridis(v / vmax)),
                    None => {
                        c.fill(cx0, cy0, cx1, cy1, [255, 235, 235]);
                        c.line(cx0 + 4, cy0 + 4, cx1 - 4, cy1 - 4, 3, FAIL);
                        c.line(cx0 + 4, cy1 - 4, cx1 - 4, cy0 + 4, 3, FAIL);
                    }
                }
            }
        }
        // Axes: the frame, ticks at the cell centres.
        GRID.axes(&mut c, x0, y0);
        for (ix, v) in map.x.iter().enumerate() {
            let x = x0 + (2 * ix as i64 + 1) * PANEL_W / (2 * nx);
            c.line(x, y0 + PANEL_H, x, y0 + PANEL_H + 6, 2, INK);
            let t = tick(*v);
            c.text(
                x - Canvas::text_width(&t, 1) / 2,
                y0 + PANEL_H + 10,
                &t,
                1,
                INK,
            );
        }
        for (iy, v) in map.y.iter().enumerate() {
            let y = y0 + PANEL_H - (2 * iy as i64 + 1) * PANEL_H / (2 * ny);
            c.line(x0 - 6, y, x0, y, 2, INK);
            let t = tick(*v);
            c.text(x0 - 10 - Canvas::text_width(&t, 1), y - 4, &t, 1, INK);
        }
        c.text(
            x0 + PANEL_W / 2 - Canvas::text_width(&map.x_label, 1) / 2,
            y0 + PANEL_H + 26,
            &map.x_label,
            1,
            INK,
        );
        c.text(x0 - 80, y0 - 16, &map.y_label, 1, INK);
    }
    // The colour bar, 0 at the bottom, with a "not reached" key.
    let bx = MARGIN_L + per_row as i64 * (PANEL_W + GAP_X);
    let (by0, by1) = (MARGIN_T, MARGIN_T + PANEL_H);
    for y in by0..by1 {
        let t = (by1 - y) as f64 / (by1 - by0) as f64;
        c.fill(bx, y, bx + BAR_W, y + 1, viridis(t));
    }
    c.line(bx, by0, bx, by1, 1, INK);
    for k in 0..=4 {
        let v = vmax * k as f64 / 4.0;
        let y = by1 - (by1 - by0) * k / 4;
        c.line(bx + BAR_W, y, bx + BAR_W + 5, y, 2, INK);
        c.text(bx + BAR_W + 8, y - 4, &tick(v), 1, INK);
    }
    c.text(bx, by0 - 16, &map.value_label, 1, INK);
    c.fill(bx, by1 + 20, bx + BAR_W, by1 + 40, [255, 235, 235]);
    c.line(bx + 3, by1 + 23, bx + BAR_W - 3, by1 + 37, 2, FAIL);
    c.line(bx + 3, by1 + 37, bx + BAR_W - 3, by1 + 23, 2, FAIL);
    c.text(bx + BAR_W + 8, by1 + 26, "not reached", 1, INK);
    c
}
