//! The removals of a large mesh on independent pieces, in parallel (not in the paper; issue 4's
//! speed goal). The greedy loop of Algorithm 2 (section 3.3) is serial: each removal re-keys
//! its ring, and the next pop depends on it. Rounds of independent removals on one shared
//! mesh lost more to hand-off and cache traffic than the second core gave
//! (docs/simplification.md, speed round 5). Pieces need no synchronisation at all:
//!
//! ```text
//! hubs  <- fan centres (more spokes than a patch takes): owned by no piece
//! owner <- recursive median bisection of the other vertices along the longest box axis
//!          (or an axis whose cut crosses far fewer edges), until each part has at most
//!          `piece_vertices` (independent of the thread count)
//! band  <- faces whose vertices other than hubs have more than one owner, or only hubs
//!          (left untouched)
//! pinned <- vertices of band faces, and the hubs
//! for each piece p, in parallel:
//!     mesh_p <- every face with a vertex owned by p (owned vertices keep their whole star;
//!               a hub or a vertex of another piece is copied once per fan of its faces here)
//!     evaluate every vertex of mesh_p; w_p <- sum of its queued keys^(1/5)
//! keep_p <- the unpinned vertices all pieces keep, split in proportion to w_p (at most p's)
//! for each piece p, in parallel:
//!     Algorithm 2's loop on mesh_p, pinned vertices locked, no edge between two pinned
//!     vertices split or flipped, until p keeps keep_p of its unpinned vertices, is blocked,
//!     or would break the quality floor next
//! merged <- the pieces' faces without another piece's vertex + the band faces, global ids
//! the whole run's loop then continues on `merged` to the exact target (and Delaunay)
//! ```
//!
//! Why it is exact: an unpinned vertex has only owned neighbours and hubs, so its star, the
//! faces across its link and every edge with an owned end are in its piece's mesh exactly as
//! in the whole mesh; every edit a piece makes (a removal of an unpinned vertex, a split or
//! flip of an edge with an unpinned end, a narrow-triangle collapse of an unpinned apex) reads
//! and writes only faces with a vertex the piece owns and no other piece's vertex, and no other
//! piece sees those faces. The band's faces are never written, so the pieces' outputs stitch
//! into a valid mesh. A piece or stitched mesh that fails to build makes the run fall back to
//! the serial loop on the untouched input (a safety net, not seen; it would catch an edge
//! between two hubs that a piece made while another piece, or the band, has it). One reading
//! is not the whole mesh's: an edge between two hubs whose other face has only hubs (the CAD
//! box's top edges) is a boundary edge in the piece, so the piece does not test it for the
//! Delaunay property; an NLD edge left there is the whole mesh's loop's to mend, as every
//! edge is after the stitch.
//!
//! **CAD parts** (docs/simplification.md, "CAD fans: shared centres and cuts"). A CAD
//! exporter's disk is one fan from one vertex, and its walls long quads from rim to rim. With
//! the fan centre owned by one piece, every neighbour in another piece was pinned, and a cut
//! between the rims pinned both: on the 1M-face CAD box and cylinder every vertex of every
//! piece was pinned, and the whole loop ran serially after the stitch. Hubs pin nobody
//! (a piece keeps them, pinned, and the whole mesh's loop removes them once their valence has
//! come down), and a cut along another axis is taken when it crosses [`CUT_GAIN`] times
//! fewer edges ([`cut_axis`]).
//!
//! The pieces together stop a little short of the target: they keep their unpinned vertices
//! times the target ratio, plus [`PIECE_SLACK`] of the removals. The band is thus still at the
//! input's density when the pieces are stitched, and the whole mesh's loop removes the rest
//! where it is cheapest: mostly the band, and the last removals anywhere, which smooths the
//! step in density at the band's edges.
//!
//! **Removal shares.** Where the pieces' kept vertices go is the serial greedy loop's choice,
//! estimated before the loops run. A first version gave every piece the same ratio; the
//! serial loop (cheapest key first) keeps more vertices where the surface bends more, so on a
//! 1M-face height field flat on three eighths and bumpy beyond the split output's Hausdorff
//! distance was 41% above the serial one (docs/simplification.md, "Pieces' removal shares").
//! The greedy loop stops where the next key everywhere is about one threshold `T`. On a
//! smooth surface the key `volume * move^3` goes as `d^-5` in the vertex density `d`
//! ([`SHARE_EXPONENT`]), so a region whose initial key is `kappa` keeps about
//! `(kappa / T)^(1/5)` of its vertices, and the pieces' shares of the kept vertices are their
//! sums of initial keys to the 1/5, whatever `T` is: no threshold or quantile to estimate
//! (the initial keys underestimate the final threshold by orders of magnitude, but the
//! threshold cancels). Where the input is sampled unevenly (closer one way than the other),
//! the loop evens the spacing first, and each key counts times its star's [`anisotropy`] to
//! the 4th. The initial keys are those of the pieces' own evaluation (an unpinned
//! vertex's star is the whole mesh's), summed in vertex order per piece and combined in piece
//! order: the shares depend on the mesh only, not on the thread count. The total kept is the
//! equal-ratio one, so the whole mesh's loop has the same work left; a piece's share is at
//! most its unpinned vertices, the excess going to the others ([`shares`]). A piece whose keys
//! are all 0 (flat) gets no share and removes until it is blocked or its next removal would
//! break the soft quality floor: the piece then stops and leaves the floor breaks to the whole
//! mesh's loop, where a plain removal elsewhere may still be cheaper (without that stop the
//! flat pieces of the height field above broke the floor down to 0.6 degrees).
//!
//! **Progress.** The pieces' loops run as rayon tasks of one scope; each publishes its pops and
//! vertex count into two shared atomics every [`PROGRESS_EVERY`] pops (through the loop's
//! trace hook: no lock or atomic per removal) and when it ends. The calling thread, when it
//! is not one of the pool's threads (the CLI's main thread), waits for the pieces on a channel
//! and reports the summed removals to the run's progress callback every [`PROGRESS_MS`] and
//! at every finished piece; the callback (`FnMut`, not `Send`) never leaves that thread. A
//! caller on a pool thread (inside `ThreadPool::install`) helps run the pieces instead and
//! gets no report until they are done.
//!
//! Not used under a shape bound (`max_hausdorff_rel`): the per-face error estimates would have
//! to travel through the pieces and back. Pieces lock their boundary (a boundary removal would
//! move the cut); with `lock_boundary = false` the boundary removals are left to the whole
//! mesh's loop. Hand-written: the bisection is a `select_nth_unstable` per part (the two halves
//! of a part in parallel), and the
//! stitching needs the halfedge mesh's fans, which no partitioning crate knows.

use super::worker::{
    is_fan_centre, nld_pairs, pair, removal_loop, Counters, LoopLimits, Scales, Worker,
};
use super::{Phase, Progress, SimplifyError, SimplifyOptions};
use crate::mesh::{FaceId, Mesh, VertexId};
use crate::IndexedMesh;
use rayon::prelude::*;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Default size above which a mesh is split (`SimplifyOptions::split_above_vertices`):
/// smaller meshes take the serial loop (every shared test mesh does), whose order the pieces
/// only approximate.
pub const SPLIT_ABOVE_VERTICES: usize = 150_000;

/// Default most vertices of a piece (`SimplifyOptions::split_piece_vertices`): a 1M-face mesh
/// gives 32 pieces of about 60k faces. Smaller pieces are faster because a piece's arrays stay
/// in cache while its loop pops them in cost order, spatially at random: the 1M sphere's
/// `time_ms` fell by 8-24% (mean 17%) from 4 pieces of 150k vertices to 32 of 30k (five
/// alternated runs, docs/simplification.md, "Smaller pieces"), with the Hausdorff distance within 0.2% of
/// before on the sphere and lower on a torus. Below 30k the band between the pieces grows
/// and the gain stops.
pub const SPLIT_PIECE_VERTICES: usize = 30_000;

/// The share of the pieces' removals left to the whole mesh's loop: the pieces together keep
/// their unpinned vertices at `ratio + PIECE_SLACK (1 - ratio)` instead of `ratio` (each
/// piece its [`shares`] of that). Stopping the pieces at
/// the ratio itself left the coarse interiors against the band's input density, and the
/// whole mesh's loop, removing the band's excess alone, kept some of that step: on the 1M
/// sphere to 10% Hausdorff +2.4% and smallest angle -2.4% against the serial loop, on the 2M
/// one +4.8% / -1.1%. With 0.05: +1.4% / -0.8% (1M) and -1.2% / 0 (2M), for 0.3-0.4 s more
/// of serial loop; 0.1 matched the serial loop on the 1M sphere but cost 1 s more
/// (docs/simplification.md, speed round 7).
const PIECE_SLACK: f64 = 0.05;

/// The power of a vertex's initial key in its piece's removal weight ([`shares`]). The key is
/// `volume * move^3`; on a smooth surface of curvature `k` and edge length `e` the move is
/// about `k e^2` and the volume `e^2` times the move, so the key is about `k^4 e^10`, i.e.
/// `kappa (d0 / d)^5` for the input density `d0`, the density `d` and the input's key `kappa`.
/// The greedy loop stops where every region's next key is the same threshold `T`, at
/// `d / d0 = (kappa / T)^(1/5)`: a region keeps vertices in proportion to the sum of its
/// initial keys to the 1/5, whatever `T` is.
const SHARE_EXPONENT: f64 = 0.2;

/// The largest [`anisotropy`] a star counts with: the correction is for sampling that is
/// uneven over a region, and a single odd star (a sliver beside a CAD fan, whose spokes
/// differ a thousandfold) should not outweigh its piece. Measured with 4, 8 and 1000 on the
/// 1M-face UV sphere and perturbed torus: the same outputs' distances to 4 digits.
const MAX_ANISOTROPY: f64 = 8.0;

/// Queue pops of a piece between two publications of its progress.
const PROGRESS_EVERY: usize = 4096;

/// Milliseconds between two progress reports of the pieces' phase.
const PROGRESS_MS: u64 = 200;

const NONE: u32 = u32::MAX;

/// The owner of a fan centre ([`is_fan_centre`]): no piece. A CAD exporter's fan joins one
/// vertex to thousands, more than a piece holds, and an owned centre would pin every
/// neighbour in another piece. A centre is copied into every piece that has faces around it,
/// pinned there (a piece could not remove it anyway: no patch takes that many spokes), and
/// pins none of its neighbours.
const HUB: u32 = u32::MAX - 1;

/// The outcome of the pieces' phase.
pub(super) struct PiecesDone {
    /// The stitched mesh (vertices renumbered).
    pub(super) mesh: Mesh,
    /// The feature edges on the stitched mesh (as the pieces' edits left them), when features
    /// are on.
    pub(super) features: Option<HashSet<(u32, u32)>>,
    /// Queue pops of all pieces.
    pub(super) steps: usize,
    /// How many pieces.
    pub(super) pieces: usize,
    /// The pieces' counters, summed.
    pub(super) counters: Counters,
}

/// Whether `mesh` is split for `opts` (see the module docs).
pub(super) fn splits(mesh: &Mesh, opts: &SimplifyOptions, target: usize) -> bool {
    opts.split_piece_vertices > 0
        && mesh.n_vertices() > opts.split_above_vertices.max(opts.split_piece_vertices)
        && opts.max_hausdorff_rel.is_none()
        && target < mesh.n_vertices()
}

/// Runs the removals on independent pieces of `mesh` (left unchanged) when [`splits`] says so,
/// and returns the stitched mesh; `None` for the serial path (too small, not allowed, or a
/// piece that failed to build).
///
/// # Errors
/// The invariant errors of `check_invariants`, from a piece's loop.
pub(super) fn remove_in_pieces(
    mesh: &Mesh,
    opts: &SimplifyOptions,
    scales: Scales,
    target: usize,
    features: Option<&HashSet<(u32, u32)>>,
    nld_before: usize,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Option<PiecesDone>, SimplifyError> {
    if !splits(mesh, opts, target) {
        return Ok(None);
    }
    let Some(plan) = plan(mesh, opts.split_piece_vertices) else {
        return Ok(None);
    };
    let piece_opts = SimplifyOptions {
        lock_boundary: true,
        ..opts.clone()
    };
    let ctx = plan.ctx(mesh, features, &piece_opts, scales, target, nld_before);
    let Some(pieces) = run_pieces(&ctx, &plan.owned, progress)? else {
        return Ok(None);
    };
    Ok(stitch(&ctx, &plan.owned, pieces))
}

/// The partition of a mesh into pieces.
struct Plan {
    /// Piece index per vertex id (`NONE` for dead ids).
    owner: Vec<u32>,
    /// Vertices with a neighbour in another piece (the vertices of the band's faces).
    pinned: Vec<bool>,
    /// Local id of each vertex in its owner's piece.
    owned_local: Vec<u32>,
    /// The vertices of each piece, ascending (local id = position).
    owned: Vec<Vec<u32>>,
}

impl Plan {
    fn ctx<'a>(
        &'a self,
        mesh: &'a Mesh,
        features: Option<&'a HashSet<(u32, u32)>>,
        opts: &'a SimplifyOptions,
        scales: Scales,
        target: usize,
        nld_before: usize,
    ) -> PieceCtx<'a> {
        PieceCtx {
            mesh,
            owner: &self.owner,
            pinned: &self.pinned,
            owned_local: &self.owned_local,
            features,
            opts,
            scales,
            target,
            nld_before,
        }
    }
}

/// Partitions `mesh` into pieces of at most `max_piece` vertices; `None` if that is one piece.
fn plan(mesh: &Mesh, max_piece: usize) -> Option<Plan> {
    let (owner, ranges, ids) = partition(mesh, max_piece);
    if ranges.len() < 2 {
        return None;
    }
    let cap = mesh.vertex_capacity();
    let verts: Vec<VertexId> = mesh.vertices().collect();
    let mut pinned = vec![false; cap];
    let pin: Vec<bool> = verts
        .par_iter()
        .map(|&v| {
            let o = owner[v.index()];
            o == HUB
                || mesh
                    .one_ring(v)
                    .any(|u| owner[u.index()] != o && owner[u.index()] != HUB)
        })
        .collect();
    for (&v, &p) in verts.iter().zip(&pin) {
        pinned[v.index()] = p;
    }
    let mut owned_local = vec![NONE; cap];
    let mut owned: Vec<Vec<u32>> = Vec::with_capacity(ranges.len());
    for &(a, b) in &ranges {
        let mut o = ids[a..b].to_vec();
        o.sort_unstable();
        for (l, &v) in o.iter().enumerate() {
            owned_local[v as usize] = l as u32;
        }
        owned.push(o);
    }
    Some(Plan {
        owner,
        pinned,
        owned_local,
        owned,
    })
}

/// Every piece's loop, in parallel; `None` if a piece did not build. Three phases: the pieces
/// are built and evaluated in parallel, their removal shares computed from the evaluation
/// ([`shares`]), then their loops run in parallel while the calling thread reports progress.
fn run_pieces(
    ctx: &PieceCtx<'_>,
    owned: &[Vec<u32>],
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Option<Vec<PieceOut>>, SimplifyError> {
    let built: Vec<Option<(Mesh, Built)>> = owned
        .par_iter()
        .enumerate()
        .map(|(p, o)| build_piece(ctx, p as u32, o))
        .collect();
    let Some(built) = built.into_iter().collect::<Option<Vec<(Mesh, Built)>>>() else {
        return Ok(None);
    };
    let (mut meshes, mut built): (Vec<Mesh>, Vec<Built>) = built.into_iter().unzip();
    let mut workers: Vec<(Worker<'_>, f64)> = meshes
        .par_iter_mut()
        .zip(built.par_iter_mut())
        .map(|(mesh, b)| {
            let nld = std::mem::take(&mut b.nld);
            let pinned = std::mem::take(&mut b.pinned);
            let features = b.features.take();
            let mut w = Worker::new(mesh, ctx.opts, ctx.scales, features, nld, pinned);
            w.evaluate_all();
            let weight = share_weight(&w, b.n_initial);
            (w, weight)
        })
        .collect();
    let keep = ctx.ratio() + PIECE_SLACK * (1.0 - ctx.ratio());
    let unpinned: Vec<usize> = built.iter().map(|b| b.n_unpinned).collect();
    let total: usize = unpinned
        .iter()
        .map(|&n| (keep * n as f64).round() as usize)
        .sum();
    let weights: Vec<f64> = workers.iter().map(|(_, wt)| *wt).collect();
    let kept = shares(&weights, &unpinned, total);
    let limits: Vec<LoopLimits> = built
        .iter()
        .zip(&kept)
        .map(|(b, &k)| {
            let target = b.n_initial - b.n_unpinned + k;
            LoopLimits::new(target, b.n_initial, b.n_nld, true)
        })
        .collect();
    let loops = run_loops(
        ctx,
        workers.drain(..).map(|(w, _)| w).collect(),
        &limits,
        progress,
    )?;
    let mut pieces = Vec::with_capacity(built.len());
    for ((mesh, b), out) in meshes.into_iter().zip(built).zip(loops) {
        let Some(out) = out else {
            return Ok(None);
        };
        let (steps, counters, features) = out?;
        pieces.push(PieceOut {
            mesh,
            n_owned: b.n_owned,
            n_initial: b.n_initial,
            copy_of: b.copy_of,
            features,
            steps,
            counters,
        });
    }
    Ok(Some(pieces))
}

/// What a piece's loop returns: its queue pops, counters and feature edges.
type LoopOut = Result<(usize, Counters, Option<HashSet<(u32, u32)>>), SimplifyError>;

/// Runs every piece's loop (`workers[p]` to `limits[p]`) as a rayon task, and, when the
/// calling thread is not one of the pool's (the CLI's main thread), reports the pieces'
/// summed removals to `progress` every [`PROGRESS_MS`] while they run. A piece publishes its
/// pops and vertex count into two atomics every [`PROGRESS_EVERY`] pops, through the loop's
/// own trace hook (no lock per removal). On a pool thread (a caller inside
/// `ThreadPool::install`) the calling thread helps run the pieces instead and reports nothing
/// until they are done. `None` for a result that did not come back (not seen: a panic in a
/// piece is re-raised at the end of the scope, as with `par_iter`; the waiting loop ends when
/// every sender is gone, so it cannot hang on a panicked piece). A callback that asks to stop
/// stops every piece at its next publication: [`SimplifyError::Cancelled`].
fn run_loops(
    ctx: &PieceCtx<'_>,
    workers: Vec<Worker<'_>>,
    limits: &[LoopLimits],
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Vec<Option<LoopOut>>, SimplifyError> {
    let n = workers.len();
    let removed = AtomicI64::new(0);
    let popped = AtomicUsize::new(0);
    // Set when the callback asks to stop: each piece's loop stops at its next publication.
    let cancelled = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, LoopOut)>();
    let mut outs: Vec<Option<LoopOut>> = (0..n).map(|_| None).collect();
    let report = |progress: &mut dyn FnMut(Progress) -> ControlFlow<()>| {
        if cancelled.load(Ordering::Relaxed) {
            return;
        }
        let gone = removed.load(Ordering::Relaxed).max(0) as usize;
        let asked = progress(Progress {
            phase: Phase::Removing,
            step: popped.load(Ordering::Relaxed),
            vertices: ctx.mesh.n_vertices().saturating_sub(gone),
            target: ctx.target,
            nld_edges: ctx.nld_before,
        });
        if asked.is_break() {
            cancelled.store(true, Ordering::Relaxed);
        }
    };
    rayon::in_place_scope(|s| {
        for (p, (mut w, lim)) in workers.into_iter().zip(limits).enumerate() {
            let tx = tx.clone();
            let (removed, popped, cancelled) = (&removed, &popped, &cancelled);
            s.spawn(move |_| {
                let (mut steps, mut last) = (0usize, (0usize, w.mesh.n_vertices()));
                let mut publish = |q: Progress| {
                    removed.fetch_add(last.1 as i64 - q.vertices as i64, Ordering::Relaxed);
                    popped.fetch_add(q.step - last.0, Ordering::Relaxed);
                    last = (q.step, q.vertices);
                };
                let out = removal_loop(
                    &mut w,
                    lim,
                    &mut steps,
                    &mut Vec::new(),
                    PROGRESS_EVERY,
                    &mut |q| {
                        publish(q);
                        if cancelled.load(Ordering::Relaxed) {
                            ControlFlow::Break(())
                        } else {
                            ControlFlow::Continue(())
                        }
                    },
                )
                .map(|_| {
                    // The last pops since the last publication: the pieces' phase then ends
                    // on the stitched mesh's count.
                    publish(Progress {
                        phase: Phase::Removing,
                        step: steps,
                        vertices: w.mesh.n_vertices(),
                        target: lim.target,
                        nld_edges: 0,
                    });
                    let counters = w.counts;
                    (steps, counters, w.take_features())
                });
                if tx.send((p, out)).is_err() {
                    // Not reached: the receiver outlives the scope. A lost result leaves the
                    // piece `None`, and the run falls back to the serial loop.
                }
            });
        }
        // Only the tasks' senders are left: a task that ends without sending disconnects.
        drop(tx);
        if rayon::current_thread_index().is_none() {
            let mut got = 0;
            while got < n {
                match rx.recv_timeout(Duration::from_millis(PROGRESS_MS)) {
                    Ok((p, out)) => {
                        outs[p] = Some(out);
                        got += 1;
                        report(progress);
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => report(progress),
                    Err(mpsc::RecvTimeoutError::Disconnected) => break,
                }
            }
        }
    });
    for (p, out) in rx.try_iter() {
        outs[p] = Some(out);
    }
    if cancelled.load(Ordering::Relaxed) {
        return Err(SimplifyError::Cancelled);
    }
    Ok(outs)
}

/// A piece's removal weight ([`shares`]): the sum over its queued vertices of their initial
/// key to the power [`SHARE_EXPONENT`], times their star's [`anisotropy`] to the power
/// `4 SHARE_EXPONENT` (vertices below `n_initial`, i.e. the piece's own; pinned, locked and
/// refused ones are not queued and count 0).
fn share_weight(w: &Worker<'_>, n_initial: usize) -> f64 {
    (0..n_initial as u32)
        .filter_map(|v| w.queue.priority_of(v).map(|p| (VertexId(v), p.key())))
        .filter(|(_, k)| k.is_finite() && *k > 0.0)
        .map(|(v, k)| (k * anisotropy(w.mesh, v).powi(4)).powf(SHARE_EXPONENT))
        .sum()
}

/// The star's longest spoke over its shortest, at most [`MAX_ANISOTROPY`] (1 for a degenerate
/// star). Where the input's vertices are `e` apart one way and `r e` the other (a UV sphere
/// towards its poles: `r` about 4 at 75 degrees), a removal's patch joins the near neighbours,
/// and the key is about `k^4 e^9 (r e)`; the greedy loop removes those cheap vertices first
/// until the spacing is even, and from then on the region goes as an evenly sampled one of
/// the same area, whose key is `k^4 (r e^2)^5`: `r^4` times the first. So the key that says
/// how many vertices the region keeps is the measured one times `r^4` ([`share_weight`]).
/// Without it, the pieces of the 1M-face UV sphere kept 1455 and 464 vertices beyond 70 and
/// 80 degrees of latitude where the serial loop keeps 2385 and 784, and the Hausdorff
/// distance there was 48% above the serial one (docs/simplification.md, "Pieces' shares on
/// uneven sampling").
fn anisotropy(mesh: &Mesh, v: VertexId) -> f64 {
    let c = mesh.position(v);
    let (lo, hi) = mesh
        .one_ring(v)
        .map(|u| (mesh.position(u) - c).length())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), l| {
            (lo.min(l), hi.max(l))
        });
    if lo > 0.0 && lo.is_finite() {
        (hi / lo).min(MAX_ANISOTROPY)
    } else {
        1.0
    }
}

/// The unpinned vertices each piece keeps: `total` split in proportion to `weights`, each
/// at most its piece's `unpinned` (the excess goes to the others, in proportion again). All
/// weights 0: in proportion to `unpinned` (the equal ratio). Deterministic (pieces in order).
fn shares(weights: &[f64], unpinned: &[usize], total: usize) -> Vec<usize> {
    let n = weights.len();
    let sum: f64 = weights.iter().sum();
    let w: Vec<f64> = if sum > 0.0 && sum.is_finite() {
        weights.to_vec()
    } else {
        unpinned.iter().map(|&u| u as f64).collect()
    };
    let mut capped = vec![false; n];
    let mut kept = vec![0usize; n];
    // Each round caps at least one more piece or ends: at most n rounds.
    for _ in 0..=n {
        let fixed: usize = (0..n).filter(|&p| capped[p]).map(|p| unpinned[p]).sum();
        let left = total.saturating_sub(fixed) as f64;
        let free: f64 = (0..n).filter(|&p| !capped[p]).map(|p| w[p]).sum();
        let mut more = false;
        for p in 0..n {
            if capped[p] {
                kept[p] = unpinned[p];
                continue;
            }
            let k = if free > 0.0 { left * w[p] / free } else { 0.0 };
            if k > unpinned[p] as f64 {
                capped[p] = true;
                more = true;
            }
            kept[p] = (k.round() as usize).min(unpinned[p]);
        }
        if !more {
            break;
        }
    }
    kept
}

/// Vertex owners (piece index per vertex id, `NONE` for dead ids), the pieces as ranges of
/// `ids`, and `ids` (the live vertex ids grouped by piece).
fn partition(mesh: &Mesh, max_piece: usize) -> (Vec<u32>, Vec<(usize, usize)>, Vec<u32>) {
    let mut owner = vec![NONE; mesh.vertex_capacity()];
    let mut ids: Vec<u32> = Vec::with_capacity(mesh.n_vertices());
    for v in mesh.vertices() {
        if is_fan_centre(mesh, v) {
            owner[v.index()] = HUB;
        } else {
            ids.push(v.0);
        }
    }
    let mut in_part = vec![false; mesh.vertex_capacity()];
    let ranges = bisect(mesh, &mut ids, 0, max_piece.max(1), &mut in_part);
    for (p, &(a, b)) in ranges.iter().enumerate() {
        for &v in &ids[a..b] {
            owner[v as usize] = p as u32;
        }
    }
    (owner, ranges, ids)
}

/// Median bisection of `ids` recursively, until each part has at most `max` vertices: along
/// the longest axis of their bounding box, unless another axis's median cuts far fewer edges
/// ([`cut_axis`]). Ties in the coordinate are broken by the vertex id, so the split depends
/// only on the mesh. Returns the parts' ranges in `ids` (from `offset`), in order. The two
/// halves are bisected in parallel (each is its own slice; the ranges are concatenated left
/// first, so the result is the serial one). `in_part` is scratch for [`cut_axis`] (all false).
fn bisect(
    mesh: &Mesh,
    ids: &mut [u32],
    offset: usize,
    max: usize,
    in_part: &mut [bool],
) -> Vec<(usize, usize)> {
    if ids.len() <= max {
        return vec![(offset, offset + ids.len())];
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &v in ids.iter() {
        let p = mesh.position(VertexId(v)).to_array();
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let longest = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mid = ids.len() / 2;
    let axis = cut_axis(mesh, ids, longest, in_part);
    split_median(mesh, ids, mid, axis);
    let (left, right) = ids.split_at_mut(mid);
    let n_slots = in_part.len();
    let (mut out, right_out) = rayon::join(
        || bisect(mesh, left, offset, max, in_part),
        || {
            let mut scratch = vec![false; n_slots];
            bisect(mesh, right, offset + mid, max, &mut scratch)
        },
    );
    out.extend(right_out);
    out
}

/// Vertex `v`'s place along `axis`: its coordinate, ties broken by its id (compare with
/// [`by_place`]), so that every split depends only on the mesh.
fn place(mesh: &Mesh, axis: usize, v: u32) -> (f64, u32) {
    (mesh.position(VertexId(v)).to_array()[axis], v)
}

/// The total order of [`place`]s.
fn by_place(a: &(f64, u32), b: &(f64, u32)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// Puts the `mid` vertices of `ids` lowest along `axis` (ties by id) first.
fn split_median(mesh: &Mesh, ids: &mut [u32], mid: usize, axis: usize) {
    ids.select_nth_unstable_by(mid, |&a, &b| {
        by_place(&place(mesh, axis, a), &place(mesh, axis, b))
    });
}

/// Vertices sampled per candidate axis by [`cut_axis`].
const CUT_SAMPLES: usize = 4096;

/// How many times fewer edges another axis's cut must cross to be taken over the longest.
/// The cuts of the 1M perturbed torus's 30k-vertex parts across the tube cross 2.4-3 times
/// fewer edges than along it (a different partition there: Hausdorff +3%), those of the 1M
/// CAD box and cylinder thousands of times fewer (7812 against 0-2 counted).
const CUT_GAIN: usize = 8;

/// The axis to cut `ids` along at its median: `longest`, unless another axis's cut crosses
/// [`CUT_GAIN`] times fewer edges. Each edge a cut crosses pins both its ends. On a smooth mesh
/// no axis is much better than the longest, and the pieces are those of a plain longest-axis
/// bisection; a CAD part's long wall quads join its top and bottom rims, so a cut between them
/// pins them all. Estimated on every k-th vertex (at most [`CUT_SAMPLES`]): their median along
/// the axis stands for the part's, and their edges to the part's vertices across it are
/// counted, so the choice costs a few thousand ring walks, not a pass per axis. `in_part` is
/// scratch (one entry per vertex id, all false), false again on return.
fn cut_axis(mesh: &Mesh, ids: &[u32], longest: usize, in_part: &mut [bool]) -> usize {
    let stride = ids.len().div_ceil(CUT_SAMPLES).max(1);
    let sample: Vec<u32> = ids.iter().step_by(stride).copied().collect();
    for &v in ids {
        in_part[v as usize] = true;
    }
    let part = &*in_part;
    let crossings = |axis: usize| {
        let mut keys: Vec<(f64, u32)> = sample.iter().map(|&v| place(mesh, axis, v)).collect();
        let mid = keys.len() / 2;
        let (_, &mut median, _) = keys.select_nth_unstable_by(mid, by_place);
        let below = |v: u32| by_place(&place(mesh, axis, v), &median).is_lt();
        sample
            .iter()
            .map(|&v| {
                let side = below(v);
                mesh.one_ring(VertexId(v))
                    .filter(|u| part[u.index()] && below(u.0) != side)
                    .count()
            })
            .sum::<usize>()
    };
    let at_longest = crossings(longest);
    let mut best = (at_longest, longest);
    for axis in (0..3).filter(|&a| a != longest) {
        let c = crossings(axis);
        if CUT_GAIN * c < at_longest && c < best.0 {
            best = (c, axis);
        }
    }
    for &v in ids {
        in_part[v as usize] = false;
    }
    best.1
}

/// What every piece reads.
struct PieceCtx<'a> {
    mesh: &'a Mesh,
    owner: &'a [u32],
    pinned: &'a [bool],
    owned_local: &'a [u32],
    features: Option<&'a HashSet<(u32, u32)>>,
    opts: &'a SimplifyOptions,
    scales: Scales,
    /// The whole run's target and the input's NLD edges (for the progress reports).
    target: usize,
    nld_before: usize,
}

impl PieceCtx<'_> {
    /// The whole run's target over the input's vertex count.
    fn ratio(&self) -> f64 {
        self.target as f64 / self.mesh.n_vertices().max(1) as f64
    }
}

/// A piece built, before its loop.
struct Built {
    n_owned: usize,
    n_initial: usize,
    /// Owned vertices without a neighbour in another piece.
    n_unpinned: usize,
    /// NLD edges of the piece's mesh (moved into the worker) and their count.
    nld: Vec<(u32, u32)>,
    n_nld: usize,
    copy_of: Vec<u32>,
    features: Option<HashSet<(u32, u32)>>,
    /// Pinned local vertices (moved into the worker).
    pinned: Vec<bool>,
}

/// A piece after its loop.
struct PieceOut {
    mesh: Mesh,
    /// Local ids below this are the owned vertices (in the order of the piece's owned list).
    n_owned: usize,
    /// Local ids from `n_owned` below this are copies of other pieces' vertices
    /// (`copy_of[l - n_owned]`); above it, vertices the piece inserted.
    n_initial: usize,
    copy_of: Vec<u32>,
    features: Option<HashSet<(u32, u32)>>,
    steps: usize,
    counters: Counters,
}

/// Builds piece `p` (owned vertices `owned`, ascending); `None` when its mesh does not build.
fn build_piece(ctx: &PieceCtx<'_>, p: u32, owned: &[u32]) -> Option<(Mesh, Built)> {
    let mesh = ctx.mesh;
    let mut faces: Vec<FaceId> = Vec::new();
    for &v in owned {
        for f in mesh.vertex_faces(VertexId(v)) {
            // Each face once: from its smallest owned vertex.
            let first = mesh
                .face_vertices(f)
                .into_iter()
                .filter(|u| ctx.owner[u.index()] == p)
                .map(|u| u.0)
                .min();
            if first == Some(v) {
                faces.push(f);
            }
        }
    }
    let n_owned = owned.len();
    let mut positions: Vec<[f64; 3]> = owned
        .iter()
        .map(|&v| mesh.position(VertexId(v)).to_array())
        .collect();
    let mut copy_of: Vec<u32> = Vec::new();
    // (foreign vertex, face) -> local copy id, one copy per fan of the piece's faces.
    let mut copies: HashMap<(u32, u32), u32> = HashMap::default();
    let mut fan: Vec<Option<FaceId>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(faces.len());
    for &f in &faces {
        let mut t = [0u32; 3];
        for (k, x) in mesh.face_vertices(f).into_iter().enumerate() {
            if ctx.owner[x.index()] == p {
                t[k] = ctx.owned_local[x.index()];
                continue;
            }
            if !copies.contains_key(&(x.0, f.0)) {
                // The fans of x's faces that touch the piece, each its own copy.
                let touches = |g: FaceId| {
                    mesh.face_vertices(g)
                        .iter()
                        .any(|u| ctx.owner[u.index()] == p)
                };
                fan.clear();
                fan.extend(
                    mesh.outgoing_halfedges(x)
                        .map(|h| mesh.face(h).filter(|&g| touches(g))),
                );
                let m = fan.len();
                let start = fan.iter().position(|g| g.is_none()).unwrap_or(0);
                let mut current = NONE;
                for i in 0..m {
                    match fan[(start + i) % m] {
                        Some(g) => {
                            if current == NONE {
                                current = positions.len() as u32;
                                positions.push(mesh.position(x).to_array());
                                copy_of.push(x.0);
                            }
                            copies.insert((x.0, g.0), current);
                        }
                        None => current = NONE,
                    }
                }
            }
            match copies.get(&(x.0, f.0)) {
                Some(&l) => t[k] = l,
                None => return None,
            }
        }
        triangles.push(t);
    }
    let n_initial = positions.len();
    let Ok(pm) = Mesh::from_indexed(&IndexedMesh {
        positions,
        triangles,
    }) else {
        return None;
    };
    let mut pinned: Vec<bool> = owned.iter().map(|&v| ctx.pinned[v as usize]).collect();
    pinned.resize(n_initial, true);
    let n_unpinned = pinned[..n_owned].iter().filter(|&&b| !b).count();
    let features = ctx.features.map(|all| {
        let mut local = HashSet::default();
        for &v in owned {
            for u in mesh.one_ring(VertexId(v)) {
                if !all.contains(&(v.min(u.0), v.max(u.0))) {
                    continue;
                }
                let a = ctx.owned_local[v as usize];
                let b = match ctx.owner[u.index()] {
                    o if o == p && v < u.0 => ctx.owned_local[u.index()],
                    // A fan centre's copy on the faces of this edge (one fan holds them).
                    HUB => match mesh
                        .vertex_faces(VertexId(v))
                        .find_map(|f| copies.get(&(u.0, f.0)))
                    {
                        Some(&l) => l,
                        None => continue,
                    },
                    _ => continue,
                };
                local.insert((a.min(b), a.max(b)));
            }
        }
        local
    });
    let nld = nld_pairs(&pm);
    Some((
        pm,
        Built {
            n_owned,
            n_initial,
            n_unpinned,
            n_nld: nld.len(),
            nld,
            copy_of,
            features,
            pinned,
        },
    ))
}

/// Whether a face or edge of the input with these vertex owners is the band's, left
/// untouched by every piece: its vertices other than fan centres have more than one owner, or
/// it has none but fan centres.
fn is_band(owners: &[u32]) -> bool {
    let mut owners = owners.iter().filter(|&&o| o != HUB);
    match owners.next() {
        None => true,
        Some(o) => owners.any(|x| x != o),
    }
}

/// Stitches the pieces' meshes and the band faces into one mesh; `None` if it does not build.
fn stitch(ctx: &PieceCtx<'_>, owned: &[Vec<u32>], pieces: Vec<PieceOut>) -> Option<PiecesDone> {
    let mesh = ctx.mesh;
    if pieces.len() != owned.len()
        || pieces.iter().zip(owned).any(|(piece, o)| {
            piece.n_owned != o.len() || piece.mesh.vertex_capacity() < piece.n_initial
        })
    {
        return None;
    }
    // Merged ids: the surviving input vertices in id order, then each piece's new vertices.
    let mut merged = vec![NONE; mesh.vertex_capacity()];
    let mut positions: Vec<[f64; 3]> = Vec::new();
    for v in mesh.vertices() {
        let p = ctx.owner[v.index()];
        if p == HUB {
            // Pinned in every piece: where it was.
            merged[v.index()] = positions.len() as u32;
            positions.push(mesh.position(v).to_array());
            continue;
        }
        let l = VertexId(ctx.owned_local[v.index()]);
        let pm = &pieces.get(p as usize)?.mesh;
        if pm.is_live_vertex(l) {
            merged[v.index()] = positions.len() as u32;
            positions.push(pm.position(l).to_array());
        }
    }
    let mut local_maps: Vec<Vec<u32>> = Vec::with_capacity(pieces.len());
    for (p, piece) in pieces.iter().enumerate() {
        let mut map = vec![NONE; piece.mesh.vertex_capacity()];
        for (l, &v) in owned[p].iter().enumerate() {
            map[l] = merged[v as usize];
        }
        for (i, &x) in piece.copy_of.iter().enumerate() {
            *map.get_mut(piece.n_owned + i)? = merged[x as usize];
        }
        for v in piece
            .mesh
            .vertices()
            .filter(|v| v.index() >= piece.n_initial)
        {
            map[v.index()] = positions.len() as u32;
            positions.push(piece.mesh.position(v).to_array());
        }
        local_maps.push(map);
    }
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(mesh.n_faces());
    for (piece, map) in pieces.iter().zip(&local_maps) {
        // A copy of another piece's vertex: its faces are the band's. A fan centre's copies
        // are every piece's own.
        let is_foreign = |v: VertexId| {
            (piece.n_owned..piece.n_initial).contains(&v.index())
                && ctx.owner[piece.copy_of[v.index() - piece.n_owned] as usize] != HUB
        };
        for f in piece.mesh.faces() {
            let t = piece.mesh.face_vertices(f);
            if !t.iter().any(|&v| is_foreign(v)) {
                triangles.push(t.map(|v| map.get(v.index()).copied().unwrap_or(NONE)));
            }
        }
    }
    for f in mesh.faces() {
        let t = mesh.face_vertices(f);
        if is_band(&t.map(|v| ctx.owner[v.index()])) {
            triangles.push(t.map(|v| merged[v.index()]));
        }
    }
    if triangles.iter().flatten().any(|&i| i == NONE) {
        return None;
    }
    let out = Mesh::from_indexed(&IndexedMesh {
        positions,
        triangles,
    })
    .ok()?;
    let features = ctx.features.map(|all| {
        // The band's; the pieces' own sets carry the rest.
        let mut set: HashSet<(u32, u32)> = all
            .iter()
            .filter(|&&(a, b)| is_band(&[ctx.owner[a as usize], ctx.owner[b as usize]]))
            .map(|&(a, b)| pair(VertexId(merged[a as usize]), VertexId(merged[b as usize])))
            .collect();
        for (piece, map) in pieces.iter().zip(&local_maps) {
            for &(a, b) in piece.features.iter().flatten() {
                let (a, b) = (map[a as usize], map[b as usize]);
                if a != NONE && b != NONE {
                    set.insert(pair(VertexId(a), VertexId(b)));
                }
            }
        }
        set
    });
    let mut counters = Counters::default();
    let mut steps = 0;
    for piece in &pieces {
        counters.add(&piece.counters);
        steps += piece.steps;
    }
    Some(PiecesDone {
        mesh: out,
        features,
        steps,
        pieces: pieces.len(),
        counters,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{generate, GenerateOptions, Kind};

    fn sphere(faces: usize) -> Mesh {
        let m = generate(
            Kind::PerturbedIcosphere,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        Mesh::from_indexed(&m).expect("a generated sphere builds")
    }

    /// A jittered height field on `[0, 2] x [0, 1]`, flat for `x < 0.75`, bumpy beyond.
    fn uneven(nx: u32, ny: u32) -> Mesh {
        let pi = std::f64::consts::PI;
        let m = crate::generate::height_field(nx, ny, [2.0, 1.0], 0.3, |x, y| {
            if x < 0.75 {
                0.0
            } else {
                0.03 * (6.0 * pi * (x - 0.75)).sin() * (4.0 * pi * y).sin()
            }
        });
        Mesh::from_indexed(&m).expect("the grid builds")
    }

    #[test]
    fn an_unevenly_sampled_region_weighs_as_an_evenly_sampled_one() {
        // The same bowl, sampled evenly and four times closer along y than along x: the greedy
        // loop evens the second's spacing first, so both should keep as many vertices.
        let opts = SimplifyOptions::default();
        let weights = |nx: u32, ny: u32| {
            let m = crate::generate::height_field(nx, ny, [1.0, 1.0], 0.0, |x, y| {
                0.5 * ((x - 0.5).powi(2) + (y - 0.5).powi(2))
            });
            let mut mesh = Mesh::from_indexed(&m).expect("the grid builds");
            let (n, scales, nld) = (mesh.n_vertices(), Scales::of(&mesh), nld_pairs(&mesh));
            let mut w = Worker::new(&mut mesh, &opts, scales, None, nld, Vec::new());
            w.evaluate_all();
            let plain: f64 = (0..n as u32)
                .filter_map(|v| w.queue.priority_of(v))
                .map(|p| p.key())
                .filter(|k| k.is_finite() && *k > 0.0)
                .map(|k| k.powf(SHARE_EXPONENT))
                .sum();
            (share_weight(&w, n), plain)
        };
        let (even, even_plain) = weights(40, 40);
        let (uneven, uneven_plain) = weights(40, 160);
        assert!(
            (uneven / even - 1.0).abs() < 0.3,
            "weights {uneven} (uneven) against {even} (even)"
        );
        // The keys alone would give the closely sampled region less than half the share.
        assert!(
            uneven_plain < 0.5 * even_plain,
            "keys alone {uneven_plain} against {even_plain}"
        );
        eprintln!("weights: even {even} ({even_plain} by the keys alone), uneven {uneven} ({uneven_plain})");
        let ico = Mesh::from_indexed(&crate::generate::icosphere(1)).expect("builds");
        assert!((anisotropy(&ico, VertexId(0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn shares_follow_the_weights_up_to_each_pieces_count() {
        // 15 kept of 30: the heaviest piece would get 11.25 > 10, so it keeps all 10 and the
        // other 5 go to the second; the weightless piece keeps none.
        assert_eq!(shares(&[0.0, 1.0, 3.0], &[10, 10, 10], 15), vec![0, 5, 10]);
        assert_eq!(shares(&[1.0, 1.0], &[10, 30], 20), vec![10, 10]);
        // No weight at all: the equal ratio.
        assert_eq!(shares(&[0.0, 0.0], &[10, 30], 20), vec![5, 15]);
        // More to keep than there is: every piece keeps everything.
        assert_eq!(shares(&[1.0, 2.0], &[10, 10], 50), vec![10, 10]);
    }

    #[test]
    fn flat_pieces_remove_a_larger_share_than_bumpy_ones() {
        let mesh = uneven(80, 40);
        let plan = plan(&mesh, 400).expect("several pieces");
        let opts = SimplifyOptions {
            check_invariants: true,
            ..Default::default()
        };
        let ctx = plan.ctx(
            &mesh,
            None,
            &opts,
            Scales::of(&mesh),
            mesh.n_vertices() / 5,
            0,
        );
        let mut reports = Vec::new();
        let pieces = run_pieces(&ctx, &plan.owned, &mut |p| {
            reports.push(p);
            ControlFlow::Continue(())
        })
        .expect("no invariant broken")
        .expect("every piece builds");
        // Removed share of the owned vertices, for the pieces wholly on either side.
        let (mut flat, mut bumpy) = (Vec::new(), Vec::new());
        for (piece, owned) in pieces.iter().zip(&plan.owned) {
            let xs = owned.iter().map(|&v| mesh.position(VertexId(v)).x);
            let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            let live = (0..piece.n_owned as u32)
                .filter(|&l| piece.mesh.is_live_vertex(VertexId(l)))
                .count();
            let removed = 1.0 - live as f64 / piece.n_owned as f64;
            if hi < 0.75 {
                flat.push(removed);
            } else if lo > 0.75 {
                bumpy.push(removed);
            }
        }
        assert!(flat.len() >= 2 && bumpy.len() >= 2, "{flat:?} {bumpy:?}");
        let most_bumpy = bumpy.iter().copied().fold(0.0, f64::max);
        let least_flat = flat.iter().copied().fold(1.0, f64::min);
        assert!(
            least_flat > most_bumpy + 0.05,
            "removed: flat {flat:?}, bumpy {bumpy:?}"
        );
        // The equal ratio would remove about 76% of each (0.2 + 0.05 * 0.8 kept).
        assert!(most_bumpy < 0.7, "{bumpy:?}");
        // The pieces' phase reported its progress on this (non-pool) thread, one report per
        // finished piece at least, ending at the pieces' summed count.
        assert!(reports.len() >= pieces.len(), "{} reports", reports.len());
        assert!(reports.windows(2).all(|w| w[1].vertices <= w[0].vertices));
        let done = stitch(&ctx, &plan.owned, pieces).expect("the pieces stitch");
        done.mesh.validate().expect("the stitched mesh is valid");
        let last = reports.last().expect("a report");
        assert_eq!(last.vertices, done.mesh.n_vertices());
        assert_eq!(last.step, done.steps);
    }

    #[test]
    fn the_partition_covers_every_vertex_in_balanced_pieces() {
        let mesh = sphere(8000);
        let plan = plan(&mesh, 500).expect("several pieces");
        assert!(
            (8..=16).contains(&plan.owned.len()),
            "{} pieces",
            plan.owned.len()
        );
        let n: usize = plan.owned.iter().map(Vec::len).sum();
        assert_eq!(n, mesh.n_vertices());
        for o in &plan.owned {
            assert!(o.len() <= 500 && o.len() >= 250, "{} vertices", o.len());
        }
        assert!(mesh.vertices().all(|v| plan.owner[v.index()] != NONE));
        assert!(plan.pinned.iter().any(|&p| p) && plan.pinned.iter().any(|&p| !p));
        assert!(super::plan(&mesh, mesh.n_vertices()).is_none());
    }

    #[test]
    fn pieces_that_do_not_fit_together_are_refused_not_stitched() {
        let mesh = sphere(8000);
        let sc = Scales::of(&mesh);
        let plan = plan(&mesh, 1000).expect("several pieces");
        let opts = SimplifyOptions {
            check_invariants: true,
            ..Default::default()
        };
        let ctx = plan.ctx(&mesh, None, &opts, sc, mesh.n_vertices() / 5, 0);
        let pieces = run_pieces(&ctx, &plan.owned, &mut |_| ControlFlow::Continue(()))
            .expect("no invariant broken")
            .expect("every piece builds");
        let done = stitch(&ctx, &plan.owned, pieces).expect("the pieces stitch");
        done.mesh.validate().expect("the stitched mesh is valid");
        assert!(done.mesh.n_vertices() < mesh.n_vertices());
        assert_eq!(done.mesh.euler_characteristic(), 2);
        // Two pieces' outputs exchanged: their faces no longer meet the band, and the stitch
        // must say so (the run then falls back to the serial loop) instead of panicking.
        let mut pieces = run_pieces(&ctx, &plan.owned, &mut |_| ControlFlow::Continue(()))
            .expect("no invariant broken")
            .expect("every piece builds");
        pieces.swap(0, 1);
        assert!(stitch(&ctx, &plan.owned, pieces).is_none());
    }

    /// The share of the owned vertices that are pinned.
    fn pinned_share(plan: &Plan) -> f64 {
        let owned: usize = plan.owned.iter().map(Vec::len).sum();
        let pinned = plan
            .owned
            .iter()
            .flatten()
            .filter(|&&v| plan.pinned[v as usize]);
        pinned.count() as f64 / owned as f64
    }

    #[test]
    fn cad_fan_centres_and_walls_pin_few_vertices() {
        // Each cap of the cylinder is one fan from a rim vertex, and each wall quad joins the
        // top rim to the bottom one: with the centres owned by a piece, or a cut between the
        // rims, every vertex was pinned and the pieces removed nothing.
        for (name, kind, feature) in [
            ("cylinder", Kind::CadCylinder, Some(30.0)),
            ("box", Kind::CadBoxWithHole, Some(30.0)),
            ("box without features", Kind::CadBoxWithHole, None),
        ] {
            let input = generate(
                kind,
                &GenerateOptions {
                    faces: 8000,
                    ..Default::default()
                },
            );
            let mesh = Mesh::from_indexed(&input).expect("a generated CAD mesh builds");
            let plan = plan(&mesh, 500).expect("several pieces");
            let hubs: Vec<VertexId> = mesh
                .vertices()
                .filter(|&v| plan.owner[v.index()] == HUB)
                .collect();
            assert!(!hubs.is_empty() && hubs.iter().all(|&v| is_fan_centre(&mesh, v)));
            let share = pinned_share(&plan);
            assert!(share < 0.1, "{name}: {:.0}% pinned", 100.0 * share);
            let features = feature.map(|deg| super::super::worker::feature_pairs(&mesh, deg));
            let opts = SimplifyOptions {
                check_invariants: true,
                feature_angle_deg: feature,
                ..Default::default()
            };
            let target = mesh.n_vertices() / 5;
            let ctx = plan.ctx(
                &mesh,
                features.as_ref(),
                &opts,
                Scales::of(&mesh),
                target,
                0,
            );
            let pieces = run_pieces(&ctx, &plan.owned, &mut |_| ControlFlow::Continue(()))
                .expect("no invariant broken")
                .expect("every piece builds");
            let done = stitch(&ctx, &plan.owned, pieces).expect("the pieces stitch");
            done.mesh.validate().expect("the stitched mesh is valid");
            assert_eq!(
                done.mesh.euler_characteristic(),
                mesh.euler_characteristic(),
                "{name}"
            );
            // The pieces did the work: about 0.2 + 0.05 * 0.8 of their unpinned vertices kept.
            assert!(
                done.mesh.n_vertices() < mesh.n_vertices() / 2,
                "{name}: {} of {} vertices left",
                done.mesh.n_vertices(),
                mesh.n_vertices()
            );
            if let (Some(before), Some(after)) = (&features, &done.features) {
                assert!(after.len() >= before.len() / 10, "{name}: features lost");
                for &(a, b) in after {
                    assert!(
                        done.mesh.find_halfedge(VertexId(a), VertexId(b)).is_some(),
                        "{name}: feature ({a}, {b}) is not an edge"
                    );
                }
            }
        }
    }
}
