//! A 5×7 bitmap font for the colour bar's labels: digits, `. - + e`, and `H d` for the
//! quantity's name. Other characters are drawn as blanks.

use super::Image;

/// Glyph width and height in font pixels.
pub const GLYPH: (usize, usize) = (5, 7);

/// The rows of a glyph, top first, five bits each (most significant bit on the left).
fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        'e' => [0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'd' => [0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F],
        _ => [0; 7],
    }
}

/// Draw `text` with its top-left corner at (`x`, `y`), each font pixel `scale` image pixels
/// wide, one font pixel between glyphs; pixels outside the image are dropped.
pub fn draw_text(image: &mut Image, x: usize, y: usize, text: &str, scale: usize, color: [u8; 3]) {
    let advance = (GLYPH.0 + 1) * scale;
    for (k, c) in text.chars().enumerate() {
        let rows = glyph(c);
        for (row, bits) in rows.iter().enumerate() {
            for col in 0..GLYPH.0 {
                if bits & (0x10 >> col) == 0 {
                    continue;
                }
                let (gx, gy) = (x + k * advance + col * scale, y + row * scale);
                for dy in 0..scale {
                    for dx in 0..scale {
                        image.set(gx + dx, gy + dy, color);
                    }
                }
            }
        }
    }
}

/// Width in image pixels of `text` at `scale`.
pub fn text_width(text: &str, scale: usize) -> usize {
    text.chars().count() * (GLYPH.0 + 1) * scale
}
