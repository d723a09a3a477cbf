//! Histograms of a study's figures and a bar chart of correlations, one panel each.

use super::raster::{Canvas, INK, PanelGrid, tick};

/// One histogram: a title (with the unit) and the values.
#[derive(Debug, Clone)]
pub struct Histogram {
    /// Title with unit.
    pub title: String,
    /// The values (non-finite ones left out).
    pub values: Vec<f64>,
}

/// The panels' layout.
const GRID: PanelGrid = PanelGrid {
    w: 360,
    h: 200,
    left: 60,
    top: 70,
    gap_x: 90,
    gap_y: 100,
};
const W: i64 = GRID.w;
const H: i64 = GRID.h;
/// Bars per histogram.
pub const BINS: usize = 20;

/// Draws the histograms (3 per row) and, when given, a last panel of correlations
/// (`(name, r)`, r ∈ [−1, 1], bars from the middle).
pub fn draw(
    title: &str,
    hists: &[Histogram],
    correlations: Option<(&str, &[(String, f64)])>,
) -> Canvas {
    let panels = hists.len() + usize::from(correlations.is_some());
    let per_row = 3usize.min(panels.max(1));
    let rows = panels.div_ceil(per_row).max(1);
    let (width, height) = GRID.size(per_row, rows, 0);
    let mut c = Canvas::new(width, height);
    c.text(GRID.left, 16, title, 2, INK);
    for (k, h) in hists.iter().enumerate() {
        let (x0, y0) = GRID.origin(k, per_row);
        let scale = GRID.title_scale(&h.title);
        c.text(x0, y0 - 22 - 10 * scale + 10, &h.title, scale, INK);
        let v: Vec<f64> = h.values.iter().copied().filter(|x| x.is_finite()).collect();
        GRID.axes(&mut c, x0, y0);
        if v.is_empty() {
            c.text(x0 + 10, y0 + H / 2, "no values", 1, INK);
            continue;
        }
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let span = if hi > lo {
            hi - lo
        } else {
            1e-12_f64.max(lo.abs() * 1e-6)
        };
        let mut counts = [0usize; BINS];
        for x in &v {
            let i = (((x - lo) / span) * BINS as f64).floor() as usize;
            counts[i.min(BINS - 1)] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1).max(1);
        for (i, &n) in counts.iter().enumerate() {
            let (bx0, bx1) = (
                x0 + i as i64 * W / BINS as i64,
                x0 + (i as i64 + 1) * W / BINS as i64,
            );
            let bh = n as i64 * (H - 10) / top as i64;
            c.fill(bx0 + 1, y0 + H - bh, bx1 - 1, y0 + H, [59, 82, 139]);
        }
        for (f, v) in [(0.0, lo), (0.5, lo + 0.5 * span), (1.0, hi)] {
            let x = x0 + (f * W as f64) as i64;
            c.line(x, y0 + H, x, y0 + H + 5, 2, INK);
            let t = tick(v);
            c.text(x - Canvas::text_width(&t, 1) / 2, y0 + H + 9, &t, 1, INK);
        }
        let t = format!("{} samples, tallest bar {top}", v.len());
        c.text(x0, y0 + H + 24, &t, 1, INK);
    }
    if let Some((what, r)) = correlations {
        let (x0, y0) = GRID.origin(hists.len(), per_row);
        c.text(x0, y0 - 22, &format!("correlation with {what}"), 1, INK);
        let mid = x0 + W / 2;
        c.line(mid, y0, mid, y0 + H, 1, INK);
        let n = r.len().clamp(1, 8) as i64;
        for (i, (name, v)) in r.iter().take(8).enumerate() {
            let y = y0 + i as i64 * H / n;
            let len = (v.clamp(-1.0, 1.0) * (W / 2) as f64) as i64;
            let (a, b) = if len >= 0 {
                (mid, mid + len)
            } else {
                (mid + len, mid)
            };
            c.fill(
                a,
                y + 4,
                b.max(a + 1),
                y + H / n - 4,
                if *v >= 0.0 {
                    [200, 80, 40]
                } else {
                    [40, 110, 200]
                },
            );
            let short = name.rsplit('.').next().unwrap_or(name);
            c.text(x0 + 2, y + 2, &format!("{short} {v:+.2}"), 1, INK);
        }
        c.text(x0, y0 + H + 9, "-1", 1, INK);
        c.text(x0 + W - 16, y0 + H + 9, "+1", 1, INK);
    }
    c
}
