//! Vertex fitting after the removals: moves output vertices off the input surface, along their
//! normals, so that the simplified surface is split across the input instead of inscribed in
//! it. Not in the paper (Algorithm 2, section 3.3, keeps every output vertex an input vertex);
//! it answers the shape gap of issue 4. `SimplifyOptions::fit_vertices = false` skips it.
//!
//! # Why
//!
//! Hollow patching keeps the surviving vertices where they were, on the input surface. On a
//! curved region the output is then an inscribed polyhedron: all of it lies on one side of the
//! input, and the Hausdorff distance is the full sagitta of the largest face. Moving each vertex
//! outward by about half the sagitta splits the error on both sides, as quadric-based
//! simplifiers do by placing their vertices off the surface.
//!
//! # The fit: a least-squares fit of input samples, per vertex along its normal
//!
//! ```text
//! samples    <- input vertices (weight: a third of their faces' area), plus input face
//!               centroids when the input has fewer than 8 vertices per output vertex
//! repeat ROUNDS times:
//!     for each sample p (in parallel): its closest output point q on face f, the barycentrics
//!         b of q, and the residual r_p = n_f . (p - q)          (exact BVH query)
//!     for four points q per output face f (centroid, and barycentrics (2/3, 1/6, 1/6) and
//!         its rotations): their closest input point p, r = n_f . (p - q), weight area / 4
//!     weights w_p <- area * (1 + (r_p / rms(r))^2)     (leaning towards the largest distances)
//!     n_v <- area-weighted output normal at v; t_v <- 0 for every vertex
//!     SOLVE_ITERS times (Richardson, preconditioned by D_v = sum_p w_p b_v):
//!         r'_p <- r_p - sum_i b_i t_i (n_i . n_f)
//!         t_v  <- t_v + sum_p w_p b_v r'_p / D_v          (fixed vertices keep t_v = 0)
//!     for each free vertex v, in order: try v + t_v n_v, halving t_v up to MAX_HALVINGS
//!         times until the move passes the checks below; otherwise v stays
//! ```
//!
//! This minimises `sum_p w_p (signed distance)^2` over offsets along the normals, linearised at
//! the current correspondence, in both directions the Hausdorff measure samples. The
//! output-to-input samples were added when, with input samples only, the largest distance on
//! elephant moved into output faces that bridge a concave region, which no input sample sees;
//! measurements of the variants in docs/simplification.md (Vertex fitting). (`D^-1 A` has its eigenvalues in `(0, 1]`, Gershgorin on rows that
//! sum to `D`, so the unrelaxed iteration converges.) A quadric of planes per vertex was the
//! alternative: it measures the distance of the *vertex* to the input's tangent planes, not of
//! the output's faces to the input's points, which is what the Hausdorff distance and the
//! volume (delta_r) see. On a crease of the input where the output already lies on both
//! planes the residuals are zero and the crease vertex stays put: fandisk without a feature
//! angle is measured in docs/simplification.md.
//!
//! # What a move must keep (checked for each move, against the mesh as it is)
//!
//! Moving `v` changes only the triangles of its star, hence only the opposite angles of its
//! spokes and of its link edges. A move is accepted only if:
//! - every spoke and every link edge stays locally Delaunay by the metrics' own test
//!   ([`crate::geom::is_nld`] of [`crate::geom::opposite_angle_sum`], pi + 1e-9);
//! - no star triangle becomes degenerate ([`Mesh::is_degenerate_triangle`]) or turns more than
//!   [`MAX_TURN_DEG`] from its normal before fitting (so none turns over);
//! - no star triangle's smallest angle falls below `min(a0, max(0.9 a0, m0))`, `a0` being its
//!   smallest angle before fitting and `m0` the mesh's smallest angle before fitting: the
//!   mesh's smallest angle never decreases, and no triangle loses more than a tenth of its own.
//!
//! Fixed vertices: boundary vertices (when `lock_boundary`, and always without it since such
//! meshes are refused upstream), and every vertex on a feature edge when a feature angle is set
//! (corners are locked by the simplifier; a vertex on a feature line is skipped rather than
//! slid along it).
//!
//! # The shape bound and the fall-back
//!
//! With `max_hausdorff_rel`, no offset exceeds half the bound. After the rounds, the largest
//! distance of every `k`-th input sample (at most [`ESTIMATE_SAMPLES`] of them) and the largest
//! offset (an output vertex that started on the input is at
//! most its offset away from it) are compared with the largest sample distance before fitting;
//! when the fit made that estimate worse, every move is undone (the positions restored
//! bit-identical). The simplifier then measures the exact Hausdorff distance and, when it is
//! above the bound, undoes the fit and measures again ([`FitOutcome::undo`]).
//!
//! # Performance
//!
//! One [`SurfaceDistance`] over the input (`O(n log n)`); each round builds one over the output
//! (`O(m log m)`) and runs one exact closest-point query per sample (`O(n log m + m log n)`,
//! rayon); the solve (parallel residuals) and the checks are `O(n)` and `O(m)`. Hand-written
//! on top of [`SurfaceDistance`] (the metrics' own exact query) rather than a crate: the
//! work is the correspondence, and that structure is already here. Measured in docs/simplification.md (1M-face sphere to 10%).

use crate::geom::{
    barycentric_in_triangle, doubled_area_vector, is_nld, opposite_angle_sum, triangle_angles, v3,
    DVec3,
};
use crate::mesh::{FaceId, Mesh, VertexId};
use crate::metrics::SurfaceDistance;
use crate::IndexedMesh;
use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;
use std::time::Instant;

/// Correspondence-solve-move rounds.
pub const ROUNDS: usize = 2;
/// Richardson iterations of the least-squares solve per round.
pub const SOLVE_ITERS: usize = 12;
/// Halvings of a refused move before the vertex is left where it is.
pub const MAX_HALVINGS: usize = 4;
/// The most a star triangle may turn from its normal before fitting, in degrees.
pub const MAX_TURN_DEG: f64 = 30.0;
/// Offsets are clamped to this fraction of the vertex's shortest spoke.
const MAX_OFFSET_REL: f64 = 0.25;
/// Face centroids join the samples below this many input vertices per output vertex.
const CENTROIDS_BELOW: usize = 8;
/// The most samples of the distance estimates before and after fitting.
pub const ESTIMATE_SAMPLES: usize = 100_000;
/// Samples per parallel chunk.
const CHUNK: usize = 4096;

/// What one fit did, and how to undo it.
#[derive(Clone, Debug, Default)]
pub struct FitOutcome {
    /// Vertices at a position other than their input position.
    pub moved: usize,
    /// Wall time, in milliseconds.
    pub ms: f64,
    /// Whether the fit undid itself (its estimate of the distance got worse).
    pub reverted: bool,
    /// The positions before fitting of every vertex it moved.
    original: Vec<(VertexId, DVec3)>,
}

impl FitOutcome {
    /// Puts every moved vertex back where it was before fitting (bit-identical).
    pub fn undo(&mut self, mesh: &mut Mesh) {
        for &(v, p) in &self.original {
            mesh.set_position(v, p);
        }
        self.original.clear();
        self.moved = 0;
    }
}

/// One input sample: a point and its weight (area).
#[derive(Clone, Copy)]
struct Sample {
    p: DVec3,
    w: f64,
}

/// A sample's correspondence with the output.
#[derive(Clone, Copy)]
struct Hit {
    /// Index into the round's face list (`u32::MAX`: no usable face).
    face: u32,
    b: [f64; 3],
    /// Signed distance along the face normal.
    r: f64,
    /// Unsigned distance to the output.
    d: f64,
}

/// The input samples of the fit (see the [module docs](self)).
fn samples(input: &IndexedMesh, n_out: usize) -> Vec<Sample> {
    let n = input.positions.len();
    let valid = |t: &[u32; 3]| {
        t.iter().all(|&i| (i as usize) < n) && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]
    };
    let with_centroids = n < CENTROIDS_BELOW.saturating_mul(n_out);
    // Vertex weight: a third of the faces' area, or a sixth with the centroids taking half.
    let share = if with_centroids { 1.0 / 6.0 } else { 1.0 / 3.0 };
    let mut w = vec![0.0; n];
    let mut out = Vec::new();
    for t in input.triangles.iter().filter(|t| valid(t)) {
        let [a, b, c] = t.map(|i| v3(input.positions[i as usize]));
        let area = 0.5 * doubled_area_vector(a, b, c).length();
        if !area.is_finite() {
            continue;
        }
        for &i in t {
            w[i as usize] += share * area;
        }
        if with_centroids {
            out.push(Sample {
                p: (a + b + c) / 3.0,
                w: 0.5 * area,
            });
        }
    }
    out.extend(
        input
            .positions
            .iter()
            .zip(&w)
            .filter(|(p, &w)| w > 0.0 && p.iter().all(|c| c.is_finite()))
            .map(|(p, &w)| Sample { p: v3(*p), w }),
    );
    out
}

/// The smallest angle of triangle (a, b, c).
#[inline]
fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    triangle_angles(a, b, c)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Per-face state before fitting: unit normal and angle floor (indexed by face id).
struct FaceStart {
    normal: Vec<DVec3>,
    floor: Vec<f64>,
}

fn face_start(mesh: &Mesh) -> FaceStart {
    let mut normal = vec![DVec3::ZERO; mesh.face_capacity()];
    let mut angle = vec![f64::INFINITY; mesh.face_capacity()];
    let mut m0 = f64::INFINITY;
    for f in mesh.faces() {
        let [a, b, c] = mesh.face_positions(f);
        normal[f.index()] = doubled_area_vector(a, b, c).normalize_or_zero();
        let m = min_angle(a, b, c);
        angle[f.index()] = m;
        m0 = m0.min(m);
    }
    let floor = angle
        .into_iter()
        .map(|a0| a0.min((0.9 * a0).max(m0)))
        .collect();
    FaceStart { normal, floor }
}

/// Whether `v` may move to `p`: the checks of the [module docs](self).
fn move_ok(mesh: &Mesh, start: &FaceStart, cos_turn: f64, v: VertexId, p: DVec3) -> bool {
    for h in mesh.outgoing_halfedges(v) {
        let u = mesh.head(h);
        let pu = mesh.position(u);
        // The star triangle (v, u, w) left of spoke v -> u.
        if let Some(f) = mesh.face(h) {
            let w = mesh.head(mesh.next(h));
            let pw = mesh.position(w);
            if mesh.is_degenerate_triangle(p, pu, pw) {
                return false;
            }
            let n = doubled_area_vector(p, pu, pw).normalize_or_zero();
            if n.dot(start.normal[f.index()]) < cos_turn {
                return false;
            }
            if min_angle(p, pu, pw) < start.floor[f.index()] {
                return false;
            }
            // Link edge (u, w): apexes v (moved) and the vertex beyond it.
            let beyond = mesh.next(h).twin();
            if let Some(g) = mesh.opposite_vertex(beyond) {
                if is_nld(opposite_angle_sum(pu, pw, p, mesh.position(g))) {
                    return false;
                }
            }
        }
        // Spoke (v, u): both apexes are in the star.
        let [k, g] = mesh.opposite_vertices(h.edge());
        if let (Some(k), Some(g)) = (k, g) {
            if is_nld(opposite_angle_sum(
                p,
                pu,
                mesh.position(k),
                mesh.position(g),
            )) {
                return false;
            }
        }
    }
    true
}

/// The correspondence of every sample with the output faces `faces` (a positions array indexed
/// by vertex id, so no renumbering).
fn correspond(mesh: &Mesh, faces: &[[VertexId; 3]], samples: &[Sample]) -> Vec<Hit> {
    let positions: Vec<[f64; 3]> = (0..mesh.vertex_capacity())
        .map(|i| {
            let v = VertexId(i as u32);
            if mesh.is_live_vertex(v) {
                mesh.position(v).to_array()
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let triangles: Vec<[u32; 3]> = faces.iter().map(|t| t.map(|v| v.0)).collect();
    let out = IndexedMesh {
        positions,
        triangles,
    };
    let bvh = SurfaceDistance::new(&out);
    samples
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            chunk.iter().map(|s| {
                let none = Hit {
                    face: u32::MAX,
                    b: [0.0; 3],
                    r: 0.0,
                    d: 0.0,
                };
                let Some((q, d, f)) = bvh.closest_point(s.p) else {
                    return none;
                };
                let [a, b, c] = faces[f as usize].map(|v| mesh.position(v));
                let n = doubled_area_vector(a, b, c).normalize_or_zero();
                match barycentric_in_triangle(q, a, b, c) {
                    Some(bary) if n != DVec3::ZERO => Hit {
                        face: f,
                        b: bary,
                        r: n.dot(s.p - q),
                        d,
                    },
                    _ => Hit { d, ..none },
                }
            })
        })
        .collect()
}

/// Output-to-input samples: four points per output face (centroid and the three points at
/// barycentrics (2/3, 1/6, 1/6)), each with the residual to its closest input point along the
/// face normal and a quarter of the face's area as weight; appended to `hits` and `w`.
fn reverse_hits(
    mesh: &Mesh,
    faces: &[[VertexId; 3]],
    input: &SurfaceDistance,
    hits: &mut Vec<Hit>,
    w: &mut Vec<f64>,
) {
    const B: [[f64; 3]; 4] = [
        [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
        [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
        [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
        [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
    ];
    let found: Vec<(Hit, f64)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(fi, tri)| {
            let [a, b, c] = tri.map(|v| mesh.position(v));
            let n2 = doubled_area_vector(a, b, c);
            let area = 0.5 * n2.length();
            let n = n2.normalize_or_zero();
            B.iter().filter_map(move |bary| {
                let p = a * bary[0] + b * bary[1] + c * bary[2];
                let (q, d, _) = input.closest_point(p)?;
                (n != DVec3::ZERO).then_some((
                    Hit {
                        face: fi as u32,
                        b: *bary,
                        r: n.dot(q - p),
                        d,
                    },
                    0.25 * area,
                ))
            })
        })
        .collect();
    for (h, a) in found {
        hits.push(h);
        w.push(a);
    }
}

/// One term of the least-squares solve: a sample's output face corners `v`, its weight times
/// their barycentrics `wb`, the residual's derivative in each corner's offset `c`, and its
/// residual `r` before the offsets.
struct Row {
    v: [u32; 3],
    wb: [f64; 3],
    c: [f64; 3],
    r: f64,
}

/// The fit parameters from the simplifier.
pub(super) struct FitParams<'a> {
    /// Feature edges of the output (vertex pairs): their vertices never move.
    pub features: Option<&'a HashSet<(u32, u32)>>,
    /// The shape bound in mesh units (infinite when none).
    pub h_abs: f64,
}

/// Fits the vertices of the simplified `mesh` to `input` (see the [module docs](self)).
pub(super) fn fit(mesh: &mut Mesh, input: &IndexedMesh, params: &FitParams<'_>) -> FitOutcome {
    let t0 = Instant::now();
    let cap = mesh.vertex_capacity();
    let mut fixed = vec![true; cap];
    for v in mesh.vertices() {
        let on_feature = params.features.is_some_and(|fs| {
            mesh.one_ring(v)
                .any(|u| fs.contains(&(v.0.min(u.0), v.0.max(u.0))))
        });
        // Boundary vertices stay even without `lock_boundary` (such meshes are refused anyway).
        fixed[v.index()] = on_feature || mesh.is_boundary_vertex(v);
    }
    let samples = samples(input, mesh.n_vertices());
    let start = face_start(mesh);
    let cos_turn = MAX_TURN_DEG.to_radians().cos();
    let face_ids: Vec<FaceId> = mesh.faces().collect();
    let faces: Vec<[VertexId; 3]> = face_ids.iter().map(|&f| mesh.face_vertices(f)).collect();
    let mut original: Vec<Option<DVec3>> = vec![None; cap];
    let mut est_before = 0.0f64;
    let stride = samples.len().div_ceil(ESTIMATE_SAMPLES).max(1);
    let mut t = vec![0.0f64; cap];
    let mut normal = vec![DVec3::ZERO; cap];
    let mut den = vec![0.0f64; cap];
    let mut num = vec![0.0f64; cap];
    let mut weight: Vec<f64> = Vec::with_capacity(samples.len());
    let mut resid: Vec<f64> = Vec::new();
    let input_bvh = SurfaceDistance::new(input);
    for round in 0..ROUNDS {
        let mut hits = correspond(mesh, &faces, &samples);
        if round == 0 {
            est_before = hits.iter().step_by(stride).map(|h| h.d).fold(0.0, f64::max);
        }
        let mut base_w: Vec<f64> = samples.iter().map(|s| s.w).collect();
        reverse_hits(mesh, &faces, &input_bvh, &mut hits, &mut base_w);
        normal.iter_mut().for_each(|n| *n = DVec3::ZERO);
        for tri in &faces {
            let [a, b, c] = tri.map(|v| mesh.position(v));
            let n = doubled_area_vector(a, b, c);
            for v in tri {
                normal[v.index()] += n;
            }
        }
        normal.iter_mut().for_each(|n| *n = n.normalize_or_zero());
        // Per sample and corner: the normal's component along the face normal.
        let face_n: Vec<DVec3> = faces
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|v| mesh.position(v));
                doubled_area_vector(a, b, c).normalize_or_zero()
            })
            .collect();
        // Weights: area, raised where the residual is large (towards the largest distance).
        let (sw, swr2) = base_w
            .iter()
            .zip(&hits)
            .filter(|(_, h)| h.face != u32::MAX)
            .fold((0.0, 0.0), |(a, b), (w, h)| (a + w, b + w * h.r * h.r));
        let rms = if sw > 0.0 { (swr2 / sw).sqrt() } else { 0.0 };
        weight.clear();
        weight.extend(base_w.iter().zip(&hits).map(|(&w, h)| {
            if rms > 0.0 {
                w * (1.0 + (h.r / rms).powi(2))
            } else {
                w
            }
        }));
        den.iter_mut().for_each(|x| *x = 0.0);
        for (w, h) in weight.iter().zip(&hits) {
            if h.face == u32::MAX {
                continue;
            }
            for (i, v) in faces[h.face as usize].iter().enumerate() {
                den[v.index()] += w * h.b[i];
            }
        }
        t.iter_mut().for_each(|x| *x = 0.0);
        // One row per usable hit: corners, weighted barycentrics, and each corner's normal
        // component along the face normal (the derivative of the residual in t).
        let rows: Vec<Row> = hits
            .par_iter()
            .zip(weight.par_iter())
            .filter(|(h, _)| h.face != u32::MAX)
            .map(|(h, &w)| {
                let tri = faces[h.face as usize];
                let nf = face_n[h.face as usize];
                Row {
                    v: tri.map(|v| v.0),
                    wb: h.b.map(|b| w * b),
                    c: [0, 1, 2].map(|i| h.b[i] * normal[tri[i].index()].dot(nf)),
                    r: h.r,
                }
            })
            .collect();
        resid.resize(rows.len(), 0.0);
        for _ in 0..SOLVE_ITERS {
            let tt = &t;
            resid
                .par_iter_mut()
                .zip(rows.par_iter())
                .with_min_len(CHUNK)
                .for_each(|(r, row)| {
                    *r = row.r
                        - (0..3)
                            .map(|i| row.c[i] * tt[row.v[i] as usize])
                            .sum::<f64>();
                });
            num.iter_mut().for_each(|x| *x = 0.0);
            for (row, &r) in rows.iter().zip(&resid) {
                for i in 0..3 {
                    num[row.v[i] as usize] += row.wb[i] * r;
                }
            }
            for v in 0..cap {
                if !fixed[v] && den[v] > 0.0 {
                    t[v] += num[v] / den[v];
                }
            }
        }
        // Move, in vertex order, each checked against the mesh as it is now.
        for v in mesh.vertices().collect::<Vec<_>>() {
            let tv = t[v.index()];
            if fixed[v.index()] || tv == 0.0 || !tv.is_finite() {
                continue;
            }
            let p0 = mesh.position(v);
            let shortest = mesh
                .one_ring(v)
                .map(|u| (mesh.position(u) - p0).length())
                .fold(f64::INFINITY, f64::min);
            let limit = (MAX_OFFSET_REL * shortest).min(0.5 * params.h_abs);
            let mut step = tv.clamp(-limit, limit);
            let n = normal[v.index()];
            for _ in 0..=MAX_HALVINGS {
                let p = p0 + step * n;
                if move_ok(mesh, &start, cos_turn, v, p) {
                    original[v.index()].get_or_insert(p0);
                    mesh.set_position(v, p);
                    break;
                }
                step *= 0.5;
            }
        }
    }
    let mut outcome = FitOutcome {
        original: mesh
            .vertices()
            .filter_map(|v| original[v.index()].map(|p| (v, p)))
            .collect(),
        ..Default::default()
    };
    // The estimate after: the samples' distances now, and each vertex's offset.
    // Every `stride`-th sample, as for the estimate before.
    let sub: Vec<Sample> = samples.iter().step_by(stride).copied().collect();
    let hits_after = correspond(mesh, &faces, &sub);
    let offset = outcome
        .original
        .iter()
        .map(|&(v, p)| (mesh.position(v) - p).length())
        .fold(0.0, f64::max);
    let est_after = hits_after.iter().map(|h| h.d).fold(offset, f64::max);
    outcome.moved = outcome
        .original
        .iter()
        .filter(|&&(v, p)| mesh.position(v) != p)
        .count();
    if est_after > est_before && outcome.moved > 0 {
        outcome.undo(mesh);
        outcome.reverted = true;
    }
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    outcome
}
