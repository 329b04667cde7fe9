//! A z-buffered RGB canvas: filled triangles with per-corner colours (Gouraud), lines of a given
//! width, and round point splats. Pixel centres are sampled at `(x + 0.5, y + 0.5)`; a fragment
//! is drawn when it is nearer than what the pixel holds (strictly: the first drawn wins ties, so
//! the result depends only on the drawing order, which the caller fixes).

use super::camera::Projected;

/// An RGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// Colour and depth buffers.
#[derive(Clone, Debug)]
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
    depth: Vec<f64>,
    /// Pixels written at least once.
    pub covered: usize,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        let n = width as usize * height as usize;
        Canvas { width, height, rgb: background.repeat(n), depth: vec![f64::INFINITY; n], covered: 0 }
    }

    /// Writes a fragment if it is nearer than the pixel's (less `bias`, which lets lines drawn on
    /// a surface show in front of it).
    fn fragment(&mut self, x: i64, y: i64, depth: f64, bias: f64, color: Rgb) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = y as usize * self.width as usize + x as usize;
        if depth - bias < self.depth[i] {
            if self.depth[i] == f64::INFINITY {
                self.covered += 1;
            }
            self.depth[i] = depth;
            self.rgb[3 * i..3 * i + 3].copy_from_slice(&color);
        }
    }

    /// A filled triangle with the colours `c` at its corners, interpolated.
    pub fn triangle(&mut self, p: [Projected; 3], c: [[f64; 3]; 3]) {
        let area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
        if area.abs() < 1e-12 || !area.is_finite() {
            return;
        }
        let clamp_x = |v: f64| v.clamp(0.0, f64::from(self.width));
        let clamp_y = |v: f64| v.clamp(0.0, f64::from(self.height));
        let x0 = clamp_x(p.iter().map(|q| q.x).fold(f64::INFINITY, f64::min)).floor() as i64;
        let x1 = clamp_x(p.iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max)).ceil() as i64;
        let y0 = clamp_y(p.iter().map(|q| q.y).fold(f64::INFINITY, f64::min)).floor() as i64;
        let y1 = clamp_y(p.iter().map(|q| q.y).fold(f64::NEG_INFINITY, f64::max)).ceil() as i64;
        let edge = |a: Projected, b: Projected, x: f64, y: f64| (b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y);
        for y in y0..y1 {
            for x in x0..x1 {
                let (sx, sy) = (x as f64 + 0.5, y as f64 + 0.5);
                let w =
                    [edge(p[1], p[2], sx, sy) / area, edge(p[2], p[0], sx, sy) / area, edge(p[0], p[1], sx, sy) / area];
                if w.iter().any(|&v| v < 0.0) {
                    continue;
                }
                let depth = w[0] * p[0].depth + w[1] * p[1].depth + w[2] * p[2].depth;
                let color = std::array::from_fn(|k| {
                    (w[0] * c[0][k] + w[1] * c[1][k] + w[2] * c[2][k]).clamp(0.0, 1.0).mul_add(255.0, 0.5) as u8
                });
                self.fragment(x, y, depth, 0.0, color);
            }
        }
    }

    /// A line `width` pixels wide, in front of surfaces within `bias` depth.
    pub fn line(&mut self, a: Projected, b: Projected, width: f64, bias: f64, color: Rgb) {
        let steps = ((b.x - a.x).abs().max((b.y - a.y).abs()).ceil() as usize).clamp(1, 1 << 16);
        // At least 0.75 px: a thinner brush misses pixels whose centres a diagonal passes by.
        let r = (width / 2.0).max(0.75);
        let reach = r.ceil() as i64;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y, d) = (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.depth + t * (b.depth - a.depth));
            let (cx, cy) = (x.floor() as i64, y.floor() as i64);
            for dy in self.span(cy, reach, self.height) {
                for dx in self.span(cx, reach, self.width) {
                    let (px, py) = (cx + dx, cy + dy);
                    let (ex, ey) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
                    if ex * ex + ey * ey <= r * r {
                        self.fragment(px, py, d, bias, color);
                    }
                }
            }
        }
    }

    /// The offsets `-reach..=reach` around `centre` that land inside `0..size`: brushes larger
    /// than the image cost the image, not the brush.
    fn span(&self, centre: i64, reach: i64, size: u32) -> std::ops::RangeInclusive<i64> {
        (-reach).max(-centre)..=reach.min(i64::from(size) - 1 - centre)
    }

    /// A round splat of `radius` pixels.
    pub fn splat(&mut self, p: Projected, radius: f64, color: Rgb) {
        let reach = radius.ceil() as i64;
        let (cx, cy) = (p.x.floor() as i64, p.y.floor() as i64);
        for dy in self.span(cy, reach, self.height) {
            for dx in self.span(cx, reach, self.width) {
                let (ex, ey) = ((cx + dx) as f64 + 0.5 - p.x, (cy + dy) as f64 + 0.5 - p.y);
                if ex * ex + ey * ey <= radius * radius {
                    self.fragment(cx + dx, cy + dy, p.depth, 0.0, color);
                }
            }
        }
    }
}
