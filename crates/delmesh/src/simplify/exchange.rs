//! Vertex exchange (not in the paper; issue 4): after the removals, the relaxation and the fit,
//! move vertices from where the output is close to the input to where it is farthest, keeping
//! the vertex count.
//!
//! Algorithm 2 stops at the target count; its greedy order decides where the last removals cut
//! across the input. On `bumpy.off` at 50% the symmetric Hausdorff distance sits at the tip of
//! a bump whose nearest output vertex is 1.8% of the diagonal away, and both directions of the
//! distance are equal there (0.278% input to output, 0.263% output to input, on dense samples
//! of both surfaces): a removal cut the tip off and the fit split the error on both sides. No
//! move of the existing vertices brings the tip back; a vertex there does.
//!
//! ```text
//! M, spots <- measure: input vertices (and under a slack, below, the centroid and edge
//!             midpoints of input faces) to the output, and the centroid, edge midpoints and
//!             corners of each output face to the input; spots = the samples within
//!             SPOT_FRACTION of the largest distance M, the farthest per output face (input
//!             face samples are not spots)
//! if M is within fit::ON_INPUT_REL of the diagonal: stop (the output is on the input)
//! slack <- 1
//! until MAX_ROUNDS rounds are kept:
//!     for each spot (at most MAX_SPOTS):
//!         split the free edge of the spot's face nearest the spot (the far edge itself when
//!         the farthest sample was an edge midpoint), put the new vertex on the spot (an
//!         input vertex), restore the Delaunay property around it by Lawson flips
//!         remove the cheapest queued vertex (the removal loop's own queue, patch and checks)
//!         away from every spot whose patch stays within slack * LEVEL_FRACTION * M of the
//!         input
//!         any check failing: the insertion is undone (flips back, the vertex removed)
//!     no exchange made: stop if a round was kept or no insertion passed; else slack <- the
//!         next of REMOVAL_SLACK (none left, or no fit: stop), and the round again
//!     slack above 1: fit the whole mesh again (the vertex fit); from then on the measure also
//!         takes the input's face samples, the step's start measured again that way
//!     measure again: keep the round if M did not grow and the excess of the distances over
//!     SPOT_FRACTION * M shrank; otherwise restore the mesh as it was before the round, stop
//! if M did not drop over the kept rounds: restore the mesh as it was before the step
//! ```
//!
//! The slack: a removal's patch is not fitted yet when it is checked, and the fit then splits
//! its error on both sides of the input, so a patch held to the level before its fit is held
//! tighter than the output will be. On `bumpy.off` at 50% the loop had spent the error evenly
//! and every removal the queue offered was refused at slack 1: no exchange. A first round whose
//! insertions pass but no removal does is tried again with removals up to 1.15, then 1.3 times
//! the level, and fitted again before it is measured (docs/simplification.md, "The exchange's
//! refit"). Where removals pass at 1 the rounds are as they were, without a refit.
//!
//! The excess criterion lets a round count when several spots share the largest distance
//! (three symmetric bump tips on `bumpy.off`), each round lowering some of them; the final test
//! keeps only steps that lower the measured maximum.
//!
//! # What every exchange keeps
//! The vertex count (one insertion, one removal); the Delaunay property (every edge of every
//! face at a changed vertex is tested at `pi + 1e-9`; the removal is the loop's checked
//! removal); the boundary and the feature lines (no boundary or feature edge is split or
//! flipped, and the removal's locks hold); the topology (a split, flips, a checked removal);
//! the mesh's smallest angle (no new face is sharper than the sharpest face when the step
//! starts); input positions (a new vertex is put on an input vertex, so without the fit and the
//! relaxation every output vertex is still an input vertex). New faces face like the faces they
//! replace and fold no sharper than the removals allow. The shape bound: removals keep the
//! loop's estimate, and the caller undoes the whole step when the exact distance at the end
//! breaks `max_hausdorff_rel` ([`ExchangeOutcome::start`]).
//!
//! # Why after the fit
//! Run between the removals and the relaxation (the first version), the step lowered its own
//! measure on every row where it made exchanges, but the fit after it did not keep the gain:
//! bumpy at 20% went 0.550% -> 0.722%, fertility at 20% 0.417% -> 0.482%, and delta_r on
//! elephant at 20% 0.0003 -> 0.0095. Measured after the fit, it judges the surface that is
//! output. The fit's own undo (when the bound breaks) restores vertex positions by id, so the
//! exchange is undone first.
//!
//! # The angle lift
//! Faces sharper than the removals' quality floor (`min_angle_deg`, 10 degrees by default) can
//! outlive the removals: the floor compares a patch with its star's own sharpest angle, and
//! the soft floor lets a few removals below it. The relaxation moves vertices and keeps the
//! connectivity; the faces it leaves need a new vertex. [`lift_angles`] runs the same
//! exchanges with other spots, as Delaunay refinement does:
//!
//! ```text
//! faces <- the faces below the floor with no CAD fan centre as a corner, sharpest first
//! if none, or more than LIFT_ROUNDS * MAX_SPOTS: stop (the smallest angle could not rise)
//! M <- measure; repeat at most LIFT_ROUNDS times:
//!     the MAX_SPOTS sharpest faces; bar <- min(the next face's angle, the floor)
//!     for each: its circumcentre put on the input (the nearest input vertex when the fit
//!         and the relaxation are off), in the output face found by walking there across
//!         free edges (none beyond a boundary or feature edge); split, move, Lawson flips,
//!         remove the cheapest vertex elsewhere, as above, with no new face sharper than bar
//!         and none farther than LEVEL_FRACTION * M (or ON_INPUT_REL of the diagonal)
//!     measure again: keep the round if M did not grow and the faces' smallest angle rose,
//!         or held with fewer faces below the floor; otherwise restore it and stop
//! ```
//!
//! The circumcentre is the point that Delaunay refinement inserts: in the plane, each new
//! face at the old face's shortest edge has twice its smallest angle (5.7 -> 11.4 degrees in
//! the unit test). A fan's slivers are left alone: every exchange there re-evaluates the
//! centre's thousands of neighbours. The caller measures the output exactly before and after
//! the lift and undoes it when the Hausdorff distance grew, `delta_r` rose above both its
//! value before and [`LIFT_DELTA_R`], or the output is above the shape bound (the fit's and
//! the relaxation's undos, which may follow, restore positions the lift's faces were never
//! checked under); measured in docs/simplification.md, "The angle lift".
//!
//! # Performance
//! A measurement builds a [`SurfaceDistance`] of the output (`O(m log m)`) and runs one exact
//! closest-point query per input vertex, four per input face, four per output face and one per
//! output vertex (the faces' corners), in parallel, capped at about [`MEASURE_CAP`] each kind
//! by a stride (the input faces only under a slack); a face's samples after the first climb
//! from the triangle the one before found ([`SurfaceDistance::closest_point_near`], the fresh
//! answer, ties included); the step builds one over the input, and clones the mesh once per
//! round (the snapshot). Each round with a slack above 1 fits the whole mesh again (as much as
//! the fit after the removals). Each exchange is a bounded number of flips ([`MAX_FLIPS`]) and
//! queue pops ([`MAX_POPS`]). Measured in docs/simplification.md.

use super::bound::point_triangle_distance;
use super::worker::{edge_is_nld, is_fan_centre, pair, Worker};
use super::SimplifyError;
use crate::geom::{doubled_area_vector, triangle_angles, v3, DVec3};
use crate::mesh::{EdgeId, FaceId, HalfedgeId, Mesh, VertexId};
use crate::metrics::SurfaceDistance;
use crate::IndexedMesh;
use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;
use std::time::Instant;

/// The most measure-and-exchange rounds.
pub const MAX_ROUNDS: usize = 4;
/// The most exchanges in one round.
pub const MAX_SPOTS: usize = 16;
/// Spots within this fraction of the largest distance are exchanged in the same round (a round
/// must lower every spot at the largest distance to lower the maximum: on `bumpy.off` three
/// symmetric bump tips share it).
pub const SPOT_FRACTION: f64 = 0.9;
/// New faces (of an insertion or of a removal) must stay within this fraction of the largest
/// distance measured at the start of the round.
pub const LEVEL_FRACTION: f64 = 0.97;
/// A round is kept only when it lowers the measured maximum by at least this fraction.
pub const MIN_GAIN: f64 = 1e-3;
/// How far a removal's patch may reach, as multiples of the round's level, tried in turn: a
/// first round whose insertions pass but no removal does is tried again at the next, and a
/// round above 1 is fitted again before it is measured. The patch of a removal is not fitted
/// when it is checked, and the fit splits an error on both sides of the input, so a level that
/// holds the unfitted patch is stricter than what the output will have: on `bumpy.off` at 50%
/// every removal the queue offered was refused at 1 (docs/simplification.md, "The exchange's
/// refit").
pub const REMOVAL_SLACK: [f64; 3] = [1.0, 1.15, 1.3];
/// About the most closest-point queries of one measurement in each direction (input vertices
/// to the output; samples of the output faces to the input): larger meshes are measured at a
/// stride, so that a measurement costs about as much as 1/8 of the removal loop at 1M faces.
pub const MEASURE_CAP: usize = 1 << 17;
/// Lawson flips allowed per insertion.
pub const MAX_FLIPS: usize = 64;
/// Queue pops allowed per removal.
pub const MAX_POPS: usize = 64;

/// What the exchange step did.
#[derive(Clone, Debug, Default)]
pub(super) struct ExchangeOutcome {
    /// Exchanges kept (each one insertion and one removal).
    pub exchanges: usize,
    /// Rounds measured.
    pub rounds: usize,
    /// Time of the step.
    pub ms: f64,
    /// The mesh before the step, when asked for and changed: the caller's fall-back when the
    /// exact measurement breaks the shape bound.
    pub start: Option<Mesh>,
}

/// A place where the output is far from the input.
#[derive(Clone, Copy, Debug)]
struct Spot {
    /// The distance measured there.
    d: f64,
    /// The point of the input surface to put a vertex on.
    target: DVec3,
    /// The output face nearest to it, by its vertices (face ids do not survive edits).
    face: [VertexId; 3],
    /// The output edge whose midpoint was the farthest sample (output to input), by its ends:
    /// the chord to split, which need not be the face's edge nearest to `target`.
    edge: Option<[VertexId; 2]>,
    /// The angle lift's spots: the face the target lies in (`face` is then the sharp face,
    /// whose ring the round protects from removals).
    at: Option<[VertexId; 3]>,
}

/// The corner of input triangle `t` nearest to `q` other than the points `taken` (the output
/// face's corners: a vertex put there would make a degenerate face): exchanges put vertices
/// only at input positions, so that without the fit and the relaxation every output vertex is
/// an input vertex. `None` when every corner is taken: such a spot is not used.
fn nearest_corner(input: &IndexedMesh, t: u32, q: DVec3, taken: &[DVec3]) -> Option<DVec3> {
    input.triangles[t as usize]
        .iter()
        .map(|&i| v3(input.positions[i as usize]))
        .filter(|c| !taken.contains(c))
        .min_by(|a, b| {
            (*a - q)
                .length_squared()
                .total_cmp(&(*b - q).length_squared())
        })
}

/// One measurement of the output against the input.
struct Measured {
    /// The largest distance found.
    max: f64,
    /// Every distance measured (input vertices, then output faces' largest sample, then input
    /// faces' largest sample).
    all: Vec<f64>,
    /// The spots above that level, farthest first, one per output face.
    spots: Vec<Spot>,
    /// The input vertices nearest to each output face (by face index), as ranges of `near`.
    near_start: Vec<u32>,
    near: Vec<u32>,
}

impl Measured {
    /// The sum of the distances' excess over `SPOT_FRACTION` times `reference`.
    fn excess(&self, reference: f64) -> f64 {
        let floor = SPOT_FRACTION * reference;
        self.all.iter().map(|d| (d - floor).max(0.0)).sum()
    }

    /// The input vertices that were nearest to face `f` when measured (none for a newer face).
    fn near(&self, f: FaceId) -> &[u32] {
        let i = f.index();
        if i + 1 >= self.near_start.len() {
            return &[];
        }
        &self.near[self.near_start[i] as usize..self.near_start[i + 1] as usize]
    }
}

/// Measures the output against the input: input vertices (and with `input_faces` input face
/// samples) to the output, output face samples to the input; spots within `SPOT_FRACTION` of
/// the largest distance.
fn measure(
    mesh: &Mesh,
    input: &IndexedMesh,
    input_dist: &SurfaceDistance,
    input_faces: bool,
) -> Measured {
    let out = mesh.to_indexed();
    let face_ids: Vec<FaceId> = mesh.faces().collect();
    let faces: Vec<[VertexId; 3]> = face_ids.iter().map(|&f| mesh.face_vertices(f)).collect();
    let dist = SurfaceDistance::new(&out);
    // Work cap: at most about MEASURE_CAP queries each way (a stride over the input vertices
    // and over the output faces; 1 on the shared meshes).
    let in_stride = input.positions.len().div_ceil(MEASURE_CAP).max(1);
    let out_stride = (7 * out.triangles.len()).div_ceil(MEASURE_CAP).max(1);
    let to_out: Vec<(f64, usize, u32)> = (0..input.positions.len())
        .into_par_iter()
        .step_by(in_stride)
        .filter_map(|i| {
            dist.closest_point(v3(input.positions[i]))
                .map(|(_, d, t)| (d, i, t))
        })
        .collect();
    // The corners' answers, once per output vertex of the measured faces: a corner is shared
    // by all its faces, a CAD fan's apex by thousands, and a query there tests thousands of
    // slivers.
    let mut measured = vec![false; out.positions.len()];
    for t in (0..out.triangles.len()).step_by(out_stride) {
        for &i in &out.triangles[t] {
            measured[i as usize] = true;
        }
    }
    let corner_answers: Vec<Option<(DVec3, f64, u32)>> = out
        .positions
        .par_iter()
        .zip(measured.par_iter())
        .map(|(&x, &m)| m.then(|| input_dist.closest_point(v3(x))).flatten())
        .collect();
    let to_in: Vec<(f64, Option<DVec3>, usize, usize)> = (0..out.triangles.len())
        .into_par_iter()
        .step_by(out_stride)
        .filter_map(|t| {
            // The centroid, the edge midpoints and the corners: a corner is where the fit's
            // offsets are largest, a midpoint where a long edge cuts across.
            let p = out.triangles[t].map(|i| v3(out.positions[i as usize]));
            let c = (p[0] + p[1] + p[2]) / 3.0;
            let samples = [
                c,
                (p[0] + p[1]) * 0.5,
                (p[1] + p[2]) * 0.5,
                (p[2] + p[0]) * 0.5,
                p[0],
                p[1],
                p[2],
            ];
            // The farthest sample, the last of equal ones (as `Iterator::max_by`). Each
            // sample after the first climbs from the triangle the one before found (the fresh
            // answer, ties included); the faces are strided at 1M faces, so the first sample
            // of a face starts fresh (a climb from a far start costs more than a fresh query).
            // The corners' answers are the fresh ones too, computed once above.
            let mut far: Option<(f64, Option<DVec3>, usize, usize)> = None;
            let mut prev = u32::MAX;
            for (k, &x) in samples.iter().enumerate() {
                let answer = match k {
                    4..=6 => corner_answers[out.triangles[t][k - 4] as usize],
                    _ => input_dist.closest_point_near(x, prev),
                };
                let Some((q, d, it)) = answer else {
                    continue;
                };
                prev = it;
                if far.is_none_or(|f| d.total_cmp(&f.0).is_ge()) {
                    far = Some((d, nearest_corner(input, it, q, &p), t, k));
                }
            }
            far
        })
        .collect();
    // The input's faces too (centroid and edge midpoints, the largest per face) once a round
    // with the slack made exchanges: on a coarse input a ridge between input vertices can be
    // farther from the output than any of them, and such a round judged by the vertices alone
    // was kept while the exact distance grew. Not spots (a vertex goes on an input vertex);
    // they count in the maximum and the excess. Not always: near a CAD fan each query tests
    // thousands of slivers (the 100k-face CAD box's step took twice as long).
    let face_stride = (4 * input.triangles.len()).div_ceil(MEASURE_CAP).max(1);
    let n_faces = if input_faces {
        input.triangles.len()
    } else {
        0
    };
    let in_faces: Vec<f64> = (0..n_faces)
        .into_par_iter()
        .step_by(face_stride)
        .map(|t| {
            let p = input.triangles[t].map(|i| v3(input.positions[i as usize]));
            let c = (p[0] + p[1] + p[2]) / 3.0;
            [
                c,
                (p[0] + p[1]) * 0.5,
                (p[1] + p[2]) * 0.5,
                (p[2] + p[0]) * 0.5,
            ]
            .iter()
            .map(|&x| dist.distance(x))
            .fold(0.0, f64::max)
        })
        .collect();
    let max = to_out
        .iter()
        .map(|x| x.0)
        .chain(to_in.iter().map(|x| x.0))
        .chain(in_faces.iter().copied())
        .fold(0.0, f64::max);
    let mut near_start = vec![0u32; mesh.face_capacity() + 1];
    for &(_, _, t) in &to_out {
        near_start[face_ids[t as usize].index() + 1] += 1;
    }
    for i in 1..near_start.len() {
        near_start[i] += near_start[i - 1];
    }
    let mut fill = near_start.clone();
    let mut near = vec![0u32; to_out.len()];
    for &(_, i, t) in &to_out {
        let slot = &mut fill[face_ids[t as usize].index()];
        near[*slot as usize] = i as u32;
        *slot += 1;
    }
    let floor = SPOT_FRACTION * max;
    let all = to_out
        .iter()
        .map(|x| x.0)
        .chain(to_in.iter().map(|x| x.0))
        .chain(in_faces.iter().copied())
        .collect();
    let mut spots: Vec<Spot> = to_out
        .iter()
        .filter(|x| x.0 >= floor && x.0 > 0.0)
        .map(|&(d, i, t)| Spot {
            d,
            target: v3(input.positions[i]),
            face: faces[t as usize],
            edge: None,
            at: None,
        })
        .chain(
            to_in
                .iter()
                .filter(|x| x.0 >= floor && x.0 > 0.0)
                // A spot with no free input corner would put a vertex off the input's
                // vertices: left to the other spots.
                .filter_map(|&(d, q, t, k)| {
                    Some(Spot {
                        d,
                        target: q?,
                        face: faces[t],
                        // Samples 1..=3 are the midpoints of edges (0, 1), (1, 2), (2, 0).
                        edge: (1..=3)
                            .contains(&k)
                            .then(|| [faces[t][k - 1], faces[t][k % 3]]),
                        at: None,
                    })
                }),
        )
        .collect();
    spots.sort_by(|a, b| b.d.total_cmp(&a.d));
    // One spot per output face: the farthest; the others are its neighbours on the input,
    // brought closer by the same vertex.
    let mut claimed: HashSet<[u32; 3]> = HashSet::default();
    spots.retain(|s| claimed.insert(s.face.map(|v| v.0)));
    spots.truncate(MAX_SPOTS);
    Measured {
        max,
        all,
        spots,
        near_start,
        near,
    }
}

/// Unit normal of a face (zero when degenerate).
fn face_normal(mesh: &Mesh, f: FaceId) -> DVec3 {
    let [a, b, c] = mesh.face_positions(f);
    doubled_area_vector(a, b, c).normalize_or_zero()
}

/// The smallest angle of triangle (a, b, c), radians.
fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    triangle_angles(a, b, c)
        .into_iter()
        .fold(f64::MAX, f64::min)
}

/// The distance check of the faces an insertion makes.
struct Probe<'a> {
    input: &'a SurfaceDistance,
    input_mesh: &'a IndexedMesh,
    /// The measurement of the round's start: which input vertices lie near which face.
    measured: &'a Measured,
    /// The largest distance a new face may have to the input.
    level: f64,
    /// The smallest angle a new face may have (radians): the mesh's smallest angle when the
    /// step starts, so that the step never lowers it.
    min_angle: f64,
    /// The largest distance a removal's patch may have to the input.
    remove_level: f64,
}

impl Probe<'_> {
    /// Whether a sample of triangle `t` (centroid, edge midpoints, the points halfway between
    /// them and the corners) is farther than `level` from the input.
    fn exceeds(&self, t: [DVec3; 3], level: f64) -> bool {
        let c = (t[0] + t[1] + t[2]) / 3.0;
        let mut samples = [c; 10];
        for i in 0..3 {
            samples[1 + i] = (t[i] + t[(i + 1) % 3]) * 0.5;
            samples[4 + i] = (t[i] + c) * 0.5;
            samples[7 + i] = (samples[1 + i] + c) * 0.5;
        }
        samples
            .iter()
            .any(|&p| self.input.closest_point_within(p, level).is_none())
    }
}

/// A vertex put on a spot: what is needed to check it and to undo it.
struct Inserted {
    s: VertexId,
    /// The split edge's ends and apexes: the two old faces were (a, b, c) and (b, a, d).
    a: VertexId,
    b: VertexId,
    c: VertexId,
    d: VertexId,
    /// The new diagonal of each flip, in order.
    flips: Vec<(VertexId, VertexId)>,
}

impl Worker<'_> {
    /// Whether `e` may be split or flipped: interior and not a feature edge.
    fn is_free_edge(&self, e: EdgeId) -> bool {
        let [x, y] = self.mesh.edge_vertices(e);
        !self.mesh.is_boundary_edge(e)
            && !self
                .features
                .as_ref()
                .is_some_and(|f| f.contains(&pair(x, y)))
    }

    /// Splits the free edge of the spot's face nearest to the spot, moves the new vertex onto
    /// the spot and restores the Delaunay property around it by Lawson flips. `None` when the
    /// face is gone, no edge is free, or a check fails (the mesh is then as before).
    fn insert_at(&mut self, spot: &Spot, probe: &Probe<'_>) -> Option<Inserted> {
        // The face nearest the spot among the faces at the measured face's vertices (an
        // earlier exchange of the round may have replaced the measured face).
        let f = spot
            .at
            .as_ref()
            .unwrap_or(&spot.face)
            .iter()
            .filter(|&&v| self.mesh.is_live_vertex(v))
            .flat_map(|&v| self.mesh.vertex_faces(v))
            .map(|f| {
                (
                    point_triangle_distance(spot.target, self.mesh.face_positions(f)),
                    f,
                )
            })
            .min_by(|p, q| p.0.total_cmp(&q.0))?
            .1;
        let hs = self.mesh.face_halfedges(f);
        let seg_dist = |p: DVec3, a: DVec3, b: DVec3| {
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            ((p - (a + ab * t)).length(), t)
        };
        // A far edge midpoint: split that chord, when it is still there and free. The face's
        // edge nearest to the target may be another one, and splitting it leaves the chord (a
        // long edge across a groove of fertility.off) as far as it was.
        let chord = spot
            .edge
            .and_then(|[x, y]| self.mesh.find_halfedge(x, y))
            .filter(|h| self.is_free_edge(h.edge()));
        let one;
        let candidates: &[HalfedgeId] = match chord {
            Some(h) => {
                one = [h];
                &one
            }
            None => &hs,
        };
        let (he, t) = candidates
            .iter()
            .filter(|&&he| self.is_free_edge(he.edge()))
            .map(|&he| {
                let (a, b) = (self.mesh.tail(he), self.mesh.head(he));
                let (dd, t) = seg_dist(spot.target, self.mesh.position(a), self.mesh.position(b));
                (dd, he, t)
            })
            .min_by(|p, q| p.0.total_cmp(&q.0))
            .map(|(_, he, t)| (he, t))?;
        let e = he.edge();
        let h0 = e.halfedge(0);
        let t = if h0 == he { t } else { 1.0 - t }.clamp(0.2, 0.8);
        let (a, b) = (self.mesh.tail(h0), self.mesh.head(h0));
        let c = self.mesh.opposite_vertex(h0)?;
        let d = self.mesh.opposite_vertex(h0.twin())?;
        let (f0, f1) = (self.mesh.face(h0)?, self.mesh.face(h0.twin())?);
        let n_ref = (face_normal(self.mesh, f0) + face_normal(self.mesh, f1)).normalize_or_zero();
        let s = self.mesh.split_edge(e, t).ok()?;
        self.mesh.set_position(s, spot.target);
        let mut ins = Inserted {
            s,
            a,
            b,
            c,
            d,
            flips: Vec::new(),
        };
        // Lawson flips on the link of s and beyond, bounded.
        let mut stack: Vec<(VertexId, VertexId)> = self
            .mesh
            .link(s)
            .into_iter()
            .map(|h| (self.mesh.tail(h), self.mesh.head(h)))
            .collect();
        let mut flips = 0;
        while let Some((p, q)) = stack.pop() {
            let Some(hpq) = self.mesh.find_halfedge(p, q) else {
                continue;
            };
            let e = hpq.edge();
            if !self.is_free_edge(e) || !edge_is_nld(self.mesh, e) {
                continue;
            }
            if flips >= MAX_FLIPS || !self.flip_is_sound(e, n_ref) {
                break;
            }
            let [k, g] = self.mesh.opposite_vertices(e);
            let (Some(k), Some(g)) = (k, g) else {
                continue;
            };
            if self.mesh.flip_with(e, true).is_err() {
                break;
            }
            flips += 1;
            ins.flips.push((k, g));
            stack.extend([(p, k), (k, q), (q, g), (g, p)]);
        }
        if self.region_is_sound(&ins, n_ref, probe) {
            Some(ins)
        } else {
            self.undo_insert(&ins);
            None
        }
    }

    /// The face whose plane holds `q` inside it, found by walking from `f` across free edges
    /// toward `q` (at most `max_steps` faces); `None` when the walk meets a boundary or a
    /// feature edge, or does not arrive.
    fn locate(&self, mut f: FaceId, q: DVec3, max_steps: usize) -> Option<FaceId> {
        let mut came_over: Option<EdgeId> = None;
        for _ in 0..max_steps {
            let [a, b, c] = self.mesh.face_positions(f);
            let n = doubled_area_vector(a, b, c);
            // The edge `q` lies farthest beyond (signed distance in the face's plane).
            let beyond = self
                .mesh
                .face_halfedges(f)
                .into_iter()
                .filter(|h| Some(h.edge()) != came_over)
                .map(|h| {
                    let t = self.mesh.position(self.mesh.tail(h));
                    let e = self.mesh.position(self.mesh.head(h)) - t;
                    let side = e.cross(q - t).dot(n) / e.length().max(f64::MIN_POSITIVE);
                    (side, h)
                })
                .filter(|&(side, _)| side < 0.0)
                .min_by(|x, y| x.0.total_cmp(&y.0));
            let Some((_, h)) = beyond else {
                return Some(f);
            };
            if !self.is_free_edge(h.edge()) {
                return None;
            }
            came_over = Some(h.edge());
            f = self.mesh.face(h.twin())?;
        }
        None
    }

    /// Whether flipping `e` keeps its two new faces facing like the old ones and unfolded.
    fn flip_is_sound(&self, e: EdgeId, n_ref: DVec3) -> bool {
        let h = e.halfedge(0);
        let (a, b) = (self.mesh.tail(h), self.mesh.head(h));
        let [Some(c), Some(d)] = self.mesh.opposite_vertices(e) else {
            return false;
        };
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.mesh.position(v));
        // New faces (c, a, d) and (d, b, c).
        let n0 = doubled_area_vector(pc, pa, pd).normalize_or_zero();
        let n1 = doubled_area_vector(pd, pb, pc).normalize_or_zero();
        n0.dot(n_ref) > 0.0 && n1.dot(n_ref) > 0.0 && n0.dot(n1) >= self.crease_cos
    }

    /// The checks of a finished insertion: every face at a changed vertex proper, facing like
    /// the old faces and above the angle floor where it is new, and every edge of those faces
    /// locally Delaunay and unfolded.
    fn region_is_sound(&self, ins: &Inserted, n_ref: DVec3, probe: &Probe<'_>) -> bool {
        let mesh: &Mesh = self.mesh;
        let mut verts = vec![ins.s, ins.a, ins.b, ins.c, ins.d];
        verts.extend(ins.flips.iter().flat_map(|&(k, g)| [k, g]));
        for &v in &verts {
            for f in mesh.vertex_faces(v) {
                let [p, q, r] = mesh.face_positions(f);
                let n = doubled_area_vector(p, q, r).normalize_or_zero();
                let is_new = mesh.face_vertices(f).contains(&ins.s)
                    || mesh.face_vertices(f).iter().all(|x| verts.contains(x));
                if is_new
                    && (mesh.is_degenerate_triangle(p, q, r)
                        || n.dot(n_ref) <= 0.0
                        || min_angle(p, q, r) < probe.min_angle
                        || probe.exceeds([p, q, r], probe.level))
                {
                    return false;
                }
                for h in mesh.face_halfedges(f) {
                    let e = h.edge();
                    if edge_is_nld(mesh, e) {
                        return false;
                    }
                    if is_new {
                        if let Some(g) = mesh.face(h.twin()) {
                            if n.dot(face_normal(mesh, g)) < self.crease_cos {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }

    /// Undoes an insertion: the flips back in reverse order, then the new vertex removed with
    /// the two old faces as its patch.
    fn undo_insert(&mut self, ins: &Inserted) -> bool {
        for &(k, g) in ins.flips.iter().rev() {
            let Some(h) = self.mesh.find_halfedge(k, g) else {
                return false;
            };
            if self.mesh.flip(h.edge()).is_err() {
                return false;
            }
        }
        let patch = [[ins.a, ins.b, ins.c], [ins.b, ins.a, ins.d]];
        self.mesh.remove_vertex(ins.s, &patch).is_ok()
    }

    /// The vertices whose stars an insertion changed, and their one-rings.
    fn changed_around(&self, ins: &Inserted) -> Vec<VertexId> {
        let mut changed = vec![ins.s, ins.a, ins.b, ins.c, ins.d];
        changed.extend(ins.flips.iter().flat_map(|&(k, g)| [k, g]));
        let core = changed.clone();
        // A set beside the list (which keeps its order): around a CAD fan centre the list
        // has its thousands of neighbours, and a scan per neighbour was quadratic.
        let mut seen: HashSet<VertexId> = changed.iter().copied().collect();
        for v in core {
            if self.mesh.is_live_vertex(v) {
                for u in self.mesh.one_ring(v) {
                    if seen.insert(u) {
                        changed.push(u);
                    }
                }
            }
        }
        changed.retain(|&v| self.mesh.is_live_vertex(v));
        changed
    }

    /// Gives the faces around an insertion the largest error estimate of the faces they
    /// replace (the shape bound's estimate; the insertion only brings the surface closer).
    fn mark_faces(&mut self, ins: &Inserted, err: f64) {
        if !self.h_abs.is_finite() {
            return;
        }
        let mut verts = vec![ins.s];
        verts.extend(ins.flips.iter().flat_map(|&(k, g)| [k, g]));
        for v in verts {
            let fs: Vec<FaceId> = self.mesh.vertex_faces(v).collect();
            for f in fs {
                if f.index() >= self.face_err.len() {
                    self.face_err.resize(f.index() + 1, 0.0);
                }
                self.face_err[f.index()] = self.face_err[f.index()].max(err);
            }
        }
    }

    /// Whether removing `v` with `patch` keeps the surface within the probe's level: the patch
    /// sampled against the input, and the input vertices that were nearest to `v`'s star (and
    /// `v`'s own input position) against the patch and the faces around it.
    fn removal_is_close(&self, v: VertexId, patch: &[[VertexId; 3]], probe: &Probe<'_>) -> bool {
        let mesh: &Mesh = self.mesh;
        let tris: Vec<[DVec3; 3]> = patch.iter().map(|t| t.map(|x| mesh.position(x))).collect();
        if tris.iter().any(|&t| {
            min_angle(t[0], t[1], t[2]) < probe.min_angle || probe.exceeds(t, probe.remove_level)
        }) {
            return false;
        }
        let mut around: Vec<[DVec3; 3]> = tris.clone();
        for u in mesh.one_ring(v) {
            for f in mesh.vertex_faces(u) {
                let fv = mesh.face_vertices(f);
                if !fv.contains(&v) {
                    around.push(mesh.face_positions(f));
                }
            }
        }
        let far = |p: DVec3| {
            around
                .iter()
                .all(|&t| point_triangle_distance(p, t) > probe.remove_level)
        };
        let own = (v.index() < probe.input_mesh.positions.len())
            .then(|| v3(probe.input_mesh.positions[v.index()]));
        if own.is_some_and(far) {
            return false;
        }
        !mesh.vertex_faces(v).any(|f| {
            probe
                .measured
                .near(f)
                .iter()
                .any(|&i| far(v3(probe.input_mesh.positions[i as usize])))
        })
    }

    /// Removes the cheapest removable queued vertex outside `protected`. Whether one was.
    fn remove_cheapest(
        &mut self,
        protected: &HashSet<u32>,
        probe: &Probe<'_>,
        step: usize,
    ) -> Result<bool, SimplifyError> {
        let mut skipped = Vec::new();
        let mut patch = Vec::new();
        let mut removed = false;
        let mut pops = 0;
        while pops < MAX_POPS {
            let Some((vi, popped)) = self.queue.pop() else {
                break;
            };
            let v = VertexId(vi);
            if self.mesh.is_live_vertex(v) && self.queued_bound(v) {
                // A lower bound: its key, and look again (not one of the pops).
                self.refine(v, popped);
                continue;
            }
            pops += 1;
            if !self.mesh.is_live_vertex(v) {
                continue;
            }
            if self.dirty.get(v.index()).copied().unwrap_or(false) {
                self.requeue(v);
                continue;
            }
            if protected.contains(&vi) {
                skipped.push(v);
                continue;
            }
            if !self.removal_patch(v, &mut patch) {
                self.park(v);
                continue;
            }
            if !self.removal_is_close(v, &patch, probe) {
                skipped.push(v);
                continue;
            }
            if self.try_collapse(v, step)? {
                removed = true;
                break;
            }
        }
        for v in skipped {
            self.requeue(v);
        }
        Ok(removed)
    }
}

/// Runs the exchange rounds on the worker's mesh (the removal loop must have reached its
/// target with no NLD edge). With `keep_start`, the outcome keeps the mesh before the step when
/// exchanges were kept. With `refit` (the run fits its vertices), a round whose removals took
/// the slack of [`REMOVAL_SLACK`] is fitted again (`fit::fit`, as after the removals) before it
/// is measured; without it there is no slack.
pub(super) fn exchange(
    w: &mut Worker<'_>,
    input: &IndexedMesh,
    input_dist: &SurfaceDistance,
    keep_start: bool,
    on_input: f64,
    step: usize,
    refit: bool,
) -> Result<ExchangeOutcome, SimplifyError> {
    let t0 = Instant::now();
    let mut now = measure(w.mesh, input, input_dist, false);
    let mut start_max = now.max;
    let mut outcome = ExchangeOutcome::default();
    if now.max <= on_input {
        // The output lies on the input (see `fit::ON_INPUT_REL`): no spot worth a vertex.
        outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
        return Ok(outcome);
    }
    let n0 = w.mesh.n_vertices();
    let start_angle = {
        let mesh: &Mesh = w.mesh;
        let faces: Vec<FaceId> = mesh.faces().collect();
        faces
            .par_iter()
            .map(|&f| {
                let [a, b, c] = mesh.face_positions(f);
                min_angle(a, b, c)
            })
            .reduce(|| f64::MAX, f64::min)
    };
    let mut start = Some(snapshot(w));
    // Without a refit a patch above the level stays there: no slack.
    let slacks: &[f64] = if refit { &REMOVAL_SLACK } else { &[1.0] };
    let mut slack = 0;
    let mut kept = 0;
    // Whether the measure takes the input's faces (once a round with the slack made exchanges).
    let mut faces = false;
    while kept < MAX_ROUNDS && !now.spots.is_empty() {
        outcome.rounds += 1;
        let level = LEVEL_FRACTION * now.max;
        let probe = Probe {
            input: input_dist,
            input_mesh: input,
            measured: &now,
            level,
            min_angle: start_angle,
            remove_level: level * slacks[slack],
        };
        // The first kept round's snapshot is the start's.
        let before_round = (kept > 0).then(|| snapshot(w));
        let RoundMade {
            exchanges: made,
            no_removal,
        } = exchange_round(w, &now.spots, &probe, step)?;
        if made == 0 {
            // Every removal refused, or every insertion (the mesh is as it was). Before any
            // exchange, the removals may have spent the error evenly: where an insertion
            // passed and no removal did, try a larger slack. After kept rounds the step is
            // done (each try above 1 costs a fit).
            slack += 1;
            if kept > 0 || no_removal == 0 || slack == slacks.len() {
                // As a refused round: the mesh as it was (the undone insertions may have
                // moved its slots).
                if let Some(s) = before_round.or_else(|| start.take()) {
                    restore(w, s);
                }
                break;
            }
            if let Some(s) = start.clone() {
                restore(w, s);
            }
            continue;
        }
        if slacks[slack] > 1.0 {
            let params = super::fit::FitParams {
                features: w.features.as_ref(),
                h_abs: w.h_abs,
                on_input,
            };
            super::fit::fit(w.mesh, input, input_dist, &params);
            if !faces {
                // From here on the input's faces are measured too (see `measure`), the
                // step's start first (no round is kept yet).
                if let Some((start_mesh, ..)) = &start {
                    now = measure(start_mesh, input, input_dist, true);
                    start_max = now.max;
                }
                faces = true;
            }
        }
        // Kept when the largest distance does not grow and the excess above the round's level
        // shrinks: several spots may share the largest distance, and each round lowers some.
        let next = (w.mesh.n_vertices() == n0).then(|| measure(w.mesh, input, input_dist, faces));
        match next {
            Some(m)
                if m.max <= now.max
                    && m.excess(now.max) < now.excess(now.max) * (1.0 - MIN_GAIN) =>
            {
                outcome.exchanges += made;
                kept += 1;
                now = m;
            }
            _ => {
                if let Some(s) = before_round.or_else(|| start.take()) {
                    restore(w, s);
                }
                break;
            }
        }
    }
    if outcome.exchanges > 0 && now.max >= start_max * (1.0 - MIN_GAIN) {
        // The rounds lowered the excess but not the largest distance: give the vertices back.
        if let Some(s) = start.take() {
            restore(w, s);
        }
        outcome.exchanges = 0;
    } else if keep_start && outcome.exchanges > 0 {
        outcome.start = start.map(|s| s.0);
    }
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(outcome)
}

/// A copy of the worker's state that the later steps read.
type Snapshot = (
    Mesh,
    super::worker::NldSet,
    Option<HashSet<(u32, u32)>>,
    usize,
);

fn snapshot(w: &Worker<'_>) -> Snapshot {
    (
        w.mesh.clone(),
        w.nld.clone(),
        w.features.clone(),
        w.counts.collapses,
    )
}

fn restore(w: &mut Worker<'_>, snapshot: Snapshot) {
    let (mesh, nld, features, collapses) = snapshot;
    *w.mesh = mesh;
    w.nld = nld;
    w.features = features;
    w.counts.collapses = collapses;
}

/// What a round of exchanges did.
#[derive(Clone, Copy, Debug, Default)]
struct RoundMade {
    /// Exchanges made.
    exchanges: usize,
    /// Insertions undone because no removal passed (a larger slack may pass one).
    no_removal: usize,
}

/// One exchange per spot where it passes every check.
fn exchange_round(
    w: &mut Worker<'_>,
    spots: &[Spot],
    probe: &Probe<'_>,
    step: usize,
) -> Result<RoundMade, SimplifyError> {
    // Every spot's face and its ring: removals there would undo the round's work.
    let mut protected: HashSet<u32> = HashSet::default();
    for s in spots {
        for &v in &s.face {
            protected.insert(v.0);
            if w.mesh.is_live_vertex(v) {
                protected.extend(w.mesh.one_ring(v).map(|u| u.0));
            }
        }
    }
    let mut made = RoundMade::default();
    for spot in spots {
        if spot.at.is_some() && !is_sharper_than(w.mesh, spot.face, probe.min_angle) {
            // An earlier exchange of the round replaced or lifted the sharp face.
            continue;
        }
        let err = if w.h_abs.is_finite() {
            spot.face
                .iter()
                .filter(|v| w.mesh.is_live_vertex(**v))
                .flat_map(|&v| w.mesh.vertex_faces(v))
                .map(|f| w.face_err.get(f.index()).copied().unwrap_or(0.0))
                .fold(0.0, f64::max)
        } else {
            0.0
        };
        let Some(ins) = w.insert_at(spot, probe) else {
            continue;
        };
        w.validate(step)?;
        w.mark_faces(&ins, err);
        let changed = w.changed_around(&ins);
        protected.extend(changed.iter().map(|v| v.0));
        w.touch(&changed);
        if w.remove_cheapest(&protected, probe, step)? {
            w.validate(step)?;
            made.exchanges += 1;
        } else {
            let changed = w.changed_around(&ins);
            if !w.undo_insert(&ins) {
                // Not expected (the flips and the split are undone exactly): report nothing
                // made, and the caller restores its snapshot.
                return Ok(RoundMade::default());
            }
            w.validate(step)?;
            w.touch(&changed);
            made.no_removal += 1;
        }
    }
    Ok(made)
}

/// The most rounds of the angle lift.
pub const LIFT_ROUNDS: usize = 8;
/// The largest `delta_r` the angle lift may leave when the output had less before it (the
/// QEM tools leave 0.002 to 0.012 on the shared meshes at 20%, fandisk's 2e-5 and 7e-5
/// aside; bench/simplify/results.md).
pub const LIFT_DELTA_R: f64 = 1e-3;
/// The most faces the lift's walk to a circumcentre crosses.
pub const LIFT_WALK: usize = 32;

/// What the angle lift did.
#[derive(Clone, Debug, Default)]
pub(super) struct LiftOutcome {
    /// Exchanges kept (each one insertion and one removal).
    pub exchanges: usize,
    /// Time of the step.
    pub ms: f64,
    /// The mesh and the collapse count before the step, when exchanges were kept: the
    /// caller's fall-back when the exact measurement finds the output farther from the input.
    pub start: Option<(Mesh, usize)>,
}

/// The smallest angle (radians) and the vertices of every face below `floor` with no CAD fan
/// centre among its corners, sharpest first. A fan's slivers (thousands around one vertex)
/// are not lifted: each exchange there re-evaluates the centre's whole ring, and 16 a round
/// cannot lift a fan.
fn sharp_faces(mesh: &Mesh, floor: f64) -> Vec<(f64, [VertexId; 3])> {
    let faces: Vec<FaceId> = mesh.faces().collect();
    let mut all: Vec<(f64, [VertexId; 3])> = faces
        .par_iter()
        .filter_map(|&f| {
            let [a, b, c] = mesh.face_positions(f);
            let angle = min_angle(a, b, c);
            let v = mesh.face_vertices(f);
            (angle < floor && !v.iter().any(|&x| is_fan_centre(mesh, x))).then_some((angle, v))
        })
        .collect();
    all.par_sort_unstable_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.map(|v| v.0).cmp(&b.1.map(|v| v.0)))
    });
    all
}

/// The face with these vertices in this order, when it is still there.
fn find_face(mesh: &Mesh, v: [VertexId; 3]) -> Option<FaceId> {
    if !v.iter().all(|&x| mesh.is_live_vertex(x)) {
        return None;
    }
    let h = mesh.find_halfedge(v[0], v[1])?;
    (mesh.opposite_vertex(h)? == v[2]).then_some(())?;
    mesh.face(h)
}

/// Whether the face with these vertices is still there with an angle below `angle`.
fn is_sharper_than(mesh: &Mesh, v: [VertexId; 3], angle: f64) -> bool {
    find_face(mesh, v).is_some_and(|f| {
        let [a, b, c] = mesh.face_positions(f);
        min_angle(a, b, c) < angle
    })
}

/// The lift's spot for sharp face `v`: its circumcentre put on the input surface (with
/// `snap`, the input vertex nearest to that), in the output face that holds it. `None` when
/// that point is beyond a boundary or feature edge, or too far.
fn circumcentre_spot(
    w: &Worker<'_>,
    input: &IndexedMesh,
    input_dist: &SurfaceDistance,
    v: [VertexId; 3],
    snap: bool,
) -> Option<Spot> {
    let f = find_face(w.mesh, v)?;
    let p = w.mesh.face_positions(f);
    let (q, _, t) = input_dist.closest_point(crate::geom::circumcenter(p[0], p[1], p[2])?)?;
    // The nearest input vertex is a poorer place (on rounded_cube.stl's slivered blends it
    // lifted nothing) and is only taken where the output must keep input positions.
    let target = if snap {
        // None when every corner of the input triangle is a corner of the face.
        nearest_corner(input, t, q, &p)?
    } else {
        q
    };
    let at = w.locate(f, target, LIFT_WALK)?;
    Some(Spot {
        d: 0.0,
        target,
        face: v,
        edge: None,
        at: Some(w.mesh.face_vertices(at)),
    })
}

/// The angle lift (not in the paper): exchanges that replace faces sharper than `floor`
/// (the removals' quality floor, radians) by inserting a vertex at each one's circumcentre,
/// as Delaunay refinement does, and removing the cheapest removable vertex elsewhere. With
/// `snap`, new vertices are put on input vertices. See the module docs, "The angle lift".
pub(super) fn lift_angles(
    w: &mut Worker<'_>,
    input: &IndexedMesh,
    input_dist: &SurfaceDistance,
    floor: f64,
    snap: bool,
    on_input: f64,
    step: usize,
) -> Result<LiftOutcome, SimplifyError> {
    let t0 = Instant::now();
    let mut outcome = LiftOutcome::default();
    // Progress, compared in order: the smallest angle of the faces the lift may change, then
    // fewer of them below the floor.
    let progress =
        |faces: &[(f64, [VertexId; 3])]| (faces.first().map_or(floor, |x| x.0), faces.len());
    let better = |a: (f64, usize), b: (f64, usize)| a.0 > b.0 || (a.0 == b.0 && a.1 < b.1);
    let mut faces = sharp_faces(w.mesh, floor);
    // More faces below the floor than the rounds can take (the walls of a 1M-face CAD
    // cylinder have 50k slivers): the smallest angle could not rise.
    if faces.is_empty() || faces.len() > LIFT_ROUNDS * MAX_SPOTS {
        outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
        return Ok(outcome);
    }
    let n0 = w.mesh.n_vertices();
    let mut now = measure(w.mesh, input, input_dist, false);
    let mut start = Some(snapshot(w));
    for round in 0..LIFT_ROUNDS {
        let k = faces.len().min(MAX_SPOTS);
        if k == 0 {
            break;
        }
        let before_round = (round > 0).then(|| snapshot(w));
        // New faces must be at least as good as every face the round leaves alone, and need
        // not be better than the floor.
        let probe = Probe {
            input: input_dist,
            input_mesh: input,
            measured: &now,
            level: (LEVEL_FRACTION * now.max).max(on_input),
            min_angle: faces.get(k).map_or(floor, |x| x.0.min(floor)),
            remove_level: (LEVEL_FRACTION * now.max).max(on_input),
        };
        let spots: Vec<Spot> = faces[..k]
            .iter()
            .filter_map(|x| circumcentre_spot(w, input, input_dist, x.1, snap))
            .collect();
        let made = exchange_round(w, &spots, &probe, step)?.exchanges;
        // The angles first: they are a scan, the distance a measurement.
        let next = (made > 0 && w.mesh.n_vertices() == n0)
            .then(|| sharp_faces(w.mesh, floor))
            .filter(|f| better(progress(f), progress(&faces)))
            .map(|f| (measure(w.mesh, input, input_dist, false), f))
            .filter(|(m, _)| m.max <= now.max.max(on_input));
        match next {
            Some((m, f)) => {
                outcome.exchanges += made;
                faces = f;
                now = m;
            }
            None => {
                if let Some(s) = before_round.or_else(|| start.take()) {
                    restore(w, s);
                }
                break;
            }
        }
    }
    if outcome.exchanges > 0 {
        outcome.start = start.map(|s| (s.0, s.3));
    }
    outcome.ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::icosphere;

    #[test]
    fn measure_finds_the_cut_bump() {
        // The input has a bump (one vertex pushed out); the output is the sphere without it, as
        // if a removal had cut across the bump: the largest distance is at the bump's tip, from
        // the input to the output, and the first spot puts a vertex there.
        let sphere = icosphere(2);
        let mut input = sphere.clone();
        let tip = 7;
        input.positions[tip] = input.positions[tip].map(|c| c * 1.3);
        let output = Mesh::from_indexed(&sphere).expect("sphere builds");
        let input_dist = SurfaceDistance::new(&input);
        let m = measure(&output, &input, &input_dist, false);
        let tip_p = v3(input.positions[tip]);
        let d_tip = output_distance(&sphere, tip_p);
        assert!((m.max - d_tip).abs() < 1e-12, "max {} tip {}", m.max, d_tip);
        let first = m.spots.first().expect("a spot");
        assert_eq!(first.target, tip_p);
        assert!(first.face.iter().all(|v| output.is_live_vertex(*v)));
        // The excess over 90% of the largest distance is positive and only near the tip.
        assert!(m.excess(m.max) > 0.0);
        assert!(m.spots.iter().all(|s| (s.target - tip_p).length() < 0.5));
        // Measured against itself, nothing is far.
        let same = measure(&output, &sphere, &SurfaceDistance::new(&sphere), false);
        assert!(same.max < 1e-12);
    }

    #[test]
    fn a_far_chord_is_the_spot_edge() {
        // The input is a valley z = |x|; the output triangle spans it: its corners lie on the
        // input, its edge (A, B) crosses above the valley's bottom. The farthest sample (output
        // to input) is that edge's midpoint, 1/sqrt(2) from the input, and the spot names the
        // edge to split (not the edge nearest to the target, which is another one).
        let input = valley();
        let output = valley_span();
        let mesh = Mesh::from_indexed(&output).expect("one triangle builds");
        let m = measure(&mesh, &input, &SurfaceDistance::new(&input), false);
        let first = m.spots.first().expect("a spot");
        assert!((m.max - 0.5f64.sqrt()).abs() < 1e-12, "max {}", m.max);
        let [x, y] = first.edge.expect("the farthest sample is an edge midpoint");
        let mut ends = [x.0, y.0];
        ends.sort_unstable();
        assert_eq!(ends, [0, 1], "the chord (A, B)");
        let mid = (mesh.position(x) + mesh.position(y)) * 0.5;
        let d = SurfaceDistance::new(&input).distance(mid);
        assert!((d - first.d).abs() < 1e-12, "midpoint {d} spot {}", first.d);
        // The target is an input vertex other than the chord's ends (a vertex put on an end
        // would make a degenerate face): the valley's bottom under the chord. (The input
        // triangle nearest the midpoint has an end of the chord and the bottom as corners, at
        // the same distance from the midpoint's foot.)
        assert_eq!(first.target, v3([0.0, 0.0, 0.0]));
    }

    #[test]
    fn measure_sees_an_input_ridge_between_its_vertices() {
        // The chord case turned over: the input is one triangle spanning a valley z = |x|, and
        // the output is the valley. Every input vertex lies on the output, and every output
        // sample is within 0.1 of the input's steep triangle; the input's edge (A, B) crosses
        // above the valley's bottom, its midpoint 1/sqrt(2) from the output. Measured at the
        // input's vertices alone (the step's measure until removals take a slack), that
        // distance goes unseen.
        let input = valley_span();
        let out = valley();
        let output = Mesh::from_indexed(&out).expect("the valley builds");
        let m = measure(&output, &input, &SurfaceDistance::new(&input), true);
        let ridge = output_distance(&out, v3([0.0, 0.0, 1.0]));
        assert!((ridge - 0.5f64.sqrt()).abs() < 1e-12, "ridge {ridge}");
        assert!((m.max - ridge).abs() < 1e-12, "max {} ridge {ridge}", m.max);
        let vertices_only = measure(&output, &input, &SurfaceDistance::new(&input), false);
        assert!(vertices_only.max < 0.1, "max {}", vertices_only.max);
        // The excess counts it; spots stay at input vertices and output samples, all far
        // below the maximum here, so there is none.
        assert!(m.excess(m.max) > 0.0);
        assert!(m.spots.is_empty(), "{:?}", m.spots);
    }

    /// A valley z = |x|, a strip 0.1 wide in y.
    fn valley() -> IndexedMesh {
        IndexedMesh {
            positions: vec![
                [-1.0, 0.0, 1.0],
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 1.0],
                [-1.0, 0.1, 1.0],
                [0.0, 0.1, 0.0],
                [1.0, 0.1, 1.0],
            ],
            triangles: vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]],
        }
    }

    /// One triangle with its corners on [`valley`], its edge (A, B) spanning the valley.
    fn valley_span() -> IndexedMesh {
        IndexedMesh {
            positions: vec![[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 0.1, 0.0]],
            triangles: vec![[0, 1, 2]],
        }
    }

    fn output_distance(mesh: &IndexedMesh, p: DVec3) -> f64 {
        SurfaceDistance::new(mesh).distance(p)
    }

    #[test]
    fn nearest_corner_is_an_input_vertex() {
        let sphere = icosphere(1);
        let q = v3(sphere.positions[3]) * 0.9 + v3(sphere.positions[0]) * 0.1;
        let t = sphere
            .triangles
            .iter()
            .position(|t| t.contains(&3))
            .expect("vertex 3 is used") as u32;
        let c = nearest_corner(&sphere, t, q, &[]).expect("a free corner");
        assert!(sphere.positions.iter().any(|&p| v3(p) == c));
        // A taken corner (an output vertex already there) is passed over.
        let other = nearest_corner(&sphere, t, q, &[c]).expect("a free corner");
        assert_ne!(other, c);
        assert!(sphere.positions.iter().any(|&p| v3(p) == other));
        // With every corner taken there is no input vertex to use.
        let all = sphere.triangles[t as usize].map(|i| v3(sphere.positions[i as usize]));
        assert_eq!(nearest_corner(&sphere, t, q, &all), None);
    }

    /// A flat `n x n` grid of squares (each split into two triangles) over `[0, 10]^2`.
    fn plane(n: u32) -> IndexedMesh {
        crate::generate::height_field(n, n, [10.0, 10.0], 0.0, |_, _| 0.0)
    }

    /// Lawson flips until no interior edge is NLD (a planar mesh: they terminate).
    fn flip_to_delaunay(mesh: &mut Mesh) {
        loop {
            let nld: Vec<EdgeId> = mesh
                .edges()
                .filter(|&e| !mesh.is_boundary_edge(e) && edge_is_nld(mesh, e))
                .collect();
            if nld.is_empty() {
                return;
            }
            for e in nld {
                if edge_is_nld(mesh, e) {
                    mesh.flip(e).expect("a planar NLD edge flips");
                }
            }
        }
    }

    fn smallest_angle(mesh: &Mesh) -> f64 {
        mesh.faces()
            .map(|f| {
                let [a, b, c] = mesh.face_positions(f);
                min_angle(a, b, c)
            })
            .fold(f64::MAX, f64::min)
    }

    #[test]
    fn locate_walks_to_the_face_holding_the_point_and_stops_at_the_boundary() {
        let input = plane(8);
        let mut mesh = Mesh::from_indexed(&input).expect("grid builds");
        let opts = super::super::SimplifyOptions::default();
        let scales = super::super::worker::Scales::of(&mesh);
        let w = Worker::new(&mut mesh, &opts, scales, None, Vec::new(), Vec::new());
        let start = w.mesh.faces().next().expect("a face");
        let q = v3([7.9, 7.0, 0.0]);
        let f = w.locate(start, q, 64).expect("inside the grid");
        let [a, b, c] = w.mesh.face_positions(f);
        // q is inside (a, b, c): the three sub-triangles' areas add up to the face's.
        let area = |x: DVec3, y: DVec3, z: DVec3| doubled_area_vector(x, y, z).length();
        let sum = area(q, b, c) + area(a, q, c) + area(a, b, q);
        assert!(
            (sum - area(a, b, c)).abs() < 1e-12,
            "{sum} {}",
            area(a, b, c)
        );
        // Beyond the boundary: no face.
        assert!(w.locate(start, v3([11.9, 5.0, 0.0]), 64).is_none());
        // Too far for the walk.
        assert!(w.locate(start, q, 2).is_none());
    }

    #[test]
    fn the_lift_replaces_sharp_faces_keeping_the_count_and_the_delaunay_property() {
        for snap in [false, true] {
            lift_on_a_plane(snap);
        }
    }

    fn lift_on_a_plane(snap: bool) {
        // The output: a 10 x 10 grid of unit squares on a 100 x 100 input grid of the same
        // plane (every output vertex an input vertex), with one interior vertex slid to the
        // input vertex a tenth from its right neighbour, made Delaunay by flips: the faces at
        // the short edge have 5.7 degrees, and on the plane every removal keeps the output
        // on the input.
        let input = plane(100);
        let fine = |i: u32, j: u32| input.positions[(j * 101 + i) as usize];
        let coarse = plane(10);
        let output = IndexedMesh {
            positions: (0..=10)
                .flat_map(|j| (0..=10).map(move |i| (i, j)))
                .map(|(i, j)| fine(10 * i, 10 * j))
                .collect(),
            triangles: coarse.triangles.clone(),
        };
        let mut mesh = Mesh::from_indexed(&output).expect("grid builds");
        let v = VertexId(5 * 11 + 4);
        mesh.set_position(v, v3(fine(49, 50)));
        flip_to_delaunay(&mut mesh);
        let floor = 10f64.to_radians();
        let before = smallest_angle(&mesh);
        assert!(before < floor, "{}", before.to_degrees());
        let n0 = mesh.n_vertices();
        let opts = super::super::SimplifyOptions {
            check_invariants: true,
            ..Default::default()
        };
        let scales = super::super::worker::Scales::of(&mesh);
        let on_input = 1e-7 * scales.diag;
        let input_dist = SurfaceDistance::new(&input);
        let mut w = Worker::new(&mut mesh, &opts, scales, None, Vec::new(), Vec::new());
        w.evaluate_all();
        let out = lift_angles(&mut w, &input, &input_dist, floor, snap, on_input, 0)
            .expect("the invariants hold");
        assert!(out.exchanges > 0, "snap {snap}: {out:?}");
        assert!(out.start.is_some(), "the caller's fall-back");
        w.mesh.validate().expect("valid");
        assert_eq!(w.mesh.n_vertices(), n0, "the count is kept");
        assert!(nld_pairs_of(w.mesh).is_empty(), "Delaunay");
        let after = smallest_angle(w.mesh);
        assert!(
            after >= floor,
            "{} -> {}",
            before.to_degrees(),
            after.to_degrees()
        );
        // Every vertex is still on the plane, inside the grid; with `snap`, every vertex is
        // at an input position.
        for x in w.mesh.vertices() {
            let p = w.mesh.position(x);
            assert!(p.z.abs() < 1e-12 && (0.0..=10.0).contains(&p.x), "{p}");
            if snap {
                assert!(
                    input.positions.contains(&p.to_array()),
                    "{p} is not an input vertex"
                );
            }
        }
    }

    fn nld_pairs_of(mesh: &Mesh) -> Vec<(u32, u32)> {
        super::super::worker::nld_pairs(mesh)
    }
}
