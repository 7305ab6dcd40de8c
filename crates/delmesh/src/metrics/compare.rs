//! Comparing a mesh with a reference: relative changes of `r`, volume and area, and the
//! symmetric Hausdorff and mean surface distances (the paper's shape-preservation measures).
//!
//! Distances are exact point-to-triangle distances ([`SurfaceDistance`]) from sample points of
//! each surface to the other: every vertex of the surface, plus `samples` points drawn
//! uniformly by area with a ChaCha8 generator seeded from [`CompareOptions::seed`], one stream
//! per chunk of samples so that the draw does not depend on the number of threads.

use super::{compute, is_valid_triangle, par_chunked, Metrics, QueryHint, Sum, SurfaceDistance};
use crate::geom::{v3, DVec3};
use crate::mesh::{origin_shift, shifted};
use crate::IndexedMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The fewest random samples per surface chosen automatically.
pub const MIN_AUTO_SAMPLES: usize = 100_000;
/// The most random samples per surface chosen automatically.
pub const MAX_AUTO_SAMPLES: usize = 1_000_000;

/// Samples per chunk of work (and per random stream).
const SAMPLE_CHUNK: usize = 1 << 16;

/// How [`compare`] samples the surfaces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompareOptions {
    /// Area-uniform random samples per surface, on top of its vertices. 0 (the default) means
    /// automatic: `max(MIN_AUTO_SAMPLES, 4 x the larger face count)`, at most
    /// `MAX_AUTO_SAMPLES`.
    pub samples: usize,
    /// The seed of the sample generator: the same seed gives the same numbers.
    pub seed: u64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            samples: 0,
            seed: 0x00de_1a07_5eed,
        }
    }
}

impl CompareOptions {
    /// The number of random samples per surface for meshes with these face counts.
    pub fn samples_for(&self, faces_a: usize, faces_b: usize) -> usize {
        if self.samples > 0 {
            self.samples
        } else {
            faces_a
                .max(faces_b)
                .saturating_mul(4)
                .clamp(MIN_AUTO_SAMPLES, MAX_AUTO_SAMPLES)
        }
    }
}

/// How a mesh differs from a reference. Relative distances are fractions of the REFERENCE's
/// bounding box diagonal.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Comparison {
    /// `|r - r_ref| / |r_ref|`; `None` unless both have an `r`.
    pub delta_r: Option<f64>,
    /// `(volume - volume_ref) / |volume_ref|`; `None` unless both are closed and the
    /// reference's volume is not 0.
    pub volume_change_rel: Option<f64>,
    /// `(area - area_ref) / area_ref`; 0 when both areas are 0, infinite (JSON `null`) when
    /// only the reference's is.
    pub area_change_rel: f64,
    /// The symmetric Hausdorff distance: the largest distance from a sample of either surface
    /// to the other surface. Infinite (JSON `null`) when exactly one surface is empty.
    pub hausdorff: f64,
    /// `hausdorff / bbox_diagonal(reference)`.
    pub hausdorff_rel: f64,
    /// The mean of those distances over all samples of both surfaces.
    pub mean_distance: f64,
    /// `mean_distance / bbox_diagonal(reference)`.
    pub mean_distance_rel: f64,
    /// The random samples drawn on each surface (on top of its vertices).
    pub samples_per_surface: usize,
}

/// Compares `mesh` with `reference`. Never panics; empty or invalid triangles are skipped.
///
/// # Performance
/// Builds a [`SurfaceDistance`] for each mesh and runs one exact nearest-point query per
/// sample (about 0.7 us each near the surface at 1M triangles), all in parallel. Two
/// one-million-face tori with the automatic 1M samples per surface: 4.3 s through
/// [`compare_with_metrics`], 7 s with the two `compute` calls, measured on two cores shared
/// with other builds (about 4 s of CPU in all; see `tests/metrics_timing.rs`).
pub fn compare(mesh: &IndexedMesh, reference: &IndexedMesh, opts: &CompareOptions) -> Comparison {
    let (m, r) = rayon::join(|| compute(mesh), || compute(reference));
    compare_with_metrics(mesh, &m, reference, &r, opts)
}

/// [`compare`] for callers that already hold both meshes' [`Metrics`] (from [`compute`] on
/// these same arrays), which it would otherwise compute again.
pub fn compare_with_metrics(
    mesh: &IndexedMesh,
    m: &Metrics,
    reference: &IndexedMesh,
    r: &Metrics,
    opts: &CompareOptions,
) -> Comparison {
    // The samples are barycentric combinations of corners: far from the origin they land off
    // the surface by the spacing of f64s there (a mesh 1e12 from the origin measured 1.1e-4 of
    // its diagonal from itself). Near it, by an exact shift, they do not; `m` and `r` do not
    // depend on the shift.
    near_origin(mesh, reference, |mesh, reference| {
        compare_built(mesh, m, reference, r, opts)
    })
}

/// `f` of `mesh` and `reference` moved near the origin together by an exact shift
/// ([`origin_shift`]), or of the arrays as they are when they need none.
pub(super) fn near_origin<T>(
    mesh: &IndexedMesh,
    reference: &IndexedMesh,
    f: impl FnOnce(&IndexedMesh, &IndexedMesh) -> T,
) -> T {
    let all = mesh.positions.iter().chain(&reference.positions);
    let shift = origin_shift(all.map(|p| DVec3::from_array(*p)));
    if shift != DVec3::ZERO {
        return f(&shifted(mesh, -shift), &shifted(reference, -shift));
    }
    f(mesh, reference)
}

/// [`compare_with_metrics`] once near the origin: both hierarchies built here.
fn compare_built(
    mesh: &IndexedMesh,
    m: &Metrics,
    reference: &IndexedMesh,
    r: &Metrics,
    opts: &CompareOptions,
) -> Comparison {
    let (dm, dr) = rayon::join(
        || SurfaceDistance::new(mesh),
        || SurfaceDistance::new(reference),
    );
    compare_with_parts(mesh, m, &dm, reference, r, &dr, opts)
}

/// [`compare_with_metrics`] for callers that also hold both meshes' [`SurfaceDistance`]s
/// (built on these same arrays): a caller comparing several versions of one mesh with one
/// reference builds the reference's hierarchy once.
pub fn compare_with_parts(
    mesh: &IndexedMesh,
    m: &Metrics,
    dm: &SurfaceDistance,
    reference: &IndexedMesh,
    r: &Metrics,
    dr: &SurfaceDistance,
    opts: &CompareOptions,
) -> Comparison {
    let samples = opts.samples_for(mesh.triangles.len(), reference.triangles.len());
    let (to_ref, to_mesh) = rayon::join(
        || one_way(mesh, dr, samples, opts.seed, 0, true),
        || one_way(reference, dm, samples, opts.seed, 1, true),
    );
    let hausdorff = to_ref.max.max(to_mesh.max);
    let count = to_ref.count + to_mesh.count;
    let mut sum = to_ref.sum;
    sum.merge(to_mesh.sum);
    let mean_distance = if count > 0 {
        sum.value() / count as f64
    } else {
        0.0
    };
    let rel = |x: f64| relative(x, r.bbox_diagonal);
    let delta_r = delta_r(m, r);
    let volume_change_rel = match (m.volume, r.volume) {
        (Some(a), Some(b)) if b != 0.0 => Some((a - b) / b.abs()),
        _ => None,
    };
    let area_change_rel = if r.area > 0.0 {
        (m.area - r.area) / r.area
    } else if m.area == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    Comparison {
        delta_r,
        volume_change_rel,
        area_change_rel,
        hausdorff,
        hausdorff_rel: rel(hausdorff),
        mean_distance,
        mean_distance_rel: rel(mean_distance),
        samples_per_surface: samples,
    }
}

/// `|r - r_ref| / |r_ref|` of a mesh's and a reference's [`Metrics`] ([`Comparison::delta_r`]);
/// `None` unless both have an `r` and the reference's is not 0.
pub fn delta_r(m: &Metrics, r: &Metrics) -> Option<f64> {
    match (m.r, r.r) {
        (Some(a), Some(b)) if b != 0.0 => Some((a - b).abs() / b.abs()),
        _ => None,
    }
}

/// `x` as a fraction of `diag`: 0 for 0, infinite for anything else when `diag` is 0.
pub(super) fn relative(x: f64, diag: f64) -> f64 {
    if diag > 0.0 {
        x / diag
    } else if x == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// The symmetric Hausdorff distance of [`compare_with_parts`] and its fraction of `diag` (the
/// reference's bounding-box diagonal for [`Comparison::hausdorff_rel`]): the same samples and
/// exactly the same value, without the mean distance, so that a sample gets a full query only
/// when it lies beyond the largest distance found so far in its chunk.
///
/// # Performance
/// On a CAD part whose output lies on its input (every sample on a fan's spokes up to
/// rounding), a full query rules out every spoke's box around the point; the simplifier's
/// final measurement of the 1M-face CAD cylinder took 6.7 s of them
/// (docs/simplification.md, "Outputs on the input").
pub fn hausdorff_with_parts(
    mesh: &IndexedMesh,
    dm: &SurfaceDistance,
    reference: &IndexedMesh,
    dr: &SurfaceDistance,
    diag: f64,
    opts: &CompareOptions,
) -> (f64, f64) {
    let samples = opts.samples_for(mesh.triangles.len(), reference.triangles.len());
    let (to_ref, to_mesh) = rayon::join(
        || one_way(mesh, dr, samples, opts.seed, 0, false),
        || one_way(reference, dm, samples, opts.seed, 1, false),
    );
    let hausdorff = to_ref.max.max(to_mesh.max);
    (hausdorff, relative(hausdorff, diag))
}

/// Distances from the samples of one surface to another.
struct OneWay {
    max: f64,
    sum: Sum,
    count: usize,
}

impl OneWay {
    fn add(&mut self, d: f64) {
        self.max = self.max.max(d);
        self.sum.add(d);
        self.count += 1;
    }

    /// Adds the distance from `p` to `to`; without `mean`, only what the largest needs: a
    /// point within the largest so far cannot raise it, and a check says so at the first
    /// triangle within it ([`SurfaceDistance::within_with_hint`]) instead of a full query
    /// (`sum` and `count` are then not kept).
    fn measure(&mut self, to: &SurfaceDistance, p: DVec3, hint: &mut QueryHint, mean: bool) {
        if mean {
            self.add(to.distance_with_hint(p, hint));
        } else if !to.within_with_hint(p, self.max, hint) {
            self.max = self.max.max(to.distance_with_hint(p, hint));
        }
    }

    fn merge(&mut self, o: &OneWay) {
        self.max = self.max.max(o.max);
        self.sum.merge(o.sum);
        self.count += o.count;
    }
}

/// Samples `from` (its vertices and `samples` random points) and measures each sample's
/// distance to `to`. `side` separates the random streams of the two directions.
fn one_way(
    from: &IndexedMesh,
    to: &SurfaceDistance,
    samples: usize,
    seed: u64,
    side: u64,
    mean: bool,
) -> OneWay {
    let pos = &from.positions;
    let n = pos.len();
    // Triangles worth sampling, with their cumulative areas.
    let tris: Vec<[DVec3; 3]> = from
        .triangles
        .iter()
        .filter(|t| is_valid_triangle(t, n))
        .map(|t| t.map(|i| v3(pos[i as usize])))
        .filter(|c| c.iter().all(|p| p.is_finite()))
        .collect();
    let mut used = vec![false; n];
    for t in from.triangles.iter().filter(|t| is_valid_triangle(t, n)) {
        for &i in t {
            used[i as usize] = true;
        }
    }
    let vertices: Vec<DVec3> = pos
        .iter()
        .zip(&used)
        .filter(|(p, &u)| u && p.iter().all(|c| c.is_finite()))
        .map(|(p, _)| v3(*p))
        .collect();
    let mut total = Sum::default();
    let cdf: Vec<f64> = tris
        .iter()
        .map(|[a, b, c]| {
            total.add(crate::geom::triangle_area(*a, *b, *c));
            total.value()
        })
        .collect();
    let total = total.value();
    // All-degenerate surfaces are sampled by triangle instead of by area.
    let by_area = total > 0.0 && total.is_finite();
    let samples = if tris.is_empty() { 0 } else { samples };

    let mut acc = OneWay {
        max: 0.0,
        sum: Sum::default(),
        count: 0,
    };
    let parts = par_chunked(vertices.len(), SAMPLE_CHUNK, |_, range| {
        let mut part = OneWay {
            max: 0.0,
            sum: Sum::default(),
            count: 0,
        };
        let mut hint = QueryHint::default();
        for &p in &vertices[range] {
            part.measure(to, p, &mut hint, mean);
        }
        part
    });
    for p in &parts {
        acc.merge(p);
    }
    let parts = par_chunked(samples, SAMPLE_CHUNK, |chunk, range| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream((side << 48) ^ chunk as u64);
        let mut part = OneWay {
            max: 0.0,
            sum: Sum::default(),
            count: 0,
        };
        // Draw the chunk, then visit it in area order (= mesh order): each triangle lookup is a
        // short forward search in the cumulative areas, and nearby queries reuse the last
        // answer. Sorting iid draws does not change their distribution.
        let mut draws: Vec<(f64, f64, f64)> = range
            .map(|_| (rng.random::<f64>(), rng.random(), rng.random()))
            .collect();
        draws.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        let mut f = 0usize;
        let draws = draws.into_iter().map(|(x, r1, r2)| {
            if by_area {
                f = next_at_or_after(&cdf, f, x * total);
            } else {
                f = ((x * tris.len() as f64) as usize).min(tris.len() - 1);
            }
            (f, r1, r2)
        });
        let mut hint = QueryHint::default();
        for (f, r1, r2) in draws {
            let [a, b, c] = tris[f];
            let s = r1.sqrt();
            let p = a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2);
            part.measure(to, p, &mut hint, mean);
        }
        part
    });
    for p in &parts {
        acc.merge(p);
    }
    acc
}

/// The first index `i >= from` with `cdf[i] > x` (clamped to the last one), by galloping: the
/// cost is logarithmic in the distance walked, so a sorted batch costs O(k log(n / k)).
fn next_at_or_after(cdf: &[f64], from: usize, x: f64) -> usize {
    let last = cdf.len() - 1;
    let (mut lo, mut step) = (from.min(last), 1usize);
    let mut hi = lo;
    while hi < last && cdf[hi] <= x {
        lo = hi;
        hi = (hi + step).min(last);
        step *= 2;
    }
    (lo + cdf[lo..hi].partition_point(|&c| c <= x)).min(last)
}
