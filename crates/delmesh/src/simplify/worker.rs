//! The private worker of Algorithm 2: vertex evaluation (type, patch, cost), the hybrid loop,
//! and the bookkeeping that keeps the NLD count, the feature lines and the face error bounds in
//! step with the edits. See the module docs of [`super`] for the algorithm and its readings.

use super::bound::{local_move, patch_distance};
use super::cost::{removal_volume, Priority};
use super::layout::exp_map_layout;
use super::patch::{delaunay_patch, patch_diagonals, PatchScratch};
use super::predicates::{has_angle_below, is_nld_quad, succ};
use super::queue::VertexQueue;
use super::report::{Phase, Progress, SimplifyReport, TraceRow};
use super::{SimplifyError, SimplifyOptions};
use crate::delaunay::{
    insert_on_edge, is_coplanar, InsertOutcome, InsertParams, Quad, COPLANAR_TOLERANCE,
};
use crate::geom::{doubled_area_vector, triangle_angles, DVec3};
use crate::mesh::{EdgeId, HalfedgeId, Mesh, VertexId};
use crate::metrics::SurfaceDistance;
use glam::DVec2;
use rayon::prelude::*;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::ops::ControlFlow;
use std::time::Instant;

mod border;

/// New creases sharper than this (angle between face normals, degrees) are refused when no
/// feature angle is set: they would be folds, not features.
const FOLD_ANGLE_DEG: f64 = 150.0;

/// The largest surface move of one narrow-triangle collapse during insertion, as a fraction of
/// the bounding-box diagonal (Algorithm 1's default bound).
const COLLAPSE_DEVIATION_REL: f64 = 5e-4;

/// Stars of higher valence get no patch (the patch is `O(k^3)`): such a vertex is refused, and
/// removing its neighbours brings its valence down.
const MAX_PATCH_VALENCE: usize = 48;

/// Sorted vertex pair: an edge's name that survives edits that renumber edge ids.
#[inline]
pub(super) fn pair(a: VertexId, b: VertexId) -> (u32, u32) {
    (a.0.min(b.0), a.0.max(b.0))
}

/// The NLD edges of `v`'s link `D(v)`, in link order (as [`Mesh::link`]). The tracked set
/// holds every NLD edge (each edit re-tests the edges whose faces it changed), so an edge
/// outside it needs no angle test: on the thousands of link edges of a CAD fan's centre that
/// test was a third of the 1M-face box's loop (docs/simplification.md, "CAD fans: the link
/// of a centre"). Checked against the plain angle tests in debug builds.
fn nld_link<'m>(
    mesh: &'m Mesh,
    nld: &'m NldSet,
    v: VertexId,
) -> impl Iterator<Item = HalfedgeId> + 'm {
    #[cfg(debug_assertions)]
    for h in mesh.link(v) {
        debug_assert!(
            !edge_is_nld(mesh, h.edge()) || nld.contains(&pair(mesh.tail(h), mesh.head(h))),
            "an NLD edge of {v:?}'s link is not tracked"
        );
    }
    mesh.outgoing_halfedges(v)
        .filter(move |&h| mesh.face(h).is_some())
        .map(move |h| mesh.next(h))
        .filter(move |&h| {
            nld.contains(&pair(mesh.tail(h), mesh.head(h))) && edge_is_nld(mesh, h.edge())
        })
}

/// Whether interior edge `e` is NLD (boundary edges are Delaunay by definition).
#[inline]
pub(super) fn edge_is_nld(mesh: &Mesh, e: EdgeId) -> bool {
    let [k, g] = mesh.opposite_vertices(e);
    let (Some(k), Some(g)) = (k, g) else {
        return false;
    };
    let [i, j] = mesh.edge_vertices(e);
    is_nld_quad(
        mesh.position(i),
        mesh.position(j),
        mesh.position(k),
        mesh.position(g),
    )
}

/// The NLD edges of the mesh, as vertex pairs.
pub(super) fn nld_pairs(mesh: &Mesh) -> Vec<(u32, u32)> {
    let edges: Vec<EdgeId> = mesh.edges().collect();
    edges
        .par_iter()
        .filter(|&&e| edge_is_nld(mesh, e))
        .map(|&e| {
            let [a, b] = mesh.edge_vertices(e);
            pair(a, b)
        })
        .collect()
}

/// The tracked NLD edges, as vertex pairs, with the number of tracked pairs at each vertex.
///
/// The counts let [`NldSet::contains`] answer "no" without hashing when either end has no
/// tracked pair: on a 1M-face mesh with 80k NLD edges, the hash probes of the star's NLD count
/// (two per ring vertex and evaluation, at random addresses) were a fifth of `evaluate`.
///
/// It also keeps the [`FanFacts`] of the fan centres (the vertices of more than
/// [`MAX_PATCH_VALENCE`] spokes) evaluated so far: here, because the exchange snapshots and
/// restores the set together with the mesh, and the facts must stay those of the mesh they
/// describe. A set made afresh ([`NldSet::from_pairs`], the recounts) has none, and the
/// centres are enrolled again.
#[derive(Clone, Default)]
pub(super) struct NldSet {
    set: HashSet<(u32, u32)>,
    at: Vec<u32>,
    fans: HashMap<u32, FanFacts>,
}

/// What [`fan_eval`] needs of a fan centre `v`'s star, kept so that it is not walked: candidates
/// for its NLD spokes, its NLD link edges and its feature spokes. Each list holds every such
/// edge the mesh has now (and maybe more, which [`fan_facts`] filters out by looking each one
/// up from its other, low-valence end): filled from one walk of the star when `v` is enrolled
/// ([`Worker::refresh_fan`]), then by [`Worker::note_fan_edits`] from every edited region `v`
/// is in (an edit makes an edge NLD, a feature, a spoke or a link edge of `v` only among the
/// vertices it hands to [`Worker::touch`]), and pruned to the true ones when `v` is requeued.
#[derive(Clone, Default, Debug)]
struct FanFacts {
    /// The other ends `x` of tracked NLD pairs `(v, x)`.
    nld_spokes: Vec<u32>,
    /// Tracked NLD pairs opposite `v` in one of its faces.
    nld_link: Vec<(u32, u32)>,
    /// The other ends `x` of feature pairs `(v, x)`.
    feature_spokes: Vec<u32>,
}

/// Pushes `x` unless `list` has it (the lists are short: a fan centre's few NLD and feature
/// edges).
#[inline]
fn push_new<T: PartialEq>(list: &mut Vec<T>, x: T) {
    if !list.contains(&x) {
        list.push(x);
    }
}

/// Whether `v` has more than [`MAX_PATCH_VALENCE`] spokes (so never a patch). O(1): at most
/// `MAX_PATCH_VALENCE + 1` steps.
#[inline]
pub(super) fn is_fan_centre(mesh: &Mesh, v: VertexId) -> bool {
    mesh.outgoing_halfedges(v).nth(MAX_PATCH_VALENCE).is_some()
}

/// How many faces of `v` have the edge `p` opposite `v` (0, 1, or 2 on a doubled face).
fn faces_opposite(mesh: &Mesh, p: (u32, u32), v: VertexId) -> u32 {
    let Some(h) = mesh.find_halfedge_either(VertexId(p.0), VertexId(p.1)) else {
        return 0;
    };
    [h, h.twin()]
        .into_iter()
        .filter(|&x| mesh.opposite_vertex(x) == Some(v))
        .count() as u32
}

impl NldSet {
    fn from_pairs(pairs: impl IntoIterator<Item = (u32, u32)>) -> Self {
        let mut s = Self::default();
        s.extend(pairs);
        s
    }

    #[inline]
    fn count_at(&self, v: u32) -> u32 {
        self.at.get(v as usize).copied().unwrap_or(0)
    }

    #[inline]
    fn contains(&self, p: &(u32, u32)) -> bool {
        self.count_at(p.0) > 0 && self.count_at(p.1) > 0 && self.set.contains(p)
    }

    fn insert(&mut self, p: (u32, u32)) {
        if self.set.insert(p) {
            let hi = p.0.max(p.1) as usize;
            if hi >= self.at.len() {
                self.at.resize(hi + 1, 0);
            }
            self.at[p.0 as usize] += 1;
            self.at[p.1 as usize] += 1;
        }
    }

    fn remove(&mut self, p: &(u32, u32)) {
        if self.contains(p) && self.set.remove(p) {
            self.at[p.0 as usize] -= 1;
            self.at[p.1 as usize] -= 1;
        }
    }

    fn extend(&mut self, pairs: impl IntoIterator<Item = (u32, u32)>) {
        for p in pairs {
            self.insert(p);
        }
    }

    fn retain(&mut self, mut keep: impl FnMut(&(u32, u32)) -> bool) {
        let at = &mut self.at;
        self.set.retain(|p| {
            let k = keep(p);
            if !k {
                at[p.0 as usize] -= 1;
                at[p.1 as usize] -= 1;
            }
            k
        });
    }

    fn len(&self) -> usize {
        self.set.len()
    }

    fn is_empty(&self) -> bool {
        self.set.is_empty()
    }
}

/// Smallest triangle angle in degrees (180 for an empty mesh).
fn min_angle_deg(mesh: &Mesh) -> f64 {
    let faces: Vec<_> = mesh.faces().collect();
    faces
        .par_iter()
        .map(|&f| {
            let [a, b, c] = mesh.face_positions(f);
            triangle_angles(a, b, c)
                .into_iter()
                .fold(f64::INFINITY, f64::min)
        })
        .reduce(|| f64::INFINITY, f64::min)
        .min(std::f64::consts::PI)
        .to_degrees()
}

/// How many times the quality floor is halved, when every vertex is blocked above the
/// target, before it is turned off (10 -> 5 -> 2.5 -> 0 degrees by default). With the soft
/// floor ([`SOFT_FLOOR_PENALTY`]) a type-II vertex blocked by the floor is deferred, not
/// parked, so this last resort is reached only when type-I vertices blocked by the floor are
/// all that is left.
const FLOOR_HALVINGS: usize = 2;

/// The soft quality floor's penalty: a removal that only the floor refuses is deferred, queued
/// at this many times its key ([`VertexQueue::push_deferred`]), so it is taken once every
/// removal that keeps the floor costs more than this factor times it. Keys are
/// `volume * height^3`, about `area * height^4` for one star: 128 is the key of the same star
/// moving the surface about 3.4 times as far. Measured in docs/simplification.md ("A soft quality floor"): 64 lowered
/// fertility's smallest angle at 50% (11.6 -> 8.7 degrees), 256 gave cross.stl at 20% 1.68%
/// instead of 1.51%.
const SOFT_FLOOR_PENALTY: f64 = 128.0;

/// The soft floor's tiers: a deferred removal whose patch falls below what the floor asks of
/// it (the floor, or the star's own sharpest angle if smaller) by more than this factor pays
/// the penalty once more per factor (at most [`SOFT_FLOOR_TIERS`] times), so a high floor does
/// not let the sharpest patches through as cheaply as mild breaks: with one penalty for every
/// break, `--min-angle 25` on fertility.off at 20% kept 5.95 degrees, with the tiers 8.89. The
/// default floor's breaks on the 13 shared meshes all stay within the first tier, so the
/// tiers leave those runs unchanged. (Measured against the floor alone, the tiers took back
/// the soft floor's gain on a raw CAD box, whose stars start with slivers.)
const SOFT_FLOOR_TIER: f64 = 4.0;

/// The most penalties a deferred removal pays ([`SOFT_FLOOR_TIER`]).
const SOFT_FLOOR_TIERS: i32 = 3;

/// The soft floor's least price, as a fraction of the bounding-box diagonal: a deferred
/// removal is queued at least at the key of a removal of the same patch area that moved the
/// surface by this much, so a floor break that destroys no volume (a sliver on a flat face,
/// key 0) still waits for every floor-respecting removal that moves the surface less. Without
/// it fandisk's flat faces took 94 slivers at 50% (smallest angle 10.3 -> 1.7 degrees); 1e-4
/// let rounded_cube.stl's flat faces break the floor 15 times (2.0 degrees kept); 1e-2 raised
/// rounded_cube.stl at 20% from 0.58% to 0.67% Hausdorff.
const SOFT_FLOOR_MOVE_REL: f64 = 1e-3;

/// Why a vertex cannot be removed now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Refusal {
    /// Boundary vertex (locked) or feature corner.
    Locked,
    /// No patch passed the 2D and 3D checks.
    Patch,
    /// The shape bound would be exceeded.
    Hausdorff,
}

/// The outcome of evaluating a vertex.
#[derive(Clone, Copy, Debug)]
enum Eval {
    /// `D(v)` has NLD edges: insert on them.
    TypeI { priority: Priority },
    /// Removable with the patch left in the scratch. With `bound` (re-keying only), the
    /// priority's `height` is [`patch_distance`], a lower bound of the local move: the loop
    /// measures the rest when the vertex reaches the top ([`Worker::refine`]).
    Collapsible {
        priority: Priority,
        new_err: f64,
        bound: bool,
    },
    /// Not removable now.
    Refused(Refusal),
}

/// Read-only context of an evaluation.
struct Ctx<'a> {
    features: Option<&'a HashSet<(u32, u32)>>,
    /// The tracked NLD edges.
    nld: &'a NldSet,
    /// Face error estimates (empty when there is no shape bound).
    face_err: &'a [f64],
    /// The shape bound in mesh units (infinite when none).
    h_abs: f64,
    lock_boundary: bool,
    /// Cosine of the sharpest new crease allowed.
    crease_cos: f64,
    /// Smallest angle (radians) a patch triangle may have unless the star already had a
    /// sharper one; 0 turns the check off.
    angle_floor: f64,
    /// `tan(angle_floor)`.
    tan_angle_floor: f64,
    /// Vertices a piece of a split run must not remove or move (empty otherwise; see
    /// [`Worker::pinned`]).
    pinned: &'a [bool],
}

impl Ctx<'_> {
    #[inline]
    fn is_pinned(&self, v: VertexId) -> bool {
        is_pinned_in(self.pinned, v)
    }
}

/// Whether `v` is pinned by `pinned` (ids beyond it, inserted vertices, are not).
#[inline]
fn is_pinned_in(pinned: &[bool], v: VertexId) -> bool {
    pinned.get(v.index()).copied().unwrap_or(false)
}

/// Per-thread buffers of an evaluation.
#[derive(Default)]
struct Scratch {
    out: Vec<HalfedgeId>,
    ring: Vec<VertexId>,
    pos: Vec<DVec3>,
    uv: Vec<DVec2>,
    tris: Vec<[u32; 3]>,
    diags: Vec<(u32, u32)>,
    /// Per hole boundary edge `i`, the position of the apex across it outside the star.
    outer: Vec<Option<DVec3>>,
    patch: PatchScratch,
    forced: Option<(u32, u32)>,
}

/// Unit normal of triangle (a, b, c) (zero when degenerate).
#[inline]
fn unit_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    doubled_area_vector(a, b, c).normalize_or_zero()
}

/// The apex of directed edge (a, b) in the patch, if a patch triangle has it.
#[inline]
fn patch_apex(tris: &[[u32; 3]], a: u32, b: u32) -> Option<(usize, u32)> {
    tris.iter().enumerate().find_map(|(ti, t)| {
        (0..3).find_map(|s| (t[s] == a && t[(s + 1) % 3] == b).then_some((ti, t[(s + 2) % 3])))
    })
}

/// Lawson flips among the patch's own diagonals until each is locally Delaunay in 3D, keeping
/// every triangle proper and facing the star normal `n`; at most `n^2` flips. Returns whether a
/// flip was made.
fn flip_patch_3d(
    mesh: &Mesh,
    pos: &[DVec3],
    n_star: DVec3,
    forced: Option<(u32, u32)>,
    tris: &mut [[u32; 3]],
    diags: &mut Vec<(u32, u32)>,
) -> bool {
    let budget = pos.len() * pos.len();
    let mut flipped = false;
    for _ in 0..budget {
        patch_diagonals(pos.len(), tris, diags);
        let mut did = false;
        for &(a, b) in diags.iter() {
            if forced == Some((a, b)) {
                continue;
            }
            let (Some((t0, k)), Some((t1, g))) = (patch_apex(tris, a, b), patch_apex(tris, b, a))
            else {
                continue;
            };
            let (pa, pb, pk, pg) = (
                pos[a as usize],
                pos[b as usize],
                pos[k as usize],
                pos[g as usize],
            );
            if !is_nld_quad(pa, pb, pk, pg) {
                continue;
            }
            // The flipped pair: (k, g) replaces (a, b); triangles (a, g, k) and (b, k, g).
            if patch_apex(tris, k, g).is_some() || patch_apex(tris, g, k).is_some() {
                continue;
            }
            let ok = |x: DVec3, y: DVec3, z: DVec3| {
                !mesh.is_degenerate_triangle(x, y, z)
                    && doubled_area_vector(x, y, z).dot(n_star) > 0.0
            };
            if !ok(pa, pg, pk) || !ok(pb, pk, pg) {
                continue;
            }
            tris[t0] = [a, g, k];
            tris[t1] = [b, k, g];
            did = true;
            flipped = true;
            break;
        }
        if !did {
            break;
        }
    }
    flipped
}

/// Counts the feature edges at `v` and returns the ring indices of the first two.
fn feature_degree(
    features: &HashSet<(u32, u32)>,
    v: VertexId,
    ring: &[VertexId],
) -> (usize, [u32; 2]) {
    let mut count = 0;
    let mut at = [0u32; 2];
    for (i, &u) in ring.iter().enumerate() {
        if features.contains(&pair(v, u)) {
            if count < 2 {
                at[count] = i as u32;
            }
            count += 1;
        }
    }
    (count, at)
}

/// Loads the star of `v` into the scratch: outgoing halfedges, ring vertices and positions
/// (ccw, from the vertex's own halfedge); clears the forced diagonal.
#[inline]
fn load_star(mesh: &Mesh, v: VertexId, s: &mut Scratch) {
    s.out.clear();
    s.out.extend(mesh.outgoing_halfedges(v));
    s.ring.clear();
    s.ring.extend(s.out.iter().map(|&h| mesh.head(h)));
    s.pos.clear();
    s.pos.extend(s.ring.iter().map(|&u| mesh.position(u)));
    s.forced = None;
}

/// The NLD spokes and NLD link edges of the star loaded in `s`.
///
/// The counts come from the worker's tracked set (kept exact by every edit, recounted at the
/// end): a hash lookup per edge instead of an angle test, none once it is empty.
#[inline]
fn star_nld(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId, s: &Scratch) -> (u32, u32) {
    let mut nld_spokes = 0u32;
    let mut nld_link = 0u32;
    if !ctx.nld.is_empty() {
        let n = s.ring.len();
        for (i, &h) in s.out.iter().enumerate() {
            if ctx.nld.contains(&pair(v, s.ring[i])) {
                nld_spokes += 1;
            }
            // The tracked set first: its per-vertex counts usually say no, and the face is not read.
            if ctx.nld.contains(&pair(s.ring[i], s.ring[succ(i, n)])) && mesh.face(h).is_some() {
                nld_link += 1;
            }
        }
    }
    (nld_spokes, nld_link)
}

/// Stars of higher valence are not cached ([`CachedPatch`]): rare, and a fixed-size entry keeps
/// the cache one flat array.
const CACHE_VALENCE: usize = 12;

/// The outcome of a vertex's last cost evaluation, reused when the vertex is popped.
///
/// Between a re-keying and the pop the vertex's star usually has not changed, and the pop
/// evaluation would recompute the same layout, patch, 3D flips, volume and local move. Those
/// are pure functions of the centre, the ring positions in ring order and the forced diagonal,
/// so the entry is keyed by a fingerprint of exactly these ([`star_fingerprint`]), not by edit
/// bookkeeping: a star changed in any way misses and is evaluated from scratch. The pop then
/// runs only the checks that look beyond the star (the 3D acceptance test, the shape bound) on
/// the cached patch, and its outcome is that of the plain evaluation.
#[derive(Clone, Copy)]
struct CachedPatch {
    /// [`star_fingerprint`] of the evaluation's inputs; 0 for an empty entry.
    fp: u64,
    /// The priority computed with the patch after the 3D flips (its `height` is the local move,
    /// or with `bound` only [`patch_distance`], a lower bound of it).
    priority: Priority,
    bound: bool,
    n_tris: u8,
    /// The patch after the 3D flips, in ring indices.
    tris: [[u8; 3]; CACHE_VALENCE - 2],
}

// One cache line per entry: it is read at every pop and re-keying.
const _: () = assert!(std::mem::size_of::<CachedPatch>() == 64);

const NO_CACHE: CachedPatch = CachedPatch {
    fp: 0,
    bound: false,
    priority: Priority {
        nld: 0,
        volume: 0.0,
        height: 0.0,
    },
    n_tris: 0,
    tris: [[0; 3]; CACHE_VALENCE - 2],
};

/// A 64-bit fingerprint of an evaluation's inputs: the centre, the ring positions in order (bit
/// patterns) and the forced diagonal. Never 0. Each word passes a bijective multiply-xorshift
/// step, so two different inputs collide with probability about `2^-64`.
fn star_fingerprint(center: DVec3, pos: &[DVec3], forced: Option<(u32, u32)>) -> u64 {
    let mut h: u64 = 0x243F_6A88_85A3_08D3 ^ pos.len() as u64;
    let mut mix = |w: u64| {
        h = (h ^ w).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h ^= h >> 29;
    };
    mix(forced.map_or(u64::MAX, |(a, b)| (u64::from(a) << 32) | u64::from(b)));
    for p in std::iter::once(&center).chain(pos) {
        mix(p.x.to_bits());
        mix(p.y.to_bits());
        mix(p.z.to_bits());
    }
    h | 1
}

/// The local move of `v`'s removal with the patch of its cache entry `c`, when the entry
/// matches the star as it is now (leaves the star and patch in `s`); `None` otherwise.
fn refined_height(
    ctx: &Ctx<'_>,
    mesh: &Mesh,
    v: VertexId,
    s: &mut Scratch,
    c: &CachedPatch,
) -> Option<f64> {
    cache_hit(ctx, mesh, v, s, c)?;
    load_cached_patch(s, c);
    Some(local_move(mesh.position(v), &s.pos, &s.tris))
}

/// The patch of cache entry `c` into `s.tris`.
fn load_cached_patch(s: &mut Scratch, c: &CachedPatch) {
    s.tris.clear();
    s.tris.extend(
        c.tris[..usize::from(c.n_tris)]
            .iter()
            .map(|t| [u32::from(t[0]), u32::from(t[1]), u32::from(t[2])]),
    );
}

/// Whether the star and patch in `s` fit a [`CachedPatch`].
fn cacheable(s: &Scratch) -> bool {
    s.ring.len() <= CACHE_VALENCE && s.tris.len() <= CACHE_VALENCE - 2
}

/// The cache entry of a `Collapsible` evaluation whose patch is left in `s` (after the 3D
/// flips), or an empty entry when the star is too large.
fn cache_entry(center: DVec3, s: &Scratch, priority: Priority, bound: bool) -> CachedPatch {
    if !cacheable(s) {
        return NO_CACHE;
    }
    let mut c = CachedPatch {
        fp: star_fingerprint(center, &s.pos, s.forced),
        priority,
        bound,
        n_tris: s.tris.len() as u8,
        ..NO_CACHE
    };
    for (d, t) in c.tris.iter_mut().zip(&s.tris) {
        *d = [t[0] as u8, t[1] as u8, t[2] as u8];
    }
    c
}

/// Whether the cache entry `c` matches `v`'s star as it is now (loaded into `s`, with its
/// forced diagonal); then the star's NLD spokes and NLD link edges, which the entry does not
/// keep (they depend on the apexes beyond the star). `None` for an empty entry, a boundary
/// vertex, a locked feature vertex, or a star changed in any way.
#[inline]
fn cache_hit(
    ctx: &Ctx<'_>,
    mesh: &Mesh,
    v: VertexId,
    s: &mut Scratch,
    c: &CachedPatch,
) -> Option<(u32, u32)> {
    if c.fp == 0 || mesh.is_boundary_vertex(v) {
        return None;
    }
    load_star(mesh, v, s);
    if s.ring.len() != usize::from(c.n_tris) + 2 {
        return None;
    }
    if let Some(features) = ctx.features {
        let (deg, at) = feature_degree(features, v, &s.ring);
        match deg {
            0 => {}
            2 => s.forced = Some((at[0].min(at[1]), at[0].max(at[1]))),
            _ => return None,
        }
    }
    if star_fingerprint(mesh.position(v), &s.pos, s.forced) != c.fp {
        return None;
    }
    Some(star_nld(ctx, mesh, v, s))
}

/// The pop-time evaluation of `v` (`evaluate(.., full = true)`) from its cache entry, when the
/// entry matches the star as it is now; `None` when it does not (or the vertex is locked), and
/// the caller evaluates from scratch. Leaves the patch in `s` as [`evaluate`] does.
///
/// The outcome equals the plain evaluation's, except the priority of a refused type-I vertex
/// (the pre-flip key, which no caller at pop time reads).
fn evaluate_cached(
    ctx: &Ctx<'_>,
    mesh: &Mesh,
    v: VertexId,
    s: &mut Scratch,
    c: &CachedPatch,
) -> Option<Eval> {
    let (nld_spokes, nld_link) = cache_hit(ctx, mesh, v, s, c)?;
    let center = mesh.position(v);
    load_cached_patch(s, c);
    let mut priority = Priority {
        nld: nld_spokes + nld_link,
        ..c.priority
    };
    if c.bound {
        priority.height = local_move(center, &s.pos, &s.tris);
    }
    let refuse = |r: Refusal| {
        if nld_link > 0 {
            Eval::TypeI { priority }
        } else {
            Eval::Refused(r)
        }
    };
    let n_star = star_normal(center, &s.pos);
    if !check_flipped_patch_3d(ctx, mesh, center, n_star, s) {
        return Some(refuse(Refusal::Patch));
    }
    let mut new_err = 0.0;
    if ctx.h_abs.is_finite() {
        new_err = star_err(ctx, mesh, v) + priority.height;
        if new_err > ctx.h_abs {
            return Some(refuse(Refusal::Hausdorff));
        }
    }
    Some(Eval::Collapsible {
        priority,
        new_err,
        bound: false,
    })
}

/// Evaluates `v`: its type, and for a removable type-II vertex its patch (left in `s.tris`,
/// indices into `s.ring`), cost and new error estimate.
///
/// With `full = false` (re-keying after an edit) the patch is repaired by the 3D flips and its
/// cost computed, but the remaining acceptance checks and the shape bound are left to the
/// evaluation at pop time, which always runs `full`: a vertex that would be refused is then
/// refused (and parked) when popped instead of now.
fn evaluate(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId, s: &mut Scratch, full: bool) -> Eval {
    if let Some(e) = fan_eval(ctx, mesh, v) {
        // The shortcut must give the walk's answer: checked on every use in debug builds (the
        // tests), where it makes the loop on a fan quadratic again.
        #[cfg(debug_assertions)]
        {
            let walked = evaluate_walk(ctx, mesh, v, &mut Scratch::default(), full);
            debug_assert_eq!(
                format!("{e:?}"),
                format!("{walked:?}"),
                "fan centre {v:?}: {:?}",
                ctx.nld.fans.get(&v.0)
            );
        }
        return e;
    }
    evaluate_walk(ctx, mesh, v, s, full)
}

/// [`evaluate`] by walking the star: [`border::evaluate`] for a boundary vertex that is not
/// locked, [`evaluate_star`] otherwise.
fn evaluate_walk(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId, s: &mut Scratch, full: bool) -> Eval {
    if !ctx.lock_boundary && mesh.is_boundary_vertex(v) {
        return border::evaluate(ctx, mesh, v, s, full);
    }
    evaluate_star(ctx, mesh, v, s, full)
}

/// The answer of [`evaluate_walk`] for a fan centre (a vertex with too many spokes for a
/// patch), without walking its star; `None` for other vertices, and for a fan centre not
/// enrolled yet ([`FanFacts`]) while the tracked NLD set or the features are not empty. The
/// centre of a CAD fan (one vertex for a whole disk: 25k spokes on a 100k-face `cad-cylinder`)
/// is re-evaluated at every removal of a neighbour, and walking its star each time made the
/// loop quadratic (docs/simplification.md, "CAD fans").
///
/// Without a patch the walk's answer needs only the star's NLD spoke and link counts, its
/// feature degree, and whether it is locked: type I (key infinite, counts summed) when an NLD
/// edge is opposite `v` in one of its faces, else refused, locked or for want of a patch. A
/// boundary vertex that is not locked ([`border::evaluate`]) is locked by any feature spoke,
/// and not by a pin.
fn fan_eval(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId) -> Option<Eval> {
    if !is_fan_centre(mesh, v) {
        return None;
    }
    let (nld_spokes, nld_link, feature_degree) = if ctx.nld.is_empty() && ctx.features.is_none() {
        (0, 0, 0)
    } else {
        let facts = fan_facts(ctx, mesh, v)?;
        #[cfg(test)]
        FAN_SHORTCUTS.with(|c| c.set(c.get() + 1));
        facts
    };
    if nld_link > 0 {
        return Some(Eval::TypeI {
            priority: Priority {
                nld: nld_spokes + nld_link,
                volume: f64::INFINITY,
                height: 1.0,
            },
        });
    }
    let boundary = mesh.is_boundary_vertex(v);
    let locked = if boundary && !ctx.lock_boundary {
        feature_degree > 0
    } else {
        boundary
            || ctx.is_pinned(v)
            || (ctx.features.is_some() && feature_degree != 0 && feature_degree != 2)
    };
    Some(Eval::Refused(if locked {
        Refusal::Locked
    } else {
        Refusal::Patch
    }))
}

/// Whether re-keying queues [`patch_distance`] bounds (always, but in the tests that compare
/// with the eager order).
#[cfg(not(test))]
#[inline]
fn defer_samples() -> bool {
    true
}

#[cfg(test)]
fn defer_samples() -> bool {
    DEFER_SAMPLES.with(|c| c.get())
}

#[cfg(test)]
thread_local! {
    /// [`defer_samples`] on this thread (tests only).
    static DEFER_SAMPLES: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
    /// How many [`Worker::refine`] calls raised a key on this thread (tests only).
    static RAISED_BOUNDS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

#[cfg(test)]
thread_local! {
    /// How many times [`fan_eval`] answered from [`FanFacts`] on this thread (tests only).
    static FAN_SHORTCUTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The NLD spokes, NLD link edges and feature spokes of enrolled fan centre `v` (as
/// [`star_nld`] and [`feature_degree`] count them on its star), from its [`FanFacts`]: each
/// candidate is checked in the sets and looked up in the mesh from its low-valence end. `None`
/// when `v` is not enrolled.
fn fan_facts(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId) -> Option<(u32, u32, usize)> {
    let facts = ctx.nld.fans.get(&v.0)?;
    let spoke = |x: u32| mesh.find_halfedge_either(v, VertexId(x)).is_some();
    let nld_spokes = facts
        .nld_spokes
        .iter()
        .filter(|&&x| ctx.nld.contains(&pair(v, VertexId(x))) && spoke(x))
        .count() as u32;
    let nld_link = facts
        .nld_link
        .iter()
        .filter(|p| ctx.nld.contains(p))
        .map(|&p| faces_opposite(mesh, p, v))
        .sum();
    let feature_degree = ctx.features.map_or(0, |f| {
        facts
            .feature_spokes
            .iter()
            .filter(|&&x| f.contains(&pair(v, VertexId(x))) && spoke(x))
            .count()
    });
    Some((nld_spokes, nld_link, feature_degree))
}

/// [`evaluate`] from the star itself.
fn evaluate_star(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId, s: &mut Scratch, full: bool) -> Eval {
    load_star(mesh, v, s);
    let (nld_spokes, nld_link) = star_nld(ctx, mesh, v, s);
    let nld = nld_spokes + nld_link;
    let center = mesh.position(v);
    let boundary = mesh.is_boundary_vertex(v);
    // The cost needs a patch; boundary vertices have none (they are locked).
    let patched = !boundary
        && s.ring.len() <= MAX_PATCH_VALENCE
        && exp_map_layout(center, &s.pos, &mut s.uv)
        && {
            if let Some(features) = ctx.features {
                let (deg, at) = feature_degree(features, v, &s.ring);
                match deg {
                    0 => true,
                    2 => {
                        s.forced = Some((at[0].min(at[1]), at[0].max(at[1])));
                        true
                    }
                    _ => false,
                }
            } else {
                true
            }
        }
        && delaunay_patch(&s.uv, s.forced, &mut s.patch, &mut s.tris).is_ok();
    // Only a type-I vertex needs the key of the patch before the 3D flips (it is queued even
    // if refused), and only at pop time: when patched, every other path returns the key of the
    // flipped patch, so this is not computed for them.
    let (volume, height) = if !patched {
        (f64::INFINITY, 1.0)
    } else if full && nld_link > 0 {
        (
            removal_volume(center, &s.pos, &s.tris),
            local_move(center, &s.pos, &s.tris),
        )
    } else {
        (f64::NAN, f64::NAN) // never read
    };
    let priority = Priority {
        nld,
        volume,
        height,
    };
    let type_one = Eval::TypeI { priority };
    let refuse = |r: Refusal| {
        if nld_link > 0 {
            type_one
        } else {
            Eval::Refused(r)
        }
    };
    if (boundary && ctx.lock_boundary) || ctx.is_pinned(v) {
        return refuse(Refusal::Locked);
    }
    if let Some(features) = ctx.features {
        let (deg, _) = feature_degree(features, v, &s.ring);
        if deg != 0 && deg != 2 {
            return refuse(Refusal::Locked);
        }
    }
    if !patched {
        return refuse(Refusal::Patch);
    }
    if !full {
        flip_patch_3d(
            mesh,
            &s.pos,
            star_normal(center, &s.pos),
            s.forced,
            &mut s.tris,
            &mut s.diags,
        );
        let volume = removal_volume(center, &s.pos, &s.tris);
        // The samples of the local move wait for the pop when the patch can wait in the cache:
        // most re-keyed vertices are re-keyed again before they reach the top.
        let bound = cacheable(s) && defer_samples();
        let height = if bound {
            patch_distance(center, &s.pos, &s.tris)
        } else {
            local_move(center, &s.pos, &s.tris)
        };
        return Eval::Collapsible {
            priority: Priority {
                nld,
                volume,
                height,
            },
            new_err: 0.0,
            bound,
        };
    }
    if !check_patch_3d(ctx, mesh, center, s) {
        return refuse(Refusal::Patch);
    }
    // Flips may have changed the patch: recompute its cost.
    let volume = removal_volume(center, &s.pos, &s.tris);
    let mv = local_move(center, &s.pos, &s.tris);
    let mut new_err = 0.0;
    if ctx.h_abs.is_finite() {
        new_err = star_err(ctx, mesh, v) + mv;
        if new_err > ctx.h_abs {
            return refuse(Refusal::Hausdorff);
        }
    }
    Eval::Collapsible {
        priority: Priority {
            nld,
            volume,
            height: mv,
        },
        new_err,
        bound: false,
    }
}

/// The star's area vector (twice the vector area of the cone from `center` over `ring`).
fn star_normal(center: DVec3, ring: &[DVec3]) -> DVec3 {
    let n = ring.len();
    let mut n_star = DVec3::ZERO;
    for i in 0..n {
        n_star += doubled_area_vector(center, ring[i], ring[succ(i, n)]);
    }
    n_star
}

/// The largest error estimate carried by the faces of `v`'s star (the shape bound's state).
fn star_err(ctx: &Ctx<'_>, mesh: &Mesh, v: VertexId) -> f64 {
    mesh.vertex_faces(v)
        .map(|f| ctx.face_err.get(f.index()).copied().unwrap_or(0.0))
        .fold(0.0, f64::max)
}

/// The 3D acceptance test of the patch in `s.tris` (after Lawson repair); see the module docs
/// of [`super`].
fn check_patch_3d(ctx: &Ctx<'_>, mesh: &Mesh, center: DVec3, s: &mut Scratch) -> bool {
    let n_star = star_normal(center, &s.pos);
    flip_patch_3d(mesh, &s.pos, n_star, s.forced, &mut s.tris, &mut s.diags);
    check_flipped_patch_3d(ctx, mesh, center, n_star, s)
}

/// The checks of [`check_patch_3d`] after its Lawson repair, on the patch in `s.tris`; `n_star`
/// is the star's area vector.
fn check_flipped_patch_3d(
    ctx: &Ctx<'_>,
    mesh: &Mesh,
    center: DVec3,
    n_star: DVec3,
    s: &mut Scratch,
) -> bool {
    let n = s.ring.len();
    // The reads beyond the star first, in loops of independent loads: at 1M faces they are
    // cache misses (a tenth of the run when interleaved with the arithmetic below, which kept
    // them from overlapping). The answer is the same conjunction of the same tests.
    s.outer.clear();
    // (An open fan's `out[0]` is its boundary halfedge: hole edge 0 is the new boundary edge.)
    s.outer.extend(s.out.iter().map(|&h| {
        if mesh.is_boundary_halfedge(h) {
            return None;
        }
        mesh.opposite_vertex(mesh.next(h).twin())
            .map(|g| mesh.position(g))
    }));
    patch_diagonals(n, &s.tris, &mut s.diags);
    let diagonal_exists = s.diags.iter().any(|&(a, b)| {
        mesh.find_halfedge(s.ring[a as usize], s.ring[b as usize])
            .is_some()
    });
    if diagonal_exists {
        return false;
    }
    if let Some(f) = s.forced {
        if !s.diags.contains(&f) {
            return false;
        }
    }
    for t in s.tris.iter() {
        let (a, b, c) = (
            s.pos[t[0] as usize],
            s.pos[t[1] as usize],
            s.pos[t[2] as usize],
        );
        if mesh.is_degenerate_triangle(a, b, c) || doubled_area_vector(a, b, c).dot(n_star) <= 0.0 {
            return false;
        }
    }
    // Triangle quality: no patch triangle sharper than both the floor and the star's own
    // sharpest, so removals never make the mesh's smallest angle worse below the floor. The
    // star's sharpest matters only for a patch triangle below the floor, found without trig
    // first (usually none is).
    if ctx.angle_floor > 0.0
        && s.tris.iter().any(|t| {
            has_angle_below(
                s.pos[t[0] as usize],
                s.pos[t[1] as usize],
                s.pos[t[2] as usize],
                ctx.angle_floor,
                ctx.tan_angle_floor,
            )
        })
    {
        let smallest = |a: DVec3, b: DVec3, c: DVec3| {
            let [x, y, z] = triangle_angles(a, b, c);
            x.min(y).min(z)
        };
        let star_min = (0..n)
            .filter(|&i| !mesh.is_boundary_halfedge(s.out[i]))
            .map(|i| smallest(center, s.pos[i], s.pos[succ(i, n)]))
            .fold(f64::INFINITY, f64::min);
        let bar = ctx.angle_floor.min(star_min);
        if s.tris.iter().any(|t| {
            smallest(
                s.pos[t[0] as usize],
                s.pos[t[1] as usize],
                s.pos[t[2] as usize],
            ) < bar
        }) {
            return false;
        }
    }
    for &(a, b) in s.diags.iter() {
        let (Some((t0, k)), Some((t1, g))) = (patch_apex(&s.tris, a, b), patch_apex(&s.tris, b, a))
        else {
            return false;
        };
        let (pa, pb, pk, pg) = (
            s.pos[a as usize],
            s.pos[b as usize],
            s.pos[k as usize],
            s.pos[g as usize],
        );
        if is_nld_quad(pa, pb, pk, pg) {
            return false;
        }
        let (ta, tb) = (s.tris[t0], s.tris[t1]);
        let n0 = unit_normal(
            s.pos[ta[0] as usize],
            s.pos[ta[1] as usize],
            s.pos[ta[2] as usize],
        );
        let n1 = unit_normal(
            s.pos[tb[0] as usize],
            s.pos[tb[1] as usize],
            s.pos[tb[2] as usize],
        );
        if n0.dot(n1) < ctx.crease_cos {
            return false;
        }
    }
    // Hole boundary edges: the patch apex inside, the old apex outside.
    for i in 0..n {
        let (a, b) = (i as u32, succ(i, n) as u32);
        let Some((ti, k)) = patch_apex(&s.tris, a, b) else {
            return false;
        };
        let Some(pg) = s.outer[i] else {
            continue; // a mesh boundary edge: Delaunay by definition
        };
        let (pa, pb, pk) = (s.pos[a as usize], s.pos[b as usize], s.pos[k as usize]);
        if is_nld_quad(pa, pb, pk, pg) {
            return false;
        }
        let t = s.tris[ti];
        let n_new = unit_normal(
            s.pos[t[0] as usize],
            s.pos[t[1] as usize],
            s.pos[t[2] as usize],
        );
        let n_out = unit_normal(pb, pa, pg);
        let n_old = unit_normal(center, pa, pb);
        if n_new.dot(n_out) < ctx.crease_cos.min(n_old.dot(n_out)) {
            return false;
        }
    }
    true
}

/// The state of one run.
pub(super) struct Worker<'m> {
    pub(super) mesh: &'m mut Mesh,
    pub(super) features: Option<HashSet<(u32, u32)>>,
    pub(super) face_err: Vec<f64>,
    pub(super) h_abs: f64,
    lock_boundary: bool,
    pub(super) crease_cos: f64,
    angle_floor: f64,
    tan_angle_floor: f64,
    check_invariants: bool,
    lazy_rekey: bool,
    /// The narrow-triangle threshold of the insertions (paper 4.2's default).
    delta: f64,
    /// The largest surface move of one narrow-triangle collapse.
    max_deviation: f64,
    pub(super) queue: VertexQueue,
    /// Vertices refused or deferred: re-evaluated when their neighbourhood changes.
    parked: Vec<bool>,
    /// How many entries of `parked` are set: [`Worker::touch`] skips its walk beyond the
    /// changed region when none is (most of a run on a smooth mesh).
    n_parked: usize,
    /// Queued vertices whose star changed since their key (`SimplifyOptions::lazy_rekey`).
    pub(super) dirty: Vec<bool>,
    /// Type-II vertices popped while the count was at the target but NLD edges remained.
    deferred: Vec<VertexId>,
    pub(super) nld: NldSet,
    /// The last cost evaluation of each vertex, reused at pop ([`CachedPatch`]).
    cache: Vec<CachedPatch>,
    scratch: Scratch,
    /// Reused buffers of a removal: the patch in vertex ids, the ring.
    patch_buf: Vec<[VertexId; 3]>,
    ring_buf: Vec<VertexId>,
    /// Reused buffer of [`Worker::touch`].
    beyond_buf: Vec<VertexId>,
    /// The report's counters (also summed over the pieces of a split run).
    pub(super) counts: Counters,
    locked: usize,
    /// Whether the quality floor is soft (a floor, and no shape bound): a removal only the
    /// floor refuses is deferred ([`SOFT_FLOOR_PENALTY`]) instead of parked.
    soft_floor: bool,
    /// Vertices queued deferred by the soft floor (cleared by any plain re-key).
    floor_deferred: Vec<bool>,
    /// [`SOFT_FLOOR_MOVE_REL`] times the input's bounding-box diagonal.
    floor_move: f64,
    /// In a piece of a split run (`super::split`), the vertices on or next to the band of
    /// faces shared with other pieces: never removed or moved, and no edge between two of
    /// them is split or flipped, so the band stays as it was. Empty for a whole mesh; vertices
    /// beyond its length (inserted ones) are not pinned.
    pinned: Vec<bool>,
}

/// The evaluation context of a worker, from its fields (a macro so that
/// [`Worker::eval_parts`] can borrow the scratch mutably beside it).
macro_rules! worker_ctx {
    ($w:expr) => {
        Ctx {
            features: $w.features.as_ref(),
            nld: &$w.nld,
            face_err: &$w.face_err,
            h_abs: $w.h_abs,
            lock_boundary: $w.lock_boundary,
            crease_cos: $w.crease_cos,
            angle_floor: $w.angle_floor,
            tan_angle_floor: $w.tan_angle_floor,
            pinned: &$w.pinned,
        }
    };
}

impl Worker<'_> {
    fn ctx(&self) -> Ctx<'_> {
        worker_ctx!(self)
    }

    /// Untracks the NLD edges that edits fixed (or removed) as a side effect.
    fn drop_stale_nld(&mut self) {
        let mesh: &Mesh = self.mesh;
        self.nld.retain(|&(a, b)| {
            mesh.find_halfedge_either(VertexId(a), VertexId(b))
                .is_some_and(|h| edge_is_nld(mesh, h.edge()))
        });
    }

    /// The context, the mesh and the scratch of an evaluation, borrowed field by field: the
    /// scratch is used in place (moving it out and back with `mem::take` copied its 200 bytes
    /// twice per evaluation, a visible `memmove` in the profile).
    fn eval_parts(&mut self) -> (Ctx<'_>, &Mesh, &mut Scratch) {
        (worker_ctx!(self), &*self.mesh, &mut self.scratch)
    }

    fn count_refusal(&mut self, r: Refusal) {
        match r {
            Refusal::Locked => {}
            Refusal::Patch => self.counts.refused_patch += 1,
            Refusal::Hausdorff => self.counts.refused_hausdorff += 1,
        }
    }

    pub(super) fn park(&mut self, v: VertexId) {
        let i = v.index();
        if i >= self.parked.len() {
            self.parked.resize(i + 1, false);
        }
        if !self.parked[i] {
            self.parked[i] = true;
            self.n_parked += 1;
        }
    }

    fn unpark(&mut self, v: VertexId) {
        if let Some(p) = self.parked.get_mut(v.index()) {
            if *p {
                *p = false;
                self.n_parked -= 1;
            }
        }
    }

    #[inline]
    fn is_pinned(&self, v: VertexId) -> bool {
        is_pinned_in(&self.pinned, v)
    }

    fn is_parked(&self, v: VertexId) -> bool {
        self.parked.get(v.index()).copied().unwrap_or(false)
    }

    /// Enrolls fan centre `v` ([`FanFacts`], from one walk of its star) when the tracked NLD
    /// set or the features are not empty, or prunes its facts to the true ones when it is
    /// enrolled already; nothing for other vertices. Called before the evaluations that may
    /// change the mesh next ([`Worker::requeue`], [`Worker::try_collapse`]).
    fn refresh_fan(&mut self, v: VertexId) {
        if (self.nld.is_empty() && self.features.is_none()) || !self.mesh.is_live_vertex(v) {
            return;
        }
        let mesh: &Mesh = self.mesh;
        let nld = &mut self.nld;
        let features = self.features.as_ref();
        if let Some(mut facts) = nld.fans.remove(&v.0) {
            let spoke = |x: u32| mesh.find_halfedge_either(v, VertexId(x)).is_some();
            facts
                .nld_spokes
                .retain(|&x| nld.contains(&pair(v, VertexId(x))) && spoke(x));
            facts
                .nld_link
                .retain(|p| nld.contains(p) && faces_opposite(mesh, *p, v) > 0);
            facts.feature_spokes.retain(|&x| {
                features.is_some_and(|f| f.contains(&pair(v, VertexId(x)))) && spoke(x)
            });
            nld.fans.insert(v.0, facts);
            return;
        }
        if !is_fan_centre(mesh, v) {
            return;
        }
        let mut facts = FanFacts::default();
        for h in mesh.outgoing_halfedges(v) {
            let u = mesh.head(h);
            if nld.contains(&pair(v, u)) {
                facts.nld_spokes.push(u.0);
            }
            if features.is_some_and(|f| f.contains(&pair(v, u))) {
                facts.feature_spokes.push(u.0);
            }
            if mesh.face(h).is_some() {
                let p = pair(u, mesh.head(mesh.next(h)));
                if nld.contains(&p) {
                    push_new(&mut facts.nld_link, p);
                }
            }
        }
        nld.fans.insert(v.0, facts);
    }

    /// Adds to the [`FanFacts`] of every enrolled fan centre in `changed` the NLD and feature
    /// spokes and the NLD link edges it has towards `core`: the only ones an edit can have
    /// made. Its new edges and faces join vertices of `core`, and the pairs it made NLD or
    /// feature edges have both ends there (so an apex of one is joined to a vertex of `core`).
    /// `core` is `changed` itself, or for [`Worker::touch_around`] the edit's own vertices
    /// before their one-rings were added: a fan centre in a flip's quad has its thousands of
    /// neighbours in `changed`. Runs before `changed` is evaluated.
    fn note_fan_edits(&mut self, changed: &[VertexId], core: &[VertexId]) {
        if self.nld.fans.is_empty() {
            return;
        }
        let mesh: &Mesh = self.mesh;
        let features = self.features.as_ref();
        let mut fans = std::mem::take(&mut self.nld.fans);
        let nld = &self.nld;
        for &u in changed {
            let Some(facts) = fans.get_mut(&u.0) else {
                continue;
            };
            for &w in core {
                if w == u {
                    continue;
                }
                let Some(h) = mesh.find_halfedge_either(w, u) else {
                    continue;
                };
                let spoke = pair(u, w);
                if nld.contains(&spoke) {
                    push_new(&mut facts.nld_spokes, w.0);
                }
                if features.is_some_and(|f| f.contains(&spoke)) {
                    push_new(&mut facts.feature_spokes, w.0);
                }
                // The faces on the spoke: (w, u, x) and (u, w, y), whose edges opposite `u`
                // are (x, w) and (w, y).
                for x in [mesh.opposite_vertex(h), mesh.opposite_vertex(h.twin())]
                    .into_iter()
                    .flatten()
                {
                    let p = pair(w, x);
                    if nld.contains(&p) {
                        push_new(&mut facts.nld_link, p);
                    }
                }
            }
        }
        self.nld.fans = fans;
    }

    /// Evaluates `v` and queues it (type I, or collapsible), or parks it (refused).
    pub(super) fn requeue(&mut self, v: VertexId) {
        if let Some(d) = self.dirty.get_mut(v.index()) {
            *d = false;
        }
        self.set_floor_deferred(v, false);
        if !self.mesh.is_live_vertex(v) {
            self.queue.remove(v.0);
            self.unpark(v);
            return;
        }
        self.refresh_fan(v);
        let cached = self.cache.get(v.index()).copied().unwrap_or(NO_CACHE);
        let (ctx, mesh, s) = self.eval_parts();
        // A star unchanged since its last evaluation (a parked vertex beyond an edit, the
        // one-ring around a flip or split) has the same patch and cost: only the NLD counts,
        // which look beyond the star, are taken afresh.
        if let Some((nld_spokes, nld_link)) = cache_hit(&ctx, mesh, v, s, &cached) {
            self.unpark(v);
            let priority = Priority {
                nld: nld_spokes + nld_link,
                ..cached.priority
            };
            self.queue.push(v.0, priority);
            return;
        }
        let eval = evaluate(&ctx, mesh, v, s, false);
        let entry = match eval {
            Eval::Collapsible {
                priority, bound, ..
            } => cache_entry(mesh.position(v), s, priority, bound),
            _ => NO_CACHE,
        };
        self.store_cache(v, entry);
        self.unpark(v);
        match eval {
            Eval::TypeI { priority } | Eval::Collapsible { priority, .. } => {
                self.queue.push(v.0, priority)
            }
            Eval::Refused(r) => {
                self.count_refusal(r);
                self.queue.remove(v.0);
                self.park(v);
            }
        }
    }

    /// Whether `v`'s queued key is only a lower bound ([`Eval::Collapsible`]'s `bound`): its
    /// cache entry says so (every push of a collapsible vertex stores its entry first).
    pub(super) fn queued_bound(&self, v: VertexId) -> bool {
        self.cache
            .get(v.index())
            .is_some_and(|c| c.fp != 0 && c.bound)
    }

    /// Queues `v`, popped with the lower bound `popped`, at its key: the local move with its
    /// samples, from the cached patch. The key is the one an eager re-keying would have queued
    /// (the same patch, the same function), so popping bounds first and refining them changes
    /// no pop: a vertex comes out for good only when its key is at most every other queued
    /// key or bound. A star changed since (not expected in the loop: every edit re-keys the
    /// stars it changes) is re-keyed from scratch.
    pub(super) fn refine(&mut self, v: VertexId, popped: Priority) {
        let cached = self.cache[v.index()];
        let (ctx, mesh, s) = self.eval_parts();
        let height = refined_height(&ctx, mesh, v, s, &cached);
        self.queue_refined(v, popped, height);
    }

    /// [`Worker::refine`] for every queued bound, the heights in parallel: before the
    /// relaxation and the fit move vertices, so that the exchange, which pops this queue,
    /// pops it in the order of eager keys.
    pub(super) fn refine_queued(&mut self) {
        let ctx = self.ctx();
        let mesh: &Mesh = self.mesh;
        let bounds: Vec<VertexId> = mesh
            .vertices()
            .filter(|&v| self.queue.contains(v.0) && self.queued_bound(v))
            .collect();
        let heights: Vec<Option<f64>> = bounds
            .par_iter()
            .map_init(Scratch::default, |s, &v| {
                refined_height(&ctx, mesh, v, s, &self.cache[v.index()])
            })
            .collect();
        for (v, height) in bounds.into_iter().zip(heights) {
            let queued = self.queue.priority_of(v.0).expect("queued");
            self.queue_refined(v, queued, height);
        }
    }

    /// Queues `v` at `queued` with its refined `height`, and keeps that in its cache entry;
    /// re-keys it from scratch when there is none (the cache missed).
    fn queue_refined(&mut self, v: VertexId, queued: Priority, height: Option<f64>) {
        let Some(height) = height else {
            self.requeue(v);
            return;
        };
        #[cfg(test)]
        if height != queued.height {
            RAISED_BOUNDS.with(|c| c.set(c.get() + 1));
        }
        let c = &mut self.cache[v.index()];
        c.priority.height = height;
        c.bound = false;
        self.queue.push(v.0, Priority { height, ..queued });
    }

    /// Re-evaluates the ring of a changed region, and un-parks the vertices one face beyond it
    /// (their patch checks look across the region's boundary).
    pub(super) fn touch(&mut self, changed: &[VertexId]) {
        self.touch_noting(changed, changed);
    }

    /// [`Worker::touch`], with the edit's own vertices `core` (a part of `changed`) for
    /// [`Worker::note_fan_edits`].
    fn touch_noting(&mut self, changed: &[VertexId], core: &[VertexId]) {
        self.note_fan_edits(changed, core);
        for &u in changed {
            if self.lazy_rekey && self.mesh.is_live_vertex(u) && self.queue.contains(u.0) {
                // Keep the old key; re-keyed at the top (`SimplifyOptions::lazy_rekey`).
                if u.index() >= self.dirty.len() {
                    self.dirty.resize(u.index() + 1, false);
                }
                self.dirty[u.index()] = true;
            } else {
                self.requeue(u);
            }
        }
        // Re-evaluation does not edit the mesh, so the walk may follow it; with nothing parked
        // (counted after those re-evaluations, which park and un-park) it would find nothing.
        if self.n_parked == 0 {
            return;
        }
        let mut beyond = std::mem::take(&mut self.beyond_buf);
        beyond.clear();
        let mesh: &Mesh = self.mesh;
        let across = |h: HalfedgeId, beyond: &mut Vec<VertexId>| {
            if mesh.face(h).is_some() {
                if let Some(x) = mesh.opposite_vertex(mesh.next(h).twin()) {
                    beyond.push(x);
                }
            }
        };
        for &u in changed {
            if !mesh.is_live_vertex(u) {
                continue;
            }
            if mesh.outgoing_halfedges(u).nth(MAX_PATCH_VALENCE).is_none() {
                for h in mesh.outgoing_halfedges(u) {
                    across(h, &mut beyond);
                }
                continue;
            }
            // A fan centre: only its faces with another changed vertex were edited; walking
            // all of them at every removal around it made the loop quadratic on CAD fans.
            for &w in changed {
                if w == u || !mesh.is_live_vertex(w) {
                    continue;
                }
                if let Some(h) = mesh.find_halfedge_either(w, u) {
                    across(h.twin(), &mut beyond);
                    across(mesh.next(h), &mut beyond);
                }
            }
        }
        // Around a fan centre `changed` has its thousands of neighbours: a set then.
        let in_changed: Option<HashSet<VertexId>> =
            (changed.len() > 64).then(|| changed.iter().copied().collect());
        for &x in &beyond {
            let changed_x = match &in_changed {
                Some(set) => set.contains(&x),
                None => changed.contains(&x),
            };
            if self.is_parked(x) && !changed_x {
                self.requeue(x);
            }
        }
        self.beyond_buf = beyond;
    }

    fn store_cache(&mut self, v: VertexId, entry: CachedPatch) {
        let i = v.index();
        if i >= self.cache.len() {
            if entry.fp == 0 {
                return;
            }
            self.cache.resize(i + 1, NO_CACHE);
        }
        self.cache[i] = entry;
    }

    /// Whether moving `x` would break a lock: a locked boundary vertex or any feature vertex.
    fn is_lock_relevant(&self, x: VertexId) -> bool {
        self.is_pinned(x)
            || (self.lock_boundary && self.mesh.is_boundary_vertex(x))
            || self
                .features
                .as_ref()
                .is_some_and(|f| self.mesh.one_ring(x).any(|u| f.contains(&pair(x, u))))
    }

    /// Live vertices that can never be removed: locked boundary vertices, feature corners.
    fn count_locked(&self) -> usize {
        let mesh: &Mesh = self.mesh;
        mesh.vertices()
            .filter(|&v| {
                self.is_pinned(v)
                    || (self.lock_boundary && mesh.is_boundary_vertex(v))
                    || self.features.as_ref().is_some_and(|f| {
                        let ring: Vec<VertexId> = mesh.one_ring(v).collect();
                        !matches!(feature_degree(f, v, &ring).0, 0 | 2)
                    })
            })
            .count()
    }

    pub(super) fn validate(&self, step: usize) -> Result<(), SimplifyError> {
        if self.check_invariants {
            self.mesh
                .validate()
                .map_err(|error| SimplifyError::Invariant { step, error })?;
        }
        Ok(())
    }

    fn set_floor_deferred(&mut self, v: VertexId, on: bool) {
        let i = v.index();
        if i >= self.floor_deferred.len() {
            if !on {
                return;
            }
            self.floor_deferred.resize(i + 1, false);
        }
        self.floor_deferred[i] = on;
    }

    /// `f` with the quality floor set to `floor` radians, then restored.
    fn with_floor<T>(&mut self, floor: f64, f: impl FnOnce(&mut Self) -> T) -> T {
        let saved = (self.angle_floor, self.tan_angle_floor);
        self.angle_floor = floor;
        self.tan_angle_floor = floor.tan();
        let out = f(self);
        (self.angle_floor, self.tan_angle_floor) = saved;
        out
    }

    /// The main loop's removal of a popped vertex (`popped`: its queue priority), with the
    /// soft quality floor: [`Worker::try_collapse`], except that a type-II vertex refused only
    /// by the floor is deferred ([`SOFT_FLOOR_PENALTY`], per tier [`SOFT_FLOOR_TIER`] below
    /// the floor) instead of parked, and a deferred
    /// vertex coming back up is removed without the floor (every plain entry left costs more
    /// than the penalty times it). Returns whether `v` was removed.
    fn try_collapse_soft(
        &mut self,
        v: VertexId,
        popped: Priority,
        step: usize,
    ) -> Result<bool, SimplifyError> {
        if self.floor_deferred.get(v.index()).copied().unwrap_or(false) {
            self.set_floor_deferred(v, false);
            let floor = self.angle_floor;
            if !self.with_floor(0.0, |w| w.try_collapse(v, step))? {
                return Ok(false);
            }
            // The patch left in the buffer, now faces of the mesh: its sharpest angle.
            let sharpest = self.sharpest_angle(&self.patch_buf);
            if sharpest < floor {
                self.counts.floor_breaks += 1;
                self.counts.floor_kept = self.counts.floor_kept.min(sharpest);
            }
            return Ok(true);
        }
        if self.try_collapse(v, step)? {
            return Ok(true);
        }
        if self.soft_floor && self.angle_floor > 0.0 && self.is_parked(v) {
            let mut patch = std::mem::take(&mut self.patch_buf);
            let below = self.with_floor(0.0, |w| w.removal_patch(v, &mut patch));
            if below {
                // Queued at the penalty times its key, and at least at the key of a removal
                // of the same patch area moving the surface by `floor_move` (a pyramid of that
                // height: volume area * move / 3).
                let area: f64 = patch
                    .iter()
                    .map(|t| {
                        let [a, b, c] = t.map(|u| self.mesh.position(u));
                        0.5 * doubled_area_vector(a, b, c).length()
                    })
                    .sum();
                let least = area * self.floor_move.powi(4) / 3.0;
                // One penalty, and one more per SOFT_FLOOR_TIER the patch falls below what the
                // floor asks of it: the floor, or the star's own sharpest angle if smaller.
                let star: Vec<[VertexId; 3]> = self
                    .mesh
                    .outgoing_halfedges(v)
                    .filter_map(|h| self.mesh.face(h))
                    .map(|f| self.mesh.face_vertices(f))
                    .collect();
                let asked = self.angle_floor.min(self.sharpest_angle(&star));
                let below_by = asked / self.sharpest_angle(&patch).max(f64::MIN_POSITIVE);
                let tiers = (below_by.ln() / SOFT_FLOOR_TIER.ln()).ceil() as i32;
                let penalty = SOFT_FLOOR_PENALTY.powi(tiers.clamp(1, SOFT_FLOOR_TIERS));
                let key = (penalty * popped.key()).max(least);
                self.unpark(v);
                self.counts.floor_deferrals += 1;
                self.set_floor_deferred(v, true);
                self.queue.push_deferred(v.0, popped, key);
            }
            self.patch_buf = patch;
        }
        Ok(false)
    }

    /// The smallest angle (radians) of the triangles `tris` of the mesh's vertices.
    fn sharpest_angle<'t>(&self, tris: impl IntoIterator<Item = &'t [VertexId; 3]>) -> f64 {
        tris.into_iter()
            .map(|t| {
                let [a, b, c] = t.map(|u| self.mesh.position(u));
                triangle_angles(a, b, c)
                    .into_iter()
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The patch [`Worker::try_collapse`] would fill `v`'s hole with, in `out`, if `v` is
    /// removable now; the mesh is not changed. Whether it is.
    pub(super) fn removal_patch(&mut self, v: VertexId, out: &mut Vec<[VertexId; 3]>) -> bool {
        let cached = self.cache.get(v.index()).copied().unwrap_or(NO_CACHE);
        let (ctx, mesh, s) = self.eval_parts();
        let eval = evaluate_cached(&ctx, mesh, v, s, &cached)
            .unwrap_or_else(|| evaluate(&ctx, mesh, v, s, true));
        out.clear();
        let ok = matches!(eval, Eval::Collapsible { .. });
        if ok {
            out.extend(s.tris.iter().map(|t| t.map(|i| s.ring[i as usize])));
        }
        ok
    }

    /// The NLD edges of `v`'s link as (tail, head) of their link halfedges: in link order
    /// ([`nld_link`]), or for an enrolled fan centre from its [`FanFacts`] in vertex order,
    /// without the walk of its thousands of link edges (on the 1M-face CAD box the whole
    /// mesh's loop spent half its time walking centres' links).
    fn nld_link_pairs(&mut self, v: VertexId) -> Vec<(VertexId, VertexId)> {
        self.refresh_fan(v);
        self.refreshed_link_pairs(v)
    }

    /// [`Worker::nld_link_pairs`] once `v`'s fan facts are refreshed.
    fn refreshed_link_pairs(&self, v: VertexId) -> Vec<(VertexId, VertexId)> {
        let mesh: &Mesh = self.mesh;
        let Some(facts) = self.nld.fans.get(&v.0) else {
            return nld_link(mesh, &self.nld, v)
                .map(|h| (mesh.tail(h), mesh.head(h)))
                .collect();
        };
        // The tracked NLD pairs opposite `v` (as `nld_link` takes them; `refresh_fan` has pruned
        // the list unless nothing is tracked), each oriented as `v`'s link orients it.
        let mut pairs: Vec<(VertexId, VertexId)> = facts
            .nld_link
            .iter()
            .filter(|&p| self.nld.contains(p))
            .filter_map(|&(x, y)| {
                let h = mesh.find_halfedge_either(VertexId(x), VertexId(y))?;
                let h = if mesh.opposite_vertex(h) == Some(v) {
                    h
                } else {
                    h.twin()
                };
                edge_is_nld(mesh, h.edge()).then(|| (mesh.tail(h), mesh.head(h)))
            })
            .collect();
        pairs.sort_unstable();
        #[cfg(debug_assertions)]
        {
            // As unordered pairs: an edge opposite `v` in two faces is walked twice.
            let mut walked: Vec<(u32, u32)> = nld_link(mesh, &self.nld, v)
                .map(|h| pair(mesh.tail(h), mesh.head(h)))
                .collect();
            walked.sort_unstable();
            walked.dedup();
            let mut found: Vec<(u32, u32)> = pairs.iter().map(|&(a, b)| pair(a, b)).collect();
            found.sort_unstable();
            debug_assert_eq!(found, walked, "fan facts of {v:?} disagree with its link");
        }
        pairs
    }

    /// Whether `v`'s link has an NLD edge (type I): [`Worker::nld_link_pairs`] for a fan
    /// centre, the first edge [`nld_link`] finds otherwise (no list).
    fn has_nld_link(&mut self, v: VertexId) -> bool {
        self.refresh_fan(v);
        if self.nld.fans.contains_key(&v.0) {
            !self.refreshed_link_pairs(v).is_empty()
        } else {
            nld_link(self.mesh, &self.nld, v).next().is_some()
        }
    }

    /// Removes `v` if it is (still) collapsible. Returns whether it was removed.
    pub(super) fn try_collapse(&mut self, v: VertexId, step: usize) -> Result<bool, SimplifyError> {
        self.refresh_fan(v);
        let cached = self.cache.get(v.index()).copied().unwrap_or(NO_CACHE);
        let mut patch = std::mem::take(&mut self.patch_buf);
        let mut ring = std::mem::take(&mut self.ring_buf);
        let (ctx, mesh, s) = self.eval_parts();
        let eval = evaluate_cached(&ctx, mesh, v, s, &cached)
            .unwrap_or_else(|| evaluate(&ctx, mesh, v, s, true));
        let Eval::Collapsible { new_err, .. } = eval else {
            self.patch_buf = patch;
            self.ring_buf = ring;
            // A type-I vertex that is not removable is left to the caller, which inserts.
            if let Eval::Refused(r) = eval {
                self.count_refusal(r);
                self.park(v);
            }
            return Ok(false);
        };
        patch.clear();
        patch.extend(s.tris.iter().map(|t| {
            [
                s.ring[t[0] as usize],
                s.ring[t[1] as usize],
                s.ring[t[2] as usize],
            ]
        }));
        ring.clear();
        ring.extend_from_slice(&s.ring);
        let forced = s
            .forced
            .map(|(a, b)| (s.ring[a as usize], s.ring[b as usize]));
        let removed = self.mesh.remove_vertex(v, &patch);
        self.patch_buf = patch;
        let new_faces = match removed {
            Ok(f) => f,
            Err(_) => {
                // The mesh's own checks refused the patch (e.g. a topology change): refuse v.
                self.ring_buf = ring;
                self.counts.refused_patch += 1;
                self.park(v);
                return Ok(false);
            }
        };
        self.validate(step)?;
        self.counts.collapses += 1;
        self.queue.remove(v.0);
        self.store_cache(v, NO_CACHE);
        self.nld.fans.remove(&v.0);
        // Every ring vertex's star changed: its entry cannot match, so [`Worker::requeue`]
        // need not compute its fingerprint to find that out.
        for &u in &ring {
            self.store_cache(u, NO_CACHE);
        }
        // The spokes are gone; the hole boundary and the patch were checked locally Delaunay.
        for (i, &u) in ring.iter().enumerate() {
            self.nld.remove(&pair(v, u));
            self.nld.remove(&pair(u, ring[(i + 1) % ring.len()]));
        }
        if self.h_abs.is_finite() {
            for f in &new_faces {
                if f.index() >= self.face_err.len() {
                    self.face_err.resize(f.index() + 1, 0.0);
                }
                self.face_err[f.index()] = new_err;
            }
        }
        if let (Some(features), Some((a, b))) = (self.features.as_mut(), forced) {
            features.remove(&pair(v, a));
            features.remove(&pair(v, b));
            features.insert(pair(a, b));
        }
        self.touch(&ring);
        self.ring_buf = ring;
        Ok(true)
    }

    /// Flips the NLD edge of `h` when its two triangles are coplanar (the construction's first
    /// deviation, [`crate::delaunay`]): the surface does not move and no vertex is added. On
    /// the flat faces of CAD meshes, splits alone cascade: a 20k-face `cad-box-with-hole`
    /// simplified to 50% spent its whole step budget inserting and removing (15 646
    /// insertions) and ended with 128 NLD edges. Returns whether it flipped.
    fn flip_if_coplanar(&mut self, h: HalfedgeId, step: usize) -> Result<bool, SimplifyError> {
        let (a, b) = (self.mesh.tail(h), self.mesh.head(h));
        let (Some(k), Some(g)) = (
            self.mesh.opposite_vertex(h),
            self.mesh.opposite_vertex(h.twin()),
        ) else {
            return Ok(false);
        };
        let quad = Quad {
            i: self.mesh.position(a),
            j: self.mesh.position(b),
            k: self.mesh.position(k),
            g: self.mesh.position(g),
        };
        let feature = self
            .features
            .as_ref()
            .is_some_and(|f| f.contains(&pair(a, b)));
        if feature || !is_coplanar(&quad, COPLANAR_TOLERANCE) || self.mesh.flip(h.edge()).is_err() {
            return Ok(false);
        }
        self.validate(step)?;
        self.counts.flips += 1;
        self.nld.remove(&pair(a, b));
        // The flip keeps the edge and both face ids; the surface is unchanged, so each new
        // face carries the larger of the two old error estimates.
        if self.h_abs.is_finite() {
            let faces = [self.mesh.face(h), self.mesh.face(h.twin())];
            let err = faces
                .iter()
                .flatten()
                .map(|f| self.face_err.get(f.index()).copied().unwrap_or(0.0))
                .fold(0.0, f64::max);
            for f in faces.into_iter().flatten() {
                if let Some(x) = self.face_err.get_mut(f.index()) {
                    *x = err;
                }
            }
        }
        for (x, y) in [(k, g), (a, k), (k, b), (b, g), (g, a)] {
            if let Some(hx) = self.mesh.find_halfedge_either(x, y) {
                if edge_is_nld(self.mesh, hx.edge()) {
                    self.nld.insert(pair(x, y));
                } else {
                    self.nld.remove(&pair(x, y));
                }
            }
        }
        self.touch_around(vec![a, b, k, g], &[(a, b), (k, g)]);
        Ok(true)
    }

    /// [`Self::touch`] after an edit (a split, a flip) whose faces, old and new, all have their
    /// vertices in `core`, and which joined or cut only the vertex pairs `joined` among the
    /// edges of those faces: on [`touched_around`] of them.
    fn touch_around(&mut self, core: Vec<VertexId>, joined: &[(VertexId, VertexId)]) {
        let n_core = core.len();
        let changed = touched_around(self.mesh, core, joined);
        self.touch_noting(&changed, &changed[..n_core]);
    }

    /// Improved vertex inserting on every NLD edge of `D(v)` (an edge between coplanar
    /// triangles is flipped instead). Returns how many edits were made.
    fn insert_around(&mut self, v: VertexId, step: usize) -> Result<usize, SimplifyError> {
        let link = self.nld_link_pairs(v);
        let mut made = 0;
        for (a, b) in link {
            if self.is_pinned(a) && self.is_pinned(b) {
                // A band edge of a piece (or next to it): left to the whole mesh.
                continue;
            }
            let Some(h) = self.mesh.find_halfedge_either(a, b) else {
                continue;
            };
            let e = h.edge();
            if !edge_is_nld(self.mesh, e) {
                continue;
            }
            if self.flip_if_coplanar(h, step)? {
                made += 1;
                continue;
            }
            let err = if self.h_abs.is_finite() {
                [Some(h), Some(h.twin())]
                    .into_iter()
                    .filter_map(|x| x.and_then(|x| self.mesh.face(x)))
                    .map(|f| self.face_err.get(f.index()).copied().unwrap_or(0.0))
                    .fold(0.0, f64::max)
            } else {
                0.0
            };
            // Algorithm 1's narrow-triangle collapse moves an apex onto the edge: allowed only
            // when neither apex is locked, and within the shape budget left.
            let [k, g] = self.mesh.opposite_vertices(e);
            let movable = [k, g]
                .into_iter()
                .flatten()
                .all(|x| !self.is_lock_relevant(x));
            let params = InsertParams {
                delta: if movable { self.delta } else { 0.0 },
                max_deviation: self.max_deviation.min((self.h_abs - err).max(0.0)),
            };
            let ins = match insert_on_edge(self.mesh, e, &params) {
                Ok(ins) => ins,
                Err(_) => {
                    self.counts.failed_insertions += 1;
                    continue;
                }
            };
            let s = ins.vertex;
            // A collapsed apex's other faces are now `s`'s, with their own estimates: the
            // insertion's faces carry the largest of those too, plus the move.
            let err = if self.h_abs.is_finite() {
                self.mesh
                    .vertex_faces(s)
                    .map(|f| self.face_err.get(f.index()).copied().unwrap_or(0.0))
                    .fold(err, f64::max)
                    + ins.deviation
            } else {
                err + ins.deviation
            };
            if ins.outcome == InsertOutcome::CollapsedBoth {
                // One apex died: forget its pairs.
                let dead: Vec<u32> = [k, g]
                    .into_iter()
                    .flatten()
                    .filter(|&x| !self.mesh.is_live_vertex(x))
                    .map(|x| x.0)
                    .collect();
                self.nld
                    .retain(|&(x, y)| !dead.contains(&x) && !dead.contains(&y));
                for &x in &dead {
                    self.unpark(VertexId(x));
                }
            }
            self.validate(step)?;
            made += 1;
            self.counts.insertions += 1;
            self.nld.remove(&pair(a, b));
            if let Some(features) = self.features.as_mut() {
                if features.remove(&pair(a, b)) {
                    features.insert(pair(a, s));
                    features.insert(pair(s, b));
                }
            }
            // Every face whose shape changed is incident to `s`: re-test their edges.
            let mut changed: Vec<VertexId> = vec![s];
            changed.extend(self.mesh.one_ring(s));
            let hs: Vec<HalfedgeId> = self.mesh.outgoing_halfedges(s).collect();
            for h in hs {
                for e in [h.edge(), self.mesh.next(h).edge()] {
                    let [x, y] = self.mesh.edge_vertices(e);
                    if edge_is_nld(self.mesh, e) {
                        self.nld.insert(pair(x, y));
                    } else {
                        self.nld.remove(&pair(x, y));
                    }
                }
                if self.h_abs.is_finite() {
                    if let Some(f) = self.mesh.face(h) {
                        if f.index() >= self.face_err.len() {
                            self.face_err.resize(f.index() + 1, 0.0);
                        }
                        self.face_err[f.index()] = err;
                    }
                }
            }
            self.touch_around(changed, &[(a, b)]);
        }
        Ok(made)
    }
}

/// `core` (first, in order) and every vertex an evaluation of which may have been changed by
/// an edit (a split, a flip) whose faces, old and new, all have their vertices in `core`, and
/// which joined or cut only the vertex pairs `joined` among the edges of those faces; each
/// once.
///
/// Beyond its star, an evaluation of `w` reads only faces with two vertices in `w`'s ring:
/// the face across a link edge, whether two ring vertices are joined, the NLD and feature
/// state of those edges. So a vertex outside `core` is affected only when it neighbours two
/// vertices `c`, `d` of one edited face. Every neighbour of an ordinary core vertex is
/// touched; of a fan centre (more than [`MAX_PATCH_VALENCE`] spokes) only those found
/// through another core vertex: when `c` and `d` are both centres and their edge was there
/// before and after, only its two apexes read an edited face (one is the face's third
/// vertex, and with two centres in `core` that vertex is ordinary), while a joined or cut
/// pair of centres changes what every common neighbour's patch may use. Touching a
/// centre's thousands of neighbours at every flip or split beside it re-evaluated each of
/// them (most refused, so from scratch) and made the loop on CAD fans quadratic again
/// (docs/simplification.md, "CAD fans: the flip cascade").
fn touched_around(
    mesh: &Mesh,
    mut changed: Vec<VertexId>,
    joined: &[(VertexId, VertexId)],
) -> Vec<VertexId> {
    let core = changed.len();
    let mut seen: HashSet<VertexId> = changed.iter().copied().collect();
    let mut centres: Vec<VertexId> = Vec::new();
    for i in 0..core {
        let u = changed[i];
        if is_fan_centre(mesh, u) {
            centres.push(u);
            continue;
        }
        for w in mesh.one_ring(u) {
            if seen.insert(w) {
                changed.push(w);
            }
        }
    }
    if centres.len() >= 2 {
        // The far apex of each edge between two centres in a face at an ordinary core
        // vertex `x` (face (x, c, d): its edge (c, d) is the next halfedge).
        for i in 0..core {
            let x = changed[i];
            if centres.contains(&x) {
                continue;
            }
            for h in mesh.outgoing_halfedges(x) {
                let cd = mesh.next(h);
                if mesh.face(h).is_some()
                    && centres.contains(&mesh.head(h))
                    && centres.contains(&mesh.head(cd))
                {
                    if let Some(w) = mesh.opposite_vertex(cd.twin()) {
                        if seen.insert(w) {
                            changed.push(w);
                        }
                    }
                }
            }
        }
        // Every common neighbour of a joined or cut pair of centres, and of any two of
        // three or more centres (whose face may have no ordinary vertex).
        for (i, &c) in centres.iter().enumerate() {
            for &d in &centres[i + 1..] {
                let cut = joined.iter().any(|&(p, q)| pair(p, q) == pair(c, d));
                if !cut && centres.len() == 2 {
                    continue;
                }
                for w in mesh.one_ring(c) {
                    if !seen.contains(&w) && mesh.find_halfedge_either(w, d).is_some() {
                        seen.insert(w);
                        changed.push(w);
                    }
                }
            }
        }
    }
    changed
}

/// The feature edges of `mesh` (angle between face normals above `deg` degrees), as vertex
/// pairs.
pub(super) fn feature_pairs(mesh: &Mesh, deg: f64) -> HashSet<(u32, u32)> {
    let c = deg.to_radians().cos();
    mesh.edges()
        .filter(|&e| {
            let h = e.halfedge(0);
            let (Some(f0), Some(f1)) = (mesh.face(h), mesh.face(h.twin())) else {
                return false;
            };
            let [a, b, c0] = mesh.face_positions(f0);
            let [d, e2, g] = mesh.face_positions(f1);
            unit_normal(a, b, c0).dot(unit_normal(d, e2, g)) < c
        })
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            pair(a, b)
        })
        .collect()
}

/// The edges of `mesh` along each segment (an edge of another mesh, here the input): the chain
/// from the vertex at one end to the vertex at the other through vertices on the segment, in
/// order. `None` when an end is not a vertex of `mesh` or the chain breaks.
pub(super) fn edges_along(mesh: &Mesh, segments: &[[DVec3; 2]]) -> Option<Vec<(u32, u32)>> {
    let at: HashMap<[u64; 3], VertexId> = mesh
        .vertices()
        .map(|v| (mesh.position(v).to_array().map(f64::to_bits), v))
        .collect();
    let find = |p: DVec3| at.get(&p.to_array().map(f64::to_bits)).copied();
    let mut edges = Vec::new();
    for &[a, b] in segments {
        let (mut cur, end) = (find(a)?, find(b)?);
        let d = b - a;
        let len2 = d.length_squared();
        // Split points are interpolated on the segment: on it up to rounding.
        let tol = 1e-9 * len2.sqrt();
        let param = |p: DVec3| (p - a).dot(d) / len2;
        while cur != end {
            let t = param(mesh.position(cur));
            let next = mesh
                .one_ring(cur)
                .filter(|&w| {
                    let p = mesh.position(w);
                    let s = param(p);
                    s > t && s <= 1.0 + 1e-12 && (a + s * d - p).length() <= tol
                })
                .min_by(|&u, &w| param(mesh.position(u)).total_cmp(&param(mesh.position(w))))?;
            edges.push(pair(cur, next));
            cur = next;
        }
    }
    Some(edges)
}

/// The scales of the whole input that a worker's thresholds derive from: the same for a
/// piece of a split run as for the whole mesh.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scales {
    /// The input's bounding-box diagonal.
    pub(super) diag: f64,
    /// The input's mean edge length.
    pub(super) mean_edge: f64,
}

impl Scales {
    /// The scales of `mesh`.
    pub(super) fn of(mesh: &Mesh) -> Self {
        let (sum, count) = mesh.edges().fold((0.0, 0usize), |(s, c), e| {
            let [a, b] = mesh.edge_vertices(e);
            (s + (mesh.position(a) - mesh.position(b)).length(), c + 1)
        });
        Scales {
            diag: mesh.bounding_box_diagonal(),
            mean_edge: if count > 0 { sum / count as f64 } else { 0.0 },
        }
    }
}

/// The report counters of a worker, summed over the pieces of a split run.
#[derive(Clone, Copy, Debug)]
pub(super) struct Counters {
    pub(super) collapses: usize,
    insertions: usize,
    flips: usize,
    refused_patch: usize,
    refused_hausdorff: usize,
    failed_insertions: usize,
    /// Evaluations deferred by the soft floor.
    floor_deferrals: usize,
    /// Removals taken below the floor.
    floor_breaks: usize,
    /// The smallest patch angle (radians) of a removal taken below the floor (infinite: none).
    floor_kept: f64,
}

impl Default for Counters {
    fn default() -> Self {
        Self {
            collapses: 0,
            insertions: 0,
            flips: 0,
            refused_patch: 0,
            refused_hausdorff: 0,
            failed_insertions: 0,
            floor_deferrals: 0,
            floor_breaks: 0,
            floor_kept: f64::INFINITY,
        }
    }
}

impl Counters {
    pub(super) fn add(&mut self, o: &Counters) {
        self.collapses += o.collapses;
        self.insertions += o.insertions;
        self.flips += o.flips;
        self.refused_patch += o.refused_patch;
        self.refused_hausdorff += o.refused_hausdorff;
        self.failed_insertions += o.failed_insertions;
        self.floor_deferrals += o.floor_deferrals;
        self.floor_breaks += o.floor_breaks;
        self.floor_kept = self.floor_kept.min(o.floor_kept);
    }
}

impl<'m> Worker<'m> {
    /// A worker on `mesh` with nothing queued yet ([`Worker::evaluate_all`] queues).
    /// `features` and `nld_init` are the mesh's feature edges and NLD edges as vertex pairs,
    /// `pinned` the vertices a piece must keep (empty for a whole mesh).
    pub(super) fn new(
        mesh: &'m mut Mesh,
        opts: &SimplifyOptions,
        scales: Scales,
        features: Option<HashSet<(u32, u32)>>,
        nld_init: Vec<(u32, u32)>,
        pinned: Vec<bool>,
    ) -> Self {
        let h_abs = opts
            .max_hausdorff_rel
            .map_or(f64::INFINITY, |h| h * scales.diag);
        // The fold limit holds with or without features. Limiting new creases to the feature
        // angle when one is set (the first version) refused 23140 patches on fandisk at 20%
        // and raised its Hausdorff distance from 0.026% to 0.228%: the removals it forbade,
        // near the curved blends along the feature lines, were the cheap ones. Features are
        // kept by the lock itself.
        let crease_cos = FOLD_ANGLE_DEG.to_radians().cos();
        Worker {
            features,
            face_err: if h_abs.is_finite() {
                vec![0.0; mesh.face_capacity()]
            } else {
                Vec::new()
            },
            h_abs,
            lock_boundary: opts.lock_boundary,
            crease_cos,
            angle_floor: opts.min_angle_deg.to_radians(),
            tan_angle_floor: opts.min_angle_deg.to_radians().tan(),
            check_invariants: opts.check_invariants,
            lazy_rekey: opts.lazy_rekey,
            delta: 2.0 * scales.mean_edge * 15f64.to_radians().sin(),
            max_deviation: COLLAPSE_DEVIATION_REL * scales.diag,
            queue: VertexQueue::with_capacity(mesh.vertex_capacity()),
            parked: vec![false; mesh.vertex_capacity()],
            n_parked: 0,
            deferred: Vec::new(),
            dirty: vec![false; mesh.vertex_capacity()],
            nld: NldSet::from_pairs(nld_init),
            cache: vec![NO_CACHE; mesh.vertex_capacity()],
            scratch: Scratch::default(),
            patch_buf: Vec::new(),
            ring_buf: Vec::new(),
            beyond_buf: Vec::new(),
            counts: Counters::default(),
            locked: 0,
            soft_floor: !h_abs.is_finite(),
            floor_deferred: Vec::new(),
            floor_move: SOFT_FLOOR_MOVE_REL * scales.diag,
            pinned,
            mesh,
        }
    }

    /// Evaluates every vertex, in parallel (the mesh is read-only here), and queues or parks
    /// each.
    pub(super) fn evaluate_all(&mut self) {
        let ctx = self.ctx();
        let mesh: &Mesh = self.mesh;
        let verts: Vec<VertexId> = mesh.vertices().collect();
        let evals: Vec<(VertexId, Eval, CachedPatch)> = verts
            .par_iter()
            .map_init(Scratch::default, |s, &v| {
                let e = evaluate(&ctx, mesh, v, s, true);
                let c = match e {
                    Eval::Collapsible {
                        priority, bound, ..
                    } => cache_entry(mesh.position(v), s, priority, bound),
                    _ => NO_CACHE,
                };
                (v, e, c)
            })
            .collect();
        let mut locked = 0;
        for (v, e, c) in evals {
            self.store_cache(v, c);
            match e {
                Eval::TypeI { priority } | Eval::Collapsible { priority, .. } => {
                    self.queue.push(v.0, priority)
                }
                Eval::Refused(r) => {
                    if r == Refusal::Locked {
                        locked += 1;
                    }
                    self.count_refusal(r);
                    self.park(v);
                }
            }
        }
        self.locked = locked;
    }

    /// The feature edges (vertex pairs) as the edits left them.
    pub(super) fn take_features(&mut self) -> Option<HashSet<(u32, u32)>> {
        self.features.take()
    }
}

/// Where the removal loop stops.
#[derive(Clone, Copy, Debug)]
pub(super) struct LoopLimits {
    /// The vertex count to reach.
    pub(super) target: usize,
    /// Queue pops allowed (counted from the run's first pop).
    pub(super) max_steps: usize,
    /// Insertions allowed (counted over the whole run).
    pub(super) max_insertions: usize,
    /// The vertices the loop's mesh started with (for the report's words).
    pub(super) initial: usize,
    /// A piece of a split run: stop as soon as the count is at the target, Delaunay or not,
    /// and stop when blocked or when the next removal would break the soft quality floor,
    /// instead of lowering or breaking the floor (the whole mesh's loop afterwards does all).
    pub(super) piece: bool,
}

impl LoopLimits {
    /// The limits of a loop to `target` on a mesh of `n` vertices and `n_nld` NLD edges: at
    /// most `4 n + 16 n_nld + 64` insertions and 40 queue pops per operation possible.
    pub(super) fn new(target: usize, n: usize, n_nld: usize, piece: bool) -> Self {
        let max_insertions = 4 * n + 16 * n_nld + 64;
        LoopLimits {
            target,
            max_steps: 40 * (n + 2 * max_insertions) + 1024,
            max_insertions,
            initial: n,
            piece,
        }
    }
}

/// Records a trace row and reports it as progress.
fn push_trace_row(
    trace: &mut Vec<TraceRow>,
    row: TraceRow,
    target: usize,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<(), SimplifyError> {
    trace.push(row);
    report_progress(
        progress,
        Progress {
            phase: Phase::Removing,
            step: row.step,
            vertices: row.vertices,
            target,
            nld_edges: row.nld_edges,
        },
    )
}

/// Reports `p`, and turns the callback's request to stop into [`SimplifyError::Cancelled`].
fn report_progress(
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    p: Progress,
) -> Result<(), SimplifyError> {
    match progress(p) {
        ControlFlow::Continue(()) => Ok(()),
        ControlFlow::Break(()) => Err(SimplifyError::Cancelled),
    }
}

#[cfg(test)]
thread_local! {
    /// Every how many steps [`removal_loop`] asserts that no vertex was left with a stale
    /// evaluation ([`stale_evaluations`]); 0 = never (tests only).
    static CHECK_STALE_EVERY: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The vertices whose state in the loop disagrees with a fresh evaluation: parked although a
/// pop would now remove them, or queued (not deferred, not dirty) with another cost than a
/// re-keying would give. An edit that changes what some vertex's evaluation reads but does not
/// hand that vertex to [`Worker::touch`] leaves one (tests only).
#[cfg(test)]
fn stale_evaluations(w: &mut Worker<'_>) -> Vec<String> {
    let vertices: Vec<VertexId> = w.mesh.vertices().collect();
    let mut stale = Vec::new();
    for v in vertices {
        let deferred_or_dirty = w.floor_deferred.get(v.index()).copied().unwrap_or(false)
            || w.dirty.get(v.index()).copied().unwrap_or(false);
        let parked = w.is_parked(v);
        let queued = w.queue.priority_of(v.0);
        let queued_bound = w.queued_bound(v);
        let (ctx, mesh, s) = w.eval_parts();
        if parked {
            if let e @ Eval::Collapsible { .. } = evaluate(&ctx, mesh, v, s, true) {
                stale.push(format!("{v:?} parked but {e:?}"));
            }
        } else if let (Some(q), false) = (queued, deferred_or_dirty) {
            if let Eval::Collapsible {
                mut priority,
                bound,
                ..
            } = evaluate(&ctx, mesh, v, s, false)
            {
                if bound && !queued_bound {
                    // Refined at a pop and queued again ([`Worker::refine`]).
                    priority.height = local_move(mesh.position(v), &s.pos, &s.tris);
                }
                let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
                if !same(q.volume, priority.volume) || !same(q.height, priority.height) {
                    stale.push(format!("{v:?} queued at {q:?}, now {priority:?}"));
                }
            }
        }
    }
    stale
}

/// The hybrid loop of Algorithm 2 on a worker whose vertices are evaluated
/// ([`Worker::evaluate_all`]): returns why it stopped short, if it did. `step` counts the queue
/// pops, `trace` gets a row every `trace_every` of them.
///
/// # Errors
/// The invariant errors of `check_invariants`.
pub(super) fn removal_loop(
    w: &mut Worker<'_>,
    limits: &LoopLimits,
    step: &mut usize,
    trace: &mut Vec<TraceRow>,
    trace_every: usize,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Option<String>, SimplifyError> {
    let LoopLimits {
        target,
        max_steps,
        max_insertions,
        initial,
        ..
    } = *limits;
    let mut recounts = 0;
    let mut end_game_tried: HashSet<(u32, u32)> = HashSet::default();
    let mut floor_lowerings = 0usize;
    let trace_row = |trace: &mut Vec<TraceRow>,
                     step: usize,
                     w: &Worker<'_>,
                     progress: &mut dyn FnMut(Progress) -> ControlFlow<()>| {
        if trace_every > 0 && step % trace_every == 0 {
            let row = TraceRow {
                step,
                vertices: w.mesh.n_vertices(),
                nld_edges: w.nld.len(),
            };
            push_trace_row(trace, row, target, progress)?;
        }
        Ok::<(), SimplifyError>(())
    };
    #[cfg(test)]
    let mut checked_at = usize::MAX;
    let stopped_short = loop {
        #[cfg(test)]
        {
            let every = CHECK_STALE_EVERY.with(|c| c.get());
            if every > 0 && *step % every == 0 && checked_at != *step {
                checked_at = *step;
                let stale = stale_evaluations(w);
                assert!(stale.is_empty(), "step {step}: {stale:#?}");
            }
        }
        let n = w.mesh.n_vertices();
        if limits.piece && n <= target {
            // A piece stops at its share, Delaunay or not: the whole mesh finishes the job.
            break None;
        }
        if n <= target && !w.nld.is_empty() {
            // Edits can fix tracked NLD edges as a side effect without untracking them. At the
            // target only NLD edges keep the loop going, so drop the stale ones: the loop then
            // stops as soon as the mesh is Delaunay, and the trace reports real counts.
            w.drop_stale_nld();
        }
        if n <= target && w.nld.is_empty() {
            if w.check_invariants || recounts == 0 {
                // Safety net: the tracked set must agree with a recount.
                let counted = nld_pairs(w.mesh);
                if !counted.is_empty() && recounts < 3 {
                    if w.check_invariants {
                        return Err(SimplifyError::NldMismatch {
                            tracked: 0,
                            counted: counted.len(),
                        });
                    }
                    recounts += 1;
                    let vs: Vec<VertexId> = counted
                        .iter()
                        .flat_map(|&(a, b)| [VertexId(a), VertexId(b)])
                        .collect();
                    w.nld.extend(counted);
                    let mut around = Vec::new();
                    for v in vs {
                        around.push(v);
                        around.extend(w.mesh.one_ring(v));
                    }
                    w.touch(&around);
                    continue;
                }
                if !counted.is_empty() {
                    break Some(format!("{} NLD edges left after 3 recounts", counted.len()));
                }
            }
            break if n < target {
                // `n` counts the insertions that made the mesh Delaunay: the input is the
                // user's count.
                Some(if n == initial {
                    format!("the input has {n} vertices, fewer than the target {target}")
                } else {
                    format!(
                        "the input has {initial} vertices, fewer than the target {target} ({n} \
                         after the insertions that made it Delaunay)"
                    )
                })
            } else {
                None
            };
        }
        if *step >= max_steps {
            break Some(format!("step budget of {max_steps} queue pops exhausted"));
        }
        if w.counts.insertions >= max_insertions {
            break Some(format!(
                "insertion budget of {max_insertions} exhausted with {} NLD edges left",
                w.nld.len()
            ));
        }
        if n <= target && !w.nld.is_empty() {
            // At the target only NLD edges keep the loop going. Popping would walk the whole
            // queue (deferring every type-II vertex) to reach the next type-I one: go to an
            // apex of a tracked NLD edge directly, the smallest pair first (deterministic).
            // A pair whose apexes make no edit is skipped until some edit succeeds.
            let next = w
                .nld
                .set
                .iter()
                .filter(|p| !end_game_tried.contains(*p))
                .min()
                .copied();
            if let Some((a, b)) = next {
                *step += 1;
                let before = w.mesh.n_vertices();
                let mut made = 0;
                if let Some(h) = w.mesh.find_halfedge_either(VertexId(a), VertexId(b)) {
                    for apex in [w.mesh.opposite_vertex(h), w.mesh.opposite_vertex(h.twin())]
                        .into_iter()
                        .flatten()
                    {
                        if w.nld.contains(&(a, b)) {
                            made += w.insert_around(apex, *step)?;
                        }
                    }
                }
                if made == 0 {
                    end_game_tried.insert((a, b));
                } else {
                    end_game_tried.clear();
                }
                if before <= target && w.mesh.n_vertices() > target {
                    for u in std::mem::take(&mut w.deferred) {
                        w.requeue(u);
                    }
                }
                trace_row(trace, *step, w, progress)?;
                continue;
            }
        }
        let Some((vi, popped)) = w.queue.pop() else {
            if limits.piece {
                // Blocked short of its share: the whole mesh's loop decides what to do.
                break Some(format!("piece blocked at {} vertices", w.mesh.n_vertices()));
            }
            if !w.nld.is_empty() && recounts < 3 {
                // The tracked set may hold edges fixed as a side effect: trust a recount.
                recounts += 1;
                w.nld = NldSet::from_pairs(nld_pairs(w.mesh));
                continue;
            }
            if !w.nld.is_empty() {
                break Some(format!(
                    "{} NLD edges left that no insertion could remove ({} insertions failed)",
                    w.nld.len(),
                    w.counts.failed_insertions
                ));
            }
            if w.mesh.n_vertices() > target && w.angle_floor > 0.0 && !w.h_abs.is_finite() {
                // Every vertex is blocked above the target and the quality floor may be what
                // blocks them: the target is the requirement and the floor a preference, so
                // lower the floor (halved, then off after FLOOR_HALVINGS) and evaluate the
                // parked vertices again. Bounded: at most FLOOR_HALVINGS + 1 times per run.
                // Not under a shape bound: there the user chose to stop short rather than
                // lose shape, and the floor keeps its meaning.
                floor_lowerings += 1;
                w.angle_floor = if floor_lowerings > FLOOR_HALVINGS {
                    0.0
                } else {
                    0.5 * w.angle_floor
                };
                w.tan_angle_floor = w.angle_floor.tan();
                let parked: Vec<VertexId> = w.mesh.vertices().filter(|&u| w.is_parked(u)).collect();
                for u in parked {
                    w.requeue(u);
                }
                continue;
            }
            w.locked = w.count_locked();
            break Some(format!(
                "every remaining vertex is blocked: {} locked (boundary or feature corner), \
                 {} refusals for want of a Delaunay patch, {} by the shape bound",
                w.locked, w.counts.refused_patch, w.counts.refused_hausdorff
            ));
        };
        let v = VertexId(vi);
        if !w.mesh.is_live_vertex(v) {
            continue;
        }
        if w.dirty.get(v.index()).copied().unwrap_or(false) {
            // A stale key at the top: re-key and look again (not a step; each edit dirties a
            // bounded number of vertices, so this terminates).
            w.requeue(v);
            continue;
        }
        if w.queued_bound(v) {
            // A lower bound at the top: its key, and look again (not a step; once per push).
            w.refine(v, popped);
            continue;
        }
        if limits.piece && w.floor_deferred.get(v.index()).copied().unwrap_or(false) {
            // A removal below the soft quality floor is next: every other one left in the
            // piece costs more than its penalty. The whole mesh's loop decides whether it is
            // taken (elsewhere a plain removal may be cheaper).
            break Some(format!("piece at the quality floor at {n} vertices"));
        }
        *step += 1;
        // Removal first, while above the target: the 3D check makes it safe for type I too.
        // (A refused removal changes nothing, so the type is tested after it, only when needed.)
        let collapsed = w.mesh.n_vertices() > target && w.try_collapse_soft(v, popped, *step)?;
        if collapsed {
        } else if w.has_nld_link(v) {
            let before = w.mesh.n_vertices();
            let made = w.insert_around(v, *step)?;
            if made == 0 {
                w.park(v);
            }
            if before <= target && w.mesh.n_vertices() > target {
                for u in std::mem::take(&mut w.deferred) {
                    w.requeue(u);
                }
            }
        } else if w.mesh.n_vertices() > target {
            // Refused: parked until its neighbourhood changes.
        } else {
            // At the target with NLD edges elsewhere: wait for an insertion to make room.
            w.deferred.push(v);
        }
        trace_row(trace, *step, w, progress)?;
    };
    Ok(stopped_short)
}

/// Runs Algorithm 2 on `mesh`; see the module docs of [`super`].
/// What the final measurement reports: [`crate::metrics::Comparison`]'s `delta_r` and
/// `hausdorff_rel`, the same numbers.
struct Shape {
    delta_r: Option<f64>,
    hausdorff_rel: f64,
}

pub(super) fn run(
    mesh: &mut Mesh,
    opts: &SimplifyOptions,
    removal_bound: Option<f64>,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    let t0 = Instant::now();
    let input = mesh.to_indexed();
    run_on(mesh, &input, t0, opts, removal_bound, progress)
}

/// [`run`] with the input's arrays (`mesh.to_indexed()`) from the caller, which keeps them for
/// a run again (the quality retry); `t0` is when the caller started taking them (`time_ms`
/// counts from there).
pub(super) fn run_on(
    mesh: &mut Mesh,
    input: &crate::IndexedMesh,
    t0: Instant,
    opts: &SimplifyOptions,
    removal_bound: Option<f64>,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    // The removals' estimate may run under a tighter bound than the one the exact measurement
    // at the end is held to (a run again, see `super::simplify_with_progress`).
    let removal_opts = SimplifyOptions {
        max_hausdorff_rel: removal_bound.or(opts.max_hausdorff_rel),
        ..opts.clone()
    };
    let vertices_in = mesh.n_vertices();
    let target = opts.target.count(vertices_in);
    let scales = Scales::of(mesh);
    let diag = scales.diag;
    let min_angle_before_deg = min_angle_deg(mesh);
    let mut nld_init = nld_pairs(mesh);
    let nld_before = nld_init.len();
    let mut features = opts.feature_angle_deg.map(|deg| {
        let mut found = feature_pairs(mesh, deg);
        found.extend(opts.feature_edges.iter().copied());
        found
    });
    let h_abs = opts.max_hausdorff_rel.map_or(f64::INFINITY, |h| h * diag);
    let mut trace = vec![TraceRow {
        step: 0,
        vertices: vertices_in,
        nld_edges: nld_before,
    }];
    let mut step = 0usize;
    // Large meshes: the removals first run on independent pieces in parallel (super::split),
    // then the loop finishes on the stitched mesh. The input's hierarchy and metrics are
    // computed beside them (the whole mesh's loop is serial, and every run needs both, for the
    // final measurement at least).
    let mut piece_counters = Counters::default();
    let (mut pieces, mut pieces_ms) = (0, 0.0);
    let (mut w, stopped_short, input_dist, input_metrics) = std::thread::scope(|scope| {
        let built = scope.spawn(|| (SurfaceDistance::new(input), crate::metrics::compute(input)));
        let t_pieces = Instant::now();
        if let Some(done) = super::split::remove_in_pieces(
            mesh,
            &removal_opts,
            scales,
            target,
            features.as_ref(),
            nld_before,
            progress,
        )? {
            *mesh = done.mesh;
            features = done.features;
            nld_init = nld_pairs(mesh);
            step = done.steps;
            piece_counters = done.counters;
            pieces = done.pieces;
            pieces_ms = t_pieces.elapsed().as_secs_f64() * 1e3;
            let row = TraceRow {
                step,
                vertices: mesh.n_vertices(),
                nld_edges: nld_init.len(),
            };
            push_trace_row(&mut trace, row, target, progress)?;
        }
        let mut w = Worker::new(mesh, &removal_opts, scales, features, nld_init, Vec::new());
        w.counts.add(&piece_counters);
        w.evaluate_all();
        let mut limits = LoopLimits::new(target, vertices_in, nld_before, false);
        if super::budgets_for_a_retry(opts) {
            // A run whose insertions outgrow the input is run again from the constructed
            // input: an insertion storm under the bound need not spend the full budget first.
            limits = LoopLimits {
                max_insertions: vertices_in + 4 * nld_before + 64,
                ..limits
            };
        }
        let stopped_short = removal_loop(
            &mut w,
            &limits,
            &mut step,
            &mut trace,
            opts.trace_every,
            progress,
        )?;
        let (dist, metrics) = built
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        Ok::<_, SimplifyError>((w, stopped_short, dist, metrics))
    })?;
    if opts.exchange_vertices && stopped_short.is_none() {
        w.refine_queued();
    }
    let loop_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut phase = |phase: Phase, w: &Worker<'_>| {
        let p = Progress {
            phase,
            step,
            vertices: w.mesh.n_vertices(),
            target,
            nld_edges: w.nld.len(),
        };
        report_progress(progress, p)
    };
    let mut relax = super::relax::RelaxOutcome::default();
    if opts.relax_angles {
        phase(Phase::Relaxing, &w)?;
        let params = super::relax::RelaxParams {
            features: w.features.as_ref(),
            h_abs,
            input_dist: Some(&input_dist),
        };
        relax = super::relax::relax(w.mesh, input, &params);
    } else {
        let m = min_angle_deg(w.mesh);
        relax.min_angle_before_deg = m;
        relax.min_angle_after_deg = m;
    }
    // Closer than this to the input, both ways, the output is neither fitted nor exchanged.
    let on_input = super::fit::ON_INPUT_REL * diag;
    let mut fit = super::fit::FitOutcome::default();
    if opts.fit_vertices {
        phase(Phase::Fitting, &w)?;
        let params = super::fit::FitParams {
            features: w.features.as_ref(),
            h_abs,
            on_input,
        };
        fit = super::fit::fit(w.mesh, input, &input_dist, &params);
    }
    let mut exchange = super::exchange::ExchangeOutcome::default();
    // The fit found the output on the input (and moved nothing since): no spot to exchange.
    if opts.exchange_vertices && stopped_short.is_none() && !fit.on_input {
        phase(Phase::Exchanging, &w)?;
        exchange = super::exchange::exchange(
            &mut w,
            input,
            &input_dist,
            opts.max_hausdorff_rel.is_some(),
            on_input,
            step,
            opts.fit_vertices,
        )?;
    }
    let mut lift = super::exchange::LiftOutcome::default();
    if opts.exchange_vertices && stopped_short.is_none() && opts.min_angle_deg > 0.0 {
        lift = super::exchange::lift_angles(
            &mut w,
            input,
            &input_dist,
            opts.min_angle_deg.to_radians(),
            !opts.fit_vertices && !opts.relax_angles,
            on_input,
            step,
        )?;
    }
    // The input's metrics and hierarchy serve every comparison below (up to four, one per
    // undo); both were computed during the removals.
    // The report needs `delta_r` and the Hausdorff distance, not the mean distance: the
    // Hausdorff distance alone is the same number for far fewer full queries.
    let compare = |mesh: &Mesh| {
        let output = mesh.to_indexed();
        let (m, dm) = rayon::join(
            || crate::metrics::compute(&output),
            || SurfaceDistance::new(&output),
        );
        let diag = input_metrics.bbox_diagonal;
        let (_, sampled) = crate::metrics::hausdorff_with_parts(
            &output,
            &dm,
            input,
            &input_dist,
            diag,
            &crate::metrics::CompareOptions::default(),
        );
        // Under a shape bound the bound is a promise, and the sampled distance is a lower bound
        // that fell up to 41% short: near the bound the certified one decides (its upper bound;
        // where a work cap stopped it, the farthest point it found). docs/simplification.md,
        // "The shape bound, certified".
        let hausdorff_rel = match opts.max_hausdorff_rel {
            Some(bound) if sampled > super::CERTIFY_ABOVE_SHARE * bound => {
                let h =
                    crate::metrics::certified_with_parts(&output, &dm, input, &input_dist, diag);
                sampled.max(if h.converged {
                    h.upper_rel
                } else {
                    h.lower_rel
                })
            }
            _ => sampled,
        };
        Shape {
            delta_r: crate::metrics::delta_r(&m, &input_metrics),
            hausdorff_rel,
        }
    };
    let above_bound = |c: &Shape| opts.max_hausdorff_rel.is_some_and(|h| c.hausdorff_rel > h);
    // The lift's measurement of the output, while nothing has moved since.
    let mut measured = None;
    if let Some((start, collapses)) = lift.start.take() {
        // The lift trades no distance for angles, and little of `r`: undone when the exact
        // measurement finds the output farther from the input than before it, or its
        // `delta_r` above both the one before and [`LIFT_DELTA_R`]; and above the shape bound,
        // since the undos below restore the fit's and the relaxation's positions, under which
        // the lift's new faces were never checked.
        let before = compare(&start);
        let cmp = compare(w.mesh);
        if cmp.hausdorff_rel > before.hausdorff_rel
            || above_bound(&cmp)
            || cmp
                .delta_r
                .zip(before.delta_r)
                .is_some_and(|(a, b)| a > b.max(super::exchange::LIFT_DELTA_R))
        {
            *w.mesh = start;
            w.counts.collapses = collapses;
            lift.exchanges = 0;
            measured = Some(before);
        } else {
            measured = Some(cmp);
        }
    }
    let mut polish = super::polish::PolishOutcome::default();
    if opts.polish_peaks && opts.fit_vertices && !fit.on_input {
        phase(Phase::Polishing, &w)?;
        let sampled = |mesh: &Mesh| {
            let output = mesh.to_indexed();
            let dm = SurfaceDistance::new(&output);
            let opts = crate::metrics::CompareOptions::default();
            crate::metrics::hausdorff_with_parts(&output, &dm, input, &input_dist, diag, &opts).1
        };
        polish = super::polish::polish(w.mesh, input, &input_dist, w.features.as_ref(), &sampled);
    }
    let time_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let nld_after = nld_pairs(w.mesh).len();
    // A run stopped above the target (a budget) still tracks the edges its edits fixed.
    w.drop_stale_nld();
    if opts.check_invariants && nld_after != w.nld.len() {
        return Err(SimplifyError::NldMismatch {
            tracked: w.nld.len(),
            counted: nld_after,
        });
    }
    let vertices_out = w.mesh.n_vertices();
    let last = TraceRow {
        step,
        vertices: vertices_out,
        nld_edges: nld_after,
    };
    if trace.last() != Some(&last) {
        trace.push(last);
    }
    report_progress(
        progress,
        Progress {
            phase: Phase::Measuring,
            step,
            vertices: vertices_out,
            target,
            nld_edges: nld_after,
        },
    )?;
    let mut cmp = match measured {
        Some(m) if polish.moved == 0 => m,
        _ => compare(w.mesh),
    };
    if polish.moved > 0 && above_bound(&cmp) {
        // Above the bound with the polish: undone first (its moves came last).
        polish.undo(w.mesh);
        polish.reverted = true;
        cmp = compare(w.mesh);
    }
    if let (Some(start), Some(h)) = (exchange.start.take(), opts.max_hausdorff_rel) {
        if cmp.hausdorff_rel > h {
            // Above the bound with the exchanges: undo them first (super::exchange).
            *w.mesh = start;
            exchange.exchanges = 0;
            cmp = compare(w.mesh);
        }
    }
    if fit.moved > 0 && above_bound(&cmp) {
        // The fit broke the bound: undo it (super::fit, "The shape bound and the fall-back").
        fit.undo(w.mesh);
        fit.reverted = true;
        cmp = compare(w.mesh);
    }
    if relax.moved > 0 && above_bound(&cmp) {
        // Still above the bound: undo the relaxation too (super::relax, "What a move must keep").
        relax.undo(w.mesh);
        relax.reverted = true;
        cmp = compare(w.mesh);
    }
    let (delta_r, hausdorff_rel) = (cmp.delta_r, cmp.hausdorff_rel);
    let min_angle_after_deg = min_angle_deg(w.mesh);
    w.locked = w.count_locked();
    let reached = stopped_short.is_none() && vertices_out == target && nld_after == 0;
    Ok(SimplifyReport {
        vertices_in,
        vertices_out,
        target,
        reached,
        stopped_short,
        collapses: w.counts.collapses,
        insertions: w.counts.insertions,
        flips: w.counts.flips,
        min_angle_floor_deg: w.angle_floor.min(w.counts.floor_kept).to_degrees(),
        floor_deferrals: w.counts.floor_deferrals,
        floor_breaks: w.counts.floor_breaks,
        steps: step,
        refused_patch: w.counts.refused_patch,
        refused_hausdorff: w.counts.refused_hausdorff,
        locked: w.locked,
        nld_before,
        nld_after,
        min_angle_before_deg,
        min_angle_after_deg,
        delta_r,
        hausdorff_rel,
        time_ms,
        loop_ms,
        pieces,
        pieces_ms,
        measure_ms: t1.elapsed().as_secs_f64() * 1e3,
        exchanges: exchange.exchanges,
        exchange_ms: exchange.ms,
        polish_moved: polish.moved,
        polish_ms: polish.ms,
        polish_reverted: polish.reverted,
        angle_lifts: lift.exchanges,
        lift_ms: lift.ms,
        bound_retries: 0,
        quality_retry_floor_deg: None,
        quality_retry_kept: false,
        above_bound: false,
        constructed_first: false,
        fit_moved: fit.moved,
        fit_ms: fit.ms,
        fit_reverted: fit.reverted,
        fit_on_input: fit.on_input,
        relax_moved: relax.moved,
        relax_ms: relax.ms,
        relax_min_angle_before_deg: relax.min_angle_before_deg,
        relax_min_angle_after_deg: relax.min_angle_after_deg,
        relax_reverted: relax.reverted,
        trace,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{generate, GenerateOptions, Kind};

    /// The outcome of a pop-time evaluation, without the priority of a refused type-I vertex
    /// (the one part [`evaluate_cached`] does not reproduce).
    fn outcome(e: &Eval, s: &Scratch) -> String {
        match e {
            Eval::TypeI { .. } => "type I".to_string(),
            Eval::Refused(r) => format!("{r:?}"),
            Eval::Collapsible {
                priority, new_err, ..
            } => {
                format!("{priority:?} {new_err} {:?}", s.tris)
            }
        }
    }

    /// Every fan centre of `mesh`, enrolled in a worker whose tracked NLD set and features are
    /// the given pairs, gets from [`fan_eval`] the answer of the walk of its star, for each
    /// setting of the boundary lock and of the pins. Returns the number of comparisons, and how
    /// many answers were type I.
    fn fan_eval_matches_walk(
        mesh: &mut Mesh,
        nld: Vec<(u32, u32)>,
        features: Option<HashSet<(u32, u32)>>,
    ) -> (usize, usize) {
        let (mut fans, mut type_one) = (0, 0);
        for lock_boundary in [true, false] {
            for pinned in [Vec::new(), vec![true; mesh.vertex_capacity()]] {
                let opts = SimplifyOptions {
                    lock_boundary,
                    ..Default::default()
                };
                let scales = Scales::of(mesh);
                let mut w = Worker::new(mesh, &opts, scales, features.clone(), nld.clone(), pinned);
                let verts: Vec<VertexId> = w.mesh.vertices().collect();
                for &v in &verts {
                    w.refresh_fan(v);
                }
                let ctx = w.ctx();
                let mut s = Scratch::default();
                for &v in &verts {
                    let Some(short) = fan_eval(&ctx, &*w.mesh, v) else {
                        assert!(w.mesh.valence(v) <= MAX_PATCH_VALENCE, "vertex {v:?}");
                        continue;
                    };
                    fans += 1;
                    type_one += usize::from(matches!(short, Eval::TypeI { .. }));
                    for full in [false, true] {
                        let walked = evaluate_walk(&ctx, &*w.mesh, v, &mut s, full);
                        assert_eq!(format!("{short:?}"), format!("{walked:?}"), "vertex {v:?}");
                    }
                }
            }
        }
        (fans, type_one)
    }

    #[test]
    fn a_fan_centre_is_refused_as_its_star_would_refuse_it() {
        // cad-cylinder caps are fans: one centre vertex with a spoke to every rim vertex.
        for kind in [Kind::CadCylinder, Kind::CadBoxWithHole] {
            let mut mesh = Mesh::from_indexed(&generate(
                kind,
                &GenerateOptions {
                    faces: 4000,
                    ..Default::default()
                },
            ))
            .expect("generated mesh builds");
            // Nothing tracked (the answer needs no facts), then the mesh's own NLD edges and
            // features (the cylinder has none of the first).
            let (fans, _) = fan_eval_matches_walk(&mut mesh, Vec::new(), None);
            assert!(
                fans >= 8,
                "{kind:?}: two or more centres, four settings: {fans}"
            );
            let features = Some(feature_pairs(&mesh, 30.0));
            let nld = nld_pairs(&mesh);
            let (fans, _) = fan_eval_matches_walk(&mut mesh, nld, features);
            assert!(fans >= 8, "{kind:?}: {fans}");
            // Arbitrary tracked and feature sets (the facts must reproduce the walk's counts
            // for any sets, stale pairs included): every third edge tracked, every fifth a
            // feature, and pairs that are no edges.
            let edges: Vec<(u32, u32)> = mesh
                .edges()
                .map(|e| {
                    let [a, b] = mesh.edge_vertices(e);
                    pair(a, b)
                })
                .collect();
            let mut nld: Vec<(u32, u32)> = edges.iter().copied().step_by(3).collect();
            nld.extend([(0, 7), (1, 9), (2, 11)]);
            let features: HashSet<(u32, u32)> = edges.iter().copied().step_by(5).collect();
            let (fans, type_one) = fan_eval_matches_walk(&mut mesh, nld, Some(features));
            assert!(fans >= 8 && type_one >= 4, "{kind:?}: {fans} {type_one}");
        }
        // A fan centre on the boundary (a half disk of 60 slivers around vertex 0): the boundary
        // answers, locked and not ([`border::evaluate`] when not).
        let k = 60;
        let mut positions = vec![[0.0, 0.0, 0.0]];
        positions.extend((0..=k).map(|i| {
            let t = std::f64::consts::PI * i as f64 / k as f64;
            [t.cos(), t.sin(), 0.01 * (i % 3) as f64]
        }));
        let triangles: Vec<[u32; 3]> = (1..=k as u32).map(|i| [0, i, i + 1]).collect();
        let mut mesh = Mesh::from_indexed(&crate::soup::IndexedMesh {
            positions,
            triangles,
        })
        .expect("half disk builds");
        let all: Vec<(u32, u32)> = mesh
            .edges()
            .map(|e| {
                let [a, b] = mesh.edge_vertices(e);
                pair(a, b)
            })
            .collect();
        let spokes: Vec<(u32, u32)> = all.iter().copied().filter(|p| p.0 == 0).collect();
        let rim: Vec<(u32, u32)> = all.iter().copied().filter(|p| p.0 != 0).collect();
        let cases = [
            (
                all.iter().copied().step_by(2).collect(),
                all.iter().copied().step_by(7).collect(),
            ),
            (Vec::new(), Vec::new()),
            (
                spokes.iter().copied().step_by(3).collect(),
                vec![(0, 5), (0, 9)],
            ),
            (
                spokes.iter().copied().step_by(5).collect(),
                rim[..3].to_vec(),
            ),
            (rim.iter().copied().step_by(9).collect(), vec![(0, 5)]),
            (spokes[..2].to_vec(), vec![(0, 5)]),
        ];
        let mut type_one = 0;
        for (nld, features) in cases {
            let features: HashSet<(u32, u32)> = features.into_iter().collect();
            let (fans, t) = fan_eval_matches_walk(&mut mesh, nld, Some(features));
            assert_eq!(fans, 4, "the centre, four settings");
            type_one += t;
        }
        assert!(type_one >= 8, "{type_one}");
    }

    /// What [`loop_to_a_tenth`] saw.
    struct LoopRun {
        nld_before: usize,
        stopped: Option<String>,
        vertices: usize,
        target: usize,
        /// Flips and insertions.
        edits: usize,
        /// [`fan_eval`]'s answers from the facts during the loop.
        fan_shortcuts: usize,
        /// The mesh at the end.
        out: crate::IndexedMesh,
    }

    /// The removal loop, with the invariant checks and every `check_stale_every` steps
    /// [`stale_evaluations`] (0: never), on a generated `kind` of about `faces` faces to a
    /// tenth of its vertices.
    fn loop_to_a_tenth(
        kind: Kind,
        faces: usize,
        feature_angle_deg: Option<f64>,
        check_stale_every: usize,
    ) -> LoopRun {
        let mut mesh = Mesh::from_indexed(&generate(
            kind,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        ))
        .expect("generated mesh builds");
        let nld = nld_pairs(&mesh);
        let opts = SimplifyOptions {
            feature_angle_deg,
            check_invariants: true,
            ..Default::default()
        };
        let features = feature_angle_deg.map(|d| feature_pairs(&mesh, d));
        let n = mesh.n_vertices();
        let target = n / 10;
        let scales = Scales::of(&mesh);
        let nld_before = nld.len();
        let mut w = Worker::new(&mut mesh, &opts, scales, features, nld, Vec::new());
        w.evaluate_all();
        let before = fan_shortcuts();
        let limits = LoopLimits::new(target, n, nld_before, false);
        let (mut step, mut trace) = (0, Vec::new());
        CHECK_STALE_EVERY.with(|c| c.set(check_stale_every));
        let stopped = removal_loop(&mut w, &limits, &mut step, &mut trace, 0, &mut |_| {
            ControlFlow::Continue(())
        });
        CHECK_STALE_EVERY.with(|c| c.set(0));
        LoopRun {
            nld_before,
            stopped: stopped.expect("invariants hold"),
            vertices: w.mesh.n_vertices(),
            target,
            edits: w.counts.flips + w.counts.insertions,
            fan_shortcuts: fan_shortcuts() - before,
            out: w.mesh.to_indexed(),
        }
    }

    /// How many evaluations [`fan_eval`] answered from the facts of an enrolled centre, on
    /// this thread (the removal loop's).
    fn fan_shortcuts() -> usize {
        FAN_SHORTCUTS.with(|c| c.get())
    }

    #[test]
    fn the_loop_on_a_cad_box_with_nld_edges_and_features_takes_the_fan_shortcut() {
        // In a debug build every shortcut answer is compared with the walk's
        // ([`evaluate`]): this run fails if an edit leaves a centre's facts short.
        if !cfg!(debug_assertions) {
            eprintln!("SKIP: the cross-check runs in debug builds only");
            return;
        }
        for feature_angle_deg in [None, Some(30.0)] {
            let run = loop_to_a_tenth(Kind::CadBoxWithHole, 4000, feature_angle_deg, 0);
            assert!(run.nld_before > 0, "the raw CAD box has NLD edges");
            assert_eq!(run.stopped, None, "{feature_angle_deg:?}");
            assert_eq!(run.vertices, run.target);
            let used = run.fan_shortcuts;
            assert!(used > 100, "{feature_angle_deg:?}: {used} shortcut answers");
        }
    }

    /// The vertices of `mesh` an edit with the old and new faces `faces` may affect, by the rule
    /// [`touched_around`] rests on, checked on every vertex: the faces' own vertices, and every
    /// vertex with two vertices of one of the faces in its ring.
    fn affected_by(mesh: &Mesh, faces: &[[VertexId; 3]]) -> HashSet<VertexId> {
        mesh.vertices()
            .filter(|&w| {
                let ring: HashSet<VertexId> = mesh.one_ring(w).collect();
                faces
                    .iter()
                    .any(|f| f.contains(&w) || f.iter().filter(|x| ring.contains(x)).count() >= 2)
            })
            .collect()
    }

    /// Every flip and split of an edge beside a fan centre of a CAD box, on a copy: the set
    /// [`touched_around`] hands to [`Worker::touch`] holds every vertex the edit may affect,
    /// and not the centre's whole ring.
    #[test]
    fn touched_around_a_fan_centre_holds_every_affected_vertex_and_not_its_ring() {
        let mesh = Mesh::from_indexed(&generate(
            Kind::CadBoxWithHole,
            &GenerateOptions {
                faces: 4000,
                ..Default::default()
            },
        ))
        .expect("generated mesh builds");
        let (mut flips, mut splits) = (0, 0);
        for e in mesh.edges() {
            let h = e.halfedge(0);
            let (a, b) = (mesh.tail(h), mesh.head(h));
            let (Some(k), Some(g)) = (mesh.opposite_vertex(h), mesh.opposite_vertex(h.twin()))
            else {
                continue;
            };
            let quad = [a, b, k, g];
            let Some(&centre) = quad.iter().find(|&&x| is_fan_centre(&mesh, x)) else {
                continue;
            };
            let valence = mesh.one_ring(centre).count();
            let old = [[a, b, k], [b, a, g]];
            if flips < 150 {
                let mut m = mesh.clone();
                if m.flip(e).is_ok() {
                    flips += 1;
                    let mut faces = old.to_vec();
                    faces.push([k, g, a]);
                    faces.push([g, k, b]);
                    let touched = touched_around(&m, quad.to_vec(), &[(a, b), (k, g)]);
                    let set: HashSet<VertexId> = touched.iter().copied().collect();
                    assert_eq!(set.len(), touched.len(), "each vertex once");
                    let missed: Vec<_> =
                        affected_by(&m, &faces).difference(&set).copied().collect();
                    assert!(missed.is_empty(), "flip {a:?}-{b:?}: missed {missed:?}");
                    assert!(touched.len() < valence, "{} of {valence}", touched.len());
                }
            }
            if splits < 150 {
                let mut m = mesh.clone();
                if let Ok(ins) = insert_on_edge(&mut m, e, &InsertParams::default()) {
                    splits += 1;
                    let sv = ins.vertex;
                    let mut core = vec![sv];
                    core.extend(m.one_ring(sv));
                    let mut faces = old.to_vec();
                    faces.extend(m.vertex_faces(sv).map(|f| m.face_vertices(f)));
                    let touched = touched_around(&m, core, &[(a, b)]);
                    let set: HashSet<VertexId> = touched.iter().copied().collect();
                    let missed: Vec<_> =
                        affected_by(&m, &faces).difference(&set).copied().collect();
                    assert!(missed.is_empty(), "split {a:?}-{b:?}: missed {missed:?}");
                    assert!(touched.len() < valence, "{} of {valence}", touched.len());
                }
            }
        }
        assert!(
            flips >= 100 && splits >= 100,
            "{flips} flips, {splits} splits"
        );
    }

    /// The removal loop on raw CAD boxes (fan centres, NLD edges, flips and splits beside the
    /// centres) and on a sphere, with and without features: every few steps, no parked or
    /// queued vertex disagrees with a fresh evaluation ([`stale_evaluations`]).
    #[test]
    fn no_vertex_is_left_with_a_stale_evaluation() {
        for (kind, faces, feature_angle_deg) in [
            (Kind::CadBoxWithHole, 4000, None),
            (Kind::CadBoxWithHole, 4000, Some(30.0)),
            (Kind::PerturbedIcosphere, 2000, None),
        ] {
            let run = loop_to_a_tenth(kind, faces, feature_angle_deg, 5);
            assert_eq!(run.stopped, None, "{kind:?}");
            assert_eq!(run.vertices, run.target);
            assert!(
                run.edits > 0 || kind != Kind::CadBoxWithHole,
                "flips or splits ran"
            );
        }
    }

    /// Queuing re-keyed vertices at a lower bound of their key and refining it at the top
    /// removes the same vertices in the same order as queuing the key itself: the same mesh
    /// at the end, bit for bit, with bounds raised on the way (the path that re-queues).
    #[test]
    fn deferred_samples_keep_the_eager_order() {
        // (On icospheres the patch's distance to the centre is always the key.)
        for (kind, faces) in [
            (Kind::PerturbedTorus, 3000),
            (Kind::PerturbedUvSphere, 3000),
            (Kind::CadBoxWithHole, 3000),
        ] {
            let raised = RAISED_BOUNDS.with(|c| c.get());
            let lazy = loop_to_a_tenth(kind, faces, None, 0);
            let raised = RAISED_BOUNDS.with(|c| c.get()) - raised;
            DEFER_SAMPLES.with(|c| c.set(false));
            let eager = loop_to_a_tenth(kind, faces, None, 0);
            DEFER_SAMPLES.with(|c| c.set(true));
            assert_eq!(lazy.vertices, lazy.target, "{kind:?}");
            assert_eq!(lazy.out.triangles, eager.out.triangles, "{kind:?}");
            let bits = |m: &crate::IndexedMesh| -> Vec<u64> {
                m.positions.iter().flatten().map(|x| x.to_bits()).collect()
            };
            assert_eq!(bits(&lazy.out), bits(&eager.out), "{kind:?}");
            assert!(raised > 0, "{kind:?}: no bound was below its key");
        }
    }

    /// The whole run, the exchange included (it pops the loop's queue after the fit has moved
    /// vertices), gives the same mesh with and without the deferred samples.
    #[test]
    fn deferred_samples_keep_the_exchange_as_it_was() {
        for kind in [Kind::PerturbedTorus, Kind::CadBoxWithHole] {
            let input = generate(
                kind,
                &GenerateOptions {
                    faces: 4000,
                    ..Default::default()
                },
            );
            let run = |defer: bool| {
                let mut mesh = Mesh::from_indexed(&input).expect("generated mesh builds");
                let opts = SimplifyOptions {
                    target: super::super::Target::Ratio(0.2),
                    check_invariants: true,
                    ..Default::default()
                };
                DEFER_SAMPLES.with(|c| c.set(defer));
                let report = super::super::simplify(&mut mesh, &opts).expect("simplifies");
                DEFER_SAMPLES.with(|c| c.set(true));
                (report.exchanges, mesh.to_indexed())
            };
            let (exchanges, lazy) = run(true);
            let (_, eager) = run(false);
            assert!(exchanges > 0, "{kind:?}: the exchange made no exchange");
            assert_eq!(lazy.triangles, eager.triangles, "{kind:?}");
            assert!(
                lazy.positions
                    .iter()
                    .flatten()
                    .zip(eager.positions.iter().flatten())
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{kind:?}"
            );
        }
    }

    /// On every vertex of a few meshes, with and without a shape bound: a cache entry made by
    /// the re-keying evaluation gives the pop-time evaluation's outcome and patch, and an entry
    /// of a changed star misses.
    #[test]
    fn cached_pop_evaluation_equals_the_plain_one() {
        for kind in [Kind::PerturbedIcosphere, Kind::Torus, Kind::UvSphere] {
            let mut mesh = Mesh::from_indexed(&generate(
                kind,
                &GenerateOptions {
                    faces: 2000,
                    ..Default::default()
                },
            ))
            .expect("generated mesh builds");
            let nld = NldSet::from_pairs(nld_pairs(&mesh));
            // Face errors spread so that some removals exceed the bound and some do not.
            let face_err: Vec<f64> = (0..mesh.face_capacity())
                .map(|i| 0.004 * ((i * 7919) % 13) as f64 / 13.0)
                .collect();
            let verts: Vec<VertexId> = mesh.vertices().collect();
            let (mut hits, mut collapsible, mut refused, mut rekey_hits) = (0, 0, 0, 0);
            for h_abs in [f64::INFINITY, 0.004] {
                let ctx = Ctx {
                    features: None,
                    nld: &nld,
                    face_err: &face_err,
                    h_abs,
                    lock_boundary: true,
                    crease_cos: FOLD_ANGLE_DEG.to_radians().cos(),
                    angle_floor: SimplifyOptions::default().min_angle_deg.to_radians(),
                    tan_angle_floor: SimplifyOptions::default().min_angle_deg.to_radians().tan(),
                    pinned: &[],
                };
                let (mut s, mut t) = (Scratch::default(), Scratch::default());
                for &v in &verts {
                    let entry = match evaluate(&ctx, &mesh, v, &mut s, false) {
                        Eval::Collapsible {
                            priority, bound, ..
                        } => cache_entry(mesh.position(v), &s, priority, bound),
                        _ => continue,
                    };
                    // The re-keying hit ([`Worker::requeue`]): the cached cost with fresh NLD
                    // counts is the plain re-keying evaluation's priority.
                    if let Some((spokes, link)) = cache_hit(&ctx, &mesh, v, &mut t, &entry) {
                        let Eval::Collapsible { priority, .. } =
                            evaluate(&ctx, &mesh, v, &mut s, false)
                        else {
                            panic!("vertex {v:?}: collapsible, then not");
                        };
                        let rekeyed = Priority {
                            nld: spokes + link,
                            ..entry.priority
                        };
                        assert_eq!(rekeyed, priority, "vertex {v:?}");
                        rekey_hits += 1;
                    }
                    let plain = evaluate(&ctx, &mesh, v, &mut s, true);
                    let Some(cached) = evaluate_cached(&ctx, &mesh, v, &mut t, &entry) else {
                        assert_eq!(entry.fp, 0, "an unchanged star must hit");
                        continue;
                    };
                    hits += 1;
                    match plain {
                        Eval::Collapsible { .. } => collapsible += 1,
                        _ => refused += 1,
                    }
                    assert_eq!(outcome(&plain, &s), outcome(&cached, &t), "vertex {v:?}");
                }
            }
            assert!(hits > verts.len(), "{kind:?}: {hits} hits");
            assert!(
                rekey_hits > verts.len(),
                "{kind:?}: {rekey_hits} re-keying hits"
            );
            assert!(collapsible > 0 && refused > 0, "{collapsible} {refused}");
            // Move one vertex: its star and every neighbour's star miss.
            let v = verts[verts.len() / 2];
            let ctx = Ctx {
                features: None,
                nld: &nld,
                face_err: &[],
                h_abs: f64::INFINITY,
                lock_boundary: true,
                crease_cos: FOLD_ANGLE_DEG.to_radians().cos(),
                angle_floor: SimplifyOptions::default().min_angle_deg.to_radians(),
                tan_angle_floor: SimplifyOptions::default().min_angle_deg.to_radians().tan(),
                pinned: &[],
            };
            let mut s = Scratch::default();
            let mut around: Vec<VertexId> = mesh.one_ring(v).collect();
            around.push(v);
            let entries: Vec<CachedPatch> = around
                .iter()
                .map(|&u| match evaluate(&ctx, &mesh, u, &mut s, false) {
                    Eval::Collapsible {
                        priority, bound, ..
                    } => cache_entry(mesh.position(u), &s, priority, bound),
                    _ => NO_CACHE,
                })
                .collect();
            let p = mesh.position(v);
            mesh.set_position(v, p + DVec3::splat(1e-9));
            for (&u, c) in around.iter().zip(&entries) {
                assert!(evaluate_cached(&ctx, &mesh, u, &mut s, c).is_none());
                assert!(cache_hit(&ctx, &mesh, u, &mut s, c).is_none());
            }
        }
    }
}
