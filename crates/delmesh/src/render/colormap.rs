//! The viridis colormap, as a piecewise-linear table.

/// Nine evenly spaced samples of matplotlib's viridis (the values viridisLite's `viridis(9)`
/// returns), interpolated linearly in sRGB. Perceptually ordered from dark purple to yellow,
/// readable in grey scale and by colour-blind readers. No entry is near pure red, which the
/// renderer keeps for NLD edges.
const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2D, 0x7B],
    [0x3B, 0x52, 0x8B],
    [0x2C, 0x72, 0x8E],
    [0x21, 0x90, 0x8C],
    [0x27, 0xAD, 0x81],
    [0x5D, 0xC8, 0x63],
    [0xAA, 0xDC, 0x32],
    [0xFD, 0xE7, 0x25],
];

/// The viridis colour of `x` in [0, 1] (clamped; NaN maps to 0), as linear-blend RGB in 0..=1.
pub fn viridis(x: f64) -> [f64; 3] {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    let s = x * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|k| (f64::from(a[k]) * (1.0 - f) + f64::from(b[k]) * f) / 255.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_monotone_luminance() {
        let to8 = |c: [f64; 3]| c.map(|x| (x * 255.0).round() as u8);
        assert_eq!(to8(viridis(0.0)), VIRIDIS[0]);
        assert_eq!(to8(viridis(1.0)), VIRIDIS[8]);
        assert_eq!(to8(viridis(2.0)), VIRIDIS[8]);
        let lum = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let mut last = -1.0;
        for k in 0..=100 {
            let l = lum(viridis(f64::from(k) / 100.0));
            assert!(l > last, "luminance must rise");
            last = l;
        }
    }
}
