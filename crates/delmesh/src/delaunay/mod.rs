//! Delaunay mesh construction: the paper's Algorithm 1 (section 3.2, evaluated in 4.2).
//!
//! Turns a manifold triangle mesh, with or without boundary, into a Delaunay mesh: every
//! interior edge's two opposite angles sum to at most `pi + 1e-9` ([`crate::geom::is_nld`]).
//! Boundary edges are Delaunay by definition.
//!
//! # The algorithm as implemented
//!
//! ```text
//! delta <- options.delta                                   (section 4.2; 0 = collapses off)
//! Q     <- every NLD interior edge, keyed on its opposite-angle sum, largest first
//! while e_ij <- pop(Q):                                    (stale entries are skipped)
//!     if e_ij is no longer NLD: continue                   (re-checked at every pop)
//!     if its two triangles are coplanar: flip it; re-test its quad; continue     (deviation 1)
//!     if the flip moves the surface within the guard, keeps the smallest angle and makes
//!        the new edge Delaunay: flip it; re-test its quad; continue             (deviation 2)
//!     if |e_ij| < split floor: count it stuck; continue                          (termination)
//!     s <- choose_insertion(v_i, v_j, v_k, v_g, l_i, l_j)  (section 3.2, Figure 3)
//!     d_k, d_g <- |s - v_k|, |s - v_g|
//!     if d_k <= delta and d_g <= delta: merge v_k and v_g into s     (both narrow: one vertex)
//!     elif d_k <= delta: merge v_k into its foot on e_ij            (collapseTriangle(t_ijk))
//!     elif d_g <= delta: likewise v_g                               (collapseTriangle(t_ijg))
//!     -- every collapse must pass the mesh's checks (link condition, no triangle flips, no
//!     -- degenerate faces), leave boundary vertices alone, and pass the shape guard;
//!     -- a refused collapse falls back to the split
//!     else: split e_ij at s
//!     push every NLD edge of the surviving vertex's star and link D(v)
//! once Q is empty (at most 4 rounds; the sliver pass, a reading of 3.2):
//!     for every triangle with an angle under 5 deg, smallest angle first:
//!         if its shortest edge is <= delta: merge one endpoint into the other, if the
//!         collapse rules and the shape guard hold and every new triangle's smallest angle
//!         is above the sliver's; push the survivor's star and link
//!     if nothing was collapsed: stop; else run the loop above again
//! ```
//!
//! # Readings of the paper (where it is vague)
//!
//! - **Insertion point (3.2).** The paper keeps `s` within `[l/2, l]` of an endpoint, `l`
//!   that endpoint's shortest edge, takes the midpoint of the two endpoints' ranges when they
//!   overlap, and otherwise "repeats the process". We compute the exact interval `[t2, t1]`
//!   where both halves are Delaunay (closed form, see [`insertion`]) and keep the paper's
//!   spacing window `[l_i/2, L - l_j/2]`; their intersection is never empty, so one split
//!   makes both halves Delaunay where the paper's repetition needs several to reach the same
//!   set. Inside it we choose (look-ahead, [`Choice::Lookahead`]), lexicographically: a point
//!   whose four new triangles keep the input's smallest angle; then one that keeps the most
//!   of the quad's four outer edges Delaunay (each such edge gives a closed-form bound on
//!   `t`, so the split does not cascade); then the largest smallest angle. Candidates are the
//!   pieces' midpoints and the apexes' feet (a split at an apex's foot keeps that side's
//!   angles no smaller than the old triangle's). The paper's midpoint of the overlapping
//!   ranges ([`Choice::PaperOverlap`]) and the midpoint of the clipped interval remain as
//!   fall-backs. Around a vertex that keeps attracting splits, the point is moved to a
//!   power-of-two distance from it inside the Delaunay interval (Ruppert's concentric shells),
//!   so that a cascade around a high-valence vertex ends on a concentric, Delaunay ring. A point is kept only with a margin `pi - max(sum1, sum2) >= 1e-8` where
//!   possible, so the result is Delaunay robustly, not only up to round-off.
//! - **`d_k` (3.2, Algorithm 1 line 7).** The distance from the apex `v_k` to the insertion
//!   point `s`, as the text defines `d`; it is at least the height of `v_k` over `e_ij`.
//! - **collapseTriangle (3.2, Figure 4c).** "The final narrow triangle compressed into a single
//!   edge": the apex merges with a point of `e_ij` (the mesh's `collapse_triangle`). With one
//!   narrow triangle the apex goes to its foot on `e_ij` (clipped to the spacing window), which
//!   moves it by its height only; with two, both apexes go to `s`, removing one vertex. The
//!   pseudo-code then still splits `e_ij`; after a collapse `e_ij` no longer exists, so we
//!   re-queue the neighbourhood instead. A collapse is taken only if its new triangles'
//!   smallest angle is at least that of the split it replaces (on smooth meshes the paper's
//!   delta, half an edge, otherwise collapses far more than slivers and trades angle quality
//!   for nothing), and a vertex already moved by two collapses is not moved again (so
//!   collapses cannot cycle).
//! - **delta (3.2, 4.2).** [`Delta::Default`] is 4.2's `2 * mean edge length * sin 15 deg`;
//!   [`Delta::Factor`]`(k)` is 3.2's `k * l_min * sin(theta_min)` of the input (`k = 1` is the
//!   theoretical lower bound of 4.2); [`Delta::Absolute`] is a length. `delta = 0` turns
//!   collapses off: the output surface is then exactly the input surface.
//! - **Re-tested edges (Algorithm 1 lines 26-29).** The paper pushes the link `D(v_s)`; we
//!   re-test the star and the link of the surviving vertex, which after a split are the 4
//!   edges of the old quad plus the 4 new ones and after a collapse every edge whose opposite
//!   angles changed.
//! - **Boundaries (3.1 assumes closed meshes).** Boundary edges are never queued; a boundary
//!   vertex is never collapsed (it would leave its boundary line); splits of interior edges
//!   create interior vertices. So the boundary, its loops and the Euler characteristic are
//!   unchanged.
//!
//! # Reading: the sliver pass (3.2)
//!
//! Section 3.2 removes narrow triangles only where an insertion is about to happen: an apex
//! within `delta` of the insertion point on an NLD edge. A sliver next to no NLD edge, or
//! whose NLD edge a flip fixed first, is left alone; on `rounded_cube.stl` every one of its
//! 117 NLD edges is fixed by a flip, so the construction used to leave its 20.9% of triangles
//! under 5 degrees untouched. All its slivers lie on the creases where the cube's faces meet
//! the sphere (a dihedral of 30-60 degrees at one of their edges, none on a flat patch): 228
//! needles whose short edge is a crease segment (276 slivers have an edge under 0.05 of the
//! mean edge) and 108 caps whose long edge is flat. The sliver pass applies the paper's
//! collapse with the same control factor to them once the queue is empty: every triangle
//! with an angle under 5 degrees (the report's sliver measure) whose **shortest edge is at
//! most `delta`** has that edge collapsed, one endpoint merging into the other (which does not
//! move, so a crease vertex stays on the crease), under every rule of a construction collapse
//! (not a boundary vertex, at most two moves per vertex, link condition, no triangle turned
//! over, the shape guard with its accumulated error) and one more: **every new triangle's
//! smallest angle is above the sliver's**, so the mesh's smallest angle never drops. The
//! stars and links of the survivors are re-queued and the queue is drained again (a collapse
//! can make an edge NLD). Caps onto their feet (the paper's `collapseTriangle`) were tried as
//! a second step: on rounded_cube.stl every one was refused by the shape guard (their
//! neighbourhoods had already used 0.8-0.98 of it) and, tried first, they used up the guard
//! the edge collapses need (14.3% left instead of 5.5%, measured before the crossing-point
//! sampling of the near-coplanar flips below), so the pass collapses edges only.
//! Measured (`bench/construct/results.md`): rounded_cube.stl 20.9% -> 8.8% under 5 degrees with
//! 684 vertices instead of 804, cross.stl 31.0% -> 5.9% (7.0% without the pass), the UV
//! spheres' pole needles collapsed
//! too (99k faces: 5.1% -> 0.24%, minimum angle 1.14 -> 2.27 degrees); it collapses nothing on
//! the smooth shared meshes. Off with `collapse_slivers: false`; never with `delta = 0`.
//!
//! # Deviation: coplanar flips
//!
//! An NLD edge whose two triangles are coplanar (normals within
//! [`ConstructOptions::coplanar_tolerance`] radians) is flipped instead of split: the surface
//! does not move, no vertex is added, and on the flat faces of CAD meshes (full of slivers)
//! this is Lawson's flip algorithm. An NLD edge's unfolded quad is always convex, so the flip
//! is valid. Turn it off with `flip_coplanar: false`; results with and without it are in
//! `bench/construct/results.md`.
//!
//! # Deviation: near-coplanar flips
//!
//! An NLD edge whose two triangles are not coplanar is also flipped, before any insertion,
//! when [`ConstructOptions::flip_near_coplanar`] is on (default), `flip_coplanar` is on and
//! `delta > 0` (the surface may move), and: the new edge is Delaunay with the `1e-8` margin,
//! neither new triangle turns over against the old pair, the pair's smallest angle does not
//! drop, the old edge's quarter points are within the guard of the new triangles, and the new
//! edge's quarter points and the new triangles' centroids are within the guard of the *input*
//! surface (measured with [`crate::metrics::SurfaceDistance`], built once, lazily). Both the
//! flip's own move and the measurement also sample the two points where the diagonals pass
//! each other (where the old and the new pair are farthest apart), and the measurement is
//! two-sided: the input points nearest the old edge are measured against the new pair too.
//! Without the crossing points the 4k-face perturbed UV sphere overshot the guard (measured
//! Hausdorff 5.65e-4 of the diagonal for a 5e-4 guard, in both directions alike, so the cause
//! was the sampling, not the one-sidedness); with them it is 4.87e-4. This is
//! what stops the endless insertion the paper warns of in 3.2 ("in the case of narrow
//! triangle appearance, it may repeat the vertex inserting operation endlessly") on needle
//! fans around high-valence vertices, where insertions, collapses and the concentric shells
//! did not: the 100k-face perturbed UV sphere went from 49 771 to 441 708 vertices (and
//! stopped short with 92 314 NLD edges) to 49 771 vertices with 0 NLD edges. It also lowers the
//! vertex count and raises the smallest angle on every shared mesh
//! (`bench/construct/results.md`).
//!
//! # Shape guard
//!
//! A collapse moves the surface; `delta` alone bounds the move by `delta` (half an edge),
//! which on a fine curved mesh is far above 0.1% of the bounding-box diagonal. Every collapse
//! therefore estimates the distance between the old and the new fan around the moved apex
//! (the old apex to the new triangles, the new triangles' centroids and edge midpoints to the
//! old ones; where the old fan folds, also the old triangles' points to the new ones) and
//! adds the error already accumulated by the vertices involved (each vertex carries an upper
//! estimate of how far the surface around it has moved). A collapse that
//! would push this beyond [`ConstructOptions::max_hausdorff_rel`] times the diagonal is
//! refused and the edge is split instead (splits and coplanar flips do not move the surface;
//! a near-coplanar flip records its measured distance to the input at its four vertices).
//! The estimates are sampled, not exact bounds: with near-coplanar flips off, the collapses
//! of the 4k-face perturbed UV sphere alone end at a measured 5.16e-4 of the diagonal for a
//! 5e-4 guard. That is why the default guard is half of the 0.1% goal.
//!
//! # Termination
//!
//! - Splits are bounded by [`ConstructOptions::max_insertions`] (default `8 V + 1000`).
//! - All edits together are bounded by `2 * max_insertions + 4 E` (flips and collapses
//!   included; collapses are also bounded by two per vertex); queue pushes are at most a
//!   constant per edit (the valence-bounded star and link), so pops are bounded too.
//! - The sliver pass runs at most 4 times; each run visits the slivers found at its start
//!   once, and each collapse removes a vertex; its collapses count against the edit budget.
//! - An edge shorter than the split floor (`1e-3 * ` the shortest input edge, and at least
//!   `1e-9 *` the diagonal) is never split.
//!
//! Hitting a bound is not an error: the report says `stopped_short` and counts the NLD edges
//! left. Memory is proportional to the input plus the insertions.
//!
//! # Performance
//!
//! O((n + insertions) log n): one parallel pass to fill the queue, O(1) work per pop
//! (valence-bounded neighbourhoods), no allocation in the loop except the queue's and the
//! mesh's growth. Re-tests first use an `atan2`-free sign test (`sin(alpha + beta)` from cross
//! and dot products) that proves most edges Delaunay; only the others get the exact angle sum,
//! so the verdict is always that of [`crate::geom::is_nld`]. Measured on one core of a shared
//! machine (`bench/construct/results.md`, `docs/construction.md`): 31 ms, 0.35 s and 0.75 s
//! for perturbed icospheres of 100k, 1M and 2M faces (3.3M, 2.8M and 2.7M input faces per
//! second; time / (n log2 n) 18.3, 17.7 and 17.8 ns) on a quiet machine; 2-3 times that, and
//! noisy, under a load of 4. A near-coplanar flip that exceeds the
//! accumulated bound queries a bounding-volume hierarchy of the input (O(log n), built once,
//! O(n log n), only when first needed). The sliver pass costs one O(n) scan and a sort of the
//! slivers per round; a collapse into a vertex of valence `d` costs O(d) (the link
//! condition), which on the 100k-face `cad-box-with-hole` (fans of valence 25 000) makes it
//! most of the time.

mod construct;
pub mod insertion;
mod queue;
mod report;
pub(crate) mod single_precision;

pub(crate) use construct::is_coplanar;
pub use construct::{insert_on_edge, InsertOutcome, InsertParams, Inserted};
pub use insertion::{Choice, Insertion, Quad};
pub use report::{ConstructReport, Progress};
pub use single_precision::{round_to_f32, F32Rounding};

use crate::mesh::{EditError, Mesh, ValidationError};
use std::ops::ControlFlow;

/// The narrow-triangle threshold `delta` of Algorithm 1 (paper sections 3.2 and 4.2).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize)]
pub enum Delta {
    /// `2 * mean edge length * sin 15 deg` of the input: the paper's empirical choice (4.2).
    #[default]
    Default,
    /// A length in mesh units; 0 turns collapses off.
    Absolute(f64),
    /// `k * l_min * sin(theta_min)` of the input, the paper's `delta = k l_min sin(theta_0)`
    /// (3.2); `k = 1` is the theoretical lower bound (4.2).
    Factor(f64),
}

/// The default [`ConstructOptions::coplanar_tolerance`] (radians between the two normals),
/// also the simplifier's rule for flipping an NLD edge instead of splitting it.
pub const COPLANAR_TOLERANCE: f64 = 1e-10;

/// Options of [`construct`].
#[derive(Clone, Debug, PartialEq)]
pub struct ConstructOptions {
    /// The narrow-triangle threshold.
    pub delta: Delta,
    /// At most this many splits; `None` = `8 * input vertices + 1000`.
    pub max_insertions: Option<usize>,
    /// The shape guard: refuse a collapse whose estimated surface move (accumulated) exceeds
    /// this fraction of the input's bounding-box diagonal. Default `5e-4`, half the 0.1% the
    /// measured Hausdorff distance must stay under.
    pub max_hausdorff_rel: f64,
    /// Flip NLD edges whose two triangles are coplanar (see the module docs). Default on.
    pub flip_coplanar: bool,
    /// The angle (radians) between the two triangles' normals under which they count as
    /// coplanar. Default `1e-10`.
    pub coplanar_tolerance: f64,
    /// Run `Mesh::validate` after every edit (slow: O(n) each; for tests). Default off: debug
    /// builds already check each edit's neighbourhood (`Mesh::validate_around`).
    pub check_invariants: bool,
    /// Measure the Hausdorff distance to the input for the report (O(n log n)). Default on.
    pub measure_hausdorff: bool,
    /// Place every split of an edge whose endpoints differ in valence on concentric shells
    /// (power-of-two distances) around the larger-valence endpoint, not only around vertices
    /// that have already attracted several splits. Default off: it costs 5-15% more vertices
    /// on ordinary meshes, but it is what makes needle fans around high-valence vertices (the
    /// poles of a perturbed UV sphere) converge.
    pub always_shells: bool,
    /// Also flip NLD edges whose two triangles are not coplanar when the flip moves the
    /// surface by little: the move (points of each diagonal to the other pair of triangles),
    /// accumulated per vertex like a collapse's, must stay within the shape guard
    /// (`max_hausdorff_rel`), and the new edge must be Delaunay. Only with `flip_coplanar` and
    /// a `delta > 0` (with `delta = 0` the surface must not move). Default on: it is what
    /// makes the needle fans of perturbed UV spheres converge (see the module docs and
    /// `docs/construction.md`). Counted in [`ConstructReport::near_coplanar_flips`].
    pub flip_near_coplanar: bool,
    /// Once the queue is empty, collapse the short edge of every triangle with an angle under
    /// 5 degrees whose short edge is at most `delta`, when the collapse keeps the shape guard
    /// and raises the local smallest angle, then re-run the queue (at most 4 rounds; see the
    /// module docs, "Sliver pass"). Only with `delta > 0`. Default on. Counted in
    /// [`ConstructReport::sliver_collapses`].
    pub collapse_slivers: bool,
    /// Vertices that must keep their place: no collapse moves or merges them, no near-coplanar
    /// flip takes an edge between two of them, and a vertex put on an edge between two of them
    /// is pinned too, so a line through pinned vertices stays a chain of edges (a caller's
    /// feature lines; the simplifier's construction-first run, docs/simplification.md).
    /// Default none.
    pub pinned: Vec<crate::mesh::VertexId>,
}

impl Default for ConstructOptions {
    fn default() -> Self {
        Self {
            delta: Delta::Default,
            max_insertions: None,
            max_hausdorff_rel: 5e-4,
            flip_coplanar: true,
            coplanar_tolerance: COPLANAR_TOLERANCE,
            check_invariants: false,
            measure_hausdorff: true,
            always_shells: false,
            flip_near_coplanar: true,
            collapse_slivers: true,
            pinned: Vec::new(),
        }
    }
}

/// A construction that could not run or broke an invariant. Hitting a bound is not an error
/// (see [`ConstructReport::stopped_short`]).
#[derive(Debug, thiserror::Error)]
pub enum ConstructError {
    /// The progress callback asked the run to stop ([`construct_with_progress`]).
    #[error("cancelled")]
    Cancelled,
    /// An option is out of range.
    #[error("option {name} = {value} is invalid: {why}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// A vertex of [`ConstructOptions::pinned`] is not a live vertex of the mesh.
    #[error("pinned vertex {0} is not a vertex of the mesh")]
    PinnedNotAVertex(u32),
    /// The input mesh failed validation before the construction started.
    #[error("input mesh is invalid: {0}")]
    InvalidInput(ValidationError),
    /// The input has faces and every one is degenerate ([`Mesh::is_all_degenerate`]): there
    /// is no surface. (A mesh without faces has nothing to do and runs.)
    #[error(
        "the mesh has no area: all {faces} faces are degenerate (corners on a line or repeated)"
    )]
    NoArea {
        /// How many faces it has.
        faces: usize,
    },
    /// The mesh failed validation after an edit (`check_invariants`): a bug, reported with the
    /// number of edits done so far.
    #[error("mesh invalid after edit {edit}: {source}")]
    Invariant {
        /// How many edits had been done.
        edit: usize,
        /// What broke.
        source: ValidationError,
    },
    /// An edit on the edge asked for could not be done ([`insert_on_edge`] only).
    #[error("edit refused: {0}")]
    Edit(#[from] EditError),
    /// The edge asked for is not an interior edge with two triangles ([`insert_on_edge`]).
    #[error("edge {0} is not a live interior edge")]
    NotInterior(u32),
    /// The edge's quad is degenerate: no insertion point exists ([`insert_on_edge`]).
    #[error("edge {0} has a degenerate quad")]
    Degenerate(u32),
}

/// Makes `mesh` a Delaunay mesh in place (paper Algorithm 1; see the [module docs](self)).
///
/// # Errors
/// [`ConstructError::InvalidOption`] for a negative or non-finite delta or guard bound;
/// [`ConstructError::NoArea`] when every face is degenerate;
/// [`ConstructError::InvalidInput`] / [`ConstructError::Invariant`] when `check_invariants` is
/// on and validation fails. A bound being hit is reported in the report, not as an error.
///
/// # Performance
/// O((n + insertions) log n); a 100k-face mesh takes well under a second in release builds.
/// See `bench/construct/results.md`.
///
/// # Example
/// ```
/// use delmesh::delaunay::{construct, ConstructOptions};
/// use delmesh::mesh::Mesh;
/// use delmesh::IndexedMesh;
/// // A flat quad whose diagonal is NLD: the two apexes sit close to it.
/// let quad = IndexedMesh::new(
///     vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.4, 0.0], [1.0, -0.4, 0.0]],
///     vec![[0, 1, 2], [1, 0, 3]],
/// ).unwrap();
/// let mut mesh = Mesh::from_indexed(&quad).unwrap();
/// let opts = ConstructOptions { flip_coplanar: false, ..Default::default() };
/// let report = construct(&mut mesh, &opts).unwrap();
/// assert!(report.is_complete());
/// assert_eq!(report.nld_after, 0);
/// ```
pub fn construct(
    mesh: &mut Mesh,
    opts: &ConstructOptions,
) -> Result<ConstructReport, ConstructError> {
    construct_with_progress(mesh, opts, &mut |_| ControlFlow::Continue(()))
}

/// [`construct`], calling `progress` every few thousand queue pops (for progress bars). A
/// callback that returns [`ControlFlow::Break`] stops the run at once (a user's Ctrl-C in a
/// front end that cannot kill the process): the result is [`ConstructError::Cancelled`] and
/// `mesh` is left part way, valid (every edit keeps it manifold) but neither the input nor a
/// finished output.
///
/// A mesh far from the origin (more than 4 bounding-box diagonals) is worked on shifted near
/// it, by a shift that is exact both ways: the vertices the run keeps come back bit for bit.
///
/// # Errors
/// As [`construct`], and [`ConstructError::Cancelled`].
pub fn construct_with_progress(
    mesh: &mut Mesh,
    opts: &ConstructOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<ConstructReport, ConstructError> {
    let (report, back) =
        crate::mesh::near_origin(mesh, |mesh| construct::run(mesh, opts, progress));
    let mut report = report?;
    if let Some(back) = back {
        report.nld_after = back.nld;
        // The distance measured near the origin, plus the farthest the way back moved a vertex.
        report.hausdorff_rel = report.hausdorff_rel.map(|h| h + back.moved_rel);
        note_way_back(&mut report.stopped_short, back);
    }
    Ok(report)
}

/// Adds to `why` (a run's reason for stopping short) the edges that the way back from near
/// the origin left NLD ([`crate::mesh::near_origin`]), if any.
pub(crate) fn note_way_back(why: &mut Option<String>, back: crate::mesh::BackInPlace) {
    if back.tipped == 0 {
        return;
    }
    let note = format!(
        "rounding to the mesh's own coordinates, far from the origin, left {} edges NLD",
        back.tipped
    );
    *why = Some(match why.take() {
        Some(why) => format!("{why}; {note}"),
        None => note,
    });
}

/// The mean and the shortest edge length of a mesh (0 for an empty one).
pub(crate) fn edge_extremes(mesh: &Mesh) -> (f64, f64) {
    let (mut sum, mut n, mut l_min) = (0.0, 0usize, f64::INFINITY);
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        let l = (mesh.position(a) - mesh.position(b)).length();
        sum += l;
        n += 1;
        l_min = l_min.min(l);
    }
    let mean = if n > 0 { sum / n as f64 } else { 0.0 };
    (mean, if l_min.is_finite() { l_min } else { 0.0 })
}

/// The smallest triangle angle of a mesh, radians (0 for an empty one).
pub(crate) fn min_angle(mesh: &Mesh) -> f64 {
    let m = mesh
        .faces()
        .flat_map(|f| {
            let [a, b, c] = mesh.face_positions(f);
            crate::geom::triangle_angles(a, b, c)
        })
        .fold(f64::INFINITY, f64::min);
    if m.is_finite() {
        m
    } else {
        0.0
    }
}
