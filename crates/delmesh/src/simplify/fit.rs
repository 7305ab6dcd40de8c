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
//!     from the second round: if the estimate's samples (below) are GIVE_UP_RATIO times
//!         farther than before fitting, stop and undo everything as at the end
//!     for four points q per output face f (centroid, and barycentrics (2/3, 1/6, 1/6) and
//!         its rotations): their closest input point p, r = n_f . (p - q), weight area / 4
//!     weights w_p <- area * (1 + (r_p / rms(r))^2)     (leaning towards the largest distances)
//!     n_v <- area-weighted output normal at v; t_v <- 0 for every vertex
//!     SOLVE_ITERS times (Richardson, preconditioned by D_v = sum_p w_p b_v):
//!         r'_p <- r_p - sum_i b_i t_i (n_i . n_f)
//!         t_v  <- t_v + sum_p w_p b_v r'_p / D_v          (fixed vertices keep t_v = 0)
//!     SMOOTH_ITERS times: t_v <- (1 - SMOOTH_ALPHA) t_v + SMOOTH_ALPHA mean(t_u, u in ring(v))
//!     for each free vertex v, in order: try v + t_v n_v, halving t_v up to MAX_HALVINGS
//!         times until the move passes the checks below; otherwise v stays
//! if the mesh is closed, once (keeping r = area / volume):
//!     f <- ln(A / A_in) - ln(V / V_in); g_v <- df / dt_v     (exact gradients, see ratio_step)
//!     t <- -f g / |g|^2, moved as above
//!     undone when it raised the distance estimate by more than RATIO_TOLERANCE
//! if the estimate ended above the unfitted output's: everything undone, then (closed meshes)
//!     the ratio step alone from the unfitted output, under the same rule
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
//! # Smoothing the offsets, keeping `r`
//!
//! The per-vertex solve leaves neighbouring offsets uneven; two light Jacobi passes over `t`
//! (weight 0.3 on the ring's mean) lowered the Hausdorff distance on 6 of the 8 organic
//! benchmark rows by 5-20%. The inscribed output has lost less area than volume, and the
//! least-squares fit then raises its area by about as much as its volume or more (on the
//! benchmark rows area +0.3..+2.7%, volume +0.2..+2.1%; a smooth offset would raise the area
//! by less, 2/3 of the volume on a sphere: the faces' tilt adds area), so `r = area / volume`,
//! the paper's shape measure (section 4), ends above the input's. The correction is the
//! smallest set of normal offsets (Euclidean norm) that brings the linearised `ln r` back to
//! the input's: `t = -f g / |g|^2`, one step (it leaves 1-4% of the gap, the second order),
//! each move checked as below. It trades distance for `r`; where the output cannot keep the
//! input's area at its resolution (a finely perturbed sphere to 10%: +47% Hausdorff) the
//! estimate catches it and the correction is undone. `delta_r` is then small by construction
//! where the correction is kept: it measures the constraint, not an independent property; the
//! Hausdorff distance stays the independent measure. Keeping area and volume each (two
//! constraints) was measured worse (the 1.5x Hausdorff goal met on 5 rows instead of 7);
//! docs/simplification.md (Vertex fitting) has the variants.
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
//! # An output already on the input
//!
//! When every point of the first round's correspondence (the input samples, and the four
//! points per output face) is within [`ON_INPUT_REL`] of the input's diagonal from the other
//! surface, the fit returns before moving anything ([`FitOutcome::on_input`]) and the caller
//! skips the exchange: there is no error to split (CAD parts whose removals were all
//! coplanar), and moves of 1e-7 of the diagonal, about the rounding of single-precision file
//! coordinates, would not survive the output file. The test runs before the rounds, by
//! checks that stop at the first triangle within the tolerance (a full query on a CAD fan
//! must rule out every spoke's box around the point) and at the first point beyond it (any
//! curved output: its first face's points).
//!
//! # The shape bound and the fall-back
//!
//! With `max_hausdorff_rel`, no offset exceeds half the bound. After the rounds, the largest
//! distance of every `k`-th input sample (at most [`ESTIMATE_SAMPLES`] of them) and the largest
//! offset (an output vertex that started on the input is at
//! most its offset away from it) are compared with the largest sample distance before fitting;
//! when the fit made that estimate worse, every move is undone (the positions restored
//! bit-identical). The `r` correction is judged by the same estimate, taken before and after
//! it. The simplifier then measures the exact Hausdorff distance and, when it is
//! above the bound, undoes the fit and measures again ([`FitOutcome::undo`]).
//!
//! # Performance
//!
//! One [`SurfaceDistance`] over the input (`O(n log n)`, built once by the caller and shared);
//! each round builds one over the output (`O(m log m)`: its vertices moved) and runs one exact
//! closest-point query per sample (`O(n log m + m log n)`, rayon). Each query climbs from the
//! leaf of the triangle the same sample found in the previous pass (in the first, the
//! previous sample's, or the previous reverse point's across the faces of a chunk) instead of
//! descending from the root; the answer is the fresh query's, ties included
//! ([`SurfaceDistance::closest_point_near`]), and inside the leaves the hierarchy skips the
//! triangles whose own box is already farther than the best (exact, see its docs). The queries
//! are most of the fit's time (about 60% of its CPU time on the 1M-face sphere to 10%): about
//! 21-25 nodes and, since the skip, 2-4 triangle tests per query. The solve sums the hits
//! per output face once per round (`FaceSystem`: nine coefficients per face, in hit order), so
//! each Richardson step reads the faces (100k on the 1M-face sphere to 10%) instead of the hits
//! (900k): it runs in parallel over the faces (each corner's residual) and over the vertices
//! (each gathers its corners in face order; the gather and the update are one pass), which
//! took the two rounds' solve (hits to offsets) from 230-250 to 100-145 ms on that sphere.
//! The per-face start state, the weights and the smoothing (Jacobi: each vertex reads the
//! previous pass only) run in parallel too. Sequential, `O(n)` and `O(m)`: the normals and the `r` gradients (sums in
//! face order), the per-face sums, and the checked moves (their order decides which neighbour
//! a check sees). A spatial (Morton) order of the queries
//! was measured and did not pay (the mesh orders are coherent enough). Hand-written on top of
//! [`SurfaceDistance`] (the metrics' own exact query) rather than a crate: the work is the
//! correspondence, and that structure is already here. Measured in docs/simplification.md
//! (Vertex fitting, and Speed round 6: the fit).

use super::moved::MovedFrom;
use super::predicates::{has_angle_below, star_move_ok};
use crate::geom::{barycentric_in_triangle, doubled_area_vector, triangle_angles, v3, DVec3};
use crate::mesh::{FaceId, Mesh, VertexId};
use crate::metrics::{QueryHint, SurfaceDistance};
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
/// A round after which the largest distance of the estimate's samples is more than this
/// times its value before fitting ends the fit, undone. Measured after the first round: the
/// 17 shared rows 0.62-1.34 times (cross.stl at 50%, 1.34, is undone at the end), a 30 x 30
/// bumpy grid 1.06 (the second round brings it below 1 and the fit is kept), the 100k CAD box
/// 3.55 (1.08e-6 against 2.8e-7 at the end, undone).
pub const GIVE_UP_RATIO: f64 = 2.0;
/// Smoothing passes over the solved offsets per round (`t_v <- (1 - a) t_v + a mean(t_ring)`).
pub const SMOOTH_ITERS: usize = 2;
/// The weight `a` of the ring's mean in each smoothing pass.
pub const SMOOTH_ALPHA: f64 = 0.3;
/// The most the `r` correction may raise the fit's distance estimate (relative); beyond, it is
/// undone.
pub const RATIO_TOLERANCE: f64 = 0.1;
/// Offsets are clamped to this fraction of the vertex's shortest spoke.
pub(super) const MAX_OFFSET_REL: f64 = 0.25;
/// Face centroids join the samples below this many input vertices per output vertex.
const CENTROIDS_BELOW: usize = 8;
/// The most samples of the distance estimates before and after fitting.
pub const ESTIMATE_SAMPLES: usize = 100_000;
/// Samples per parallel chunk.
const CHUNK: usize = 4096;
/// An output within this fraction of the input's bounding-box diagonal of the input, both ways,
/// is not fitted (see the [module docs](self)).
pub const ON_INPUT_REL: f64 = 1e-7;

/// What one fit did, and how to undo it.
#[derive(Clone, Debug, Default)]
pub struct FitOutcome {
    /// Vertices at a position other than their input position.
    pub moved: usize,
    /// Wall time, in milliseconds.
    pub ms: f64,
    /// Whether the fit undid itself (its estimate of the distance got worse); `moved` then
    /// counts the vertices of the ratio step kept alone, if any.
    pub reverted: bool,
    /// Whether the fit found the output already on the input (every point of its first
    /// round's correspondence, both ways, within [`FitParams::on_input`]) and moved nothing.
    pub on_input: bool,
    /// The positions before fitting of every vertex it moved.
    original: MovedFrom,
}

impl FitOutcome {
    /// Puts every moved vertex back where it was before fitting (bit-identical).
    pub fn undo(&mut self, mesh: &mut Mesh) {
        self.original.restore(mesh);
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

/// Per-face state before fitting: unit normal and angle floor, and the floor's tangent for
/// [`has_angle_below`] (indexed by face id).
pub(super) struct FaceStart {
    normal: Vec<DVec3>,
    floor: Vec<f64>,
    tan_floor: Vec<f64>,
}

pub(super) fn face_start(mesh: &Mesh) -> FaceStart {
    // Per face slot, in parallel: the unit normal and the smallest angle of a live face; a dead
    // slot (most of them: the capacity is the input's) gets no trigonometry and is never read.
    let per_face: Vec<(DVec3, f64)> = (0..mesh.face_capacity() as u32)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|i| {
            let f = FaceId(i);
            if !mesh.is_live_face(f) {
                return (DVec3::ZERO, f64::INFINITY);
            }
            let [a, b, c] = mesh.face_positions(f);
            (
                doubled_area_vector(a, b, c).normalize_or_zero(),
                min_angle(a, b, c),
            )
        })
        .collect();
    // `min` ignores NaN either way round, so the order of the fold does not matter.
    let m0 = per_face.iter().fold(f64::INFINITY, |m, &(_, a)| m.min(a));
    let (floor, tan_floor): (Vec<f64>, Vec<f64>) = per_face
        .par_iter()
        .with_min_len(CHUNK)
        .map(|&(_, a0)| {
            if a0 == f64::INFINITY {
                return (f64::INFINITY, f64::NAN);
            }
            let floor = a0.min((0.9 * a0).max(m0));
            (floor, floor.tan())
        })
        .unzip();
    FaceStart {
        normal: per_face.into_iter().map(|(n, _)| n).collect(),
        floor,
        tan_floor,
    }
}

/// Whether `v` may move to `p`: the checks of the [module docs](self).
pub(super) fn move_ok(
    mesh: &Mesh,
    start: &FaceStart,
    cos_turn: f64,
    v: VertexId,
    p: DVec3,
) -> bool {
    star_move_ok(mesh, &start.normal, cos_turn, v, p, |f, pu, pw| {
        let fi = f.index();
        !has_angle_below(p, pu, pw, start.floor[fi], start.tan_floor[fi])
    })
}

/// The correspondence of every sample with the output faces `faces` (a positions array indexed
/// by vertex id, so no renumbering). `seeds` (a face index per sample, `u32::MAX` for none,
/// e.g. the previous round's hits) start each query; without them a sample starts from the
/// previous sample's face (samples come in mesh order, so neighbours are usually close).
fn correspond(
    mesh: &Mesh,
    faces: &[[VertexId; 3]],
    samples: &[Sample],
    seeds: Option<&[u32]>,
) -> Vec<Hit> {
    let bvh = &output_surface(mesh, faces);
    samples
        .par_chunks(CHUNK)
        .enumerate()
        .flat_map_iter(|(ci, chunk)| {
            let mut prev = u32::MAX;
            chunk.iter().enumerate().map(move |(k, s)| {
                let none = Hit {
                    face: u32::MAX,
                    b: [0.0; 3],
                    r: 0.0,
                    d: 0.0,
                };
                let seed = match seeds {
                    Some(sd) => sd.get(ci * CHUNK + k).copied().unwrap_or(u32::MAX),
                    None => prev,
                };
                let Some((q, d, f)) = bvh.closest_point_near(s.p, seed) else {
                    return none;
                };
                prev = f;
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

/// The closest-point hierarchy of the output faces `faces` (triangle `i` is `faces[i]`; a
/// positions array indexed by vertex id, so no renumbering).
fn output_surface(mesh: &Mesh, faces: &[[VertexId; 3]]) -> SurfaceDistance {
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
    SurfaceDistance::new(&IndexedMesh {
        positions,
        triangles,
    })
}

/// Whether the first round would find the output on the input: every point of
/// [`reverse_hits`] (on faces with a normal) and every sample within `tol` of the other
/// surface, the same test as on that round's hits, by checks that stop at the first triangle
/// within `tol` ([`SurfaceDistance::within_with_hint`]) and at the first point beyond it. The
/// output's points go first: off the input (any curved output) the first of them answers,
/// before the output's hierarchy is built.
fn on_input(
    mesh: &Mesh,
    faces: &[[VertexId; 3]],
    samples: &[Sample],
    input_bvh: &SurfaceDistance,
    tol: f64,
) -> bool {
    let outward = faces.par_chunks(CHUNK / 4).all(|chunk| {
        let mut hint = QueryHint::default();
        chunk.iter().all(|tri| {
            let [a, b, c] = tri.map(|v| mesh.position(v));
            doubled_area_vector(a, b, c).normalize_or_zero() == DVec3::ZERO
                || REVERSE_POINTS.iter().all(|b3| {
                    let p = a * b3[0] + b * b3[1] + c * b3[2];
                    input_bvh.within_with_hint(p, tol, &mut hint)
                })
        })
    });
    outward && {
        let bvh = output_surface(mesh, faces);
        samples.par_chunks(CHUNK).all(|chunk| {
            let mut hint = QueryHint::default();
            chunk
                .iter()
                .all(|s| bvh.within_with_hint(s.p, tol, &mut hint))
        })
    }
}

/// The face of each hit (`u32::MAX` where the query found none or the face was unusable), as
/// seeds for the next queries of the same samples.
fn hit_faces(hits: &[Hit]) -> Vec<u32> {
    hits.iter().map(|h| h.face).collect()
}

/// The barycentrics of [`reverse_hits`]'s points on each output face.
const REVERSE_POINTS: [[f64; 3]; 4] = [
    [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
    [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
    [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
];

/// Output-to-input samples: four points per output face (centroid and the three points at
/// barycentrics (2/3, 1/6, 1/6)), each with the residual to its closest input point along the
/// face normal and a quarter of the face's area as weight; appended to `hits` and `w`.
/// `seeds` holds the input triangle found for each point (four per face, `u32::MAX` for none):
/// when filled (by the previous round) it starts each query, and it is refilled; when empty,
/// each point starts from the previous point's triangle (of the same face or the one before).
fn reverse_hits(
    mesh: &Mesh,
    faces: &[[VertexId; 3]],
    bvh: &SurfaceDistance,
    hits: &mut Vec<Hit>,
    w: &mut Vec<f64>,
    seeds: &mut Vec<u32>,
) {
    let old: &[u32] = seeds;
    let found: Vec<[ReverseHit; 4]> = faces
        .par_chunks(CHUNK / 4)
        .enumerate()
        .flat_map_iter(|(ci, chunk)| {
            // Without seeds, each point starts from the triangle of the point before it,
            // across the faces of the chunk (neighbouring faces are usually close).
            let mut prev = u32::MAX;
            chunk.iter().enumerate().map(move |(k, tri)| {
                let fi = ci * (CHUNK / 4) + k;
                let [a, b, c] = tri.map(|v| mesh.position(v));
                let n2 = doubled_area_vector(a, b, c);
                let area = 0.5 * n2.length();
                let n = n2.normalize_or_zero();
                let mut one = |k: usize| {
                    let bary = REVERSE_POINTS[k];
                    let p = a * bary[0] + b * bary[1] + c * bary[2];
                    let seed = old.get(4 * fi + k).copied().unwrap_or(prev);
                    let Some((q, d, t)) = bvh.closest_point_near(p, seed) else {
                        return (None, u32::MAX);
                    };
                    prev = t;
                    let hit = (n != DVec3::ZERO).then_some((
                        Hit {
                            face: fi as u32,
                            b: bary,
                            r: n.dot(q - p),
                            d,
                        },
                        0.25 * area,
                    ));
                    (hit, t)
                };
                [one(0), one(1), one(2), one(3)]
            })
        })
        .collect();
    seeds.clear();
    for quad in found {
        for (h, t) in quad {
            seeds.push(t);
            if let Some((h, a)) = h {
                hits.push(h);
                w.push(a);
            }
        }
    }
}

/// A reverse point's hit (with its weight) and the input triangle its query found
/// (`u32::MAX`: none).
type ReverseHit = (Option<(Hit, f64)>, u32);

/// The least-squares system of one round, summed per output face: over the hits on face `f`
/// (weight `w`, barycentrics `b`, residual `r`, and `c_j = b_j (n_j . n_f)` the residual's
/// derivative in corner `j`'s offset), `m[f][i][j] = sum w b_i c_j`, `g[f][i] = sum w b_i r`
/// and `d[f][i] = sum w b_i`. A Richardson step then reads nine numbers per face instead of
/// every hit (the 1M-face sphere to 10%: 100k faces against 900k hits): the same linear
/// iteration, its sums taken in another order.
struct FaceSystem {
    m: Vec<[[f64; 3]; 3]>,
    g: Vec<[f64; 3]>,
    d: Vec<[f64; 3]>,
}

impl FaceSystem {
    /// Sums the hits with a usable face (weights `weight`), in hit order; `face_n` holds the
    /// faces' unit normals, `normal` the vertices' offset directions.
    fn assemble(
        faces: &[[VertexId; 3]],
        face_n: &[DVec3],
        normal: &[DVec3],
        hits: &[Hit],
        weight: &[f64],
    ) -> Self {
        let n = faces.len();
        let mut sys = FaceSystem {
            m: vec![[[0.0; 3]; 3]; n],
            g: vec![[0.0; 3]; n],
            d: vec![[0.0; 3]; n],
        };
        // Per face, the normals' components along the face normal (a hit's c is b times it).
        let along: Vec<[f64; 3]> = faces
            .par_iter()
            .zip(face_n.par_iter())
            .with_min_len(CHUNK)
            .map(|(tri, &nf)| tri.map(|v| normal[v.index()].dot(nf)))
            .collect();
        for (h, &w) in hits.iter().zip(weight) {
            if h.face == u32::MAX {
                continue;
            }
            let f = h.face as usize;
            let c = [0, 1, 2].map(|j| h.b[j] * along[f][j]);
            for i in 0..3 {
                let wb = w * h.b[i];
                for (m, cj) in sys.m[f][i].iter_mut().zip(c) {
                    *m += wb * cj;
                }
                sys.g[f][i] += wb * h.r;
                sys.d[f][i] += wb;
            }
        }
        sys
    }
    /// [`SOLVE_ITERS`] Richardson steps from `t`, each `t_v += sum (g - m t) / D_v` over the
    /// corners of `v` (`D_v = sum d` over them), fixed vertices and vertices without rows left
    /// as they are. `den` and `resid` are scratch (one entry per vertex slot, per face).
    fn solve(
        &self,
        faces: &[[VertexId; 3]],
        corners: &Corners,
        fixed: &[bool],
        t: &mut [f64],
        den: &mut [f64],
        resid: &mut [[f64; 3]],
    ) {
        let d_corner = self.d.as_flattened();
        den.par_iter_mut()
            .with_min_len(CHUNK)
            .enumerate()
            .for_each(|(v, dv)| *dv = corners.sum_at(v, d_corner));
        let den: &[f64] = den;
        for _ in 0..SOLVE_ITERS {
            // Per face corner: its rows' weighted residuals at the current offsets.
            let tt: &[f64] = t;
            resid
                .par_iter_mut()
                .zip(faces.par_iter())
                .enumerate()
                .with_min_len(CHUNK / 4)
                .for_each(|(f, (y, tri))| {
                    let tf = tri.map(|v| tt[v.index()]);
                    let (m, g) = (&self.m[f], &self.g[f]);
                    *y = [0, 1, 2]
                        .map(|i| g[i] - (m[i][0] * tf[0] + m[i][1] * tf[1] + m[i][2] * tf[2]));
                });
            // Each vertex gathers its corners (it reads and writes only its own offset).
            let y = resid.as_flattened();
            t.par_iter_mut()
                .with_min_len(CHUNK)
                .enumerate()
                .for_each(|(v, tv)| {
                    if !fixed[v] && den[v] > 0.0 {
                        *tv += corners.sum_at(v, y) / den[v];
                    }
                });
        }
    }
}

/// For each vertex, the corners it is (`3 f + i`: corner `i` of face `f` of the fit's face
/// list), in face order (compressed sparse rows); the faces do not change during a fit.
struct Corners {
    /// `start[v]..start[v + 1]` indexes `corner` for vertex `v`.
    start: Vec<u32>,
    corner: Vec<u32>,
}

impl Corners {
    /// Groups the corners of `faces` by vertex (a counting sort, in face order).
    fn new(faces: &[[VertexId; 3]], n_vertices: usize) -> Self {
        let mut start = vec![0u32; n_vertices + 1];
        for tri in faces {
            for v in tri {
                start[v.index() + 1] += 1;
            }
        }
        for v in 0..n_vertices {
            start[v + 1] += start[v];
        }
        let mut corner = vec![0u32; start[n_vertices] as usize];
        let mut next: Vec<u32> = start[..n_vertices].to_vec();
        for (f, tri) in faces.iter().enumerate() {
            for (i, v) in tri.iter().enumerate() {
                let e = &mut next[v.index()];
                corner[*e as usize] = (3 * f + i) as u32;
                *e += 1;
            }
        }
        Corners { start, corner }
    }

    /// The sum of `per_corner` (indexed `3 f + i`) over the corners of `v`, in face order.
    #[inline]
    fn sum_at(&self, v: usize, per_corner: &[f64]) -> f64 {
        let (a, b) = (self.start[v] as usize, self.start[v + 1] as usize);
        self.corner[a..b]
            .iter()
            .fold(0.0, |acc, &k| acc + per_corner[k as usize])
    }
}

/// Total area and enclosed (signed) volume of `mesh`, as `metrics` computes them.
pub(super) fn area_volume(mesh: &Mesh) -> (f64, f64) {
    mesh.faces().fold((0.0, 0.0), |(a, v), f| {
        let [p, q, r] = mesh.face_positions(f);
        (
            a + 0.5 * doubled_area_vector(p, q, r).length(),
            v + p.dot(q.cross(r)) / 6.0,
        )
    })
}

/// Total area and enclosed (signed) volume of the valid triangles of `input`.
pub(super) fn input_area_volume(input: &IndexedMesh) -> (f64, f64) {
    let n = input.positions.len();
    input
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&i| (i as usize) < n))
        .fold((0.0, 0.0), |(a, v), t| {
            let [p, q, r] = t.map(|i| v3(input.positions[i as usize]));
            (
                a + 0.5 * doubled_area_vector(p, q, r).length(),
                v + p.dot(q.cross(r)) / 6.0,
            )
        })
}

/// Smooths the offsets `t` of the free vertices: [`SMOOTH_ITERS`] Jacobi passes of
/// `t_v <- (1 - a) t_v + a mean(t_u, u in ring(v))` (fixed vertices count with their 0).
fn smooth_offsets(mesh: &Mesh, fixed: &[bool], t: &mut [f64], prev: &mut Vec<f64>) {
    for _ in 0..SMOOTH_ITERS {
        prev.clear();
        prev.extend_from_slice(t);
        let prev: &[f64] = prev;
        // A Jacobi pass: each vertex reads only `prev`, so the vertices run in parallel.
        t.par_iter_mut()
            .with_min_len(CHUNK)
            .enumerate()
            .for_each(|(i, tv)| {
                let v = VertexId(i as u32);
                if fixed[i] || !mesh.is_live_vertex(v) {
                    return;
                }
                let (sum, k) = mesh
                    .one_ring(v)
                    .fold((0.0, 0.0), |(s, k), u| (s + prev[u.index()], k + 1.0));
                if k > 0.0 {
                    *tv = (1.0 - SMOOTH_ALPHA) * prev[i] + SMOOTH_ALPHA * sum / k;
                }
            });
    }
}

/// The state every move reads: the checks' reference, the clamp, and the undo record.
pub(super) struct Mover<'a> {
    pub(super) fixed: &'a [bool],
    pub(super) start: FaceStart,
    pub(super) cos_turn: f64,
    pub(super) h_abs: f64,
    pub(super) original: Vec<Option<DVec3>>,
}

impl Mover<'_> {
    /// Moves each free vertex `v` by `t_v` along `normal_v`, in vertex order, each move clamped
    /// and checked against the mesh as it is now, halved up to [`MAX_HALVINGS`] times.
    pub(super) fn apply(&mut self, mesh: &mut Mesh, t: &[f64], normal: &[DVec3]) {
        for v in mesh.vertices().collect::<Vec<_>>() {
            let tv = t[v.index()];
            if self.fixed[v.index()] || tv == 0.0 || !tv.is_finite() {
                continue;
            }
            let p0 = mesh.position(v);
            let shortest = mesh
                .one_ring(v)
                .map(|u| (mesh.position(u) - p0).length())
                .fold(f64::INFINITY, f64::min);
            let limit = (MAX_OFFSET_REL * shortest).min(0.5 * self.h_abs);
            let mut step = tv.clamp(-limit, limit);
            let n = normal[v.index()];
            for _ in 0..=MAX_HALVINGS {
                let p = p0 + step * n;
                if move_ok(mesh, &self.start, self.cos_turn, v, p) {
                    self.original[v.index()].get_or_insert(p0);
                    mesh.set_position(v, p);
                    break;
                }
                step *= 0.5;
            }
        }
    }
}

/// One correction step towards the input's `r = area / volume`: with
/// `f = ln(A / A_in) - ln(V / V_in)` and `g_v` its derivative in an offset of `v` along its
/// normal (`dA/dp_v = sum 1/2 n_f x (p_c - p_b)`, `dV/dp_v = sum 1/6 p_b x p_c` over the star's
/// faces `(v, b, c)`), the offsets `t = -f g / |g|^2` are the smallest (Euclidean) offsets that
/// bring the linearised `f` to 0. Sets `t` and `normal`; false when there is nothing to do (no
/// volume, or `f` or `g` zero).
pub(super) fn ratio_step(
    mesh: &Mesh,
    faces: &[[VertexId; 3]],
    fixed: &[bool],
    (a_in, v_in): (f64, f64),
    t: &mut [f64],
    normal: &mut [DVec3],
) -> bool {
    let (a, vol) = area_volume(mesh);
    if !(a > 0.0 && a_in > 0.0 && vol / v_in > 0.0) {
        return false;
    }
    let f = (a / a_in).ln() - (vol / v_in).ln();
    let mut grad_a = vec![DVec3::ZERO; t.len()];
    let mut grad_v = vec![DVec3::ZERO; t.len()];
    normal.iter_mut().for_each(|n| *n = DVec3::ZERO);
    for tri in faces {
        let p = tri.map(|v| mesh.position(v));
        let n2 = doubled_area_vector(p[0], p[1], p[2]);
        let n = n2.normalize_or_zero();
        for i in 0..3 {
            let (b, c) = (p[(i + 1) % 3], p[(i + 2) % 3]);
            let k = tri[i].index();
            grad_a[k] += 0.5 * n.cross(c - b);
            grad_v[k] += b.cross(c) / 6.0;
            normal[k] += n2;
        }
    }
    normal.iter_mut().for_each(|n| *n = n.normalize_or_zero());
    for (k, tk) in t.iter_mut().enumerate() {
        *tk = if fixed[k] {
            0.0
        } else {
            grad_a[k].dot(normal[k]) / a - grad_v[k].dot(normal[k]) / vol
        };
    }
    let gg: f64 = t.iter().map(|g| g * g).sum();
    if f == 0.0 || !f.is_finite() || gg.is_nan() || gg <= 0.0 {
        return false;
    }
    let mu = -f / gg;
    t.iter_mut().for_each(|tk| *tk *= mu);
    true
}

/// The vertices that never move (indexed by vertex slot; dead slots fixed): boundary vertices
/// (even without `lock_boundary`: such meshes are refused anyway) and every vertex on a feature
/// edge of `features`.
pub(super) fn fixed_vertices(mesh: &Mesh, features: Option<&HashSet<(u32, u32)>>) -> Vec<bool> {
    let mut fixed = vec![true; mesh.vertex_capacity()];
    for v in mesh.vertices() {
        let on_feature = features.is_some_and(|fs| {
            mesh.one_ring(v)
                .any(|u| fs.contains(&(v.0.min(u.0), v.0.max(u.0))))
        });
        fixed[v.index()] = on_feature || mesh.is_boundary_vertex(v);
    }
    fixed
}

/// The fit parameters from the simplifier.
pub(super) struct FitParams<'a> {
    /// Feature edges of the output (vertex pairs): their vertices never move.
    pub features: Option<&'a HashSet<(u32, u32)>>,
    /// The shape bound in mesh units (infinite when none).
    pub h_abs: f64,
    /// [`ON_INPUT_REL`] times the input's bounding-box diagonal: an output whose samples are
    /// all this close to the input, both ways, is left as it is.
    pub on_input: f64,
}

/// Fits the vertices of the simplified `mesh` to `input` (see the [module docs](self)).
///
/// `input_bvh` is the closest-point hierarchy of `input` (shared with the caller's other steps).
pub(super) fn fit(
    mesh: &mut Mesh,
    input: &IndexedMesh,
    input_bvh: &SurfaceDistance,
    params: &FitParams<'_>,
) -> FitOutcome {
    let t0 = Instant::now();
    let cap = mesh.vertex_capacity();
    let fixed = fixed_vertices(mesh, params.features);
    let closed = !mesh.vertices().any(|v| mesh.is_boundary_vertex(v));
    if mesh.vertices().all(|v| fixed[v.index()]) {
        // Nothing can move (a CAD part with features: every vertex on a feature line): the
        // outcome the rounds would reach, without their queries (2 s on the 1M CAD box).
        return FitOutcome {
            ms: t0.elapsed().as_secs_f64() * 1e3,
            ..Default::default()
        };
    }
    let samples = samples(input, mesh.n_vertices());
    let face_ids: Vec<FaceId> = mesh.faces().collect();
    let faces: Vec<[VertexId; 3]> = face_ids.iter().map(|&f| mesh.face_vertices(f)).collect();
    if on_input(mesh, &faces, &samples, input_bvh, params.on_input) {
        // Nothing to split: the output lies on the input (CAD parts whose removals were all
        // coplanar).
        return FitOutcome {
            on_input: true,
            ms: t0.elapsed().as_secs_f64() * 1e3,
            ..Default::default()
        };
    }
    let mut mover = Mover {
        fixed: &fixed,
        start: face_start(mesh),
        cos_turn: MAX_TURN_DEG.to_radians().cos(),
        h_abs: params.h_abs,
        original: vec![None; cap],
    };
    let mut est_before = 0.0f64;
    let stride = samples.len().div_ceil(ESTIMATE_SAMPLES).max(1);
    let mut t = vec![0.0f64; cap];
    let mut normal = vec![DVec3::ZERO; cap];
    let mut den = vec![0.0f64; cap];
    let mut weight: Vec<f64> = Vec::with_capacity(samples.len());
    let mut resid: Vec<[f64; 3]> = vec![[0.0; 3]; faces.len()];
    let mut scratch: Vec<f64> = Vec::new();
    let corners = Corners::new(&faces, cap);
    // Each query starts from the same sample's hit in the previous pass (see `correspond`).
    let mut seeds: Option<Vec<u32>> = None;
    let mut reverse_seeds: Vec<u32> = Vec::new();
    let mut worsened = false;
    for round in 0..ROUNDS {
        let mut hits = correspond(mesh, &faces, &samples, seeds.as_deref());
        seeds = Some(hit_faces(&hits));
        let sampled = hits.iter().step_by(stride).map(|h| h.d).fold(0.0, f64::max);
        if round == 0 {
            est_before = sampled;
        } else if sampled > GIVE_UP_RATIO * est_before {
            // The last round took the estimate's input points much farther from the output
            // than before fitting: undone below without the rounds left (on a CAD box the rim
            // vertices, pulled out by the hole's wall, went up off the top, and the next
            // round made it worse).
            worsened = true;
            break;
        }
        let mut base_w: Vec<f64> = samples.iter().map(|s| s.w).collect();
        reverse_hits(
            mesh,
            &faces,
            input_bvh,
            &mut hits,
            &mut base_w,
            &mut reverse_seeds,
        );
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
        base_w
            .par_iter()
            .zip(hits.par_iter())
            .with_min_len(CHUNK)
            .map(|(&w, h)| {
                if rms > 0.0 {
                    w * (1.0 + (h.r / rms).powi(2))
                } else {
                    w
                }
            })
            .collect_into_vec(&mut weight);
        t.iter_mut().for_each(|x| *x = 0.0);
        let system = FaceSystem::assemble(&faces, &face_n, &normal, &hits, &weight);
        system.solve(&faces, &corners, &fixed, &mut t, &mut den, &mut resid);
        // Independent per-vertex offsets roughen the surface: smooth them a little.
        smooth_offsets(mesh, &fixed, &mut t, &mut scratch);
        mover.apply(mesh, &t, &normal);
    }
    // The estimate of the distance: every `stride`-th sample (as for the estimate before) and
    // each moved vertex's offset.
    let sub: Vec<Sample> = samples.iter().step_by(stride).copied().collect();
    let mut sub_seeds: Vec<u32> = seeds
        .unwrap_or_default()
        .into_iter()
        .step_by(stride)
        .collect();
    let mut estimate = |mesh: &Mesh, original: &[Option<DVec3>]| {
        let offset = mesh
            .vertices()
            .filter_map(|v| original[v.index()].map(|p| (mesh.position(v) - p).length()))
            .fold(0.0, f64::max);
        let hits = correspond(mesh, &faces, &sub, Some(&sub_seeds));
        sub_seeds = hit_faces(&hits);
        hits.iter().map(|h| h.d).fold(offset, f64::max)
    };
    // Given up: infinitely far, so the fit is undone below.
    let mut est_after = if worsened {
        f64::INFINITY
    } else {
        estimate(mesh, &mover.original)
    };
    // One ratio step from the mesh as it is (closed meshes; see the module docs), undone when
    // it raised the estimate by more than RATIO_TOLERANCE over `reference`: the estimate
    // after it, if kept.
    let target = input_area_volume(input);
    let mut keep_ratio = |mesh: &mut Mesh,
                          mover: &mut Mover<'_>,
                          t: &mut [f64],
                          normal: &mut [DVec3],
                          reference: f64|
     -> Option<f64> {
        if !(closed && ratio_step(mesh, &faces, &fixed, target, t, normal)) {
            return None;
        }
        let kept: Vec<(VertexId, DVec3)> = mesh
            .vertices()
            .filter(|v| !fixed[v.index()])
            .map(|v| (v, mesh.position(v)))
            .collect();
        let kept_original = mover.original.clone();
        mover.apply(mesh, t, normal);
        let est = estimate(mesh, &mover.original);
        if est > (1.0 + RATIO_TOLERANCE) * reference {
            for &(v, p) in &kept {
                mesh.set_position(v, p);
            }
            mover.original = kept_original;
            return None;
        }
        Some(est)
    };
    if !worsened {
        if let Some(est) = keep_ratio(mesh, &mut mover, &mut t, &mut normal, est_after) {
            est_after = est;
        }
    }
    let mut outcome = FitOutcome {
        original: MovedFrom::collect(mesh, &mover.original),
        ..Default::default()
    };
    outcome.moved = outcome.original.count_moved(mesh);
    if est_after > est_before && outcome.moved > 0 {
        outcome.undo(mesh);
        outcome.reverted = true;
        // The fit made the distance worse; keeping `r` alone may not (its offsets are a
        // fraction of the fit's): the ratio step alone, from the unfitted output, under its
        // own rule. cross.stl at 50% lost its r without it (delta_r 1.3e-6 -> 3.4e-3) when a
        // soft-floor break tipped its fit over; the step alone raised its estimate by 0.03%.
        mover.original.iter_mut().for_each(|o| *o = None);
        if keep_ratio(mesh, &mut mover, &mut t, &mut normal, est_before).is_some() {
            outcome.original = MovedFrom::collect(mesh, &mover.original);
            outcome.moved = outcome.original.count_moved(mesh);
        }
    }
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An icosphere with its vertices pushed in or out by a deterministic pattern, so its
    /// `r` differs from the round sphere's.
    fn bumpy_sphere() -> (Mesh, (f64, f64)) {
        let input = crate::generate::icosphere(3);
        let reference = input_area_volume(&input);
        let mut mesh = Mesh::from_indexed(&input).expect("icosphere builds");
        for v in mesh.vertices().collect::<Vec<_>>() {
            let p = mesh.position(v);
            let s = 1.0 + 0.03 * (7.0 * p.x).sin() * (5.0 * p.y).cos();
            mesh.set_position(v, p * s);
        }
        (mesh, reference)
    }

    /// The first round's test, on its hits: every distance of the correspondence (input
    /// samples to the output, the reverse points to the input) within `tol`.
    fn first_round_on_input(mesh: &Mesh, input: &IndexedMesh, tol: f64) -> bool {
        let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
        let samples = samples(input, mesh.n_vertices());
        let mut hits = correspond(mesh, &faces, &samples, None);
        let (mut w, mut seeds) = (vec![0.0; hits.len()], Vec::new());
        reverse_hits(
            mesh,
            &faces,
            &SurfaceDistance::new(input),
            &mut hits,
            &mut w,
            &mut seeds,
        );
        hits.iter().all(|h| h.d <= tol)
    }

    #[test]
    fn the_on_input_check_agrees_with_the_first_rounds_hits() {
        let input = crate::generate::cad_box_with_hole(48);
        let bvh = SurfaceDistance::new(&input);
        let check = |mesh: &Mesh, tol: f64| {
            let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
            let samples = samples(&input, mesh.n_vertices());
            let fast = on_input(mesh, &faces, &samples, &bvh, tol);
            assert_eq!(fast, first_round_on_input(mesh, &input, tol), "tol {tol}");
            fast
        };
        let mut mesh = Mesh::from_indexed(&input).expect("the box builds");
        assert!(check(&mesh, 1e-12), "the input itself is on the input");
        // One vertex lifted off its face: beyond a small tolerance, within a large one.
        let v = mesh.vertices().nth(7).expect("a vertex");
        let n = mesh
            .vertex_faces(v)
            .map(|f| {
                let [a, b, c] = mesh.face_positions(f);
                doubled_area_vector(a, b, c)
            })
            .sum::<DVec3>()
            .normalize();
        mesh.set_position(v, mesh.position(v) + 1e-4 * n);
        assert!(!check(&mesh, 1e-6));
        assert!(check(&mesh, 1e-2));
        // A curved surface against a sphere's own input: off it at once.
        let sphere = crate::generate::icosphere(3);
        let mut round = Mesh::from_indexed(&sphere).expect("the sphere builds");
        for v in round.vertices().collect::<Vec<_>>() {
            round.set_position(v, round.position(v) * 1.001);
        }
        let faces: Vec<[VertexId; 3]> = round.faces().map(|f| round.face_vertices(f)).collect();
        let samples = samples(&sphere, round.n_vertices());
        let sphere_bvh = SurfaceDistance::new(&sphere);
        assert!(!on_input(&round, &faces, &samples, &sphere_bvh, 1e-6));
        assert!(!first_round_on_input(&round, &sphere, 1e-6));
    }

    fn log_ratio_gap(mesh: &Mesh, (a_in, v_in): (f64, f64)) -> f64 {
        let (a, v) = area_volume(mesh);
        (a / a_in).ln() - (v / v_in).ln()
    }

    #[test]
    fn the_per_face_solve_is_the_per_hit_iteration() {
        // Hits spread over the faces of a bumpy sphere (several per face, some unusable),
        // solved per face and by the per-hit iteration it sums: the same offsets.
        let (mesh, _) = bumpy_sphere();
        let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
        let cap = mesh.vertex_capacity();
        let face_n: Vec<DVec3> = faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| mesh.position(v));
                doubled_area_vector(a, b, c).normalize_or_zero()
            })
            .collect();
        let normal: Vec<DVec3> = (0..cap)
            .map(|i| mesh.position(VertexId(i as u32)).normalize_or_zero())
            .collect();
        let mut hits = Vec::new();
        let mut weight = Vec::new();
        for k in 0..7 * faces.len() {
            let x = (k as f64 * 0.618_034).fract();
            let y = (k as f64 * 0.414_214).fract() * (1.0 - x);
            hits.push(Hit {
                face: if k % 11 == 5 {
                    u32::MAX
                } else {
                    ((k * 37) % faces.len()) as u32
                },
                b: [x, y, 1.0 - x - y],
                r: 0.01 * (k as f64).sin(),
                d: 0.0,
            });
            weight.push(1.0 + (k % 3) as f64);
        }
        let mut fixed = vec![false; cap];
        fixed[3] = true;
        let system = FaceSystem::assemble(&faces, &face_n, &normal, &hits, &weight);
        let corners = Corners::new(&faces, cap);
        let mut t = vec![0.0; cap];
        let (mut den, mut resid) = (vec![0.0; cap], vec![[0.0; 3]; faces.len()]);
        system.solve(&faces, &corners, &fixed, &mut t, &mut den, &mut resid);
        // The per-hit iteration: r'_p = r_p - sum_i c_i t_i, t_v += sum_p w b_v r'_p / D_v.
        let mut want = vec![0.0; cap];
        let mut d = vec![0.0; cap];
        for (h, w) in hits.iter().zip(&weight) {
            if h.face != u32::MAX {
                for (i, v) in faces[h.face as usize].iter().enumerate() {
                    d[v.index()] += w * h.b[i];
                }
            }
        }
        for _ in 0..SOLVE_ITERS {
            let mut num = vec![0.0; cap];
            for (h, w) in hits.iter().zip(&weight) {
                if h.face == u32::MAX {
                    continue;
                }
                let tri = faces[h.face as usize];
                let nf = face_n[h.face as usize];
                let r = h.r
                    - (0..3)
                        .map(|i| h.b[i] * normal[tri[i].index()].dot(nf) * want[tri[i].index()])
                        .sum::<f64>();
                for (i, v) in tri.iter().enumerate() {
                    num[v.index()] += w * h.b[i] * r;
                }
            }
            for v in 0..cap {
                if !fixed[v] && d[v] > 0.0 {
                    want[v] += num[v] / d[v];
                }
            }
        }
        assert_eq!(t[3], 0.0, "a fixed vertex keeps its offset");
        assert!(
            want.iter().any(|&x| x.abs() > 1e-4),
            "the test moves something"
        );
        for v in 0..cap {
            assert!(
                (t[v] - want[v]).abs() <= 1e-12,
                "vertex {v}: {} vs {}",
                t[v],
                want[v]
            );
        }
    }

    #[test]
    fn area_volume_of_the_mesh_matches_the_indexed_input() {
        let input = crate::generate::icosphere(2);
        let mesh = Mesh::from_indexed(&input).expect("icosphere builds");
        let (a, v) = area_volume(&mesh);
        let (ai, vi) = input_area_volume(&input);
        assert!((a - ai).abs() < 1e-12 * ai && (v - vi).abs() < 1e-12 * vi);
        // Close to the unit sphere's 4 pi and 4/3 pi, below them (inscribed).
        assert!(a < 4.0 * std::f64::consts::PI && a > 0.95 * 4.0 * std::f64::consts::PI);
        assert!(v < 4.0 / 3.0 * std::f64::consts::PI && v > 0.9 * 4.0 / 3.0 * std::f64::consts::PI);
    }

    #[test]
    fn ratio_steps_close_the_gap_like_newton_steps() {
        let (mut mesh, reference) = bumpy_sphere();
        let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
        let fixed = vec![false; mesh.vertex_capacity()];
        let mut t = vec![0.0; mesh.vertex_capacity()];
        let mut normal = vec![DVec3::ZERO; mesh.vertex_capacity()];
        let mut gaps = vec![log_ratio_gap(&mesh, reference)];
        assert!(gaps[0].abs() > 1e-3, "the pattern must move r: {}", gaps[0]);
        for _ in 0..2 {
            assert!(ratio_step(
                &mesh,
                &faces,
                &fixed,
                reference,
                &mut t,
                &mut normal
            ));
            for v in mesh.vertices().collect::<Vec<_>>() {
                let p = mesh.position(v) + t[v.index()] * normal[v.index()];
                mesh.set_position(v, p);
            }
            gaps.push(log_ratio_gap(&mesh, reference));
        }
        // A wrong gradient (sign, factor, or a missing term) leaves a first-order gap; the
        // exact one leaves the second-order rest (3% here), and less again after a second step.
        assert!(gaps[1].abs() < 0.1 * gaps[0].abs(), "gaps {gaps:?}");
        assert!(gaps[2].abs() < 0.1 * gaps[1].abs(), "gaps {gaps:?}");
    }

    #[test]
    fn a_ratio_step_leaves_fixed_vertices_and_a_matching_mesh_alone() {
        let (mesh, _) = bumpy_sphere();
        let faces: Vec<[VertexId; 3]> = mesh.faces().map(|f| mesh.face_vertices(f)).collect();
        let mut fixed = vec![false; mesh.vertex_capacity()];
        fixed[0] = true;
        let mut t = vec![0.0; mesh.vertex_capacity()];
        let mut normal = vec![DVec3::ZERO; mesh.vertex_capacity()];
        assert!(ratio_step(
            &mesh,
            &faces,
            &fixed,
            (1.0, 1.0),
            &mut t,
            &mut normal
        ));
        assert_eq!(t[0], 0.0);
        assert!(t[1..].iter().any(|&x| x != 0.0));
        // Its own area and volume as the reference: nothing to correct.
        let own = area_volume(&mesh);
        assert!(!ratio_step(&mesh, &faces, &fixed, own, &mut t, &mut normal));
    }
}
