//! Peak polish (not in the paper; issue 4's Hausdorff goal): last, after the exchange and the
//! angle lift, moves the vertices around the farthest spots along their normals, each to the
//! offset that lowers the largest distance of its star, keeping the connectivity.
//!
//! The vertex fit is a least-squares fit: it lowers the distances on the whole and leaves the
//! largest ones where an output edge cuts across a ridge or a valley of the input. On
//! `fertility.off` at 50% the four farthest spots (0.188-0.197% of the diagonal, both
//! directions nearly equal) all sat on output edges, between two output vertices. Moving those
//! two vertices trades the peak against the rest of their stars; a least-squares fit does not
//! make that trade, a search for the smallest largest distance (minimax) does.
//!
//! ```text
//! if the input has more than SAMPLE_CAP samples, or the output more than SAMPLE_CAP edge and
//!     face points (below): stop (no stride: see "Every sample or none")
//! if the output has a CAD fan (a vertex of more than MAX_PATCH_VALENCE spokes): stop
//! J0 <- judge(mesh)                        (the simplifier's sampled Hausdorff distance)
//! samples <- input vertices; per input face its centroid, three inner points, and the points a
//!            sixth and a third along each edge; each assigned to its nearest output face
//! face_max(f) <- the largest distance to the input along f's edges (edge_max: EDGE_POINTS
//!                points, then EDGE_STEPS golden-section steps around the farthest) and at
//!                its inner points
//! repeat at most SWEEPS times:
//!     M <- the largest of face_max and of the samples' distances
//!     hot <- the free corners of the faces whose face_max or whose samples' distance is at
//!            least HOT_FRACTION * M, the farthest stars first, at most MAX_HOT
//!     in parallel, for each hot vertex v against the mesh as the sweep found it:
//!         star(t) <- the largest of: edge_max of its spokes and link edges and its faces'
//!                    inner points with v at p + t n; the distance of each sample assigned to
//!                    its faces to the nearest of them
//!         t_v <- the best of 2 COARSE offsets in [-L, L] (L = min(star(0), MAX_OFFSET_REL
//!                times the shortest spoke)) and 0, refined by GOLDEN_STEPS golden-section
//!                steps around it; kept if star(t_v) < (1 - MIN_GAIN) star(0)
//!     in order, each against the mesh as it is by then: move v by t_v, or by the largest
//!         half of it (up to fit::MAX_HALVINGS halvings) that still lowers star by MIN_GAIN,
//!         passes the fit's move checks and keeps r (below); reassign its star's samples
//!     no vertex moved, or M fell by less than SWEEP_GAIN: stop
//! closed mesh: one ratio step of the fit away from the moved vertices and their rings, kept
//!     when judge grows by at most RATIO_TOLERANCE
//! judge(mesh) > J0: undo everything
//! ```
//!
//! # What a move keeps
//! The fit's checks (`fit::move_ok`, against the faces as they were when the step
//! started): every spoke and link edge locally Delaunay, no star face degenerate, turned more
//! than [`super::fit::MAX_TURN_DEG`], or sharper than its floor (the mesh's smallest angle
//! never drops). Boundary vertices and vertices on feature edges never move. On a closed mesh
//! `|ln(r / r_in)|` (`r = area / volume`, about `delta_r`) stays within [`DELTA_R_LIMIT`] or
//! its value at the start: most peaks are chords cut inside a convex ridge, and moving them out
//! adds volume faster than area (fertility at 20%: `delta_r` 0.0002 -> 0.0085 before the
//! limit). The connectivity does not change, so face ids stay valid through the step.
//!
//! # Why the tracked largest distance never grows
//! A sample's distance is to the face it is assigned to, at least its distance to the output.
//! A move changes only its star's faces: their edges and inner points are measured again, and
//! the samples assigned to them are measured to the nearest star face (an upper bound of their
//! new distance); a sample assigned elsewhere keeps its face, hence a distance no larger. A
//! move is taken only when the star's largest value drops, so the tracked maximum never
//! rises (the ratio step, judged apart, may raise the judge's by 1%). Samples are not a proof:
//! the step is undone when the simplifier's own measurement ends above its start, and under a
//! shape bound when the final (certified) measurement breaks the bound
//! (`PolishOutcome::undo`).
//!
//! # Every sample or none
//! With the samples strided (every 42nd on the 1M-face sphere to 10%) a move lowered what the
//! step saw and raised what it did not: the sampled distance went 1.785e-5 -> 1.814e-5 of the
//! diagonal. Above [`SAMPLE_CAP`] queries (about 95 000 input faces) the step does not run.
//! The input's edges are sampled at a sixth and a third from each end (four points per edge
//! with the twin face's) rather than at their midpoints: with midpoints, a peak of the input
//! edge's distance at a sixth of it was missed on `fandisk.off` at 20% (certified 0.0254% ->
//! 0.0266%, while the sampled distance fell).
//!
//! # Performance
//! One [`SurfaceDistance`] of the output and one exact query per sample and per edge and face
//! point at the start, each climbing from the triangle the previous one found; per hot vertex
//! about `2 COARSE + 2 + GOLDEN_STEPS` evaluations of its star in parallel and one to three in
//! order, each `EDGE_POINTS + 2 + EDGE_STEPS` queries per spoke and four per face, and the
//! samples' point-triangle distances to the star (farthest first, stopping at the first that
//! cannot reach the maximum: a star face moves by at most the vertex's offset). Three judge
//! measurements. Measured in docs/simplification.md, "The peak polish".

use super::bound::point_triangle_distance;
use super::fit::{area_volume, input_area_volume, ratio_step, Mover, MAX_TURN_DEG};
use super::fit::{face_start, fixed_vertices, move_ok, FaceStart, MAX_HALVINGS, MAX_OFFSET_REL};
use super::moved::MovedFrom;
use super::worker::is_fan_centre;
use crate::geom::{doubled_area_vector, v3, DVec3};
use crate::mesh::{EdgeId, FaceId, Mesh, VertexId};
use crate::metrics::SurfaceDistance;
use crate::IndexedMesh;
use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;
use std::time::Instant;

/// The most sweeps over the hot vertices.
pub const SWEEPS: usize = 6;
/// Faces within this fraction of the largest distance make their corners hot.
pub const HOT_FRACTION: f64 = 0.9;
/// The most vertices tried in one sweep.
pub const MAX_HOT: usize = 64;
/// A move must lower its star's largest distance by at least this fraction.
pub const MIN_GAIN: f64 = 1e-4;
/// The most queries each way at the start: above, the step does not run.
pub const SAMPLE_CAP: usize = 1 << 20;
/// Input samples per input face (besides its vertices).
const SAMPLES_PER_FACE: usize = 10;
/// Coarse offsets on each side of 0.
const COARSE: usize = 2;
/// On a closed mesh no move may leave `|ln(r / r_in)|` (about `delta_r`) above this or its
/// value when the step starts (the angle lift's limit, `exchange::LIFT_DELTA_R`).
pub const DELTA_R_LIMIT: f64 = 1e-3;
/// The ratio step after the sweeps is kept when it raises the simplifier's measured distance
/// by at most this fraction.
pub const RATIO_TOLERANCE: f64 = 0.01;
/// A sweep that lowers the largest distance by less than this fraction is the last.
const SWEEP_GAIN: f64 = 1e-3;
/// Golden-section steps after the coarse search.
const GOLDEN_STEPS: usize = 6;
/// Points along an edge for its coarse scan (ends included).
const EDGE_POINTS: usize = 7;
/// Golden-section steps along an edge after its coarse scan.
const EDGE_STEPS: usize = 5;
/// Inner points of an output face, as barycentric weights (normalised when used).
const FACE_INNER: [[f64; 3]; 4] = [
    [1.0, 1.0, 1.0],
    [2.0, 1.0, 1.0],
    [1.0, 2.0, 1.0],
    [1.0, 1.0, 2.0],
];
/// Queries per output face at the start (an edge is shared by two faces).
const FACE_QUERIES: usize = 3 * (EDGE_POINTS + EDGE_STEPS + 2) / 2 + FACE_INNER.len();
/// Samples per parallel task (one chain of queries).
const CHUNK: usize = 64;
/// The golden section's ratio, `(sqrt 5 - 1) / 2`.
const GOLDEN: f64 = 0.618_033_988_749_894_8;
/// Inner points of an input face, as barycentric weights (sixths).
const INNER: [[f64; 3]; 3] = [[4.0, 1.0, 1.0], [1.0, 4.0, 1.0], [1.0, 1.0, 4.0]];

/// What the polish did, and how to undo it.
#[derive(Clone, Debug, Default)]
pub(super) struct PolishOutcome {
    /// Vertices moved.
    pub moved: usize,
    /// Sweeps run.
    pub sweeps: usize,
    /// The largest distance the step tracked, before and after (mesh units).
    pub max_before: f64,
    pub max_after: f64,
    /// Whether the step was undone: the simplifier's sampled distance ended above its start
    /// (or, set by the simplifier, the output was above the shape bound with it).
    pub reverted: bool,
    /// Wall time, in milliseconds.
    pub ms: f64,
    original: MovedFrom,
}

impl PolishOutcome {
    /// Puts every moved vertex back where it was before the step (bit-identical).
    pub fn undo(&mut self, mesh: &mut Mesh) {
        self.original.restore(mesh);
        self.moved = 0;
    }
}

/// The input samples (see the [module docs](self)): the vertices, then ten points per face.
fn input_samples(input: &IndexedMesh) -> Vec<DVec3> {
    let n = input.positions.len();
    let mut out: Vec<DVec3> = input.positions.iter().map(|&p| v3(p)).collect();
    for t in &input.triangles {
        if t.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let p = t.map(|i| v3(input.positions[i as usize]));
        out.push((p[0] + p[1] + p[2]) / 3.0);
        out.extend(INNER.map(|w| (p[0] * w[0] + p[1] * w[1] + p[2] * w[2]) / 6.0));
        // A sixth and a third along each edge from its tail: with the twin face's, an
        // interior edge gets four points, none twice.
        for i in 0..3 {
            let (a, b) = (p[i], p[(i + 1) % 3]);
            out.extend([a + (b - a) / 6.0, a + (b - a) / 3.0]);
        }
    }
    out
}

/// The state of the step: per output face (by id) the largest distance of its edges and inner
/// points, and the samples assigned to it; per sample its distance to its face.
struct Tracked {
    samples: Vec<DVec3>,
    sample_d: Vec<f64>,
    near: Vec<Vec<u32>>,
    face_max: Vec<f64>,
}

impl Tracked {
    fn measure(mesh: &Mesh, input: &IndexedMesh, input_dist: &SurfaceDistance) -> Self {
        let face_ids: Vec<FaceId> = mesh.faces().collect();
        let out = mesh.to_indexed();
        let dist = SurfaceDistance::new(&out);
        let samples = input_samples(input);
        // Each query climbs from the triangle the sample before found (a face's samples are
        // neighbours).
        let dist = &dist;
        let hits: Vec<(f64, u32)> = samples
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut prev = u32::MAX;
                chunk
                    .iter()
                    .map(move |&p| match dist.closest_point_near(p, prev) {
                        Some((_, d, t)) => {
                            prev = t;
                            (d, t)
                        }
                        None => (0.0, u32::MAX),
                    })
            })
            .collect();
        let mut near = vec![Vec::new(); mesh.face_capacity()];
        let mut sample_d = Vec::with_capacity(samples.len());
        for (s, &(d, t)) in hits.iter().enumerate() {
            sample_d.push(d);
            if t != u32::MAX {
                near[face_ids[t as usize].index()].push(s as u32);
            }
        }
        // Each edge once, then each face's inner points.
        let mut edges: Vec<EdgeId> = face_ids
            .iter()
            .flat_map(|&f| mesh.face_halfedges(f).map(|h| h.edge()))
            .collect();
        edges.sort_unstable_by_key(|e| e.0);
        edges.dedup();
        let edge_far: Vec<f64> = edges
            .par_iter()
            .map(|&e| {
                let [a, b] = mesh.edge_vertices(e).map(|v| mesh.position(v));
                let mut hint = u32::MAX;
                edge_max(a, b, input_dist, &mut hint)
            })
            .collect();
        let mut by_edge = vec![0.0; mesh.edge_capacity()];
        for (e, d) in edges.iter().zip(edge_far) {
            by_edge[e.index()] = d;
        }
        let maxes: Vec<(FaceId, f64)> = face_ids
            .par_iter()
            .map(|&f| {
                let mut hint = u32::MAX;
                let inner = inner_max(mesh.face_positions(f), input_dist, &mut hint);
                let far = mesh
                    .face_halfedges(f)
                    .iter()
                    .map(|h| by_edge[h.edge().index()])
                    .fold(inner, f64::max);
                (f, far)
            })
            .collect();
        let mut face_max = vec![0.0; mesh.face_capacity()];
        for (f, d) in maxes {
            face_max[f.index()] = d;
        }
        Self {
            samples,
            sample_d,
            near,
            face_max,
        }
    }

    /// The largest tracked distance.
    fn largest(&self) -> f64 {
        self.face_max
            .iter()
            .chain(&self.sample_d)
            .fold(0.0f64, |m, &d| m.max(d))
    }

    /// After `star`'s vertex moved to `p`: its faces' values (`per_face`, from
    /// [`Star::value`] at `p`), and each of its samples assigned to the nearest of its faces.
    fn moved(&mut self, star: &Star, p: DVec3, per_face: &[f64]) {
        for (i, &(f, _, _)) in star.faces.iter().enumerate() {
            self.face_max[f.index()] = per_face[i];
            self.near[f.index()].clear();
        }
        for &s in &star.samples {
            let q = self.samples[s as usize];
            let mut nearest = (f64::INFINITY, star.faces[0].0);
            for &(f, ib, ic) in &star.faces {
                let d = point_triangle_distance(q, [p, star.ring[ib], star.ring[ic]]);
                if d < nearest.0 {
                    nearest = (d, f);
                }
            }
            self.sample_d[s as usize] = nearest.0;
            self.near[nearest.1.index()].push(s);
        }
    }

    /// A face's largest tracked distance: its edges' and inner points', and its samples'.
    fn face_value(&self, f: FaceId) -> f64 {
        self.near[f.index()]
            .iter()
            .map(|&s| self.sample_d[s as usize])
            .fold(self.face_max[f.index()], f64::max)
    }
}

/// The largest distance to the input along segment `a b`: [`EDGE_POINTS`] points, then
/// [`EDGE_STEPS`] golden-section steps around the farthest (the distance peaks sharply where
/// the segment crosses over a crease of the input, between the points). `hint`: the input
/// triangle the last query found, the next one's start.
fn edge_max(a: DVec3, b: DVec3, dist: &SurfaceDistance, hint: &mut u32) -> f64 {
    let mut at = |s: f64| match dist.closest_point_near(a + (b - a) * s, *hint) {
        Some((_, d, t)) => {
            *hint = t;
            d
        }
        None => 0.0,
    };
    let last = (EDGE_POINTS - 1) as f64;
    let mut best = (f64::NEG_INFINITY, 0);
    for i in 0..EDGE_POINTS {
        let d = at(i as f64 / last);
        if d > best.0 {
            best = (d, i);
        }
    }
    let (lo, hi) = (
        best.1.saturating_sub(1) as f64 / last,
        (best.1 + 1).min(EDGE_POINTS - 1) as f64 / last,
    );
    let (least, _) = golden_min(lo, hi, EDGE_STEPS, |x| -at(x));
    best.0.max(-least)
}

/// A golden-section search for the smallest value of `f` on `[lo, hi]` (exact for a unimodal
/// `f`), `steps` steps after the first two points: the smallest value it saw, and where.
fn golden_min(mut lo: f64, mut hi: f64, steps: usize, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    let (mut x1, mut x2) = (hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    let mut best = if f1 <= f2 { (f1, x1) } else { (f2, x2) };
    for _ in 0..steps {
        let (fx, x) = if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - GOLDEN * (hi - lo);
            f1 = f(x1);
            (f1, x1)
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + GOLDEN * (hi - lo);
            f2 = f(x2);
            (f2, x2)
        };
        if fx < best.0 {
            best = (fx, x);
        }
    }
    best
}

/// The largest distance to the input of face `p`'s inner points.
fn inner_max(p: [DVec3; 3], dist: &SurfaceDistance, hint: &mut u32) -> f64 {
    FACE_INNER
        .iter()
        .map(|w| {
            let x = (p[0] * w[0] + p[1] * w[1] + p[2] * w[2]) / (w[0] + w[1] + w[2]);
            match dist.closest_point_near(x, *hint) {
                Some((_, d, t)) => {
                    *hint = t;
                    d
                }
                None => 0.0,
            }
        })
        .fold(0.0, f64::max)
}

/// A star under evaluation: its ring, its faces, what does not move with `v` (the link
/// edges), and the samples assigned to its faces.
struct Star {
    p0: DVec3,
    normal: DVec3,
    /// The ring's vertices' positions.
    ring: Vec<DVec3>,
    /// Per face: its id and its two other corners as indices into `ring` (counter-clockwise
    /// after `v`).
    faces: Vec<(FaceId, usize, usize)>,
    /// Per face: the largest distance along its link edge.
    link_max: Vec<f64>,
    /// Per spoke, then per face: the input triangle found last (the next query's start).
    hints: Vec<u32>,
    samples: Vec<u32>,
    /// Per spoke: its largest distance at the last evaluation.
    spoke_max: Vec<f64>,
}

impl Star {
    fn new(mesh: &Mesh, v: VertexId, tracked: &Tracked, input_dist: &SurfaceDistance) -> Self {
        let p0 = mesh.position(v);
        let mut ring_ids: Vec<VertexId> = Vec::new();
        let mut ring = Vec::new();
        let mut faces = Vec::new();
        let mut normal = DVec3::ZERO;
        let mut samples = Vec::new();
        let mut link_max = Vec::new();
        let mut slot =
            |u: VertexId, ring: &mut Vec<DVec3>| match ring_ids.iter().position(|&x| x == u) {
                Some(i) => i,
                None => {
                    ring_ids.push(u);
                    ring.push(mesh.position(u));
                    ring.len() - 1
                }
            };
        let mut hint = u32::MAX;
        for f in mesh.vertex_faces(v) {
            let vs = mesh.face_vertices(f);
            let k = vs.iter().position(|&u| u == v).unwrap_or(0);
            let ib = slot(vs[(k + 1) % 3], &mut ring);
            let ic = slot(vs[(k + 2) % 3], &mut ring);
            let (b, c) = (ring[ib], ring[ic]);
            normal += doubled_area_vector(p0, b, c);
            faces.push((f, ib, ic));
            samples.extend_from_slice(&tracked.near[f.index()]);
            link_max.push(edge_max(b, c, input_dist, &mut hint));
        }
        // Farthest first: `value` stops at the first that cannot reach its maximum.
        samples.sort_by(|&a: &u32, &b: &u32| {
            tracked.sample_d[b as usize].total_cmp(&tracked.sample_d[a as usize])
        });
        let hints = vec![u32::MAX; ring.len() + faces.len()];
        let spoke_max = vec![0.0; ring.len()];
        Self {
            p0,
            normal: normal.normalize_or_zero(),
            ring,
            faces,
            link_max,
            hints,
            samples,
            spoke_max,
        }
    }

    /// The star's area and signed volume (the faces' terms of the mesh's) with `v` at `p`.
    fn area_volume(&self, p: DVec3) -> (f64, f64) {
        self.faces
            .iter()
            .fold((0.0, 0.0), |(a, vol), &(_, ib, ic)| {
                let (b, c) = (self.ring[ib], self.ring[ic]);
                (
                    a + 0.5 * doubled_area_vector(p, b, c).length(),
                    vol + p.dot(b.cross(c)) / 6.0,
                )
            })
    }

    /// The star's largest distance with `v` at `p`; `per_face` gets each face's largest
    /// distance to the input (edges and inner points).
    fn value(
        &mut self,
        p: DVec3,
        tracked: &Tracked,
        input_dist: &SurfaceDistance,
        per_face: &mut Vec<f64>,
    ) -> f64 {
        let n_ring = self.ring.len();
        for (i, &u) in self.ring.iter().enumerate() {
            self.spoke_max[i] = edge_max(p, u, input_dist, &mut self.hints[i]);
        }
        per_face.clear();
        let mut far = 0.0f64;
        for (i, &(_, ib, ic)) in self.faces.iter().enumerate() {
            let (b, c) = (self.ring[ib], self.ring[ic]);
            let inner = inner_max([p, b, c], input_dist, &mut self.hints[n_ring + i]);
            let face = inner
                .max(self.spoke_max[ib])
                .max(self.spoke_max[ic])
                .max(self.link_max[i]);
            per_face.push(face);
            far = far.max(face);
        }
        // A sample was within `sample_d` of a star face, whose points have moved by at most
        // `|p - p0|` since: it cannot be farther than their sum.
        let moved = (p - self.p0).length();
        for &s in &self.samples {
            if tracked.sample_d[s as usize] + moved <= far {
                break;
            }
            let q = tracked.samples[s as usize];
            let d = self
                .faces
                .iter()
                .map(|&(_, ib, ic)| point_triangle_distance(q, [p, self.ring[ib], self.ring[ic]]))
                .fold(f64::INFINITY, f64::min);
            far = far.max(d);
        }
        far
    }
}

/// The offset of `v` along its star's normal with the smallest star value, found by
/// [`COARSE`] offsets on each side and [`GOLDEN_STEPS`] golden-section steps around the best;
/// `None` when none lowers the value by [`MIN_GAIN`].
fn best_offset(
    mesh: &Mesh,
    v: VertexId,
    tracked: &Tracked,
    input_dist: &SurfaceDistance,
) -> Option<f64> {
    let mut star = Star::new(mesh, v, tracked, input_dist);
    if star.normal == DVec3::ZERO {
        return None;
    }
    let mut per_face = Vec::new();
    let f0 = star.value(star.p0, tracked, input_dist, &mut per_face);
    let shortest = star
        .ring
        .iter()
        .map(|&u| (u - star.p0).length())
        .fold(f64::INFINITY, f64::min);
    // `v` starts within `f0` of the input, so beyond `2 f0` it alone would be farther than the
    // star is now; the search stays within `f0` (and the fit's clamp on a move).
    let reach = f0.min(MAX_OFFSET_REL * shortest);
    // NaN (a degenerate star) or 0: nothing to search.
    if reach.is_nan() || reach <= 0.0 {
        return None;
    }
    let mut eval = |t: f64| {
        let p = star.p0 + star.normal * t;
        star.value(p, tracked, input_dist, &mut per_face)
    };
    let mut best = (f0, 0.0);
    for i in 0..=2 * COARSE {
        if i == COARSE {
            continue;
        }
        let t = reach * (i as f64 / COARSE as f64 - 1.0);
        let f = eval(t);
        if f < best.0 {
            best = (f, t);
        }
    }
    let cell = reach / COARSE as f64;
    let refined = golden_min(best.1 - cell, best.1 + cell, GOLDEN_STEPS, &mut eval);
    if refined.0 < best.0 {
        best = refined;
    }
    (best.0 < (1.0 - MIN_GAIN) * f0).then_some(best.1)
}

/// The free corners of the faces within [`HOT_FRACTION`] of the largest tracked distance,
/// the farthest stars first, at most [`MAX_HOT`].
fn hot_vertices(mesh: &Mesh, tracked: &Tracked, fixed: &[bool]) -> Vec<VertexId> {
    let level = HOT_FRACTION * tracked.largest();
    let mut hot: Vec<(f64, VertexId)> = Vec::new();
    let mut seen = vec![false; mesh.vertex_capacity()];
    for f in mesh.faces() {
        if tracked.face_value(f) < level {
            continue;
        }
        for u in mesh.face_vertices(f) {
            if !fixed[u.index()] && !std::mem::replace(&mut seen[u.index()], true) {
                let key = mesh
                    .vertex_faces(u)
                    .map(|g| tracked.face_value(g))
                    .fold(0.0, f64::max);
                hot.push((key, u));
            }
        }
    }
    hot.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1 .0.cmp(&b.1 .0)));
    hot.truncate(MAX_HOT);
    hot.into_iter().map(|(_, v)| v).collect()
}

/// The move checks' reference, taken when the step starts.
struct Checks {
    start: FaceStart,
    cos_turn: f64,
    /// On a closed mesh: the input's area and volume, the mesh's now, and the largest
    /// `|ln(r / r_in)|` a move may leave (see [`DELTA_R_LIMIT`]).
    ratio: Option<Ratio>,
}

/// The `r = area / volume` a move must keep.
struct Ratio {
    input: (f64, f64),
    now: (f64, f64),
    limit: f64,
}

impl Ratio {
    fn gap(&self, (a, v): (f64, f64)) -> f64 {
        ((a / self.input.0) / (v / self.input.1)).ln()
    }
}

/// Moves `v` by `t` along its star's normal, or by the largest half of it (up to
/// [`MAX_HALVINGS`] halvings) that lowers its star's value by [`MIN_GAIN`] and passes the
/// checks, against the mesh as it is; updates `tracked`. Returns the old position when moved.
fn try_move(
    mesh: &mut Mesh,
    v: VertexId,
    mut t: f64,
    tracked: &mut Tracked,
    input_dist: &SurfaceDistance,
    checks: &mut Checks,
) -> Option<DVec3> {
    let mut star = Star::new(mesh, v, tracked, input_dist);
    let mut per_face = Vec::new();
    let f0 = star.value(star.p0, tracked, input_dist, &mut per_face);
    for _ in 0..=MAX_HALVINGS {
        let p = star.p0 + star.normal * t;
        let f = star.value(p, tracked, input_dist, &mut per_face);
        // The area and volume with the move, on a closed mesh.
        let now = checks.ratio.as_ref().map(|r| {
            let (a0, v0) = star.area_volume(star.p0);
            let (a1, v1) = star.area_volume(p);
            (r.now.0 - a0 + a1, r.now.1 - v0 + v1)
        });
        let keeps_r = match (&checks.ratio, now) {
            (Some(r), Some(now)) => r.gap(now).abs() <= r.limit,
            _ => true,
        };
        if f < (1.0 - MIN_GAIN) * f0
            && keeps_r
            && move_ok(mesh, &checks.start, checks.cos_turn, v, p)
        {
            if let (Some(r), Some(now)) = (checks.ratio.as_mut(), now) {
                r.now = now;
            }
            mesh.set_position(v, p);
            tracked.moved(&star, p, &per_face);
            return Some(star.p0);
        }
        t *= 0.5;
    }
    None
}

/// One ratio step of the fit on a closed `mesh` (the smallest offsets along the normals that
/// bring `r = area / volume` back to the input's), away from the vertices the sweeps moved and
/// their rings; kept when `judge` finds the output at most [`RATIO_TOLERANCE`] farther than
/// `judged` (the value before it), which it returns updated.
fn ratio_correction(
    mesh: &mut Mesh,
    input: &IndexedMesh,
    fixed: &[bool],
    checks: Checks,
    original: &mut Vec<Option<DVec3>>,
    judge: &dyn Fn(&Mesh) -> f64,
    judged: f64,
) -> f64 {
    let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
    let cap = mesh.vertex_capacity();
    // The peaks' vertices and their rings stay: the correction goes where the distance is
    // below the peaks.
    let mut fixed = fixed.to_vec();
    for v in mesh.vertices().filter(|v| original[v.index()].is_some()) {
        fixed[v.index()] = true;
        for u in mesh.one_ring(v) {
            fixed[u.index()] = true;
        }
    }
    let fixed = &fixed[..];
    let (mut t, mut normal) = (vec![0.0; cap], vec![DVec3::ZERO; cap]);
    if !ratio_step(
        mesh,
        &faces,
        fixed,
        input_area_volume(input),
        &mut t,
        &mut normal,
    ) {
        return judged;
    }
    let before: Vec<(VertexId, DVec3)> = mesh.vertices().map(|v| (v, mesh.position(v))).collect();
    let mut mover = Mover {
        fixed,
        start: checks.start,
        cos_turn: checks.cos_turn,
        h_abs: f64::INFINITY,
        original: original.clone(),
    };
    mover.apply(mesh, &t, &normal);
    let after = judge(mesh);
    if after <= (1.0 + RATIO_TOLERANCE) * judged {
        *original = mover.original;
        return after;
    }
    for (v, p) in before {
        mesh.set_position(v, p);
    }
    judged
}

/// Polishes the peaks of the simplified `mesh` against `input` (see the [module docs](self)).
/// `features`: the output's feature edges (their vertices never move). `judge`: the
/// simplifier's own measure of the distance (the sampled Hausdorff distance); the step is
/// undone when it ends farther by that measure than it started.
pub(super) fn polish(
    mesh: &mut Mesh,
    input: &IndexedMesh,
    input_dist: &SurfaceDistance,
    features: Option<&HashSet<(u32, u32)>>,
    judge: &dyn Fn(&Mesh) -> f64,
) -> PolishOutcome {
    let t0 = Instant::now();
    let fixed = fixed_vertices(mesh, features);
    let mut outcome = PolishOutcome::default();
    // Every sample or none: strided samples let a move raise the distance where none looks
    // (the 1M-face sphere to 10%: 1.785e-5 -> 1.814e-5 of the diagonal with a stride of 42).
    let queries = (input.positions.len() + SAMPLES_PER_FACE * input.triangles.len())
        .max(FACE_QUERIES * mesh.n_faces());
    // Nor on CAD fans: each query near their slivers tests thousands of them, and the fan's
    // centre, which never moves, holds the distance there (a 60k-face CAD cylinder to 10%:
    // 0.8 s without the step, 23.5 s with it, nothing moved).
    let fans = mesh.vertices().any(|v| is_fan_centre(mesh, v));
    if queries > SAMPLE_CAP || fans || mesh.vertices().all(|v| fixed[v.index()]) {
        outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
        return outcome;
    }
    let judged_before = judge(mesh);
    let mut tracked = Tracked::measure(mesh, input, input_dist);
    let closed = !mesh.vertices().any(|v| mesh.is_boundary_vertex(v));
    let ratio = closed.then(|| {
        let (input, now) = (input_area_volume(input), area_volume(mesh));
        let mut r = Ratio {
            input,
            now,
            limit: 0.0,
        };
        r.limit = r.gap(now).abs().max(DELTA_R_LIMIT);
        r
    });
    let mut checks = Checks {
        start: face_start(mesh),
        cos_turn: MAX_TURN_DEG.to_radians().cos(),
        ratio: ratio.filter(|r| r.limit.is_finite()),
    };
    let mut original: Vec<Option<DVec3>> = vec![None; mesh.vertex_capacity()];
    outcome.max_before = tracked.largest();
    for _ in 0..SWEEPS {
        outcome.sweeps += 1;
        let hot = hot_vertices(mesh, &tracked, &fixed);
        // Each hot vertex's best offset against the mesh as the sweep found it (in
        // parallel), then each taken in turn against the mesh as it is by then.
        let offsets: Vec<Option<f64>> = hot
            .par_iter()
            .map(|&v| best_offset(mesh, v, &tracked, input_dist))
            .collect();
        let before = tracked.largest();
        let mut moved_any = false;
        for (&v, t) in hot.iter().zip(offsets) {
            let Some(t) = t else {
                continue;
            };
            if let Some(p0) = try_move(mesh, v, t, &mut tracked, input_dist, &mut checks) {
                original[v.index()].get_or_insert(p0);
                moved_any = true;
            }
        }
        if !moved_any || tracked.largest() > (1.0 - SWEEP_GAIN) * before {
            break;
        }
    }
    outcome.max_after = tracked.largest();
    if !original.iter().any(Option::is_some) {
        outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
        return outcome;
    }
    let mut judged = judge(mesh);
    if closed {
        // The moves keep r within DELTA_R_LIMIT; the fit's ratio step brings it back closer.
        judged = ratio_correction(mesh, input, &fixed, checks, &mut original, judge, judged);
    }
    outcome.original = MovedFrom::collect(mesh, &original);
    outcome.moved = outcome.original.count_moved(mesh);
    if judged > judged_before {
        outcome.undo(mesh);
        outcome.reverted = true;
    }
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::icosphere;
    use std::cell::Cell;

    /// The simplifier's judge: the sampled Hausdorff distance of `mesh` to `input`.
    fn sampled<'a>(
        input: &'a IndexedMesh,
        input_dist: &'a SurfaceDistance,
    ) -> impl Fn(&Mesh) -> f64 + 'a {
        move |mesh: &Mesh| {
            let output = mesh.to_indexed();
            let dm = SurfaceDistance::new(&output);
            let opts = crate::metrics::CompareOptions::default();
            crate::metrics::hausdorff_with_parts(&output, &dm, input, input_dist, 1.0, &opts).1
        }
    }

    fn smallest_angle(mesh: &Mesh) -> f64 {
        crate::metrics::compute(&mesh.to_indexed()).min_angle_deg
    }

    /// A perturbed torus simplified to 20% without the polish: the fit's output, whose
    /// largest distances sit on a few edges.
    fn simplified_torus() -> (IndexedMesh, Mesh) {
        use crate::generate::{generate, GenerateOptions, Kind};
        let opts = GenerateOptions {
            faces: 4000,
            ..Default::default()
        };
        let input = generate(Kind::PerturbedTorus, &opts);
        let mut mesh = Mesh::from_indexed(&input).expect("torus builds");
        let opts = super::super::SimplifyOptions {
            target: super::super::Target::Ratio(0.2),
            polish_peaks: false,
            quality_retry: false,
            ..Default::default()
        };
        super::super::simplify(&mut mesh, &opts).expect("simplify");
        (input, mesh)
    }

    /// The polish lowers the peaks of the fit's output, by its own measure and by the
    /// simplifier's; the mesh stays valid and Delaunay, its smallest angle does not drop, and
    /// the same input gives the same positions.
    #[test]
    fn the_polish_lowers_the_peaks_of_a_fitted_output() {
        let (input, start) = simplified_torus();
        let input_dist = SurfaceDistance::new(&input);
        let mut mesh = start.clone();
        let angle = smallest_angle(&mesh);
        let judge = sampled(&input, &input_dist);
        let before = judge(&mesh);
        let out = polish(&mut mesh, &input, &input_dist, None, &judge);
        assert!(out.moved > 0 && !out.reverted, "{out:?}");
        assert!(out.max_after < 0.95 * out.max_before, "{out:?}");
        assert!(
            judge(&mesh) < 0.95 * before,
            "{} -> {}",
            before,
            judge(&mesh)
        );
        mesh.validate().expect("valid");
        assert_eq!(crate::metrics::compute(&mesh.to_indexed()).nld_edges, 0);
        assert!(smallest_angle(&mesh) >= angle - 1e-9);
        assert_eq!(mesh.n_vertices(), start.n_vertices());
        let mut again = start.clone();
        polish(&mut again, &input, &input_dist, None, &judge);
        let positions = |m: &Mesh| m.vertices().map(|v| m.position(v)).collect::<Vec<_>>();
        assert_eq!(positions(&mesh), positions(&again));
    }

    /// A judge that finds the polished mesh farther undoes the step, bit for bit.
    #[test]
    fn a_judge_that_finds_the_output_farther_undoes_the_step() {
        let (input, start) = simplified_torus();
        let input_dist = SurfaceDistance::new(&input);
        let mut mesh = start.clone();
        let calls = Cell::new(0.0);
        let judge = |_: &Mesh| {
            calls.set(calls.get() + 1.0);
            calls.get()
        };
        let out = polish(&mut mesh, &input, &input_dist, None, &judge);
        assert!(out.reverted && out.moved == 0, "{out:?}");
        assert!(calls.get() >= 2.0);
        for v in start.vertices() {
            assert_eq!(mesh.position(v), start.position(v));
        }
    }

    /// Fixed vertices never move: a mesh whose vertices are all on feature edges is left alone.
    #[test]
    fn vertices_on_feature_edges_stay() {
        let input = icosphere(4);
        let input_dist = SurfaceDistance::new(&input);
        let mut mesh = Mesh::from_indexed(&icosphere(1)).expect("icosphere builds");
        let features: HashSet<(u32, u32)> = mesh
            .edges()
            .map(|e| {
                let [a, b] = mesh.edge_vertices(e);
                (a.0.min(b.0), a.0.max(b.0))
            })
            .collect();
        let judge = sampled(&input, &input_dist);
        let out = polish(&mut mesh, &input, &input_dist, Some(&features), &judge);
        assert_eq!((out.moved, out.sweeps), (0, 0), "{out:?}");
    }

    /// A segment over a valley of the input: the distance peaks sharply above the crease,
    /// between the coarse points; the golden-section steps find the peak.
    #[test]
    fn edge_max_finds_the_peak_over_a_crease_between_its_points() {
        // The valley z = |x| (x in [-2, 2], y in [-2, 2]).
        let valley = IndexedMesh {
            positions: vec![
                [-2.0, -2.0, 2.0],
                [-2.0, 2.0, 2.0],
                [0.0, -2.0, 0.0],
                [0.0, 2.0, 0.0],
                [2.0, -2.0, 2.0],
                [2.0, 2.0, 2.0],
            ],
            triangles: vec![[0, 2, 3], [0, 3, 1], [2, 4, 5], [2, 5, 3]],
        };
        let dist = SurfaceDistance::new(&valley);
        // At height h above the crease the distance is (h - |x|) / sqrt 2 for |x| < h.
        let h = 0.5;
        let (a, b) = (DVec3::new(-0.55, 0.0, h), DVec3::new(0.6, 0.0, h));
        let peak = h / 2f64.sqrt();
        let coarse = (0..EDGE_POINTS)
            .map(|i| dist.distance(a + (b - a) * (i as f64 / (EDGE_POINTS - 1) as f64)))
            .fold(0.0, f64::max);
        let mut hint = u32::MAX;
        let found = edge_max(a, b, &dist, &mut hint);
        assert!(
            coarse < peak - 0.015,
            "the coarse points alone: {coarse} of {peak}"
        );
        assert!(
            found <= peak + 1e-12 && found > peak - 2e-3,
            "{found} of {peak}"
        );
    }
}
