//! The worker of Algorithm 1 (paper section 3.2): queue, improved vertex inserting,
//! narrow-triangle collapse, shape guard, bounds. See the module docs of [`super`].

use super::insertion::{apex_distances, foot_parameter, sin_min_angle, Choice, Outer, Quad};
use super::queue::EdgeQueue;
use super::report::{nld_sum, stats, ConstructReport, Progress};
use super::{edge_extremes, min_angle, ConstructError, ConstructOptions, Delta};
use crate::geom::{angle_between, doubled_area_vector, is_nld, DVec3};
use crate::mesh::{EdgeId, FaceId, HalfedgeId, Mesh, VertexId};
use crate::metrics::{QueryHint, SurfaceDistance};
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// How often (in queue pops) the progress callback runs.
const PROGRESS_EVERY: usize = 4096;

/// Parameters of one improved vertex insertion ([`insert_on_edge`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InsertParams {
    /// The narrow-triangle threshold `delta`: an apex closer than this to the insertion point
    /// is collapsed onto the edge instead of split off; 0 = never collapse.
    pub delta: f64,
    /// A collapse whose estimated surface move exceeds this (mesh units) is refused and the
    /// edge split instead.
    pub max_deviation: f64,
}

impl Default for InsertParams {
    /// No collapses (`delta = 0`), no deviation allowed.
    fn default() -> Self {
        Self {
            delta: 0.0,
            max_deviation: 0.0,
        }
    }
}

/// What [`insert_on_edge`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsertOutcome {
    /// The edge was split; the new vertex lies on the old edge.
    Split,
    /// One narrow triangle was collapsed: its apex now lies on the old edge.
    CollapsedOne,
    /// Both triangles were narrow: both apexes merged into one point on the old edge.
    CollapsedBoth,
}

/// The result of [`insert_on_edge`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inserted {
    /// The vertex now on the old edge (new for a split, the surviving apex for a collapse).
    pub vertex: VertexId,
    /// What was done.
    pub outcome: InsertOutcome,
    /// The parameter along `e.halfedge(0)` (from its tail) where the vertex was placed.
    pub t: f64,
    /// How the point was chosen.
    pub choice: Choice,
    /// The estimated surface move of the collapse (0 for a split).
    pub deviation: f64,
    /// Collapses refused by the deviation bound or the mesh's checks before falling back.
    pub refused: usize,
}

/// The improved vertex inserting of paper section 3.2 as a reusable operation (the
/// simplification calls it for type-I vertices): split the NLD edge `e` at the point that
/// makes both halves Delaunay, or, where an apex is within `delta` of that point, collapse its
/// narrow triangle onto the edge (when legal and within `max_deviation`).
///
/// Works on any interior edge; an edge that is already Delaunay is split too (at the point of
/// its exact interval, which then covers most of the edge).
///
/// # Errors
/// [`ConstructError::NotInterior`] for a dead or boundary edge, [`ConstructError::Degenerate`]
/// when no insertion point exists, [`ConstructError::Edit`] when the split is refused by the
/// mesh (the mesh is then unchanged).
pub fn insert_on_edge(
    mesh: &mut Mesh,
    e: EdgeId,
    params: &InsertParams,
) -> Result<Inserted, ConstructError> {
    // One-off insertions keep the two old triangles' own smallest angle where they can.
    insert_core(mesh, e, params, None, &mut Track::default())
}

/// The four vertices `[i, j, k, g]` of interior edge `e`: `i -> j` is `e.halfedge(0)`, `k` its
/// face's apex, `g` the twin face's apex.
fn quad_vertices(mesh: &Mesh, e: EdgeId) -> Option<[VertexId; 4]> {
    let h = e.halfedge(0);
    let k = mesh.opposite_vertex(h)?;
    let g = mesh.opposite_vertex(h.twin())?;
    Some([mesh.tail(h), mesh.head(h), k, g])
}

fn quad_of(mesh: &Mesh, v: [VertexId; 4]) -> Quad {
    Quad {
        i: mesh.position(v[0]),
        j: mesh.position(v[1]),
        k: mesh.position(v[2]),
        g: mesh.position(v[3]),
    }
}

/// The shortest edge at `v`.
fn shortest_star_edge(mesh: &Mesh, v: VertexId) -> f64 {
    let p = mesh.position(v);
    mesh.one_ring(v)
        .map(|w| (mesh.position(w) - p).length())
        .fold(f64::INFINITY, f64::min)
}

/// Per-vertex state of a construction: the shape guard's accumulated error estimate and how
/// many collapses moved the vertex. Disabled (all zero, nothing recorded) for one-off
/// [`insert_on_edge`] calls, where the deviation bound is per operation.
#[derive(Debug, Default)]
pub(crate) struct Track {
    enabled: bool,
    err: Vec<f64>,
    moves: Vec<u8>,
    splits: Vec<u16>,
    /// [`ConstructOptions::always_shells`]: every split of an edge whose endpoints differ in
    /// valence uses shells around the larger-valence one.
    all_shells: bool,
}

/// A vertex moved by this many collapses is not collapsed again: collapses cannot cycle.
const MAX_MOVES: u8 = 2;

/// Once this many edges at a vertex have been split, further splits of its edges are placed
/// on concentric shells around it (see [`Outer::hub`]).
const SHELL_AFTER: u16 = 4;

impl Track {
    pub(crate) fn new(vertices: usize) -> Self {
        Self {
            enabled: true,
            err: vec![0.0; vertices],
            moves: vec![0; vertices],
            splits: vec![0; vertices],
            all_shells: false,
        }
    }

    fn err(&self, v: VertexId) -> f64 {
        self.err.get(v.index()).copied().unwrap_or(0.0)
    }

    fn moves(&self, v: VertexId) -> u8 {
        self.moves.get(v.index()).copied().unwrap_or(0)
    }

    fn grow(&mut self, v: VertexId) {
        if v.index() >= self.err.len() {
            let n = (v.index() + 1).max(self.err.len() + self.err.len() / 2);
            self.err.resize(n, 0.0);
            self.moves.resize(n, 0);
            self.splits.resize(n, 0);
        }
    }

    /// How many splits of edges at `v` there have been.
    fn splits(&self, v: VertexId) -> u16 {
        self.splits.get(v.index()).copied().unwrap_or(0)
    }

    fn count_split(&mut self, v: VertexId) {
        if self.enabled {
            self.grow(v);
            self.splits[v.index()] = self.splits[v.index()].saturating_add(1);
        }
    }

    fn raise_err(&mut self, v: VertexId, value: f64) {
        if self.enabled {
            self.grow(v);
            self.err[v.index()] = self.err[v.index()].max(value);
        }
    }

    fn set_moves(&mut self, v: VertexId, n: u8) {
        if self.enabled {
            self.grow(v);
            self.moves[v.index()] = n;
        }
    }

    /// Whether `v` may still be moved by a collapse.
    fn may_move(&self, v: VertexId) -> bool {
        !self.enabled || self.moves(v) < MAX_MOVES
    }

    /// The largest accumulated error around `apex` (its one-ring and `also`).
    fn accumulated(&self, mesh: &Mesh, apex: VertexId, also: &[VertexId]) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let mut acc = self.err(apex);
        for w in mesh.one_ring(apex) {
            acc = acc.max(self.err(w));
        }
        for &w in also {
            acc = acc.max(self.err(w));
        }
        acc
    }

    /// After a collapse into `v`: `v` and its one-ring carry the new accumulated error.
    fn spread(&mut self, mesh: &Mesh, v: VertexId, value: f64) {
        if !self.enabled {
            return;
        }
        self.raise_err(v, value);
        let ring: smallvec_ring::Ring = mesh.one_ring(v).collect();
        for w in ring.iter() {
            self.raise_err(*w, value);
        }
    }

    /// The largest accumulated error.
    pub(crate) fn max_err(&self) -> f64 {
        self.err.iter().copied().fold(0.0, f64::max)
    }
}

/// The vertices across the quad's outer edges (see [`Outer`]).
fn outer_of(mesh: &Mesh, e: EdgeId) -> Outer {
    let h = e.halfedge(0);
    let t = h.twin();
    let across = |x: HalfedgeId| mesh.opposite_vertex(x.twin()).map(|v| mesh.position(v));
    Outer {
        ik: across(mesh.prev(h)),
        kj: across(mesh.next(h)),
        ig: across(mesh.next(t)),
        gj: across(mesh.prev(t)),
        hub: None,
    }
}

/// One improved insertion (paper section 3.2): choose the point, collapse a narrow triangle
/// when that is legal, within the guard and no worse in angles than the split, else split.
pub(crate) fn insert_core(
    mesh: &mut Mesh,
    e: EdgeId,
    params: &InsertParams,
    angle_target: Option<f64>,
    track: &mut Track,
) -> Result<Inserted, ConstructError> {
    insert_or_collapse(mesh, e, params, angle_target, track, true, 0.0, &mut 0)?
        .ok_or(ConstructError::Degenerate(e.0))
}

/// [`insert_core`], or with `split == false` its narrow-triangle collapse alone: `Ok(None)`
/// (mesh untouched) where no apex is narrow or every collapse was refused. Lets the main loop
/// give the paper's collapse precedence over the near-coplanar flip, which replaces only the
/// split (paper 3.2 order: narrow -> collapse, otherwise the flip instead of a split).
/// `angle_floor` (a sine) raises the collapse's "no worse than the split" angle rule, e.g. to
/// the flip's smallest angle; `refused_out` receives the refusals when `Ok(None)` is returned.
#[allow(clippy::too_many_arguments)] // private, two call sites
fn insert_or_collapse(
    mesh: &mut Mesh,
    e: EdgeId,
    params: &InsertParams,
    angle_target: Option<f64>,
    track: &mut Track,
    split: bool,
    angle_floor: f64,
    refused_out: &mut usize,
) -> Result<Option<Inserted>, ConstructError> {
    if !mesh.is_live_edge(e) {
        return Err(ConstructError::NotInterior(e.0));
    }
    let vs = quad_vertices(mesh, e).ok_or(ConstructError::NotInterior(e.0))?;
    let [vi, vj, vk, vg] = vs;
    let q = quad_of(mesh, vs);
    let (li, lj) = (shortest_star_edge(mesh, vi), shortest_star_edge(mesh, vj));
    let mut outer = outer_of(mesh, e);
    // The hub is the endpoint of larger valence (ties: more splits so far); shells start once
    // it has attracted SHELL_AFTER splits.
    let (si, sj) = (track.splits(vi), track.splits(vj));
    let (di, dj) = (mesh.valence(vi), mesh.valence(vj));
    let hub_is_i = (di, si) >= (dj, sj);
    if (if hub_is_i { si } else { sj }) >= SHELL_AFTER || (track.all_shells && di != dj) {
        outer.hub = Some(hub_is_i);
    }
    let ins = q
        .choose_insertion_with(li, lj, &outer, angle_target)
        .ok_or(ConstructError::Degenerate(e.0))?;
    let h = e.halfedge(0);
    let mut refused = 0;
    if params.delta > 0.0 {
        let (dk, dg) = apex_distances(&q, ins.t);
        let (nk, ng) = (dk <= params.delta, dg <= params.delta);
        if nk || ng {
            let len = (q.j - q.i).length();
            let (w_lo, w_hi) = (0.5 * li / len, 1.0 - 0.5 * lj / len);
            let clip = |t: f64| {
                t.clamp(w_lo.min(w_hi), w_hi.max(w_lo))
                    .clamp(1e-3, 1.0 - 1e-3)
            };
            // A collapse must not make the angles worse than the split it replaces.
            let min_angle = q.split_min_angle(ins.t).max(angle_floor);
            // Parameters along e.halfedge(0); the twin's base runs the other way.
            let t_k = if ng {
                ins.t
            } else {
                clip(foot_parameter(q.i, q.j, q.k))
            };
            let t_g = if nk {
                ins.t
            } else {
                clip(foot_parameter(q.i, q.j, q.g))
            };
            let attempts: [(bool, HalfedgeId, VertexId, f64); 2] =
                [(nk, h, vk, t_k), (ng, h.twin(), vg, 1.0 - t_g)];
            for (narrow, base, apex, t) in attempts {
                if !narrow {
                    continue;
                }
                let Ok((p, dev)) = collapse_apex(mesh, base, apex, t, params, min_angle, track)
                else {
                    refused += 1;
                    continue;
                };
                let mut outcome = InsertOutcome::CollapsedOne;
                let mut deviation = dev;
                // Both narrow: the other apex merges into the same point.
                let other = if apex == vk { vg } else { vk };
                if nk && ng {
                    if let Some(dev2) = merge_into(mesh, other, p, params, min_angle, track) {
                        outcome = InsertOutcome::CollapsedBoth;
                        deviation = deviation.max(dev2);
                    } else {
                        refused += 1;
                    }
                }
                return Ok(Some(Inserted {
                    vertex: p,
                    outcome,
                    t: if base == h { t } else { 1.0 - t },
                    choice: ins.choice,
                    deviation,
                    refused,
                }));
            }
        }
    }
    if !split {
        *refused_out = refused;
        return Ok(None);
    }
    let s = mesh.split_edge(e, ins.t)?;
    let v = track.err(vi).max(track.err(vj));
    track.raise_err(s, v);
    track.count_split(vi);
    track.count_split(vj);
    Ok(Some(Inserted {
        vertex: s,
        outcome: InsertOutcome::Split,
        t: ins.t,
        choice: ins.choice,
        deviation: 0.0,
        refused,
    }))
}

/// Collapses the triangle left of `base` onto it: its apex merges with the point at `t` along
/// `base` (paper section 3.2, Figure 4c). Checks the boundary, the move count, the shape guard
/// and the angles first, then the mesh's own checks. Returns the surviving vertex and the
/// estimated deviation.
fn collapse_apex(
    mesh: &mut Mesh,
    base: HalfedgeId,
    apex: VertexId,
    t: f64,
    params: &InsertParams,
    min_angle: f64,
    track: &mut Track,
) -> Result<(VertexId, f64), ()> {
    if mesh.is_boundary_vertex(apex) || !track.may_move(apex) {
        return Err(());
    }
    let f = mesh.face(base).ok_or(())?;
    let (a, b) = (mesh.tail(base), mesh.head(base));
    let p = mesh.position(a).lerp(mesh.position(b), t);
    // The far triangle (b, a, g) is split at p into two coplanar halves: part of the new fan.
    let far = mesh.opposite_vertex(base.twin()).ok_or(())?;
    let (pa, pb, pf) = (mesh.position(a), mesh.position(b), mesh.position(far));
    let extra_new = [[p, pf, pa], [p, pb, pf]];
    let extra_old = [[pb, pa, pf]];
    let acc = track.accumulated(mesh, apex, &[a, b]);
    let allowed = params.max_deviation - acc;
    let dev = fan_deviation(
        mesh,
        apex,
        p,
        Some(f),
        None,
        &extra_new,
        &extra_old,
        min_angle,
        allowed,
    )
    .ok_or(())?;
    let moves = track.moves(apex);
    let v = mesh.collapse_triangle(f, base, t).map_err(|_| ())?;
    track.spread(mesh, v, acc + dev);
    track.set_moves(v, moves.saturating_add(1));
    Ok((v, dev))
}

/// Merges vertex `v` into its neighbour `p` (which keeps its position), with the same checks.
fn merge_into(
    mesh: &mut Mesh,
    v: VertexId,
    p: VertexId,
    params: &InsertParams,
    min_angle: f64,
    track: &mut Track,
) -> Option<f64> {
    if mesh.is_boundary_vertex(v) || !track.may_move(v) {
        return None;
    }
    let h = mesh.find_halfedge(v, p)?;
    let target = mesh.position(p);
    let acc = track.accumulated(mesh, v, &[p]);
    let allowed = params.max_deviation - acc;
    let dev = fan_deviation(mesh, v, target, None, Some(p), &[], &[], min_angle, allowed)?;
    let moves = track.moves(v).max(track.moves(p));
    let w = mesh.collapse_edge(h, target).ok()?;
    track.spread(mesh, w, acc + dev);
    track.set_moves(w, moves.saturating_add(1));
    Some(dev)
}

/// A tiny fixed-capacity collection for one-rings, so the hot path does not allocate.
mod smallvec_ring {
    use crate::mesh::VertexId;

    /// Up to 32 vertices inline, spilling to the heap beyond (rare: valence > 32).
    pub(super) enum Ring {
        Inline([VertexId; 32], usize),
        Heap(Vec<VertexId>),
    }

    impl FromIterator<VertexId> for Ring {
        fn from_iter<I: IntoIterator<Item = VertexId>>(iter: I) -> Self {
            let mut buf = [VertexId(0); 32];
            let mut n = 0;
            let mut it = iter.into_iter();
            for v in it.by_ref() {
                if n == 32 {
                    let mut heap = buf.to_vec();
                    heap.push(v);
                    heap.extend(it);
                    return Ring::Heap(heap);
                }
                buf[n] = v;
                n += 1;
            }
            Ring::Inline(buf, n)
        }
    }

    impl Ring {
        pub(super) fn iter(&self) -> std::slice::Iter<'_, VertexId> {
            match self {
                Ring::Inline(buf, n) => buf[..*n].iter(),
                Ring::Heap(v) => v.iter(),
            }
        }
    }
}

/// Estimates how far the surface moves when vertex `v` moves to `p` with its fan re-attached:
/// old fan = faces of `v`; new fan = each old face `(v, a, b)` as `(p, a, b)`, minus the
/// face `skip` and faces containing `drop` (they vanish), plus `extra_new` triangles; the old
/// surface nearby is the old fan plus `extra_old`. Returns the largest distance of the old
/// apex to the new fan, of the new triangles' centroids and apex-edge midpoints to the old
/// fan, and, where the old fan folds, of the old triangles' centroids and spoke points to the
/// new fan.
/// `None` (refused) when a new triangle would turn over (its normal against the old one's),
/// when the sine of a new triangle's smallest angle is below `min_angle`, or when the
/// estimate exceeds `max_dev`.
#[allow(clippy::too_many_arguments)]
fn fan_deviation(
    mesh: &Mesh,
    v: VertexId,
    p: DVec3,
    skip: Option<FaceId>,
    drop: Option<VertexId>,
    extra_new: &[[DVec3; 3]],
    extra_old: &[[DVec3; 3]],
    min_angle: f64,
    max_dev: f64,
) -> Option<f64> {
    let pv = mesh.position(v);
    let mut old: [[DVec3; 3]; 36] = [[DVec3::ZERO; 3]; 36];
    let mut new: [[DVec3; 3]; 36] = [[DVec3::ZERO; 3]; 36];
    let (mut n_old, mut n_new) = (0usize, 0usize);
    for h in mesh.outgoing_halfedges(v) {
        let Some(f) = mesh.face(h) else { continue };
        let a = mesh.head(h);
        let b = mesh.head(mesh.next(h));
        let (pa, pb) = (mesh.position(a), mesh.position(b));
        if n_old + extra_old.len() >= old.len() || n_new + extra_new.len() >= new.len() {
            return None; // valence > 32: too unusual to be worth a collapse
        }
        old[n_old] = [pv, pa, pb];
        n_old += 1;
        if Some(f) == skip || Some(a) == drop || Some(b) == drop {
            continue;
        }
        let (n0, n1) = (
            doubled_area_vector(pv, pa, pb),
            doubled_area_vector(p, pa, pb),
        );
        if n0.dot(n1) <= 0.0 {
            return None;
        }
        new[n_new] = [p, pa, pb];
        n_new += 1;
    }
    for t in extra_new {
        new[n_new] = *t;
        n_new += 1;
    }
    for t in extra_old {
        old[n_old] = *t;
        n_old += 1;
    }
    let (old, new) = (&old[..n_old], &new[..n_new]);
    // The cheap test first: most refused collapses fail on angles.
    if new
        .iter()
        .any(|t| sin_min_angle(t[0], t[1], t[2]) < min_angle)
    {
        return None;
    }
    let dist_to = |x: DVec3, fan: &[[DVec3; 3]]| {
        fan.iter()
            .map(|t| (crate::geom::closest_point_on_triangle(x, t[0], t[1], t[2]) - x).length())
            .fold(f64::INFINITY, f64::min)
    };
    let mut dev = dist_to(pv, new);
    for t in new {
        if dev.is_nan() || dev > max_dev {
            return None;
        }
        dev = dev.max(dist_to((t[0] + t[1] + t[2]) / 3.0, old));
        dev = dev.max(dist_to(0.5 * (t[0] + t[1]), old));
        dev = dev.max(dist_to(0.5 * (t[0] + t[2]), old));
    }
    // The other direction, where the old fan is not a height field over its mean normal (a
    // triangle faces away from it: a fold, as in a flat mesh with triangles of both
    // orientations). There the new fan can cover less of the old one, and only samples of the
    // old triangles see the part it no longer covers: the centroids and the spokes' quarter
    // points (their midpoints alone missed a fold's move of 2.4e-3 of the diagonal). Elsewhere
    // the samples above bound the move both ways.
    let normal: DVec3 = old
        .iter()
        .map(|t| doubled_area_vector(t[0], t[1], t[2]))
        .sum();
    let folded = old
        .iter()
        .any(|t| doubled_area_vector(t[0], t[1], t[2]).dot(normal) <= 0.0);
    for t in old.iter().filter(|_| folded) {
        if dev.is_nan() || dev > max_dev {
            return None;
        }
        dev = dev.max(dist_to((t[0] + t[1] + t[2]) / 3.0, new));
        for w in [0.25, 0.5, 0.75] {
            dev = dev.max(dist_to(t[0].lerp(t[1], w), new));
            dev = dev.max(dist_to(t[0].lerp(t[2], w), new));
        }
    }
    (dev <= max_dev).then_some(dev)
}

/// A triangle with an angle under this (degrees) is a sliver for the sliver pass: the
/// report's "triangles under 5 degrees".
const SLIVER_DEG: f64 = 5.0;

/// At most this many sliver passes, each followed by a re-run of the queue.
const SLIVER_ROUNDS: usize = 4;

/// The sine of the smallest angle of face `f`.
fn face_sin_min(mesh: &Mesh, f: FaceId) -> f64 {
    let [a, b, c] = mesh.face_positions(f);
    sin_min_angle(a, b, c)
}

/// The sliver pass (paper 3.2's narrow-triangle collapse applied to the slivers left once the
/// queue is empty; a reading, see the module docs): every triangle with an angle under
/// [`SLIVER_DEG`], smallest first, whose shortest edge is no longer than `delta`, has that
/// edge collapsed (one endpoint merges into the other, which does not move) when the usual
/// collapse rules hold: not a boundary vertex, moved fewer than [`MAX_MOVES`] times, the
/// mesh's checks, no triangle turned over, the shape guard, and every new triangle's smallest
/// angle above the sliver's own (so the mesh's smallest angle never drops). The stars of the
/// surviving vertices are re-queued; the caller drains the queue again. Each collapse removes
/// a vertex, so a pass does at most `V` of them; at most `budget`. Returns the collapses.
fn sliver_pass(
    mesh: &mut Mesh,
    params: &InsertParams,
    track: &mut Track,
    queue: &mut EdgeQueue,
    budget: usize,
) -> usize {
    let sin_sliver = SLIVER_DEG.to_radians().sin();
    let mut candidates: Vec<(f64, FaceId)> = mesh
        .faces()
        .map(|f| (face_sin_min(mesh, f), f))
        .filter(|&(s, _)| s < sin_sliver)
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut done = 0;
    for (_, f) in candidates {
        if done >= budget {
            break;
        }
        if !mesh.is_live_face(f) {
            continue;
        }
        let s = face_sin_min(mesh, f);
        if s >= sin_sliver {
            continue;
        }
        // Strictly better than the sliver removed: the smallest angle cannot drop.
        if let Some(w) = collapse_short_edge(mesh, f, params, s * (1.0 + 1e-9), track) {
            done += 1;
            retest_around(mesh, queue, w);
        }
    }
    done
}

/// The sliver pass's needle fix: the shortest edge of `f`, if at most `delta`, collapses
/// (one endpoint merges into the other, which stays). Returns the surviving vertex.
fn collapse_short_edge(
    mesh: &mut Mesh,
    f: FaceId,
    params: &InsertParams,
    floor: f64,
    track: &mut Track,
) -> Option<VertexId> {
    let h = mesh
        .face_halfedges(f)
        .into_iter()
        .min_by(|&x, &y| edge_len(mesh, x).total_cmp(&edge_len(mesh, y)))?;
    if edge_len(mesh, h) > params.delta {
        return None;
    }
    let (a, b) = (mesh.tail(h), mesh.head(h));
    if merge_into(mesh, a, b, params, floor, track).is_some() {
        Some(b)
    } else if merge_into(mesh, b, a, params, floor, track).is_some() {
        Some(a)
    } else {
        None
    }
}

/// The length of the edge of `h`.
fn edge_len(mesh: &Mesh, h: HalfedgeId) -> f64 {
    (mesh.position(mesh.head(h)) - mesh.position(mesh.tail(h))).length()
}

/// Pushes `e` if it is an interior NLD edge.
#[inline]
fn retest(mesh: &Mesh, queue: &mut EdgeQueue, e: EdgeId) {
    if let Some(sum) = nld_sum(mesh, e) {
        queue.push(e.0, sum);
    }
}

/// Re-tests the five edges of the two faces of the just-flipped edge `e`: only those faces
/// changed (O(1), not the valence of the quad's vertices, which on CAD fans is huge).
fn retest_flipped(mesh: &Mesh, queue: &mut EdgeQueue, e: EdgeId) {
    let h = e.halfedge(0);
    for x in [h, h.twin()] {
        if mesh.face(x).is_some() {
            retest(mesh, queue, mesh.next(x).edge());
            retest(mesh, queue, mesh.prev(x).edge());
        }
    }
    retest(mesh, queue, e);
}

/// Re-tests the star and the link of `v`: every edge whose opposite angles an edit at `v` can
/// have changed.
fn retest_around(mesh: &Mesh, queue: &mut EdgeQueue, v: VertexId) {
    for h in mesh.outgoing_halfedges(v) {
        retest(mesh, queue, h.edge());
        if mesh.face(h).is_some() {
            retest(mesh, queue, mesh.next(h).edge());
        }
    }
}

/// The surface move of flipping the NLD edge of `q` (paper section 3.2 deviation, see
/// `docs/construction.md`, "Near-coplanar flips"): `None` when the flip is not wanted (a new
/// triangle would turn over against the old pair's normal, or the new edge `(k, g)` would not
/// be Delaunay with margin), else the larger of the distances from points of the new edge to
/// the old triangles and from points of the old edge to the new ones.
fn flip_deviation(q: &Quad) -> Option<f64> {
    let n = doubled_area_vector(q.i, q.j, q.k) + doubled_area_vector(q.j, q.i, q.g);
    let [a, b] = flipped_pair(q);
    if doubled_area_vector(a[0], a[1], a[2]).dot(n) <= 0.0
        || doubled_area_vector(b[0], b[1], b[2]).dot(n) <= 0.0
    {
        return None;
    }
    // The new edge must be Delaunay with the construction's margin, so the flip is progress.
    if crate::geom::opposite_angle_sum(q.k, q.g, q.i, q.j) > std::f64::consts::PI - 1e-8 {
        return None;
    }
    let old = [[q.i, q.j, q.k], [q.j, q.i, q.g]];
    let new = [a, b];
    // As in the plane (Lawson), the flip must not lower the pair's smallest angle.
    let smallest = |t: &[[DVec3; 3]; 2]| {
        t.iter()
            .map(|x| sin_min_angle(x[0], x[1], x[2]))
            .fold(f64::INFINITY, f64::min)
    };
    if smallest(&new) < smallest(&old) {
        return None;
    }
    // The two surfaces are farthest apart where the diagonals pass each other: those two
    // points are sampled besides the quarter points.
    let (on_ij, on_kg) = closest_between_segments(q.i, q.j, q.k, q.g);
    let mut dev = dist_to_pair(on_kg, &old).max(dist_to_pair(on_ij, &new));
    for s in [0.25, 0.5, 0.75] {
        dev = dev.max(dist_to_pair(q.k.lerp(q.g, s), &old));
        dev = dev.max(dist_to_pair(q.i.lerp(q.j, s), &new));
    }
    dev.is_finite().then_some(dev)
}

/// The closest points of segments `(a0, a1)` and `(b0, b1)`: one on each (midpoints for
/// parallel or degenerate segments).
fn closest_between_segments(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> (DVec3, DVec3) {
    let (d1, d2, r) = (a1 - a0, b1 - b0, a0 - b0);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let (b, c) = (d1.dot(d2), d1.dot(r));
    let denom = a * e - b * b;
    if !(a > 0.0 && e > 0.0 && denom > 1e-12 * a * e) {
        return (a0.lerp(a1, 0.5), b0.lerp(b1, 0.5));
    }
    let s = ((b * f - c * e) / denom).clamp(0.0, 1.0);
    let t = ((b * s + f) / e).clamp(0.0, 1.0);
    let s = ((b * t - c) / a).clamp(0.0, 1.0);
    (a0.lerp(a1, s), b0.lerp(b1, t))
}

/// The two triangles of `q` after flipping its edge: `(k, i, g)` and `(g, j, k)`.
fn flipped_pair(q: &Quad) -> [[DVec3; 3]; 2] {
    [[q.k, q.i, q.g], [q.g, q.j, q.k]]
}

/// The distance from `x` to the nearer of two triangles.
fn dist_to_pair(x: DVec3, tris: &[[DVec3; 3]; 2]) -> f64 {
    tris.iter()
        .map(|t| (crate::geom::closest_point_on_triangle(x, t[0], t[1], t[2]) - x).length())
        .fold(f64::INFINITY, f64::min)
}

/// Whether the two triangles of `q` are coplanar (and not folded onto each other).
/// Whether the quad's two triangles are coplanar: their normals within `tolerance` radians
/// (the construction's coplanar flips and the simplifier's, which share this rule).
pub(crate) fn is_coplanar(q: &Quad, tolerance: f64) -> bool {
    let n1 = doubled_area_vector(q.i, q.j, q.k);
    let n2 = doubled_area_vector(q.j, q.i, q.g);
    angle_between(n1, n2) <= tolerance
}

fn check(mesh: &Mesh, opts: &ConstructOptions, edits: usize) -> Result<(), ConstructError> {
    if opts.check_invariants {
        mesh.validate()
            .map_err(|source| ConstructError::Invariant {
                edit: edits,
                source,
            })?;
    }
    Ok(())
}

/// Algorithm 1.
pub(super) fn run(
    mesh: &mut Mesh,
    opts: &ConstructOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<ConstructReport, ConstructError> {
    let t_measure = Instant::now();
    if !(opts.max_hausdorff_rel >= 0.0 && opts.max_hausdorff_rel.is_finite()) {
        return Err(ConstructError::InvalidOption {
            name: "max_hausdorff_rel",
            value: opts.max_hausdorff_rel,
            why: "must be finite and >= 0",
        });
    }
    if !(opts.coplanar_tolerance >= 0.0 && opts.coplanar_tolerance.is_finite()) {
        return Err(ConstructError::InvalidOption {
            name: "coplanar_tolerance",
            value: opts.coplanar_tolerance,
            why: "must be finite and >= 0",
        });
    }
    if let Some(&v) = opts.pinned.iter().find(|&&v| !mesh.is_live_vertex(v)) {
        return Err(ConstructError::PinnedNotAVertex(v.0));
    }
    if opts.check_invariants {
        mesh.validate().map_err(ConstructError::InvalidInput)?;
    }
    if mesh.is_all_degenerate() {
        return Err(ConstructError::NoArea {
            faces: mesh.n_faces(),
        });
    }
    let input = mesh.to_indexed();
    let before = stats(mesh);
    let (vertices_in, faces_in) = (mesh.n_vertices(), mesh.n_faces());
    let measure_before_ms = t_measure.elapsed().as_secs_f64() * 1e3;

    let t0 = Instant::now();
    let diag = mesh.bounding_box_diagonal();
    let (mean_edge, l_min) = edge_extremes(mesh);
    let delta = match opts.delta {
        Delta::Default => 2.0 * mean_edge * 15f64.to_radians().sin(),
        Delta::Absolute(d) => d,
        Delta::Factor(k) => k * l_min * min_angle(mesh).sin(),
    };
    if !(delta >= 0.0 && delta.is_finite()) {
        return Err(ConstructError::InvalidOption {
            name: "delta",
            value: delta,
            why: "must resolve to a finite length >= 0",
        });
    }
    let split_floor = (1e-3 * l_min).max(1e-9 * diag);
    let max_insertions = opts.max_insertions.unwrap_or(8 * vertices_in + 1000);
    let max_edits = max_insertions
        .saturating_mul(2)
        .saturating_add(4 * mesh.n_edges());
    let input_sin_min = mesh
        .faces()
        .map(|f| {
            let [a, b, c] = mesh.face_positions(f);
            sin_min_angle(a, b, c)
        })
        .fold(1.0, f64::min);
    let params = InsertParams {
        delta,
        max_deviation: opts.max_hausdorff_rel * diag,
    };
    // The construction keeps the input's smallest angle where it can (see the module docs).
    let angle_target = Some(input_sin_min);

    // The initial scan is the one O(n) pass over all edges: in parallel.
    let edges: Vec<EdgeId> = mesh.edges().collect();
    let initial: Vec<(u32, f64)> = {
        let m: &Mesh = mesh;
        edges
            .par_iter()
            .filter_map(|&e| nld_sum(m, e).map(|s| (e.0, s)))
            .collect()
    };
    let mut queue = EdgeQueue::from_entries(mesh.edge_capacity(), initial);
    let mut track = Track::new(mesh.vertex_capacity());
    track.all_shells = opts.always_shells;
    // A pinned vertex counts as moved to the limit: no collapse takes it.
    let mut pinned = vec![false; mesh.vertex_capacity()];
    for &v in &opts.pinned {
        track.set_moves(v, MAX_MOVES);
        if let Some(p) = pinned.get_mut(v.index()) {
            *p = true;
        }
    }
    let is_pinned = |pinned: &[bool], v: VertexId| pinned.get(v.index()).copied().unwrap_or(false);
    let (mut insertions, mut collapses, mut flips, mut pops) = (0usize, 0usize, 0usize, 0usize);
    let (mut stuck, mut guard_refusals) = (0usize, 0usize);
    let mut stopped_short = None;
    let near_flips = opts.flip_coplanar && opts.flip_near_coplanar && delta > 0.0;
    let mut near_flipped = 0usize;
    let mut surface: Option<SurfaceDistance> = None;
    let mut hint = QueryHint::default();

    let sliver_pass_on = opts.collapse_slivers && delta > 0.0;
    let (mut round, mut sliver_collapses) = (0usize, 0usize);
    loop {
        while let Some((e, _)) = queue.pop() {
            pops += 1;
            if pops % PROGRESS_EVERY == 0 {
                let asked = progress(Progress {
                    pops,
                    queue_len: queue.len(),
                    vertices: mesh.n_vertices(),
                });
                if asked.is_break() {
                    return Err(ConstructError::Cancelled);
                }
            }
            let e = EdgeId(e);
            if !mesh.is_live_edge(e) {
                continue;
            }
            let Some(vs) = quad_vertices(mesh, e) else {
                continue;
            };
            let q = quad_of(mesh, vs);
            if !is_nld(q.angle_sum()) {
                continue;
            }
            let edits = insertions + collapses + flips;
            if edits >= max_edits {
                stopped_short = Some(format!("edit budget of {max_edits} reached"));
                break;
            }
            if opts.flip_coplanar
                && is_coplanar(&q, opts.coplanar_tolerance)
                && mesh.flip(e).is_ok()
            {
                flips += 1;
                check(mesh, opts, edits + 1)?;
                retest_flipped(mesh, &mut queue, e);
                continue;
            }
            // Near-coplanar flip (deviation, docs/construction.md): where the paper's insertion
            // would refine a needle fan without end (3.2, "repeat the vertex inserting operation
            // endlessly"), a flip fixes the edge with no new vertex. Allowed when the new edge is
            // Delaunay, no smallest angle drops, and the new triangles stay within the guard of
            // the input surface (measured: the input's distance to sample points of the new
            // triangles) and of the old pair. `near` is the measured move of an allowed flip.
            let mut near = None;
            if near_flips && !(is_pinned(&pinned, vs[0]) && is_pinned(&pinned, vs[1])) {
                if let Some(dev) = flip_deviation(&q) {
                    // The accumulated bound first (no query); only where it is exceeded is the
                    // input surface measured (the hierarchy is built on the first such flip).
                    let acc = vs.iter().map(|&v| track.err(v)).fold(0.0, f64::max);
                    let mut out = acc + dev;
                    if out > params.max_deviation && dev <= params.max_deviation {
                        let surface = surface.get_or_insert_with(|| SurfaceDistance::new(&input));
                        out = 0.0;
                        let (on_ij, on_kg) = closest_between_segments(q.i, q.j, q.k, q.g);
                        for p in [
                            on_kg,
                            q.k.lerp(q.g, 0.25),
                            q.k.lerp(q.g, 0.5),
                            q.k.lerp(q.g, 0.75),
                            (q.k + q.i + q.g) / 3.0,
                            (q.g + q.j + q.k) / 3.0,
                        ] {
                            out = out.max(surface.distance_with_hint(p, &mut hint));
                        }
                        // The other direction (two-sided guard): the input points nearest
                        // the removed edge, measured against the new pair (an upper bound
                        // on their distance to the new surface).
                        let pair = flipped_pair(&q);
                        for x in [on_ij, q.i.lerp(q.j, 0.25), q.i.lerp(q.j, 0.75)] {
                            out = match surface.closest_point(x) {
                                Some((y, _, _)) => out.max(dist_to_pair(y, &pair)),
                                None => f64::INFINITY,
                            };
                        }
                    }
                    if out.max(dev) <= params.max_deviation {
                        near = Some(out);
                    }
                }
            }
            // Paper 3.2 order: a narrow apex is collapsed first; the flip stands in only for the
            // split. Where a flip is allowed, the collapse must also be no worse in angles than
            // the flip it pre-empts.
            if let Some(out) = near {
                let floor = sin_min_angle(q.k, q.i, q.g).min(sin_min_angle(q.g, q.j, q.k));
                let mut refused = 0;
                if let Ok(Some(done)) = insert_or_collapse(
                    mesh,
                    e,
                    &params,
                    angle_target,
                    &mut track,
                    false,
                    floor,
                    &mut refused,
                ) {
                    guard_refusals += done.refused;
                    match done.outcome {
                        InsertOutcome::CollapsedBoth => collapses += 2,
                        _ => collapses += 1,
                    }
                    check(mesh, opts, insertions + collapses + flips)?;
                    retest_around(mesh, &mut queue, done.vertex);
                    continue;
                }
                guard_refusals += refused;
                if mesh.flip(e).is_ok() {
                    flips += 1;
                    near_flipped += 1;
                    // The measured move is the error the guard carries on for later collapses.
                    for &v in &vs {
                        track.raise_err(v, out);
                    }
                    check(mesh, opts, edits + 1)?;
                    retest_flipped(mesh, &mut queue, e);
                    continue;
                }
            }
            if (q.j - q.i).length() < split_floor {
                stuck += 1;
                continue;
            }
            if insertions >= max_insertions {
                stopped_short = Some(format!("insertion budget of {max_insertions} reached"));
                break;
            }
            let ends = mesh.edge_vertices(e);
            match insert_core(mesh, e, &params, angle_target, &mut track) {
                Ok(done) => {
                    // A vertex put on an edge between two pinned vertices (a feature line)
                    // is pinned too, so that the line stays a chain of edges.
                    if ends.iter().all(|&v| is_pinned(&pinned, v)) {
                        let v = done.vertex;
                        if v.index() >= pinned.len() {
                            pinned.resize(v.index() + 1, false);
                        }
                        pinned[v.index()] = true;
                        track.set_moves(v, MAX_MOVES);
                    }
                    guard_refusals += done.refused;
                    match done.outcome {
                        InsertOutcome::Split => insertions += 1,
                        InsertOutcome::CollapsedOne => collapses += 1,
                        InsertOutcome::CollapsedBoth => collapses += 2,
                    }
                    check(mesh, opts, insertions + collapses + flips)?;
                    retest_around(mesh, &mut queue, done.vertex);
                }
                Err(ConstructError::Edit(_) | ConstructError::Degenerate(_)) => stuck += 1,
                Err(other) => return Err(other),
            }
        }
        // The queue is empty (every edge Delaunay, or a bound hit): collapse the slivers left,
        // then drain the queue again (a collapse may make edges of its star NLD). Bounded rounds.
        if stopped_short.is_some() || !sliver_pass_on || round == SLIVER_ROUNDS {
            break;
        }
        round += 1;
        let budget = max_edits.saturating_sub(insertions + collapses + flips);
        let n = sliver_pass(mesh, &params, &mut track, &mut queue, budget);
        sliver_collapses += n;
        collapses += n;
        check(mesh, opts, insertions + collapses + flips)?;
        if n == 0 {
            break;
        }
    }
    let time_ms = t0.elapsed().as_secs_f64() * 1e3;

    let t_after = Instant::now();
    let after = stats(mesh);
    let output = mesh.to_indexed();
    let hausdorff_rel = if opts.measure_hausdorff {
        hausdorff_rel(&input, &output, diag)
    } else {
        None
    };
    stopped_short = match stopped_short {
        Some(why) => Some(format!("{why} with {} NLD edges left", after.nld)),
        None if after.nld > 0 => Some(format!(
            "{} NLD edges could not be split ({} stuck pops: shorter than the floor, degenerate or refused)",
            after.nld, stuck
        )),
        None => None,
    };
    let guard_error_rel = if diag > 0.0 {
        track.max_err() / diag
    } else {
        0.0
    };
    let volume_change_rel = (before.closed && after.closed && before.volume.abs() > 0.0)
        .then(|| (after.volume - before.volume) / before.volume);
    let area_change_rel = if before.area > 0.0 {
        (after.area - before.area) / before.area
    } else {
        0.0
    };
    Ok(ConstructReport {
        vertices_in,
        vertices_out: mesh.n_vertices(),
        faces_in,
        faces_out: mesh.n_faces(),
        insertions,
        collapses,
        flips,
        near_coplanar_flips: near_flipped,
        sliver_collapses,
        queue_pops: pops,
        stuck,
        guard_refusals,
        nld_before: before.nld,
        nld_after: after.nld,
        min_angle_before_deg: before.min_angle_deg,
        min_angle_after_deg: after.min_angle_deg,
        frac_below_5_before: before.frac_below_5,
        frac_below_5_after: after.frac_below_5,
        max_angle_sum_after_deg: after.max_angle_sum_deg,
        hausdorff_rel,
        guard_error_rel,
        volume_change_rel,
        area_change_rel,
        delta,
        split_floor,
        stopped_short,
        time_ms,
        measure_ms: measure_before_ms + t_after.elapsed().as_secs_f64() * 1e3,
    })
}

/// The symmetric Hausdorff distance between `output` and `input` over `diag`, sampled as
/// [`crate::metrics::compare`] samples (vertices plus area-uniform samples on both surfaces),
/// without its mean distance ([`crate::metrics::hausdorff_with_parts`]).
fn hausdorff_rel(
    input: &crate::IndexedMesh,
    output: &crate::IndexedMesh,
    diag: f64,
) -> Option<f64> {
    use crate::metrics::SurfaceDistance;
    let (d_out, d_in) = rayon::join(
        || SurfaceDistance::new(output),
        || SurfaceDistance::new(input),
    );
    let (h, _) = crate::metrics::hausdorff_with_parts(
        output,
        &d_out,
        input,
        &d_in,
        diag,
        &crate::metrics::CompareOptions::default(),
    );
    (diag > 0.0 && h.is_finite()).then(|| h / diag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_points_of_skew_and_parallel_segments() {
        let (p, q) = closest_between_segments(
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.5, -1.0, 1.0),
            DVec3::new(1.5, 3.0, 1.0),
        );
        assert!((p - DVec3::new(1.5, 0.0, 0.0)).length() < 1e-12, "{p}");
        assert!((q - DVec3::new(1.5, 0.0, 1.0)).length() < 1e-12, "{q}");
        // The closest point of the second segment lies past the first one's end: clamped.
        let (p, q) = closest_between_segments(
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(3.0, -1.0, 1.0),
            DVec3::new(3.0, 1.0, 1.0),
        );
        assert!((p - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12, "{p}");
        assert!((q - DVec3::new(3.0, 0.0, 1.0)).length() < 1e-12, "{q}");
        // Parallel: the midpoints.
        let (p, q) = closest_between_segments(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Y + DVec3::X);
        assert_eq!((p, q), (DVec3::X * 0.5, DVec3::Y + DVec3::X * 0.5));
    }

    /// A folded quad: the flip's move must count the gap between the two diagonals where they
    /// pass each other, not only at the quarter points.
    #[test]
    fn flip_deviation_sees_the_gap_between_the_diagonals() {
        // Diagonal i-j along x at z = 0, k and g at z = h: the new diagonal k-g passes i-j a
        // height h above it at a third of its length; its quarter points are only about
        // 0.75 h from the old pair.
        let h = 0.05;
        let q = Quad {
            i: DVec3::ZERO,
            j: DVec3::new(1.0, 0.0, 0.0),
            k: DVec3::new(0.3, 0.2, h),
            g: DVec3::new(0.3, -0.4, h),
        };
        assert!(is_nld(q.angle_sum()));
        let dev = flip_deviation(&q).expect("the flip is wanted");
        assert!(dev >= 0.95 * h, "{dev}");
    }
}
