//! Text in images: the public-domain 8x8 bitmap font of the `font8x8` crate,
//! drawn at an integer scale.

use super::Rgb;
use super::canvas::Canvas;

/// Width and height of a glyph at scale 1, pixels.
pub const GLYPH: u32 = 8;

/// Width of `text` at `scale`, pixels (one glyph per char).
pub fn text_width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32).saturating_mul(GLYPH * scale)
}

/// The glyph rows of `c` (bit `x` of row `y` is pixel `(x, y)`); characters
/// outside ASCII become `?`.
fn glyph(c: char) -> [u8; 8] {
    let i = if c.is_ascii() {
        c as usize
    } else {
        '?' as usize
    };
    font8x8::legacy::BASIC_LEGACY[i]
}

/// Draws `text` with its top-left corner at `(x, y)`, each font pixel a
/// `scale` x `scale` block; pixels outside the canvas are clipped.
pub fn draw_text(canvas: &mut Canvas, x: i64, y: i64, text: &str, scale: u32, colour: Rgb) {
    let s = i64::from(scale.max(1));
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as i64 * 8 * s;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    let px = gx + col * s;
                    let py = y + row as i64 * s;
                    canvas.fill_rect(px, py, px + s, py + s, colour);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_inside_its_box_only() {
        let mut c = Canvas::new(40, 20, [255; 3]);
        draw_text(&mut c, 2, 2, "Hi", 2, [0; 3]);
        let mut inked = 0;
        for y in 0..20 {
            for x in 0..40 {
                if c.pixel(x, y) == Some([0; 3]) {
                    inked += 1;
                    assert!((2..2 + 32).contains(&x) && (2..18).contains(&y));
                }
            }
        }
        assert!(inked > 20);
        assert_eq!(text_width("Hi", 2), 32);
        // Clipped, never a panic.
        draw_text(&mut c, -100, 15, "é long text", 3, [0; 3]);
    }
}
