//! Tangential relaxation after the removals: slides the vertices of the sharpest triangles
//! along the surface to raise the smallest angle of their stars, each kept on the *input*
//! surface and the mesh kept Delaunay. Not in the paper (Algorithm 2, section 3.3, keeps every
//! output vertex an input vertex, and its only angle control is the Delaunay patch of each
//! hole); it answers the triangle-quality goal of issue 4.
//! [`SimplifyOptions::relax_angles`](super::SimplifyOptions::relax_angles)` = false` skips it.
//!
//! # Why
//!
//! Each removal's Delaunay patch maximises the smallest angle of *that hole's* triangulation,
//! but with the surviving vertices where the input had them; where the best triangulation of a
//! hole is still sharp, only moving a vertex helps. The removals' quality floor
//! ([`SimplifyOptions::min_angle_deg`](super::SimplifyOptions::min_angle_deg)) refuses such
//! removals instead, and a higher floor costs shape (docs/simplification.md, Triangle quality).
//!
//! # The pass
//!
//! ```text
//! repeat ROUNDS times (stop early when a round moves nothing, or when it neither raised the
//!         smallest angle by MIN_RISE nor lowered the number of faces under TARGET_DEG):
//!     C <- free vertices of the faces whose smallest angle is below TARGET_DEG, ordered by the
//!          smallest such angle (worst first; ties by vertex id); from the second round only
//!          those whose star changed in the last one
//!     for v in C, in order:
//!         n <- the star's area-weighted normal; on a crease (exactly two spokes whose faces'
//!              normals differ by more than CREASE_DEG) also t, the crease's direction
//!         for each goal g in {ODT centroid (area-weighted circumcentres), area-weighted
//!                             centroid, one-ring average}, each step s in STEPS:
//!             d <- s * (g - v) in the tangent plane (and, on a crease, s * (g - v) along t)
//!             skip d unless the star's smallest angle rises with v at v + d (no query)
//!             q <- closest point of the INPUT surface to v + d           (exact BVH query)
//!             keep q if it passes the checks below
//!         move v to the kept q with the largest smallest angle whose star passes the distance
//!         check, if any
//! ```
//!
//! The ODT centroid is the vertex update of optimal Delaunay triangulations (Chen and Xu,
//! 2004): it pulls a vertex towards the point that best equalises its star. The two centroids
//! are fall-backs where the circumcentres of obtuse triangles point the wrong way.
//!
//! # What a move must keep
//!
//! A move changes only the star of `v`, hence only the opposite angles of its spokes and of
//! its link edges. It is accepted only if:
//! - the star's smallest angle rises (by more than 1e-9 rad), so the mesh's never falls;
//! - every spoke and every link edge is locally Delaunay by the metrics' own test
//!   ([`crate::geom::is_nld`] of [`crate::geom::opposite_angle_sum`], pi + 1e-9);
//! - no star triangle becomes degenerate ([`Mesh::is_degenerate_triangle`]) or turns more than
//!   [`super::fit::MAX_TURN_DEG`] from its normal before the pass (so none turns over);
//! - the projection is not a jump: the closest input point is no further from the tangent-plane
//!   point than the step is long (a thin part's other side is refused);
//! - the star does not get further from the input: the largest distance to the input of five
//!   samples per star triangle (`SAMPLES`), and of `v`'s position before the pass (an input
//!   point) to the star, stays below the larger of its value before the move and [`SLACK`]
//!   times the largest face-centroid distance among the first candidates' stars, and below the
//!   shape bound `h` (`max_hausdorff_rel`) when there is one. Without this check the first
//!   version moved crease vertices off fandisk's creases (Hausdorff 0.001% -> 1.1% of the
//!   diagonal) and bump tops down their sides. The simplifier measures the exact distance at
//!   the end and undoes the pass if the bound is broken ([`RelaxOutcome::undo`]).
//!
//! Fixed vertices: boundary vertices, and every vertex on a feature edge when a feature angle
//! is set (not slid along its line: kept where it is). A vertex on a geometric crease moves
//! where the checks allow (on a straight crease, along it).
//!
//! # Performance
//!
//! Built only when some face is below the target: one [`SurfaceDistance`] over the input
//! triangles within reach of the candidates (a grid over the candidates' balls and one parallel
//! pass over the input, `nearby_input`; the whole input when many vertices are within reach),
//! `O(n)` plus `O(r log r)` for `r` triangles within reach. Each round is one parallel scan
//! of the faces (`O(m)`), a sort of the candidates, and for each candidate at most 24
//! `O(log n)` queries, `O(k)` angle checks, and the distance samples (`5k` checks) of each kept
//! trial until one passes; the moves are sequential, so the result does not depend on the
//! thread count. A sample only needs to be within the limit, not its distance
//! ([`SurfaceDistance::within_with_hint`], which stops at the first input triangle within it),
//! a trial's check stops at its first sample beyond it, and the star's deviation before the
//! move (`5k` full queries) is measured only when a trial is beyond the slack, since the limit
//! is never below the slack (on the 1M-face CAD box: 10% of the candidates). A trial's
//! projection climbs from the last trial's triangle, and its tangent-plane check stops at the
//! first star triangle not above the floor. With the same moves, the pass on the 1M-face CAD
//! box went from about 18 s to 7 s (docs/simplification.md, CAD fans: the relaxation at 1M).
//! Hand-written on top of the metrics' exact closest-point query: the pass is the checks, and
//! the query is already here.

use super::fit::MAX_TURN_DEG;
use super::moved::MovedFrom;
use super::predicates::star_move_ok;
use crate::geom::{
    circumcenter, closest_point_on_triangle, doubled_area_vector, triangle_angles, DVec3,
};
use crate::mesh::{FaceId, Mesh, VertexId};
use crate::metrics::{QueryHint, SurfaceDistance};
use crate::IndexedMesh;
use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;
use std::time::Instant;

/// Faces whose smallest angle is below this, in degrees, have their vertices relaxed.
pub const TARGET_DEG: f64 = 20.0;
/// Rounds of the pass (each one scan of the faces and one sweep over the candidates).
pub const ROUNDS: usize = 6;
/// Fractions of the way to each goal position that are tried.
const STEPS: [f64; 4] = [1.0, 0.5, 0.25, 0.125];
/// The least rise of the star's smallest angle that counts as one, in radians.
const MIN_RISE: f64 = 1e-9;
/// A spoke whose faces' normals differ by more than this, in degrees, is a crease spoke.
pub const CREASE_DEG: f64 = 40.0;
/// A moved star may come within this fraction of the estimated largest distance of the output
/// to the input, even when that takes it further from the input than it was.
pub const SLACK: f64 = 0.25;
/// The most face centroids of that estimate.
const ESTIMATE_FACES: usize = 100_000;
/// Above this fraction of the vertices within reach, the pass queries the whole input.
const SUBSET_BELOW: f64 = 0.25;
/// An input triangle whose box spans more grid cells than this is kept without a look-up.
const MAX_CELLS: u64 = 64;

/// What one relaxation pass did, and how to undo it.
#[derive(Clone, Debug, Default)]
pub struct RelaxOutcome {
    /// Vertices at a position other than their position before the pass.
    pub moved: usize,
    /// Accepted moves (a vertex moved in several rounds counts once per round).
    pub moves: usize,
    /// Wall time, in milliseconds.
    pub ms: f64,
    /// Whether the simplifier undid the pass (the exact distance broke the shape bound).
    pub reverted: bool,
    /// Smallest triangle angle before the pass, in degrees.
    pub min_angle_before_deg: f64,
    /// Smallest triangle angle after the pass, in degrees.
    pub min_angle_after_deg: f64,
    /// The positions before the pass of every vertex it moved.
    original: MovedFrom,
}

impl RelaxOutcome {
    /// Puts every moved vertex back where it was before the pass (bit-identical).
    pub fn undo(&mut self, mesh: &mut Mesh) {
        self.original.restore(mesh);
        self.moved = 0;
    }
}

/// The pass parameters from the simplifier.
pub(super) struct RelaxParams<'a> {
    /// Feature edges of the output (vertex pairs): their vertices never move.
    pub features: Option<&'a HashSet<(u32, u32)>>,
    /// The shape bound in mesh units (infinite when none).
    pub h_abs: f64,
    /// The caller's hierarchy of the whole input (the fit and the final measurement use the
    /// same one); `None`: a hierarchy of its own when the pass needs the whole input.
    pub input_dist: Option<&'a SurfaceDistance>,
}

/// The smallest angle of triangle (a, b, c), in radians.
#[inline]
fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    triangle_angles(a, b, c)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Whether a round made progress from `before` to `now` ([`sharp_summary`]s): the smallest
/// angle rose by at least [`MIN_RISE`] (what a trial must raise its star by), or fewer faces
/// are under the target. A rise below that is rounding: on the 1M-face CAD box it kept four
/// more rounds going (the smallest angle 0.00144 -> 0.00413 degrees, 99.97% of the faces under
/// 5 degrees either way) for 5 s of the run (docs/simplification.md, "The relaxation's end").
fn made_progress(before: (f64, usize), now: (f64, usize)) -> bool {
    now.0 > before.0 + MIN_RISE || now.1 < before.1
}

/// The smallest face angle and how many faces are below `target`, of [`face_min_angles`].
fn sharp_summary(angles: &[f64], target: f64) -> (f64, usize) {
    let min = angles.iter().copied().fold(f64::INFINITY, f64::min);
    (min, angles.iter().filter(|&&a| a < target).count())
}

/// The smallest angle of every live face (indexed by face id; infinite for dead slots).
fn face_min_angles(mesh: &Mesh) -> Vec<f64> {
    let mut out = vec![f64::INFINITY; mesh.face_capacity()];
    out.par_iter_mut().enumerate().for_each(|(i, a)| {
        let f = FaceId(i as u32);
        if mesh.is_live_face(f) {
            let [p, q, r] = mesh.face_positions(f);
            *a = min_angle(p, q, r);
        }
    });
    out
}

/// The smallest angle of the star of `v` with `v` at `p`, or `None` when the move to `p`
/// breaks a check of the [module docs](self) (the shape bound aside).
fn star_min_angle(
    mesh: &Mesh,
    normal0: &[DVec3],
    cos_turn: f64,
    v: VertexId,
    p: DVec3,
) -> Option<f64> {
    let mut m = f64::INFINITY;
    let ok = star_move_ok(mesh, normal0, cos_turn, v, p, |_, pu, pw| {
        m = m.min(min_angle(p, pu, pw));
        true
    });
    (ok && m.is_finite()).then_some(m)
}

/// Whether [`star_min_angle`] of `v` at `p` is `Some(m)` with `m > floor`: the same answer,
/// but it stops at the first star triangle whose smallest angle is not above `floor` (most
/// trials of a sharp star), before that triangle's Delaunay checks and the rest of the star.
fn star_rises_above(
    mesh: &Mesh,
    normal0: &[DVec3],
    cos_turn: f64,
    v: VertexId,
    p: DVec3,
    floor: f64,
) -> bool {
    // `star_min_angle`'s `m` is the least of the triangles' angles (an infinite one, of a
    // triangle without a finite angle, changes nothing), so it is above `floor` exactly when
    // every triangle's is and one of them is finite.
    let mut m = f64::INFINITY;
    let ok = star_move_ok(mesh, normal0, cos_turn, v, p, |_, pu, pw| {
        let a = min_angle(p, pu, pw);
        m = m.min(a);
        a > floor
    });
    ok && m.is_finite() && m > floor
}

/// Barycentrics (at `v`, `u`, `w`) of the samples of a star triangle (`v`, `u`, `w`): its
/// centroid, three inner points and the midpoint of spoke (`v`, `u`). (Link edges do not move.)
const SAMPLES: [[f64; 3]; 5] = [
    [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
    [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
    [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
    [0.5, 0.5, 0.0],
];

/// The far edge `(u, w)` of each face of `v`'s star, as positions.
fn star_rim(mesh: &Mesh, v: VertexId) -> impl Iterator<Item = (DVec3, DVec3)> + '_ {
    mesh.outgoing_halfedges(v)
        .filter(move |&h| mesh.face(h).is_some())
        .map(move |h| {
            (
                mesh.position(mesh.head(h)),
                mesh.position(mesh.head(mesh.next(h))),
            )
        })
}

/// The distance of the input point `anchor` to the star of `v` with `v` at `p` (0 when the star
/// has no face).
fn anchor_distance(mesh: &Mesh, v: VertexId, p: DVec3, anchor: DVec3) -> f64 {
    let d = star_rim(mesh, v)
        .map(|(pu, pw)| (closest_point_on_triangle(anchor, p, pu, pw) - anchor).length())
        .fold(f64::INFINITY, f64::min);
    if d.is_finite() {
        d
    } else {
        0.0
    }
}

/// How far the star of `v`, with `v` at `p`, is from the input: the largest distance of its
/// samples (`SAMPLES`) to the input and of the input point `anchor` (where `v` was before
/// the pass) to the star.
fn star_deviation(
    mesh: &Mesh,
    input: &SurfaceDistance,
    v: VertexId,
    p: DVec3,
    anchor: DVec3,
) -> f64 {
    let mut hint = QueryHint::default();
    let mut dev = 0.0f64;
    for (pu, pw) in star_rim(mesh, v) {
        for b in SAMPLES {
            dev = dev.max(input.distance_with_hint(b[0] * p + b[1] * pu + b[2] * pw, &mut hint));
        }
    }
    dev.max(anchor_distance(mesh, v, p, anchor))
}

/// Whether [`star_deviation`] of the star of `v`, with `v` at `p`, is at most `limit`: the same
/// answer (the anchor's distance, then each sample's through
/// [`SurfaceDistance::within_with_hint`], which is exactly `distance <= limit`), but it stops at
/// the first sample beyond `limit`, and a sample within it needs only some input triangle
/// within `limit`, not the nearest one.
fn star_within(
    mesh: &Mesh,
    input: &SurfaceDistance,
    v: VertexId,
    p: DVec3,
    anchor: DVec3,
    limit: f64,
) -> bool {
    // `star_deviation` is the largest of 0, the anchor's distance and the samples' distances,
    // none of them NaN.
    if !(0.0 <= limit && anchor_distance(mesh, v, p, anchor) <= limit) {
        return false;
    }
    let mut hint = QueryHint::default();
    star_rim(mesh, v).all(|(pu, pw)| {
        SAMPLES
            .iter()
            .all(|b| input.within_with_hint(b[0] * p + b[1] * pu + b[2] * pw, limit, &mut hint))
    })
}

/// How a vertex may move: in its tangent plane (the star's unit normal), and, on a crease,
/// also along the crease (its unit direction).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Freedom {
    normal: DVec3,
    crease: Option<DVec3>,
}

/// The goal positions of `v` (see the [module docs](self)) and how it may move (`None`: a
/// degenerate star). A spoke whose two faces' normals differ by more than [`CREASE_DEG`] is a
/// crease spoke: with exactly two, `v` is on a crease and may also slide along it.
fn goals(mesh: &Mesh, v: VertexId, cos_crease: f64) -> ([Option<DVec3>; 3], Option<Freedom>) {
    let p = mesh.position(v);
    let (mut n, mut area, mut odt, mut cen, mut odt_ok) =
        (DVec3::ZERO, 0.0, DVec3::ZERO, DVec3::ZERO, true);
    let (mut ring, mut k) = (DVec3::ZERO, 0usize);
    let (mut creases, mut sharp) = (0usize, [DVec3::ZERO; 2]);
    for h in mesh.outgoing_halfedges(v) {
        let pu = mesh.position(mesh.head(h));
        ring += pu;
        k += 1;
        if mesh.face(h).is_some() {
            let pw = mesh.position(mesh.head(mesh.next(h)));
            let n2 = doubled_area_vector(p, pu, pw);
            let a = 0.5 * n2.length();
            n += n2;
            area += a;
            cen += a * (p + pu + pw) / 3.0;
            match circumcenter(p, pu, pw) {
                Some(c) => odt += a * c,
                None => odt_ok = false,
            }
            // The face right of the spoke: (v, x, u), x the tail of the twin's previous.
            if let Some(g) = mesh.opposite_vertex(h.twin()) {
                let pg = mesh.position(g);
                let m = doubled_area_vector(p, pg, pu).normalize_or_zero();
                if n2.normalize_or_zero().dot(m) < cos_crease {
                    if creases < 2 {
                        sharp[creases] = (pu - p).normalize_or_zero();
                    }
                    creases += 1;
                }
            }
        }
    }
    let normal = n.normalize_or_zero();
    if area.is_nan() || area <= 0.0 || k == 0 || normal == DVec3::ZERO {
        return ([None; 3], None);
    }
    let crease = (creases == 2)
        .then(|| (sharp[0] - sharp[1]).normalize_or_zero())
        .filter(|t| *t != DVec3::ZERO);
    let freedom = Some(Freedom { normal, crease });
    let odt = (odt_ok && odt.is_finite()).then(|| odt / area);
    ([odt, Some(cen / area), Some(ring / k as f64)], freedom)
}

/// A lower estimate of the largest distance of the output to the input near the pass: the
/// largest distance of the centroids of at most [`ESTIMATE_FACES`] faces of `faces`.
fn deviation_estimate(mesh: &Mesh, input: &SurfaceDistance, faces: &[FaceId]) -> f64 {
    let stride = faces.len().div_ceil(ESTIMATE_FACES).max(1);
    let centroids: Vec<DVec3> = faces
        .iter()
        .step_by(stride)
        .map(|&f| {
            let [a, b, c] = mesh.face_positions(f);
            (a + b + c) / 3.0
        })
        .collect();
    input.largest_distance(&centroids)
}

/// The input triangles the pass can reach from the `covered` vertices, as a triangle soup (each
/// triangle its own three corners), or `None` when `covered` is more than [`SUBSET_BELOW`] of
/// the mesh and the whole input is cheaper.
///
/// A covered vertex reaches the ball of twice its longest spoke around it (its star, and every
/// trial position, lies within one spoke). The balls' boxes mark cells of a grid as large as
/// the largest ball, and every input triangle whose box touches a marked cell (or spans more
/// than [`MAX_CELLS`] cells) is kept: a superset of the triangles within reach. A query outside
/// reach can only find a point further than the true closest one, which the checks refuse.
fn nearby_input(mesh: &Mesh, input: &IndexedMesh, covered: &[VertexId]) -> Option<IndexedMesh> {
    if covered.len() as f64 > SUBSET_BELOW * mesh.n_vertices() as f64 {
        return None;
    }
    let balls: Vec<(DVec3, f64)> = covered
        .iter()
        .map(|&v| {
            let p = mesh.position(v);
            let r = mesh
                .one_ring(v)
                .map(|u| (mesh.position(u) - p).length())
                .fold(0.0, f64::max);
            (p, 2.0 * r)
        })
        .collect();
    let cell = balls.iter().map(|b| b.1).fold(0.0, f64::max);
    if !(cell.is_finite() && cell > 0.0) {
        return None;
    }
    let key = |x: DVec3| (x / cell).floor().as_i64vec3().to_array();
    let mut marked: HashSet<[i64; 3]> = HashSet::default();
    for &(p, r) in &balls {
        let (lo, hi) = (key(p - DVec3::splat(r)), key(p + DVec3::splat(r)));
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    marked.insert([i, j, k]);
                }
            }
        }
    }
    let n = input.positions.len();
    let positions: Vec<[f64; 3]> = input
        .triangles
        .par_iter()
        .filter(|t| t.iter().all(|&i| (i as usize) < n))
        .filter_map(|t| {
            let c = t.map(|i| crate::geom::v3(input.positions[i as usize]));
            if !c.iter().all(|x| x.is_finite()) {
                return None;
            }
            let (lo, hi) = (key(c[0].min(c[1]).min(c[2])), key(c[0].max(c[1]).max(c[2])));
            let span = (0..3).map(|a| (hi[a] - lo[a] + 1) as u64).product::<u64>();
            let near = span > MAX_CELLS
                || (lo[0]..=hi[0]).any(|i| {
                    (lo[1]..=hi[1]).any(|j| (lo[2]..=hi[2]).any(|k| marked.contains(&[i, j, k])))
                });
            near.then(|| c.map(|x| x.to_array()))
        })
        .flatten_iter()
        .collect();
    let triangles = (0..positions.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Some(IndexedMesh {
        positions,
        triangles,
    })
}

/// Relaxes the sharpest triangles of the simplified `mesh` against `input` (see the
/// [module docs](self)).
pub(super) fn relax(
    mesh: &mut Mesh,
    input: &IndexedMesh,
    params: &RelaxParams<'_>,
) -> RelaxOutcome {
    let t0 = Instant::now();
    let target = TARGET_DEG.to_radians();
    let mut angles = face_min_angles(mesh);
    let min0 = angles.iter().copied().fold(f64::INFINITY, f64::min);
    let mut outcome = RelaxOutcome {
        min_angle_before_deg: min0.min(std::f64::consts::PI).to_degrees(),
        min_angle_after_deg: min0.min(std::f64::consts::PI).to_degrees(),
        ..Default::default()
    };
    if min0.is_nan() || min0 >= target {
        outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
        return outcome;
    }
    let cap = mesh.vertex_capacity();
    let mut fixed = vec![true; cap];
    for v in mesh.vertices() {
        let on_feature = params.features.is_some_and(|fs| {
            mesh.one_ring(v)
                .any(|u| fs.contains(&(v.0.min(u.0), v.0.max(u.0))))
        });
        fixed[v.index()] = on_feature || mesh.is_boundary_vertex(v);
    }
    let mut normal0 = vec![DVec3::ZERO; mesh.face_capacity()];
    for f in mesh.faces() {
        let [a, b, c] = mesh.face_positions(f);
        normal0[f.index()] = doubled_area_vector(a, b, c).normalize_or_zero();
    }
    let cos_turn = MAX_TURN_DEG.to_radians().cos();
    let cos_crease = CREASE_DEG.to_radians().cos();
    // The vertices the pass may try (round-0 candidates) and their rings: the input near them.
    let mut covered = vec![false; cap];
    let mut star_faces: Vec<FaceId> = Vec::new();
    for f in mesh.faces() {
        if angles[f.index()] < target {
            for v in mesh.face_vertices(f) {
                if !fixed[v.index()] && !covered[v.index()] {
                    covered[v.index()] = true;
                    star_faces.extend(mesh.vertex_faces(v));
                }
            }
        }
    }
    let first: Vec<VertexId> = mesh.vertices().filter(|v| covered[v.index()]).collect();
    for &v in &first {
        for u in mesh.one_ring(v) {
            covered[u.index()] = true;
        }
    }
    let reach: Vec<VertexId> = mesh.vertices().filter(|v| covered[v.index()]).collect();
    let own;
    let surface: &SurfaceDistance = match (nearby_input(mesh, input, &reach), params.input_dist) {
        (Some(part), _) => {
            own = SurfaceDistance::new(&part);
            &own
        }
        (None, Some(shared)) => shared,
        (None, None) => {
            own = SurfaceDistance::new(input);
            &own
        }
    };
    star_faces.sort_unstable();
    star_faces.dedup();
    // Any star may come this close to the largest distance (a lower estimate of it near the
    // candidates), bounded by the shape bound; a star already further may not get further.
    let slack = (SLACK * deviation_estimate(mesh, surface, &star_faces)).min(params.h_abs);
    let mut original: Vec<Option<DVec3>> = vec![None; cap];
    // Vertices whose star changed in the last round (all of them before the first).
    let mut dirty = vec![true; cap];
    let mut next_dirty = vec![false; cap];
    let mut seen = vec![false; cap];
    let mut cand: Vec<(f64, u32)> = Vec::new();
    let mut best: Vec<(f64, DVec3)> = Vec::new();
    // A round must raise the smallest angle or lower the number of faces under the target:
    // each move raises its own star's smallest angle but may lower a neighbour's, and on
    // meshes made of slivers (a CAD part's long faces) the moves then circle without progress
    // (a 20k-face box with a hole: 1600-2000 moves in each of 6 rounds, the same 8796 faces
    // under 20 degrees and the same smallest angle after every round).
    let mut progress = sharp_summary(&angles, target);
    for round in 0..ROUNDS {
        if round > 0 {
            angles = face_min_angles(mesh);
            let now = sharp_summary(&angles, target);
            if !made_progress(progress, now) {
                break;
            }
            progress = now;
        }
        cand.clear();
        for f in mesh.faces() {
            let a = angles[f.index()];
            if a < target {
                for v in mesh.face_vertices(f) {
                    if !fixed[v.index()] && dirty[v.index()] && covered[v.index()] {
                        cand.push((a, v.0));
                    }
                }
            }
        }
        cand.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        seen.iter_mut().for_each(|s| *s = false);
        next_dirty.iter_mut().for_each(|s| *s = false);
        let mut moves = 0;
        for &(_, vi) in &cand {
            let v = VertexId(vi);
            if std::mem::replace(&mut seen[v.index()], true) {
                continue;
            }
            let p0 = mesh.position(v);
            let Some(m0) = star_min_angle(mesh, &normal0, cos_turn, v, p0) else {
                // An already broken star (e.g. an NLD edge left by a run that stopped short):
                // no move can pass the checks that it fails now.
                continue;
            };
            let (goal, Some(freedom)) = goals(mesh, v, cos_crease) else {
                continue;
            };
            // Every trial that passes the local checks, best first. The trial is first checked
            // in the tangent plane (no query), then projected and checked again.
            best.clear();
            let mut near: Option<u32> = None;
            for g in goal.into_iter().flatten() {
                let d = g - p0;
                let n = freedom.normal;
                let dirs = [Some(d - d.dot(n) * n), freedom.crease.map(|t| d.dot(t) * t)];
                for s in dirs
                    .into_iter()
                    .flatten()
                    .flat_map(|d| STEPS.map(|s| s * d))
                {
                    let len = s.length();
                    if len == 0.0 || !len.is_finite() {
                        continue;
                    }
                    if !star_rises_above(mesh, &normal0, cos_turn, v, p0 + s, m0 + MIN_RISE) {
                        continue;
                    }
                    // From the last trial's triangle (the same answer as a fresh query, ties
                    // included; the climb starts near it).
                    let found = match near {
                        Some(t) => surface.closest_point_near(p0 + s, t),
                        None => surface.closest_point(p0 + s),
                    };
                    let Some((q, dist, tri)) = found else {
                        continue;
                    };
                    near = Some(tri);
                    if dist > len || q == p0 {
                        continue;
                    }
                    if let Some(m) = star_min_angle(mesh, &normal0, cos_turn, v, q) {
                        if m > m0 + MIN_RISE {
                            best.push((m, q));
                        }
                    }
                }
            }
            if best.is_empty() {
                continue;
            }
            best.sort_by(|x, y| y.0.total_cmp(&x.0));
            let anchor = original[v.index()].unwrap_or(p0);
            // The first trial whose star deviation is at most `limit`: the star's deviation
            // before the move (capped by the bound), but never below `slack`. A trial within
            // `slack` passes whatever the star's deviation now, so that one (a full query per
            // sample) is measured only for a trial beyond `slack`.
            let mut limit = None;
            let chosen = best.iter().map(|&(_, q)| q).find(|&q| {
                if star_within(mesh, surface, v, q, anchor, slack) {
                    return true;
                }
                let l = *limit.get_or_insert_with(|| {
                    star_deviation(mesh, surface, v, p0, anchor)
                        .min(params.h_abs)
                        .max(slack)
                });
                // `l == slack`: the same check again.
                l != slack && star_within(mesh, surface, v, q, anchor, l)
            });
            if let Some(q) = chosen {
                original[v.index()].get_or_insert(p0);
                mesh.set_position(v, q);
                moves += 1;
                next_dirty[v.index()] = true;
                for u in mesh.one_ring(v) {
                    next_dirty[u.index()] = true;
                }
            }
        }
        std::mem::swap(&mut dirty, &mut next_dirty);
        outcome.moves += moves;
        if moves == 0 {
            break;
        }
    }
    outcome.original = MovedFrom::collect(mesh, &original);
    outcome.moved = outcome.original.count_moved(mesh);
    let min1 = face_min_angles(mesh)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    outcome.min_angle_after_deg = min1.min(std::f64::consts::PI).to_degrees();
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{is_nld, opposite_angle_sum};

    #[test]
    fn a_round_that_only_rounds_the_smallest_angle_up_is_no_progress() {
        let before = (0.1, 50);
        assert!(!made_progress(before, (0.1 + 1e-17, 50)));
        assert!(!made_progress(before, (0.1 + 0.5 * MIN_RISE, 50)));
        assert!(made_progress(before, (0.2, 51)));
        assert!(made_progress(before, (0.1 + 2.0 * MIN_RISE, 50)));
        assert!(made_progress(before, (0.1, 49)));
        assert!(!made_progress(before, (0.05, 50)));
    }

    /// A flat hexagon fan whose centre (vertex 0) sits off-centre at `(x, 0, 0)`.
    fn fan(x: f64) -> IndexedMesh {
        let mut positions = vec![[x, 0.0, 0.0]];
        for i in 0..6 {
            let a = i as f64 * std::f64::consts::PI / 3.0;
            positions.push([a.cos(), a.sin(), 0.0]);
        }
        let triangles = (0..6).map(|i| [0, 1 + i, 1 + (i + 1) % 6]).collect();
        IndexedMesh {
            positions,
            triangles,
        }
    }

    fn params() -> RelaxParams<'static> {
        RelaxParams {
            features: None,
            h_abs: f64::INFINITY,
            input_dist: None,
        }
    }

    fn min_deg(mesh: &Mesh) -> f64 {
        face_min_angles(mesh)
            .into_iter()
            .fold(f64::INFINITY, f64::min)
            .to_degrees()
    }

    fn nld_count(mesh: &Mesh) -> usize {
        mesh.edges()
            .filter(|&e| {
                let [i, j] = mesh.edge_vertices(e);
                let [k, g] = mesh.opposite_vertices(e);
                k.zip(g).is_some_and(|(k, g)| {
                    is_nld(opposite_angle_sum(
                        mesh.position(i),
                        mesh.position(j),
                        mesh.position(k),
                        mesh.position(g),
                    ))
                })
            })
            .count()
    }

    #[test]
    fn an_off_centre_vertex_slides_in_its_plane_and_the_angle_rises() {
        let input = fan(0.0);
        let mut mesh = Mesh::from_indexed(&fan(0.8)).expect("fan builds");
        let before = min_deg(&mesh);
        assert!(before < TARGET_DEG, "the fixture must be sharp: {before}");
        let ring: Vec<[u64; 3]> = (1..7)
            .map(|i| mesh.position(VertexId(i)).to_array().map(f64::to_bits))
            .collect();
        let out = relax(&mut mesh, &input, &params());
        assert_eq!(out.moved, 1);
        assert!(out.min_angle_after_deg > before + 5.0, "{out:?}");
        assert!((min_deg(&mesh) - out.min_angle_after_deg).abs() < 1e-12);
        let c = mesh.position(VertexId(0));
        assert!(c.z.abs() < 1e-12 && c.x < 0.8, "{c:?}");
        // The boundary ring stays bit-identical; the mesh stays valid and Delaunay.
        for (i, bits) in (1..7).zip(&ring) {
            assert_eq!(
                &mesh.position(VertexId(i)).to_array().map(f64::to_bits),
                bits
            );
        }
        mesh.validate().expect("valid after relaxing");
        assert_eq!(nld_count(&mesh), 0);
    }

    #[test]
    fn undo_restores_the_positions_bit_for_bit() {
        let input = fan(0.0);
        let mut mesh = Mesh::from_indexed(&fan(0.8)).expect("fan builds");
        let p0 = mesh.position(VertexId(0));
        let mut out = relax(&mut mesh, &input, &params());
        assert!(out.moved > 0);
        out.undo(&mut mesh);
        assert_eq!(out.moved, 0);
        assert_eq!(
            mesh.position(VertexId(0)).to_array().map(f64::to_bits),
            p0.to_array().map(f64::to_bits)
        );
    }

    #[test]
    fn feature_vertices_and_good_meshes_are_left_alone() {
        let input = fan(0.0);
        // A spoke of the centre is a feature edge: the centre stays.
        let features: HashSet<(u32, u32)> = [(0, 1)].into_iter().collect();
        let mut mesh = Mesh::from_indexed(&fan(0.8)).expect("fan builds");
        let out = relax(
            &mut mesh,
            &input,
            &RelaxParams {
                features: Some(&features),
                h_abs: f64::INFINITY,
                input_dist: None,
            },
        );
        assert!(out.min_angle_before_deg < TARGET_DEG);
        assert_eq!((out.moved, out.moves), (0, 0));
        assert_eq!(mesh.position(VertexId(0)).x, 0.8);
        // No triangle under the target: nothing to do.
        let mut good = Mesh::from_indexed(&input).expect("fan builds");
        let out = relax(&mut good, &input, &params());
        assert_eq!(out.moved, 0);
        assert_eq!(out.min_angle_before_deg, out.min_angle_after_deg);
        assert!(out.min_angle_before_deg >= TARGET_DEG);
    }

    #[test]
    fn a_ridge_vertex_slides_along_the_ridge() {
        // A roof: ridge along x (z = 0), slopes down to z = -1 at y = +-1. The ridge vertex
        // 0 sits at x = 0.7 between ridge vertices at x = -1 and 1.
        let ridge = |x: f64| IndexedMesh {
            positions: vec![
                [x, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, -1.0],
                [-1.0, 0.0, 0.0],
                [0.0, -1.0, -1.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]],
        };
        let input = ridge(0.0);
        let mut mesh = Mesh::from_indexed(&ridge(0.7)).expect("roof builds");
        let before = min_deg(&mesh);
        let out = relax(&mut mesh, &input, &params());
        let c = mesh.position(VertexId(0));
        assert_eq!(out.moved, 1, "{out:?}");
        assert!(out.min_angle_after_deg > before);
        assert!(c.y.abs() < 1e-12 && c.z.abs() < 1e-12 && c.x < 0.7, "{c:?}");
        mesh.validate().expect("valid");
    }

    #[test]
    fn the_early_exit_checks_answer_as_the_full_measurements() {
        // `star_within(.., limit)` must be `star_deviation(..) <= limit` and
        // `star_rises_above(.., floor)` must be `star_min_angle(..) > floor`, at the measured
        // value itself and the floats either side of it (where a sample or a triangle that the
        // early exit skipped would show), on a CAD box (fans of slivers) with its vertices
        // moved off their positions in and out of the surface.
        let input = crate::generate::cad_box_with_hole(400);
        let mesh = Mesh::from_indexed(&input).expect("box builds");
        let surface = SurfaceDistance::new(&input);
        let mut normal0 = vec![DVec3::ZERO; mesh.face_capacity()];
        for f in mesh.faces() {
            let [a, b, c] = mesh.face_positions(f);
            normal0[f.index()] = doubled_area_vector(a, b, c).normalize_or_zero();
        }
        let cos_turn = MAX_TURN_DEG.to_radians().cos();
        let (mut deviations, mut rises) = (0, 0);
        for v in mesh.vertices().step_by(3) {
            let p0 = mesh.position(v);
            for (k, d) in [
                DVec3::new(1e-3, 0.0, 0.0),
                DVec3::new(0.0, -2e-3, 1e-4),
                DVec3::new(1e-5, 1e-5, 3e-3),
                DVec3::ZERO,
            ]
            .into_iter()
            .enumerate()
            {
                let p = p0 + d;
                let dev = star_deviation(&mesh, &surface, v, p, p0);
                for limit in [
                    dev,
                    dev.next_up(),
                    dev.next_down(),
                    0.0,
                    0.5 * dev,
                    f64::NAN,
                ] {
                    assert_eq!(
                        star_within(&mesh, &surface, v, p, p0, limit),
                        dev <= limit,
                        "vertex {v:?}, offset {k}, deviation {dev:e}, limit {limit:e}"
                    );
                }
                deviations += usize::from(dev > 0.0);
                let m = star_min_angle(&mesh, &normal0, cos_turn, v, p);
                let floors = m.map_or([0.0, 1.0, -1.0, 0.1], |m| {
                    [m, m.next_up(), m.next_down(), 0.5 * m]
                });
                for floor in floors {
                    assert_eq!(
                        star_rises_above(&mesh, &normal0, cos_turn, v, p, floor),
                        m.is_some_and(|m| m > floor),
                        "vertex {v:?}, offset {k}, angle {m:?}, floor {floor:e}"
                    );
                }
                rises += usize::from(m.is_some());
            }
        }
        assert!(
            deviations > 500 && rises > 200,
            "{deviations} / {rises} cases"
        );
    }

    #[test]
    fn a_tight_shape_bound_refuses_moves_that_leave_the_input() {
        // A bent fan: the input is the flat hexagon, the mesh's centre is lifted off it, so
        // every star is already `0.2` from the input; with a bound below that, moves that keep
        // the star that far are refused (the limit is min(star's distance, bound)).
        let input = fan(0.0);
        let mut lifted = fan(0.8);
        lifted.positions[0][2] = 0.2;
        let mut mesh = Mesh::from_indexed(&lifted).expect("fan builds");
        assert!(min_deg(&mesh) < TARGET_DEG);
        let out = relax(
            &mut mesh,
            &input,
            &RelaxParams {
                features: None,
                h_abs: 1e-3,
                input_dist: None,
            },
        );
        // Projected onto the input the centre drops to z = 0, which brings the star within
        // the bound: that move is allowed, and nothing ends further than the bound allows.
        if out.moved > 0 {
            assert!(mesh.position(VertexId(0)).z.abs() < 1e-12);
        }
        let surface = SurfaceDistance::new(&input);
        let p = mesh.position(VertexId(0));
        let dev = star_deviation(&mesh, &surface, VertexId(0), p, p);
        assert!(out.moved == 0 || dev <= 1e-3, "{dev}");
    }
}
