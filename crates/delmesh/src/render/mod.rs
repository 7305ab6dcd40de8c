//! A small deterministic software renderer for meshes and scalar fields (no GPU, no display).
//!
//! It draws the pictures the paper uses to judge meshes (section 4.1: "visual renderings" of
//! shape, and the thermal diffusion of its Figure 7 drawn with isotherms): an orthographic
//! z-buffered rasterizer with flat or smooth Lambert shading, a viridis colour map with a
//! legend for a per-vertex scalar, black isolines of that scalar, an optional wireframe, and
//! the mesh's non-locally-Delaunay (NLD) edges in pure red.
//!
//! ```text
//! project vertices (camera from azimuth/elevation, fit the projected extent)
//!   -> rasterize triangles in order into a z-buffer holding (depth, triangle, barycentrics)
//!   -> shade each pixel (Lambert, viridis of the interpolated scalar)
//!   -> isolines where the level index changes between neighbouring pixels of one surface
//!   -> wireframe where a pixel is within half a line width of its triangle's edge
//!   -> NLD edges as depth-tested red segments -> title, legend, labels
//! ```
//!
//! Pure red `(255, 0, 0)` is reserved for NLD edges: nothing else (shading, colour map, text)
//! produces it, so counting red pixels tells whether a picture shows NLD edges.
//!
//! The output is a function of the input alone: rasterization is sequential in triangle order
//! (ties in depth keep the first triangle), per-pixel shading has no shared state, and nothing
//! reads the clock. PNG encoding uses the [`png`] crate (the pure-Rust encoder of the
//! image-rs project, the standard choice, whose output is deterministic for given settings);
//! the glyphs come from [`font8x8`] (public-domain 8x8 bitmaps), drawn at an integer scale.

mod colormap;
mod text;

use std::io::Write;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use thiserror::Error;

use crate::geom::{is_nld, opposite_angle_sum, v3, DVec3};
use crate::io::{WriteError, WriteOptions};
use crate::IndexedMesh;
pub use colormap::viridis;
use text::{fitted, format_value, text_width, Canvas};

/// The largest image side accepted.
pub const MAX_SIDE: u32 = 16_384;
/// The largest pixel count of one image (a panel or a whole comparison): 64 Mpx.
pub const MAX_PIXELS: u64 = 1 << 26;

/// The colour of NLD edges; nothing else is drawn in it.
pub const NLD_RED: [u8; 3] = [255, 0, 0];
const BACKGROUND: [u8; 3] = [255, 255, 255];
const INK: [u8; 3] = [0, 0, 0];
const WIRE: [u8; 3] = [40, 40, 40];
const SURFACE: [f64; 3] = [0.80, 0.82, 0.86];
const NO_VALUE: [f64; 3] = [0.55, 0.55, 0.55];

/// What to draw and how.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image size in pixels (width, height). Default 800 x 800.
    pub size: (u32, u32),
    /// The camera direction (azimuth, elevation) in degrees. Azimuth turns about the +y axis
    /// starting from +z; elevation raises the camera towards +y. Default (30, 20).
    pub view: (f64, f64),
    /// A per-vertex scalar (e.g. heat distance) to colour by; `#V` values. Non-finite values
    /// (e.g. the infinite distance of a component without a source) are drawn grey and left out
    /// of the colour range.
    pub scalar: Option<Vec<f64>>,
    /// The scalar values the colour legend's ends stand for, `(lo, hi)`: values beyond are
    /// drawn in the end colours. `None`: the scalar's own finite minimum and maximum. Give
    /// pictures to be compared one range, so that a colour and an isoline mean one value in
    /// all of them.
    pub scalar_range: Option<(f64, f64)>,
    /// How many isolines of the scalar to draw, evenly spaced strictly between the ends of its
    /// range.
    pub isolines: usize,
    /// Whether to draw every visible edge.
    pub wireframe: bool,
    /// Whether to draw the NLD edges (interior edges whose opposite angles sum to more than
    /// `pi + 1e-9`, [`crate::geom::is_nld`]) in pure red.
    pub highlight_nld: bool,
    /// Smooth (per-vertex normal) instead of flat shading.
    pub smooth: bool,
    /// A title drawn at the top (ASCII; other characters show as `?`).
    pub title: Option<String>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            size: (800, 800),
            view: (30.0, 20.0),
            scalar: None,
            scalar_range: None,
            isolines: 0,
            wireframe: false,
            highlight_nld: false,
            smooth: false,
            title: None,
        }
    }
}

/// Why a picture could not be drawn or saved.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The mesh has no triangles.
    #[error("the mesh has no triangles to draw")]
    EmptyMesh,
    /// The mesh arrays themselves are bad (a non-finite coordinate, an index out of range).
    #[error(transparent)]
    Input(#[from] crate::error::IndexError),
    /// The image size is zero or too large.
    #[error("image size {width} x {height} must be 1..={MAX_SIDE} per side and at most {MAX_PIXELS} pixels")]
    InvalidSize {
        /// Width asked for.
        width: u64,
        /// Height asked for.
        height: u64,
    },
    /// The scalar does not have one value per vertex.
    #[error("the scalar has {got} values for {expected} vertices")]
    ScalarLength {
        /// `#V`.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The view angles are not finite.
    #[error("view angles ({azimuth}, {elevation}) must be finite")]
    InvalidView {
        /// Azimuth in degrees.
        azimuth: f64,
        /// Elevation in degrees.
        elevation: f64,
    },
    /// The scalar range is not two finite values, the first at most the second.
    #[error("scalar range ({lo}, {hi}) must be two finite values with lo <= hi")]
    InvalidScalarRange {
        /// Its low end.
        lo: f64,
        /// Its high end.
        hi: f64,
    },
    /// `render_compare` was given no panel.
    #[error("no panel to compare")]
    NoPanels,
    /// An [`Image`]'s pixel buffer does not match its size.
    #[error("image buffer has {got} bytes, {expected} expected for its size")]
    BadImage {
        /// `3 * width * height`.
        expected: usize,
        /// The buffer's length.
        got: usize,
    },
    /// The output file exists and overwriting was not asked for.
    #[error("{path} exists (pass overwrite to replace it)")]
    Exists {
        /// The path.
        path: PathBuf,
    },
    /// Writing failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

/// An 8-bit RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 * width * height` bytes, row-major, RGB.
    pub rgb: Vec<u8>,
}

impl Image {
    /// The colour at (x, y); `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb.get(i..i + 3).map(|s| [s[0], s[1], s[2]])
    }

    /// Iterates over the pixels, row by row.
    pub fn pixels(&self) -> impl Iterator<Item = [u8; 3]> + '_ {
        self.rgb.chunks_exact(3).map(|s| [s[0], s[1], s[2]])
    }

    /// The image as PNG bytes (8-bit RGB, default compression; deterministic).
    ///
    /// # Errors
    /// [`RenderError::BadImage`] when the buffer does not match the size,
    /// [`RenderError::Encode`] when the encoder fails.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        let expected = self.width as usize * self.height as usize * 3;
        if self.rgb.len() != expected || self.width == 0 || self.height == 0 {
            return Err(RenderError::BadImage {
                expected,
                got: self.rgb.len(),
            });
        }
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc
                .write_header()
                .map_err(|e| RenderError::Encode(e.to_string()))?;
            writer
                .write_image_data(&self.rgb)
                .map_err(|e| RenderError::Encode(e.to_string()))?;
            writer
                .finish()
                .map_err(|e| RenderError::Encode(e.to_string()))?;
        }
        Ok(out)
    }

    /// Writes the image as PNG, atomically, as meshes are written ([`crate::io::write_atomic`]).
    /// A reader never sees a half-written file, and a failed write leaves no file behind.
    ///
    /// # Errors
    /// [`RenderError::Exists`] when `path` exists and `overwrite` is false (checked atomically
    /// at the rename), [`RenderError::Io`], and those of [`Image::encode_png`].
    pub fn write_png(&self, path: &Path, overwrite: bool) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        let options = WriteOptions {
            overwrite,
            ..WriteOptions::default()
        };
        crate::io::write_atomic(path, &options, |w| w.write_all(&bytes)).map_err(|e| match e {
            WriteError::Exists { path } => RenderError::Exists { path },
            WriteError::Io { path, source } => RenderError::Io { path, source },
            other => RenderError::Io {
                path: path.to_path_buf(),
                source: std::io::Error::other(other.to_string()),
            },
        })
    }
}

fn check_size(width: u64, height: u64) -> Result<(), RenderError> {
    if width == 0
        || height == 0
        || width > u64::from(MAX_SIDE)
        || height > u64::from(MAX_SIDE)
        || width * height > MAX_PIXELS
    {
        return Err(RenderError::InvalidSize { width, height });
    }
    Ok(())
}

fn check_mesh(mesh: &IndexedMesh, opts: &RenderOptions) -> Result<(), RenderError> {
    check_size(u64::from(opts.size.0), u64::from(opts.size.1))?;
    if !(opts.view.0.is_finite() && opts.view.1.is_finite()) {
        return Err(RenderError::InvalidView {
            azimuth: opts.view.0,
            elevation: opts.view.1,
        });
    }
    if let Some((lo, hi)) = opts.scalar_range {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(RenderError::InvalidScalarRange { lo, hi });
        }
    }
    if mesh.triangles.is_empty() {
        return Err(RenderError::EmptyMesh);
    }
    let n = mesh.positions.len();
    mesh.check_arrays()?;
    if let Some(s) = &opts.scalar {
        if s.len() != n {
            return Err(RenderError::ScalarLength {
                expected: n,
                got: s.len(),
            });
        }
    }
    Ok(())
}

/// The smallest and largest finite value of `values`; `None` without one.
pub fn finite_range(values: &[f64]) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The text scale for an image of this size: glyphs 8 px below 600 px, 16 px from there.
fn text_scale(width: u32, height: u32) -> u32 {
    if width.min(height) >= 600 {
        2
    } else {
        1
    }
}

/// The NLD interior edges as vertex pairs, in a fixed order.
fn nld_edges(mesh: &IndexedMesh) -> Vec<(u32, u32)> {
    // (edge key, apex) per corner; an interior manifold edge has exactly two.
    let mut half: Vec<(u64, u32)> = mesh
        .triangles
        .iter()
        .flat_map(|t| {
            (0..3).map(move |k| {
                let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                ((u64::from(i.min(j)) << 32) | u64::from(i.max(j)), t[k])
            })
        })
        .collect();
    half.par_sort_unstable();
    let mut out = Vec::new();
    let mut run = 0;
    while run < half.len() {
        let mut end = run;
        while end < half.len() && half[end].0 == half[run].0 {
            end += 1;
        }
        if end - run == 2 {
            let key = half[run].0;
            let (i, j) = ((key >> 32) as u32, key as u32);
            let p = |v: u32| v3(mesh.positions[v as usize]);
            let sum = opposite_angle_sum(p(i), p(j), p(half[run].1), p(half[run + 1].1));
            if is_nld(sum) {
                out.push((i, j));
            }
        }
        run = end;
    }
    out
}

/// The z-buffer of one panel: depth (larger is nearer), triangle and barycentrics per pixel.
struct Frame {
    w: usize,
    h: usize,
    depth: Vec<f64>,
    tri: Vec<u32>,
    bary: Vec<[f64; 3]>,
}

/// Renders one view of a mesh.
///
/// # Errors
/// [`RenderError::InvalidSize`], [`RenderError::InvalidView`], [`RenderError::EmptyMesh`],
/// [`RenderError::Input`] (bad arrays),
/// [`RenderError::ScalarLength`], [`RenderError::InvalidScalarRange`].
///
/// # Performance
/// O(V + F + pixels covered); rasterization is sequential (for determinism), shading runs
/// on rayon over rows. Measured: a 1.3M-face icosphere with a scalar, 10 isolines and NLD
/// edges at 800 x 800 renders in 0.58 s in release on the 2-core build machine (PNG encoding
/// 0.05 s more).
pub fn render(mesh: &IndexedMesh, opts: &RenderOptions) -> Result<Image, RenderError> {
    check_mesh(mesh, opts)?;
    let (width, height) = opts.size;
    let ts = text_scale(width, height);
    let mut canvas = Canvas::new(width, height, BACKGROUND);

    let range = opts
        .scalar
        .as_ref()
        .and_then(|s| opts.scalar_range.or_else(|| finite_range(s)));

    // Layout: title strip on top, legend strip on the right.
    let title_h = if opts.title.is_some() { 8 * ts + 8 } else { 0 };
    let labels = range.map(|(lo, hi)| (format_value(lo), format_value(hi)));
    let legend_w = labels.as_ref().map_or(0, |(a, b)| {
        let bar = 12 * ts as i64;
        (8 + bar + 6 + text_width(a, ts).max(text_width(b, ts)) + 8) as u32
    });
    let area_x = 0i64;
    let area_y = i64::from(title_h);
    let area_w = width.saturating_sub(legend_w).max(1) as usize;
    let area_h = height.saturating_sub(title_h).max(1) as usize;

    // Camera.
    let (az, el) = (opts.view.0.to_radians(), opts.view.1.to_radians());
    let eye = DVec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
    let right = {
        let r = DVec3::Y.cross(eye);
        if r.length() > 1e-9 {
            r.normalize()
        } else {
            DVec3::X
        }
    };
    let up = eye.cross(right);
    let light = (eye + 0.45 * up - 0.3 * right).normalize();

    let mut used = vec![false; mesh.positions.len()];
    for t in &mesh.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (p, _) in mesh.positions.iter().zip(&used).filter(|(_, u)| **u) {
        let p = v3(*p);
        let s = [p.dot(right), p.dot(up)];
        for k in 0..2 {
            lo[k] = lo[k].min(s[k]);
            hi[k] = hi[k].max(s[k]);
        }
    }
    let margin = 0.06;
    let (dx, dy) = (hi[0] - lo[0], hi[1] - lo[1]);
    let fit = |extent: f64, px: usize| {
        if extent > 0.0 {
            px as f64 * (1.0 - 2.0 * margin) / extent
        } else {
            f64::INFINITY
        }
    };
    let mut scale = fit(dx, area_w).min(fit(dy, area_h));
    if !scale.is_finite() {
        scale = 1.0;
    }
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let screen: Vec<[f64; 3]> = mesh
        .positions
        .par_iter()
        .map(|p| {
            let p = v3(*p);
            [
                0.5 * area_w as f64 + (p.dot(right) - cx) * scale,
                0.5 * area_h as f64 - (p.dot(up) - cy) * scale,
                p.dot(eye) * scale,
            ]
        })
        .collect();

    let frame = rasterize(mesh, &screen, area_w, area_h);

    // Normals.
    let face_n: Vec<DVec3> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| v3(mesh.positions[v as usize]));
            (b - a).cross(c - a)
        })
        .collect();
    let vert_n: Vec<DVec3> = if opts.smooth {
        let mut vn = vec![DVec3::ZERO; mesh.positions.len()];
        for (t, n) in mesh.triangles.iter().zip(&face_n) {
            for &v in t {
                vn[v as usize] += *n;
            }
        }
        vn
    } else {
        Vec::new()
    };

    // Per-pixel scalar and shading.
    let scalar = opts.scalar.as_deref();
    let mut values = vec![f64::NAN; area_w * area_h];
    let mut color = vec![BACKGROUND; area_w * area_h];
    values
        .par_chunks_mut(area_w)
        .zip(color.par_chunks_mut(area_w))
        .enumerate()
        .for_each(|(y, (vrow, crow))| {
            for x in 0..area_w {
                let i = y * area_w + x;
                let f = frame.tri[i];
                if f == u32::MAX {
                    continue;
                }
                let t = mesh.triangles[f as usize];
                let b = frame.bary[i];
                let n = if opts.smooth {
                    (vert_n[t[0] as usize] * b[0]
                        + vert_n[t[1] as usize] * b[1]
                        + vert_n[t[2] as usize] * b[2])
                        .normalize_or_zero()
                } else {
                    face_n[f as usize].normalize_or_zero()
                };
                let lambert = 0.3 + 0.7 * n.dot(light).abs();
                let base = match (scalar, range) {
                    (Some(s), Some((lo, hi))) => {
                        let v = s[t[0] as usize] * b[0]
                            + s[t[1] as usize] * b[1]
                            + s[t[2] as usize] * b[2];
                        if v.is_finite() {
                            vrow[x] = v;
                            let u = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                            viridis(u)
                        } else {
                            NO_VALUE
                        }
                    }
                    (Some(_), None) => NO_VALUE,
                    _ => SURFACE,
                };
                crow[x] = base.map(|c| (c * lambert * 255.0).round().clamp(0.0, 254.0) as u8);
            }
        });

    // Isolines: where the level index changes between neighbouring pixels of one surface.
    if let (Some((lo, hi)), true) = (range, opts.isolines > 0) {
        if hi > lo {
            let step = (hi - lo) / (opts.isolines as f64 + 1.0);
            let level = |v: f64| ((v - lo) / step).floor().clamp(0.0, opts.isolines as f64) as i64;
            // Neighbours more than 3 pixels apart in depth lie on different sheets.
            let depth_tol = 3.0;
            let mut mark = vec![false; area_w * area_h];
            for y in 0..area_h {
                for x in 0..area_w {
                    let i = y * area_w + x;
                    let v = values[i];
                    if !v.is_finite() {
                        continue;
                    }
                    let mut cross = |j: usize| {
                        let u = values[j];
                        if u.is_finite()
                            && (frame.depth[i] - frame.depth[j]).abs() < depth_tol
                            && level(u) != level(v)
                        {
                            mark[i] = true;
                            if ts > 1 {
                                mark[j] = true;
                            }
                        }
                    };
                    if x + 1 < area_w {
                        cross(i + 1);
                    }
                    if y + 1 < area_h {
                        cross(i + area_w);
                    }
                }
            }
            for (c, m) in color.iter_mut().zip(&mark) {
                if *m {
                    *c = INK;
                }
            }
        }
    }

    // Wireframe: pixels within half a line width of their triangle's edges.
    if opts.wireframe {
        let half_width = 0.5 * f64::from(ts);
        color
            .par_chunks_mut(area_w)
            .enumerate()
            .for_each(|(y, crow)| {
                for (x, c) in crow.iter_mut().enumerate() {
                    let i = y * area_w + x;
                    let f = frame.tri[i];
                    if f == u32::MAX {
                        continue;
                    }
                    let t = mesh.triangles[f as usize];
                    let p = t.map(|v| screen[v as usize]);
                    let area2 = ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                        - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]))
                        .abs();
                    let b = frame.bary[i];
                    let near = (0..3).any(|k| {
                        let (q, r) = (p[(k + 1) % 3], p[(k + 2) % 3]);
                        let len = ((q[0] - r[0]).powi(2) + (q[1] - r[1]).powi(2)).sqrt();
                        len > 0.0 && b[k] * area2 / len < half_width
                    });
                    if near {
                        *c = WIRE;
                    }
                }
            });
    }

    // NLD edges: red segments, depth-tested with a tolerance so edges on the visible surface
    // win against the triangles beside them.
    if opts.highlight_nld {
        let thick = i64::from(ts);
        for (a, b) in nld_edges(mesh) {
            let (p, q) = (screen[a as usize], screen[b as usize]);
            let len = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            let steps = (2.0 * len).ceil().max(1.0) as usize;
            for s in 0..=steps {
                let f = s as f64 / steps as f64;
                let (x, y, z) = (
                    p[0] + (q[0] - p[0]) * f,
                    p[1] + (q[1] - p[1]) * f,
                    p[2] + (q[2] - p[2]) * f,
                );
                let (px, py) = (x.floor() as i64, y.floor() as i64);
                if px < 0 || py < 0 || px >= area_w as i64 || py >= area_h as i64 {
                    continue;
                }
                let i = py as usize * area_w + px as usize;
                if z + 2.0 < frame.depth[i] {
                    continue;
                }
                for oy in 0..thick {
                    for ox in 0..thick {
                        let (xx, yy) = (px + ox - thick / 2, py + oy - thick / 2);
                        if xx >= 0 && yy >= 0 && xx < area_w as i64 && yy < area_h as i64 {
                            color[yy as usize * area_w + xx as usize] = NLD_RED;
                        }
                    }
                }
            }
        }
    }

    for y in 0..area_h {
        for x in 0..area_w {
            canvas.put(area_x + x as i64, area_y + y as i64, color[y * area_w + x]);
        }
    }

    if let Some(title) = &opts.title {
        let title = fitted(title, ts, width);
        let x = (i64::from(width) - text_width(&title, ts)) / 2;
        canvas.text(x.max(2), 4, &title, ts, INK);
    }

    if let (Some((lo, hi)), Some((lo_s, hi_s))) = (range, labels) {
        let bar_w = 12 * i64::from(ts);
        let bx = i64::from(width) - i64::from(legend_w) + 8;
        let top = area_y + (area_h as f64 * 0.15) as i64;
        let bottom = area_y + (area_h as f64 * 0.85) as i64;
        let bar_h = (bottom - top).max(2);
        for yy in 0..bar_h {
            let u = 1.0 - yy as f64 / (bar_h - 1) as f64;
            let c = viridis(u).map(|c| (c * 255.0).round() as u8);
            canvas.fill_rect(bx, top + yy, bar_w, 1, c);
        }
        // Outline and isoline ticks.
        canvas.fill_rect(bx - 1, top - 1, bar_w + 2, 1, INK);
        canvas.fill_rect(bx - 1, top + bar_h, bar_w + 2, 1, INK);
        canvas.fill_rect(bx - 1, top - 1, 1, bar_h + 2, INK);
        canvas.fill_rect(bx + bar_w, top - 1, 1, bar_h + 2, INK);
        if opts.isolines > 0 && hi > lo && (opts.isolines as u128) * 3 < bar_h.max(0) as u128 {
            for k in 1..=opts.isolines {
                let u = k as f64 / (opts.isolines as f64 + 1.0);
                let yy = top + ((1.0 - u) * (bar_h - 1) as f64).round() as i64;
                canvas.fill_rect(bx, yy, bar_w / 2, 1, INK);
            }
        }
        let lx = bx + bar_w + 6;
        let glyph = 8 * i64::from(ts);
        canvas.text(lx, top - glyph / 2, &hi_s, ts, INK);
        canvas.text(lx, bottom - glyph / 2, &lo_s, ts, INK);
    }

    Ok(Image {
        width,
        height,
        rgb: canvas.rgb,
    })
}

/// Rasterizes all triangles, in order, into a z-buffer of `w x h` pixels.
fn rasterize(mesh: &IndexedMesh, screen: &[[f64; 3]], w: usize, h: usize) -> Frame {
    let mut frame = Frame {
        w,
        h,
        depth: vec![f64::NEG_INFINITY; w * h],
        tri: vec![u32::MAX; w * h],
        bary: vec![[0.0; 3]; w * h],
    };
    for (f, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| screen[v as usize]);
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area2.abs() < 1e-12 {
            continue; // Edge-on: covers no pixel centre.
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as i64).min(frame.w as i64 - 1);
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as i64).min(frame.h as i64 - 1);
        if x1 < 0 || y1 < 0 {
            continue;
        }
        let edge = |p: [f64; 3], q: [f64; 3], x: f64, y: f64| {
            (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
        };
        for y in y0..=y1 as usize {
            let py = y as f64 + 0.5;
            for x in x0..=x1 as usize {
                let px = x as f64 + 0.5;
                let w0 = edge(b, c, px, py) / area2;
                let w1 = edge(c, a, px, py) / area2;
                let w2 = edge(a, b, px, py) / area2;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * a[2] + w1 * b[2] + w2 * c[2];
                let i = y * frame.w + x;
                if z > frame.depth[i] {
                    frame.depth[i] = z;
                    frame.tri[i] = f as u32;
                    frame.bary[i] = [w0, w1, w2];
                }
            }
        }
    }
    frame
}

/// Several views side by side in one image, left to right, top-aligned, each with an optional
/// caption in a strip below. The width is the sum of the panels' widths; the height is the
/// tallest panel's plus the caption strip (present when any caption is given).
///
/// # Errors
/// [`RenderError::NoPanels`], [`RenderError::InvalidSize`] when the whole is too large, and
/// those of [`render`] for each panel.
pub fn render_compare(
    panels: &[(&IndexedMesh, &RenderOptions, Option<&str>)],
) -> Result<Image, RenderError> {
    if panels.is_empty() {
        return Err(RenderError::NoPanels);
    }
    let width: u64 = panels.iter().map(|p| u64::from(p.1.size.0)).sum();
    let max_h = panels.iter().map(|p| p.1.size.1).max().unwrap_or(1);
    let ts = panels
        .iter()
        .map(|p| text_scale(p.1.size.0, p.1.size.1))
        .max()
        .unwrap_or(1);
    let caption_h = if panels.iter().any(|p| p.2.is_some()) {
        8 * ts + 8
    } else {
        0
    };
    let height = u64::from(max_h) + u64::from(caption_h);
    if width == 0 || height == 0 || width * height > MAX_PIXELS || height > u64::from(MAX_SIDE) {
        return Err(RenderError::InvalidSize { width, height });
    }
    let images = panels
        .iter()
        .map(|(m, o, _)| render(m, o))
        .collect::<Result<Vec<_>, _>>()?;
    let mut canvas = Canvas::new(width as u32, height as u32, BACKGROUND);
    let mut x0 = 0i64;
    for (k, (img, (_, _, caption))) in images.iter().zip(panels).enumerate() {
        for y in 0..img.height {
            for x in 0..img.width {
                if let Some(c) = img.pixel(x, y) {
                    canvas.put(x0 + i64::from(x), i64::from(y), c);
                }
            }
        }
        if k > 0 {
            canvas.fill_rect(x0, 0, 1, i64::from(img.height), [170, 170, 170]);
        }
        if let Some(c) = caption {
            let c = fitted(c, ts, img.width);
            let tx = x0 + (i64::from(img.width) - text_width(&c, ts)) / 2;
            canvas.text(tx.max(x0 + 2), i64::from(max_h) + 4, &c, ts, INK);
        }
        x0 += i64::from(img.width);
    }
    Ok(Image {
        width: canvas.width,
        height: canvas.height,
        rgb: canvas.rgb,
    })
}
