//! An RGB raster with the few drawing operations the overlay needs (filled
//! rectangles and polygons, thick and dashed lines, triangles with a depth buffer), and its PNG
//! encoding through the `png` crate.

use thiserror::Error;

use super::Rgb;

/// Why an image could not be encoded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The PNG encoder failed.
    #[error("cannot encode PNG: {0}")]
    Png(#[from] png::EncodingError),
}

/// A dash pattern along a polyline: `on` pixels drawn, `off` pixels skipped.
/// `pos` carries the phase from one segment to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dash {
    /// Drawn length, pixels.
    pub on: f64,
    /// Skipped length, pixels.
    pub off: f64,
    /// Distance travelled so far, pixels.
    pub pos: f64,
}

/// An RGB image, row-major, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A `width` x `height` canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(n * 3);
        for _ in 0..n {
            rgb.extend_from_slice(&background);
        }
        Canvas { width, height, rgb }
    }

    fn offset(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height))
            .then(|| (y as usize * self.width as usize + x as usize) * 3)
    }

    /// The colour at `(x, y)`, `None` outside.
    pub fn pixel(&self, x: i64, y: i64) -> Option<Rgb> {
        self.offset(x, y)
            .map(|o| [self.rgb[o], self.rgb[o + 1], self.rgb[o + 2]])
    }

    /// Sets `(x, y)`; outside is ignored.
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if let Some(o) = self.offset(x, y) {
            self.rgb[o..o + 3].copy_from_slice(&c);
        }
    }

    /// Fills `[x0, x1) x [y0, y1)`, clipped.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        let (x0, x1) = (x0.max(0), x1.min(i64::from(self.width)));
        let (y0, y1) = (y0.max(0), y1.min(i64::from(self.height)));
        for y in y0..y1 {
            for x in x0..x1 {
                self.put(x, y, c);
            }
        }
    }

    /// Fills the pixels whose centers lie within `r` of `(cx, cy)` (at least the
    /// pixel containing the center).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        if !(cx.is_finite() && cy.is_finite()) {
            return;
        }
        if r < 0.75 {
            self.put(cx.floor() as i64, cy.floor() as i64, c);
            return;
        }
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// A line of `width` pixels from `a` to `b` (round caps), dashed when `dash`
    /// is given. Non-finite or absurdly long segments are skipped.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, c: Rgb, dash: Option<&mut Dash>) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let limit = 4.0 * f64::from(self.width + self.height);
        if !len.is_finite() || len > limit || !a[0].is_finite() || !a[1].is_finite() {
            return;
        }
        let steps = len.ceil().max(1.0) as usize;
        let step = len / steps as f64;
        let mut dash = dash;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let draw = match dash.as_deref_mut() {
                None => true,
                Some(d) => {
                    if i > 0 {
                        d.pos += step;
                    }
                    d.pos.rem_euclid(d.on + d.off) < d.on
                }
            };
            if draw {
                self.disc(a[0] + dx * t, a[1] + dy * t, width / 2.0, c);
            }
        }
    }

    /// Fills the triangle `p` where it is nearer than what `depth` holds (smaller
    /// key wins), updating `depth` (one value per pixel, row-major).
    pub fn triangle(&mut self, p: [[f64; 2]; 3], key: [f64; 3], c: Rgb, depth: &mut [f32]) {
        if p.iter().flatten().any(|v| !v.is_finite()) || key.iter().any(|k| !k.is_finite()) {
            return;
        }
        let area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
        if area == 0.0 {
            return;
        }
        let min = |i: usize| p.iter().map(|q| q[i]).fold(f64::INFINITY, f64::min);
        let max = |i: usize| p.iter().map(|q| q[i]).fold(f64::NEG_INFINITY, f64::max);
        let x0 = min(0).floor().max(0.0) as i64;
        let y0 = min(1).floor().max(0.0) as i64;
        let x1 = max(0).ceil().min(f64::from(self.width)) as i64;
        let y1 = max(1).ceil().min(f64::from(self.height)) as i64;
        let edge = |a: [f64; 2], b: [f64; 2], x: f64, y: f64| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        for y in y0..y1 {
            for x in x0..x1 {
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = edge(p[1], p[2], fx, fy) / area;
                let w1 = edge(p[2], p[0], fx, fy) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let k = (w0 * key[0] + w1 * key[1] + w2 * key[2]) as f32;
                let i = y as usize * self.width as usize + x as usize;
                if let Some(d) = depth.get_mut(i)
                    && k < *d
                {
                    *d = k;
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Paints the pixels whose centres lie inside the closed polygon `p` (even-odd
    /// rule): each becomes `paint(x, y, its colour)`. Non-finite vertices leave
    /// the polygon undrawn.
    pub fn fill_polygon(&mut self, p: &[[f64; 2]], mut paint: impl FnMut(i64, i64, Rgb) -> Rgb) {
        if p.len() < 3 || p.iter().flatten().any(|v| !v.is_finite()) {
            return;
        }
        let lo = p.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
        let hi = p.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
        let y0 = lo.floor().max(0.0) as i64;
        let y1 = hi.ceil().min(f64::from(self.height)) as i64;
        let mut xs = Vec::new();
        for y in y0..y1 {
            let fy = y as f64 + 0.5;
            xs.clear();
            for (k, a) in p.iter().enumerate() {
                let b = p[(k + 1) % p.len()];
                if (a[1] <= fy) != (b[1] <= fy) {
                    xs.push(a[0] + (fy - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
                }
            }
            xs.sort_by(f64::total_cmp);
            for span in xs.chunks_exact(2) {
                let x0 = (span[0] - 0.5).ceil().max(0.0) as i64;
                let x1 = (span[1] - 0.5).ceil().min(f64::from(self.width)) as i64;
                for x in x0..x1 {
                    if let Some(c) = self.pixel(x, y) {
                        self.put(x, y, paint(x, y, c));
                    }
                }
            }
        }
    }

    /// The image as PNG bytes (8-bit RGB).
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width.max(1), self.height.max(1));
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header()?;
            if self.width == 0 || self.height == 0 {
                w.write_image_data(&[255, 255, 255])?;
            } else {
                w.write_image_data(&self.rgb)?;
            }
            w.finish()?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_triangles_stay_inside() {
        let mut c = Canvas::new(20, 10, [255; 3]);
        c.line([-5.0, 5.0], [30.0, 5.0], 3.0, [0; 3], None);
        assert_eq!(c.pixel(10, 5), Some([0; 3]));
        assert_eq!(c.pixel(10, 0), Some([255; 3]));
        c.line([0.0, 0.0], [f64::NAN, 1.0], 3.0, [0; 3], None);
        let mut d = Dash {
            on: 2.0,
            off: 2.0,
            pos: 0.0,
        };
        c.line([0.0, 1.5], [20.0, 1.5], 1.0, [9; 3], Some(&mut d));
        let drawn = (0..20).filter(|&x| c.pixel(x, 1) == Some([9; 3])).count();
        assert!((8..=12).contains(&drawn), "{drawn}");
        let mut depth = vec![f32::INFINITY; 200];
        c.triangle(
            [[0.0, 0.0], [40.0, 0.0], [0.0, 40.0]],
            [1.0; 3],
            [7; 3],
            &mut depth,
        );
        assert_eq!(c.pixel(1, 1), Some([7; 3]));
        let png = c.encode_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn polygons_fill_the_pixel_centres_inside() {
        let mut c = Canvas::new(10, 10, [255; 3]);
        // A 4 x 4 square from (2, 2) and a triangle partly outside the canvas.
        c.fill_polygon(
            &[[2.0, 2.0], [6.0, 2.0], [6.0, 6.0], [2.0, 6.0]],
            |_, _, _| [0; 3],
        );
        let inside = (0..10)
            .flat_map(|y| (0..10).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y) == Some([0; 3]))
            .count();
        assert_eq!(inside, 16);
        assert_eq!(c.pixel(2, 2), Some([0; 3]));
        assert_eq!(c.pixel(6, 6), Some([255; 3]));
        // The paint sees the current colour: only white pixels change.
        c.fill_polygon(&[[-5.0, -5.0], [20.0, -5.0], [-5.0, 20.0]], |_, _, old| {
            if old == [255; 3] { [9; 3] } else { old }
        });
        assert_eq!(c.pixel(3, 3), Some([0; 3]));
        assert_eq!(c.pixel(0, 0), Some([9; 3]));
        assert_eq!(c.pixel(9, 9), Some([255; 3]));
        c.fill_polygon(&[[0.0, 0.0], [f64::NAN, 1.0], [1.0, 1.0]], |_, _, _| [1; 3]);
    }
}
