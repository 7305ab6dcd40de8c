//! Labels in the 8x8 bitmap font of the `font8x8` crate (public-domain glyphs, ASCII only).

use font8x8::legacy::BASIC_LEGACY;

/// An RGB canvas being drawn on.
pub(crate) struct Canvas {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Canvas {
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        for _ in 0..width as usize * height as usize {
            rgb.extend_from_slice(&background);
        }
        Self { width, height, rgb }
    }

    #[inline]
    pub fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            let i = (y as usize * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: [u8; 3]) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.put(xx, yy, c);
            }
        }
    }

    /// Draws `s` with its top-left corner at (x, y), glyphs `8 * scale` pixels square; a
    /// character outside ASCII is drawn as `?`.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: u32, c: [u8; 3]) {
        let scale = i64::from(scale.max(1));
        for (k, ch) in s.chars().enumerate() {
            let code = if ch.is_ascii() {
                ch as usize
            } else {
                '?' as usize
            };
            let glyph = BASIC_LEGACY[code];
            let x0 = x + k as i64 * 8 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    // Bit 0 is the leftmost pixel.
                    if (bits >> col) & 1 == 1 {
                        self.fill_rect(x0 + col * scale, y + row as i64 * scale, scale, scale, c);
                    }
                }
            }
        }
    }
}

/// The width in pixels of `s` drawn at `scale`.
pub(crate) fn text_width(s: &str, scale: u32) -> i64 {
    s.chars().count() as i64 * 8 * i64::from(scale.max(1))
}

/// `s` as drawn within `width` pixels at `scale` with 2 pixels of margin each side: whole
/// when it fits; otherwise shortened with `..` before its first `: ` (a caption's file name),
/// so what follows (the counts) stays whole, or in its middle when even that does not fit.
/// (A title wider than its image ran off the edge, and a caption into its neighbour's.)
pub(crate) fn fitted(s: &str, scale: u32, width: u32) -> String {
    let glyph = 8 * u64::from(scale.max(1));
    let room = (u64::from(width).saturating_sub(4) / glyph) as usize;
    let chars: Vec<char> = s.chars().collect();
    if chars.len() <= room {
        return s.to_string();
    }
    if room <= 2 {
        return chars[..room].iter().collect();
    }
    let kept = room - 2;
    let named = s
        .find(": ")
        .map(|at| s[at..].chars().count())
        .filter(|&rest| rest < kept);
    let tail = named.unwrap_or(kept / 2);
    let head = kept - tail;
    let mut out: String = chars[..head].iter().collect();
    out.push_str("..");
    out.extend(&chars[chars.len() - tail..]);
    out
}

/// A short label for a legend value: up to 4 significant digits, scientific when far from 1.
pub(crate) fn format_value(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 4) as usize;
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_caption_keeps_its_start_and_end_within_the_width() {
        let caption = "uv-sphere-2000.off: 1014 verts";
        assert_eq!(fitted(caption, 1, 400), caption);
        // 200 pixels hold 24 glyphs of 8 pixels within the margins.
        let short = fitted(caption, 1, 200);
        assert_eq!(short, "uv-sphere-..: 1014 verts");
        assert!(text_width(&short, 1) <= 196);
        assert!(text_width(&fitted(caption, 2, 200), 2) <= 196);
        assert_eq!(fitted(caption, 1, 100), "uv-sp..verts");
        assert_eq!(fitted(caption, 1, 20), "uv");
        assert_eq!(fitted(caption, 1, 0), "");
    }
}
