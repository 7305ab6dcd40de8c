//! Mesh metrics: counts and topology, the local Delaunay test over all edges, angles and shape
//! quality, volume, area and their ratio `r`, and the Hausdorff distance between two surfaces.
//!
//! These are the quantities the paper reports (its experiments section: NLD edge counts, minimum
//! angles, `r = area / volume`, and the Hausdorff distance to the input, relative to the bounding
//! box diagonal). The JSON keys of [`Report`] are a stable schema, documented key by key in
//! `docs/metrics.md`.
//!
//! Everything here works on the flat arrays of [`IndexedMesh`] and never on the halfedge
//! `mesh::Mesh`: the edge adjacency is rebuilt from sorted edge keys, so these numbers are an
//! independent check of that structure. [`compute`] accepts any arrays without panicking:
//! out-of-range or repeated indices, edges with three or more faces, inconsistent orientation,
//! bow-tie vertices are counted and make `manifold` false.
//!
//! Sums are compensated (Neumaier) and reduced over fixed-size chunks in a fixed order, so the
//! numbers do not depend on the number of threads.

mod compare;
mod distance;
mod hausdorff;
mod topology;

pub use compare::{
    compare, compare_with_metrics, compare_with_parts, delta_r, hausdorff_with_parts,
    CompareOptions, Comparison, MAX_AUTO_SAMPLES, MIN_AUTO_SAMPLES,
};
pub use distance::{QueryHint, SurfaceDistance, LEAF_SIZE};
pub use hausdorff::{
    certified_hausdorff, certified_with_parts, one_sided, CertifiedHausdorff, OneSided,
    HAUSDORFF_TOLERANCE,
};

use crate::geom::{
    is_nld, shape_quality, signed_volume, triangle_angles, v3, DVec3, NLD_TOLERANCE,
};
use crate::IndexedMesh;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;
use std::ops::Range;
use topology::{endpoints, EdgeTable, UnionFind};

/// What [`compute`] measures on one mesh. Serialises to the keys documented in
/// `docs/metrics.md`; angles are in degrees unless the key says radians, lengths, areas and
/// volumes in the mesh's units.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Rows of the position array, referenced or not.
    pub vertices: usize,
    /// Rows of the triangle array, valid or not.
    pub faces: usize,
    /// Undirected edges of the valid triangles.
    pub edges: usize,
    /// Edges with exactly one face.
    pub boundary_edges: usize,
    /// Connected components of the graph of boundary edges (the boundary loops of a manifold).
    pub boundary_loops: usize,
    /// `V - E + F` over the referenced vertices and the valid triangles.
    pub euler_characteristic: i64,
    /// Total genus `(2 components - euler_characteristic - boundary_loops) / 2`, the sum of the
    /// genera of the components; `None` unless `manifold`.
    pub genus: Option<i64>,
    /// Connected components of the valid triangles (joined through shared vertices).
    pub components: usize,
    /// At least one valid triangle, no invalid one, and every edge has exactly two faces that
    /// traverse it in opposite directions (watertight and consistently oriented).
    pub closed: bool,
    /// No invalid triangle, every edge has one or two faces, two faces traverse a shared edge
    /// in opposite directions, and the faces around each vertex form a single fan.
    pub manifold: bool,
    /// Interior edges (exactly two faces) whose opposite-angle sum exceeds `pi + 1e-9`.
    pub nld_edges: usize,
    /// `nld_edges / interior edges`; 0 without interior edges.
    pub nld_fraction: f64,
    /// The largest opposite-angle sum over interior edges, radians; 0 without interior edges.
    pub max_angle_sum: f64,
    /// `max_angle_sum` in degrees.
    pub max_angle_sum_deg: f64,
    /// Interior edges with `cot a + cot b < 0` (opposite angles summing to more than
    /// `pi + 1e-9`) plus boundary edges with `cot a < 0` (opposite angle above `pi/2 + 1e-9`).
    pub negative_cotan_weights: usize,
    /// The smallest interior angle of a valid triangle; 0 without one.
    pub min_angle_deg: f64,
    /// The mean over valid triangles of their smallest angle; 0 without one.
    pub mean_min_angle_deg: f64,
    /// The largest interior angle of a valid triangle; 0 without one.
    pub max_angle_deg: f64,
    /// The fraction of valid triangles whose smallest angle is below 5 degrees.
    pub frac_min_angle_below_5: f64,
    /// The fraction of valid triangles whose smallest angle is below 15 degrees.
    pub frac_min_angle_below_15: f64,
    /// The fraction of valid triangles whose smallest angle is below 30 degrees.
    pub frac_min_angle_below_30: f64,
    /// The smallest shape quality `2 sqrt(3) A / (p h)`; 0 without a valid triangle.
    pub min_quality: f64,
    /// The mean shape quality over valid triangles; 0 without one.
    pub mean_quality: f64,
    /// The enclosed (signed) volume, `sum (1/6) (vi x vj) . vk`; `None` unless `closed`.
    /// Negative when the faces are oriented inwards.
    pub volume: Option<f64>,
    /// The total area of the valid triangles.
    pub area: f64,
    /// `area / volume`; `None` without a volume or when it is 0.
    pub r: Option<f64>,
    /// The diagonal of the bounding box of the referenced vertices; 0 without one.
    pub bbox_diagonal: f64,
    /// The mean length of the edges; 0 without edges.
    pub mean_edge_length: f64,
    /// The shortest edge; 0 without edges.
    pub min_edge_length: f64,
    /// Position rows not referenced by any valid triangle.
    pub isolated_vertices: usize,
    /// Triangle rows with an index out of range or a repeated index; left out of every other
    /// count except `faces`.
    pub invalid_triangles: usize,
    /// Edges with three or more faces.
    pub non_manifold_edges: usize,
    /// Edges with two faces that traverse it in the same direction.
    pub inconsistent_edges: usize,
    /// Referenced vertices whose faces form more than one fan (bow-ties, and the endpoints of
    /// edges with three or more faces).
    pub non_manifold_vertices: usize,
}

/// One mesh's metrics, and optionally how it compares with a reference: the JSON of
/// `delmesh inspect --json`, every key at the top level.
#[derive(Serialize, Clone, Debug)]
pub struct Report {
    /// The mesh's own metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// The comparison with the reference, when there is one.
    #[serde(flatten)]
    pub comparison: Option<Comparison>,
    /// The certified Hausdorff distance to the reference, when asked for
    /// ([`Report::with_certified`]).
    #[serde(flatten)]
    pub certified: Option<CertifiedHausdorff>,
}

impl Report {
    /// Measures `mesh`, and compares it with `reference` when given.
    pub fn new(mesh: &IndexedMesh, reference: Option<&IndexedMesh>, opts: &CompareOptions) -> Self {
        let metrics = compute(mesh);
        let comparison =
            reference.map(|r| compare_with_metrics(mesh, &metrics, r, &compute(r), opts));
        Self {
            metrics,
            comparison,
            certified: None,
        }
    }

    /// The report with the certified Hausdorff distance between `mesh` and `reference`
    /// ([`certified_hausdorff`]; slower than the comparison's estimate).
    pub fn with_certified(self, mesh: &IndexedMesh, reference: &IndexedMesh) -> Self {
        Self {
            certified: Some(certified_hausdorff(mesh, reference)),
            ..self
        }
    }

    /// The report as pretty-printed JSON. Non-finite numbers (a distance to an empty surface)
    /// come out as `null`.
    ///
    /// # Errors
    /// Only if serde_json fails, which these plain structs do not make it do.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }
}

/// Faces per parallel chunk: large enough to amortise, fixed so that results are reproducible.
const CHUNK: usize = 1 << 13;

/// Compensated (Neumaier) summation.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }

    #[inline]
    pub fn merge(&mut self, o: Sum) {
        self.add(o.s);
        self.add(o.c);
    }

    #[inline]
    pub fn value(self) -> f64 {
        self.s + self.c
    }
}

/// Runs `f` over fixed-size chunks of `0..n` in parallel, returning the results in order.
pub(crate) fn par_chunked<T: Send>(
    n: usize,
    chunk: usize,
    f: impl Fn(usize, Range<usize>) -> T + Sync,
) -> Vec<T> {
    (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|c| f(c, c * chunk..((c + 1) * chunk).min(n)))
        .collect()
}

/// Whether a triangle's indices are in range and distinct.
#[inline]
pub(crate) fn is_valid_triangle(t: &[u32; 3], n_vertices: usize) -> bool {
    t.iter().all(|&i| (i as usize) < n_vertices) && t[0] != t[1] && t[1] != t[2] && t[2] != t[0]
}

/// Per-face accumulators.
#[derive(Clone, Copy)]
struct FaceAcc {
    faces: usize,
    min_angle: f64,
    max_angle: f64,
    sum_min_angle: Sum,
    below: [usize; 3],
    min_quality: f64,
    sum_quality: Sum,
    area: Sum,
    volume: Sum,
}

impl FaceAcc {
    const EMPTY: FaceAcc = FaceAcc {
        faces: 0,
        min_angle: f64::INFINITY,
        max_angle: f64::NEG_INFINITY,
        sum_min_angle: Sum { s: 0.0, c: 0.0 },
        below: [0; 3],
        min_quality: f64::INFINITY,
        sum_quality: Sum { s: 0.0, c: 0.0 },
        area: Sum { s: 0.0, c: 0.0 },
        volume: Sum { s: 0.0, c: 0.0 },
    };

    fn merge(&mut self, o: &FaceAcc) {
        self.faces += o.faces;
        self.min_angle = self.min_angle.min(o.min_angle);
        self.max_angle = self.max_angle.max(o.max_angle);
        self.sum_min_angle.merge(o.sum_min_angle);
        for (a, b) in self.below.iter_mut().zip(o.below) {
            *a += b;
        }
        self.min_quality = self.min_quality.min(o.min_quality);
        self.sum_quality.merge(o.sum_quality);
        self.area.merge(o.area);
        self.volume.merge(o.volume);
    }
}

/// Per-edge accumulators.
#[derive(Clone, Copy)]
struct EdgeAcc {
    boundary: usize,
    interior: usize,
    non_manifold: usize,
    inconsistent: usize,
    nld: usize,
    max_angle_sum: f64,
    negative_cotan: usize,
    length: Sum,
    min_length: f64,
}

impl EdgeAcc {
    const EMPTY: EdgeAcc = EdgeAcc {
        boundary: 0,
        interior: 0,
        non_manifold: 0,
        inconsistent: 0,
        nld: 0,
        max_angle_sum: f64::NEG_INFINITY,
        negative_cotan: 0,
        length: Sum { s: 0.0, c: 0.0 },
        min_length: f64::INFINITY,
    };

    fn merge(&mut self, o: &EdgeAcc) {
        self.boundary += o.boundary;
        self.interior += o.interior;
        self.non_manifold += o.non_manifold;
        self.inconsistent += o.inconsistent;
        self.nld += o.nld;
        self.max_angle_sum = self.max_angle_sum.max(o.max_angle_sum);
        self.negative_cotan += o.negative_cotan;
        self.length.merge(o.length);
        self.min_length = self.min_length.min(o.min_length);
    }
}

/// `x` when finite, else 0: the documented value of an empty statistic.
#[inline]
fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// Measures a mesh. Never panics, whatever the arrays hold (see the module doc).
///
/// # Performance
/// O(n): a bucket sort of the `3F` corner edges, parallel passes over faces and edges, and
/// three union-find passes run side by side. One million faces (a closed torus): 0.23 s on one
/// thread, 0.5 s with two threads on a machine shared with other builds (release; see
/// `tests/metrics_timing.rs`).
pub fn compute(mesh: &IndexedMesh) -> Metrics {
    let pos = &mesh.positions;
    let tris = &mesh.triangles;
    let n_vertices = pos.len();
    let valid: Vec<bool> = tris
        .par_iter()
        .map(|t| is_valid_triangle(t, n_vertices))
        .collect();
    let invalid_triangles = valid.iter().filter(|&&ok| !ok).count();

    let mut used = vec![false; n_vertices];
    for (t, _) in tris.iter().zip(&valid).filter(|(_, &ok)| ok) {
        for &i in t {
            used[i as usize] = true;
        }
    }
    let used_vertices = used.iter().filter(|&&u| u).count();
    let (lo, hi) = pos.iter().zip(&used).filter(|(_, &u)| u).fold(
        (DVec3::INFINITY, DVec3::NEG_INFINITY),
        |(lo, hi), (p, _)| (lo.min(v3(*p)), hi.max(v3(*p))),
    );
    let (bbox_diagonal, centre) = if used_vertices > 0 {
        ((hi - lo).length(), 0.5 * (lo + hi))
    } else {
        (0.0, DVec3::ZERO)
    };

    // Faces: angles (kept for the edge pass), quality, area, and volume about the box centre
    // (translation invariant when closed, and better conditioned than about the origin).
    let mut angles = vec![[0.0f64; 3]; tris.len()];
    let limits = [5f64.to_radians(), 15f64.to_radians(), 30f64.to_radians()];
    let face_parts: Vec<FaceAcc> = angles
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let mut acc = FaceAcc::EMPTY;
            for (i, slot) in out.iter_mut().enumerate() {
                let f = c * CHUNK + i;
                if !valid[f] {
                    continue;
                }
                let [a, b, d] = tris[f].map(|i| v3(pos[i as usize]));
                let ang = triangle_angles(a, b, d);
                *slot = ang;
                let min = ang[0].min(ang[1]).min(ang[2]);
                acc.faces += 1;
                acc.min_angle = acc.min_angle.min(min);
                acc.max_angle = acc.max_angle.max(ang[0].max(ang[1]).max(ang[2]));
                acc.sum_min_angle.add(min);
                for (count, limit) in acc.below.iter_mut().zip(limits) {
                    *count += usize::from(min < limit);
                }
                let q = shape_quality(a, b, d);
                acc.min_quality = acc.min_quality.min(q);
                acc.sum_quality.add(q);
                acc.area.add(crate::geom::triangle_area(a, b, d));
                acc.volume
                    .add(signed_volume(a - centre, b - centre, d - centre));
            }
            acc
        })
        .collect();
    let mut fa = FaceAcc::EMPTY;
    for p in &face_parts {
        fa.merge(p);
    }

    // Edges.
    let table = EdgeTable::new(tris, &valid, n_vertices);
    let n_edges = table.len();
    let corner = |c: u64| -> (usize, usize) { ((c / 3) as usize, (c % 3) as usize) };
    let edge_parts: Vec<EdgeAcc> = par_chunked(n_edges, CHUNK, |_, range| {
        let mut acc = EdgeAcc::EMPTY;
        for e in range {
            let run = table.run(e);
            let (u, v) = endpoints(run[0].0);
            let (pu, pv) = (v3(pos[u as usize]), v3(pos[v as usize]));
            let len = (pv - pu).length();
            acc.length.add(len);
            acc.min_length = acc.min_length.min(len);
            let opposite = |c: u64| {
                let (f, k) = corner(c);
                let o = (k + 2) % 3;
                (angles[f][o], v3(pos[tris[f][o] as usize]), tris[f][k] == u)
            };
            match run.len() {
                1 => {
                    acc.boundary += 1;
                    // cot a < 0 exactly when a > pi/2; the angle test with the NLD tolerance
                    // keeps right angles (weight 0 up to round-off) out of the count.
                    let (a, _, _) = opposite(run[0].1);
                    acc.negative_cotan += usize::from(a > FRAC_PI_2 + NLD_TOLERANCE);
                }
                2 => {
                    acc.interior += 1;
                    let (a1, _, fwd1) = opposite(run[0].1);
                    let (a2, _, fwd2) = opposite(run[1].1);
                    acc.inconsistent += usize::from(fwd1 == fwd2);
                    let s = a1 + a2;
                    acc.nld += usize::from(is_nld(s));
                    acc.max_angle_sum = acc.max_angle_sum.max(s);
                    // cot a + cot b = sin(a + b) / (sin a sin b) < 0 exactly when a + b > pi: the
                    // same test as NLD, so cocircular quads (weight 0 up to round-off) count
                    // as neither.
                    acc.negative_cotan += usize::from(is_nld(s));
                }
                _ => acc.non_manifold += 1,
            }
        }
        acc
    });
    let mut ea = EdgeAcc::EMPTY;
    for p in &edge_parts {
        ea.merge(p);
    }

    // Union-find passes, independent of each other: components, boundary loops, vertex fans.
    let ((components, boundary_loops), non_manifold_vertices) = rayon::join(
        || {
            rayon::join(
                || count_components(tris, &valid, &used, n_vertices),
                || count_boundary_loops(&table, n_vertices),
            )
        },
        || count_non_manifold_vertices(tris, &valid, &table, n_vertices),
    );

    let faces_valid = fa.faces;
    let euler_characteristic = used_vertices as i64 - n_edges as i64 + faces_valid as i64;
    let manifold = invalid_triangles == 0
        && ea.non_manifold == 0
        && ea.inconsistent == 0
        && non_manifold_vertices == 0;
    let closed = faces_valid > 0
        && invalid_triangles == 0
        && ea.boundary == 0
        && ea.non_manifold == 0
        && ea.inconsistent == 0;
    let twice_genus = 2 * components as i64 - euler_characteristic - boundary_loops as i64;
    let genus = (manifold && twice_genus >= 0 && twice_genus % 2 == 0).then_some(twice_genus / 2);
    let volume = closed.then(|| fa.volume.value());
    let area = fa.area.value();
    let r = volume.filter(|&v| v != 0.0).map(|v| area / v);
    let per_face = |x: f64| {
        if faces_valid > 0 {
            x / faces_valid as f64
        } else {
            0.0
        }
    };
    let max_angle_sum = finite_or_zero(ea.max_angle_sum);
    Metrics {
        vertices: n_vertices,
        faces: tris.len(),
        edges: n_edges,
        boundary_edges: ea.boundary,
        boundary_loops,
        euler_characteristic,
        genus,
        components,
        closed,
        manifold,
        nld_edges: ea.nld,
        nld_fraction: if ea.interior > 0 {
            ea.nld as f64 / ea.interior as f64
        } else {
            0.0
        },
        max_angle_sum,
        max_angle_sum_deg: max_angle_sum.to_degrees(),
        negative_cotan_weights: ea.negative_cotan,
        min_angle_deg: finite_or_zero(fa.min_angle).to_degrees(),
        mean_min_angle_deg: per_face(fa.sum_min_angle.value()).to_degrees(),
        max_angle_deg: finite_or_zero(fa.max_angle).to_degrees(),
        frac_min_angle_below_5: per_face(fa.below[0] as f64),
        frac_min_angle_below_15: per_face(fa.below[1] as f64),
        frac_min_angle_below_30: per_face(fa.below[2] as f64),
        min_quality: finite_or_zero(fa.min_quality),
        mean_quality: per_face(fa.sum_quality.value()),
        volume,
        area,
        r,
        bbox_diagonal,
        mean_edge_length: if n_edges > 0 {
            ea.length.value() / n_edges as f64
        } else {
            0.0
        },
        min_edge_length: finite_or_zero(ea.min_length),
        isolated_vertices: n_vertices - used_vertices,
        invalid_triangles,
        non_manifold_edges: ea.non_manifold,
        inconsistent_edges: ea.inconsistent,
        non_manifold_vertices,
    }
}

/// Connected components of the valid triangles, through shared vertices.
fn count_components(tris: &[[u32; 3]], valid: &[bool], used: &[bool], n: usize) -> usize {
    let mut uf = UnionFind::new(n);
    for (t, _) in tris.iter().zip(valid).filter(|(_, &ok)| ok) {
        uf.union(t[0], t[1]);
        uf.union(t[1], t[2]);
    }
    (0..n as u32)
        .filter(|&v| used[v as usize] && uf.find(v) == v)
        .count()
}

/// Connected components of the graph of boundary edges.
fn count_boundary_loops(table: &EdgeTable, n: usize) -> usize {
    let mut uf = UnionFind::new(n);
    let mut on_boundary = vec![false; n];
    for e in 0..table.len() {
        let run = table.run(e);
        if run.len() == 1 {
            let (u, v) = endpoints(run[0].0);
            uf.union(u, v);
            on_boundary[u as usize] = true;
            on_boundary[v as usize] = true;
        }
    }
    (0..n as u32)
        .filter(|&v| on_boundary[v as usize] && uf.find(v) == v)
        .count()
}

/// Referenced vertices whose corners fall into more than one fan. Corners `3f + k` of the same
/// vertex are joined across every edge with exactly two faces; a manifold vertex ends with all
/// its corners in one set.
fn count_non_manifold_vertices(
    tris: &[[u32; 3]],
    valid: &[bool],
    table: &EdgeTable,
    n: usize,
) -> usize {
    let mut uf = UnionFind::new(3 * tris.len());
    // The corner of face `f` (from corner entry `c`) that sits at vertex `w`.
    let corner_at = |c: u64, w: u32| -> u32 {
        let f = (c / 3) as usize;
        let k = (c % 3) as usize;
        let k = if tris[f][k] == w { k } else { (k + 1) % 3 };
        (3 * f + k) as u32
    };
    for e in 0..table.len() {
        let run = table.run(e);
        if run.len() == 2 {
            let (u, v) = endpoints(run[0].0);
            uf.union(corner_at(run[0].1, u), corner_at(run[1].1, u));
            uf.union(corner_at(run[0].1, v), corner_at(run[1].1, v));
        }
    }
    let mut fan = vec![u32::MAX; n];
    let mut bad = vec![false; n];
    for (f, t) in tris.iter().enumerate() {
        if !valid[f] {
            continue;
        }
        for (k, &w) in t.iter().enumerate() {
            let root = uf.find((3 * f + k) as u32);
            let slot = &mut fan[w as usize];
            if *slot == u32::MAX {
                *slot = root;
            } else if *slot != root {
                bad[w as usize] = true;
            }
        }
    }
    bad.iter().filter(|&&b| b).count()
}

impl Metrics {
    /// A few human-readable lines for the CLI.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} vertices, {} faces, {} edges ({} boundary, {} loops); {} component(s), Euler {}, {}\n",
            self.vertices,
            self.faces,
            self.edges,
            self.boundary_edges,
            self.boundary_loops,
            self.components,
            self.euler_characteristic,
            match (self.manifold, self.genus) {
                (true, Some(g)) => format!("manifold, genus {g}"),
                _ => "NOT manifold".to_string(),
            }
        );
        if !self.manifold {
            s += &format!(
                "  problems: {} invalid triangles, {} edges with 3+ faces, {} misoriented edges, {} non-manifold vertices\n",
                self.invalid_triangles,
                self.non_manifold_edges,
                self.inconsistent_edges,
                self.non_manifold_vertices
            );
        }
        s += &format!(
            "NLD edges: {} ({:.2}% of interior), max angle sum {:.4} deg, {} negative cotan weights\n",
            self.nld_edges,
            100.0 * self.nld_fraction,
            self.max_angle_sum_deg,
            self.negative_cotan_weights
        );
        s += &format!(
            "angles: min {:.3} deg, mean min {:.3} deg, max {:.3} deg; min angle < 5/15/30 deg: {:.2}%/{:.2}%/{:.2}%; quality min {:.4}, mean {:.4}\n",
            self.min_angle_deg,
            self.mean_min_angle_deg,
            self.max_angle_deg,
            100.0 * self.frac_min_angle_below_5,
            100.0 * self.frac_min_angle_below_15,
            100.0 * self.frac_min_angle_below_30,
            self.min_quality,
            self.mean_quality
        );
        s += &format!("area {:.6e}", self.area);
        match (self.volume, self.r) {
            (Some(v), Some(r)) => s += &format!(", volume {v:.6e}, r = area/volume {r:.6e}"),
            (Some(v), None) => s += &format!(", volume {v:.6e}"),
            _ => s += ", no volume (not closed)",
        }
        s += &format!(
            "; bbox diagonal {:.6e}, edge length mean {:.6e}, min {:.6e}",
            self.bbox_diagonal, self.mean_edge_length, self.min_edge_length
        );
        s
    }
}
