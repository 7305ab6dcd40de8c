//! Delaunay mesh simplification by minimal volume destruction: the paper's Algorithm 2
//! (section 3.3; evaluation in section 4.3, Table 1, Figure 11).
//!
//! ```text
//! calCost(v):  patch <- hollowPatching(v);  volume <- sum_t |vol(t, v)|
//!              return (volume, -num_of_NLD(Omega(v)))           -- "volume - num_of_NLD"
//! Q <- every vertex keyed by calCost
//! repeat until #V == target and no NLD edge is left:
//!     v <- pop(Q); re-evaluate v against the mesh as it is now
//!     if #V > target and v's Delaunay patch passes the 3D checks: improved vertex collapsing
//!     else if D(v) has NLD edges (type I): improved vertex inserting on each of them
//!     update calCost of every vertex whose star changed
//! ```
//!
//! # Readings chosen (each a place where the paper leaves a choice)
//!
//! - **Hollow patching (3.3, Figure 5b).** The rule "for each directed hole edge, the vertex on
//!   its left whose triangle's circumcentre is nearest the edge" is read with a *signed*
//!   distance and with visibility inside the hole; it is then the constrained Delaunay
//!   triangulation of the hole polygon (see [`patch`]). The polygon is the one-ring laid out by
//!   a discrete exponential map at `v` ([`layout`]). The patch is then checked in 3D and, where
//!   the layout's distortion left a new edge NLD in 3D, repaired by Lawson flips among the new
//!   edges (bounded by `n^2`); it is accepted only if, in 3D, no new edge already exists in the
//!   mesh, no new triangle is degenerate (the mesh's own test) or faces away from the star's
//!   normal, no new crease folds over (dihedral above `max(old, 150 deg)`, with or without a
//!   feature angle), and every new edge and every hole boundary edge is locally Delaunay
//!   at `pi + 1e-9`. Otherwise `v` is refused until its neighbourhood changes.
//! - **Cost (3.3, Figure 6, Algorithm 2 `calCost`).** The volume destroyed is the sum of the
//!   absolute volumes of the tetrahedra spanned by `v` and each patch triangle (absolute, so that
//!   a saddle's volumes above and below do not cancel). `volume - num_of_NLD` mixes cubic units
//!   and a count; it is read as *volume first, more NLD edges (among the edges of the star's
//!   triangles) breaking ties*. The literal unit-box reading (NLD count first) was measured and
//!   blows up the insertions on meshes with many NLD edges; see [`cost`] for both, and the test
//!   that the order is scale-invariant.
//! - **The queue key (an addition; a further departure from "cost = volume destroyed").** The
//!   queue is keyed by the volume destroyed *times the cube of the local move*
//!   ([`bound::local_move`]: the distance from `v` to its patch and from the patch's samples to
//!   the old star). The paper's cost is the volume alone; here the volume is one factor, and it
//!   orders only between stars of the same local move. The first addition, `volume * move`
//!   (about `area * move^2`), ranked a small tall detail as cheap and removed it early, which is
//!   where the largest distances sat; `volume * move^3` (about `area * move^4`) lets the move,
//!   the quantity the Hausdorff distance measures, dominate. Measured on the ten shared-mesh rows
//!   against exponents 0.5 to 10, the move alone, and the move plus the error already carried by
//!   the star's faces (the shape bound's estimate): exponent 3 has the lowest mean Hausdorff
//!   ratio to the best QEM tool without losing minimum angle (table in docs/simplification.md;
//!   the carried error made each key worse on the mean). Earlier, with volume alone or the
//!   first product: adding the volume already destroyed in the star, adding star area times the
//!   largest carried distance, and volume times the distance from `v` to the patch alone (0
//!   whenever `v` lies on one patch triangle, e.g. on a straight crease, however far the rest of
//!   the patch cuts: fandisk went 0.04% -> 0.45%) were worse.
//! - **Type I / type II (3.3).** A vertex is type I when its link `D(v)` has an NLD edge. A type-I
//!   vertex gets the construction's improved vertex inserting
//!   ([`crate::delaunay::insert_on_edge`]) on each NLD edge of its link, as a pure split
//!   (`delta = 0`): Algorithm 1's narrow-triangle collapse would move vertices, including locked
//!   boundary and feature vertices, while here narrow triangles are removed by the simplifier's
//!   own vertex removal. While the mesh is above the target, removal is tried first for every
//!   popped vertex, type I included: the paper sends type I to insertion because removal does not
//!   guarantee `D(v)` locally Delaunay, but the 3D check verifies exactly that (removing `v`
//!   changes the angle opposite each link edge, and can make an NLD link edge Delaunay). Only a
//!   type-I vertex whose removal is refused, or any type-I vertex once the count is at the target,
//!   gets insertions. Removing a vertex with NLD spokes destroys them, so the removals convert the
//!   mesh as they simplify it (the paper: "this operation can still work on `v_i` as long as the
//!   edges of `D(v_i)` are locally Delaunay"). An NLD link edge between coplanar triangles is
//!   flipped instead of split, as in the construction ([`crate::delaunay`], "coplanar flips"):
//!   the surface does not move, and on the flat faces of raw CAD tessellations splits alone
//!   cascade (a 20k-face `cad-box-with-hole` to 50% ran out of queue pops with 15 646
//!   insertions and 128 NLD edges left; with the flips: 8 insertions, 3 298 flips, 0 NLD).
//! - **Stopping (Algorithm 2 "until the number of vertices matches").** The loop ends when the
//!   mesh has exactly the target count and no NLD edge. At the target, the loop goes to the
//!   apexes of the tracked NLD edges directly (smallest vertex pair first) instead of popping
//!   the queue, which would defer every type-II vertex on its way to the next type-I one (on
//!   the CAD box above: 1 066 828 pops for 5 008 removals, then 9 704). Every loop is bounded: a refused vertex
//!   is retried only after an edit touches its neighbourhood, insertions have a budget of
//!   `4 #V + 16 #NLD + 64`, and the queue pops have a budget of 40 times the number of
//!   operations possible. When the target cannot be reached -- every remaining vertex locked or
//!   refused, or the shape bound would be exceeded -- the run stops and the report says why and
//!   how far it got ([`SimplifyReport::stopped_short`]); the output is still Delaunay unless the
//!   report says otherwise.
//! - **Features (not in the paper; the issue's requirement).** Boundary vertices are locked by
//!   default, so the boundary keeps every vertex and the boundary loops stay as they are. With
//!   `lock_boundary = false` a boundary vertex is removed along the boundary: its open fan is
//!   unrolled, patched and checked like an interior star, its two boundary neighbours joined by
//!   the new boundary edge, and its local move counts how far the boundary moves (see
//!   `worker/border.rs`); a boundary vertex on a feature edge stays locked.
//!   With `feature_angle_deg`, an edge is a feature edge when the angle between its faces'
//!   normals exceeds it. A vertex on 1 or 3+ feature edges (a corner or an end) is locked; a
//!   vertex on exactly 2 may be removed only along its feature line: its two feature neighbours
//!   are joined by a forced diagonal of the patch, which becomes a feature edge.
//! - **Shape bound (the issue's requirement).** With `max_hausdorff_rel = H`, every face carries
//!   an accumulated error estimate and a removal is refused when a new face's estimate would
//!   exceed `H` times the input's bounding-box diagonal ([`bound`]). The exact symmetric
//!   Hausdorff distance is measured at the end ([`crate::metrics::compare`]) and reported; a
//!   run above `H` starts again with a tighter estimate, and a run on a non-Delaunay input that
//!   leaves NLD edges or more vertices than the input is tried again on the input made
//!   Delaunay by the construction first (under `H / 2`; [`SimplifyReport::constructed_first`]).
//! - **Triangle quality (not in the paper; for the users' solvers).** A removal is also refused
//!   when its patch has a triangle whose smallest angle is below both
//!   [`SimplifyOptions::min_angle_deg`] (default 10 degrees) and the smallest angle already in
//!   the star. The Delaunay patch maximises the smallest angle of the hole's triangulation in
//!   the plane, but nothing stopped the greedy order from choosing a removal whose best
//!   triangulation is still a sliver (fandisk at 50% came out with 1.66 degrees from an input of
//!   18.4). Measured on the ten shared rows (docs/simplification.md, Triangle quality): floors
//!   of 0, 10, 12, 13.5 and 15 degrees; 10 raised every row's smallest angle to about 10 (fandisk
//!   1.66 -> 10.0) and kept the Hausdorff distance on eight rows, lowered it on two and raised it
//!   on one (bunny 20%); higher floors cost Hausdorff on bumpy and fertility at 20%.
//!   The floor is a preference, the target a requirement. Without a shape bound the floor is
//!   *soft*: a type-II removal that only the floor refuses is deferred, queued at `128` times
//!   its key and at least at the key of the same patch area moving the surface by `1e-3` of
//!   the diagonal (`worker::SOFT_FLOOR_PENALTY`, `SOFT_FLOOR_MOVE_REL`), and taken without
//!   the floor when it comes back up: only once every floor-respecting removal costs more.
//!   The first version refused such removals until every vertex was blocked and then halved
//!   the floor: while it refused, the greedy order took removals that cut cross.stl's arms
//!   (20%: 10.9% Hausdorff against 1.76% without a floor; soft: 1.51%). The halving is kept
//!   as the last resort, reached only when floor-blocked type-I vertices are all that is left.
//!   [`SimplifyReport::min_angle_floor_deg`] reports the floor the removals kept (the option,
//!   or the sharpest patch angle of a removal taken below it), `floor_breaks` how many were.
//!   Under a shape bound the floor stays hard: never deferred, never lowered.
//!   **The quality retry** ([`SimplifyOptions::quality_retry`], default on): a greedy run on a
//!   well-shaped input can still end far below the input's own smallest angle (fandisk at 50%:
//!   10.3 degrees from 18.4). Without a shape bound, when the output's smallest angle is below
//!   [`QUALITY_RETRY_SHARE`] (0.8) of the input's, capped at [`QUALITY_RETRY_MAX_DEG`] (15), and
//!   that is above the floor, the input is simplified again with the floor there; the second
//!   output is kept only when it reaches the target with no more NLD edges, a larger smallest
//!   angle, a Hausdorff distance within [`QUALITY_RETRY_TOLERANCE`] (1%) of the first's and no
//!   worse `delta_r` (or below 1e-3), else the first output stays, bit for bit. It costs a
//!   second run where it applies and nothing elsewhere (docs/simplification.md, "The quality
//!   retry": fandisk 50% 10.34 -> 15.24 degrees at a smaller distance).
//! - **Vertex fitting (not in the paper; issue 4).** After the loop, [`fit`] moves the free
//!   vertices along their normals by a least-squares fit of samples of both surfaces, each move
//!   checked to keep the mesh Delaunay, proper, and its smallest angle; boundary and feature
//!   vertices stay. It lowered the Hausdorff distance on every organic shared row (2-22%; see
//!   docs/simplification.md, Vertex fitting) and is undone when it breaks the shape bound.
//!   [`SimplifyOptions::fit_vertices`]` = false` and
//!   [`SimplifyOptions::relax_angles`]` = false` keep the paper's input vertices.
//! - **Tangential relaxation (not in the paper; issue 4).** Between the loop and the fit,
//!   [`relax`] slides the free vertices of triangles sharper than [`relax::TARGET_DEG`] along
//!   the input surface (each put back on it by an exact closest-point query) when that raises
//!   their star's smallest angle, keeps the mesh Delaunay and proper, and does not take the
//!   star further from the input; it is undone when the shape bound breaks. Measured in
//!   docs/simplification.md (Tangential relaxation).
//! - **Vertex exchange (not in the paper; issue 4).** After the fit, the exchange step
//!   (`simplify/exchange.rs`) inserts vertices where the output is farthest from the input
//!   (measured: on bumpy and fertility at 50% the largest distance sits where a removal cut
//!   across a bump, both directions equal, no output vertex near) and removes as many of the
//!   cheapest removable vertices elsewhere, in rounds kept only while the measured largest
//!   distance drops; every exchange keeps the count, the Delaunay property, locks, topology and
//!   the smallest angle. It lowered the mean Hausdorff ratio to the best QEM tool from 1.096 to
//!   1.050 on the ten shared rows but meets neither missed row (docs/simplification.md, Vertex
//!   exchange). Then the angle lift exchanges faces sharper than the quality floor for a
//!   vertex at their circumcentre (Delaunay refinement's point) and a removal elsewhere; it is
//!   undone when the output ends farther from the input (docs/simplification.md, The angle
//!   lift). [`SimplifyOptions::exchange_vertices`]` = false` turns both off.
//! - **Peak polish (not in the paper; issue 4).** Last, with the fit, [`polish`] moves the
//!   vertices around the farthest spots along their normals, each to the offset that lowers its
//!   star's largest distance to the input (a minimax search over the star's edges, measured by
//!   golden-section steps along each, and the input samples nearest its faces). The fit is a
//!   least-squares fit and leaves its largest distances on output edges that cut across a
//!   ridge or a valley. Every move passes the fit's checks and keeps `r`; the step is undone
//!   when the simplifier's sampled distance ends above its start, and under a shape bound when
//!   the final measurement breaks it. It does not run above about 95 000 input faces (it needs
//!   every sample) nor on an output with a CAD fan (a vertex of more than 48 spokes). It
//!   lowered the certified Hausdorff distance on 6 of the 10 shared rows and kept it on the
//!   others: fertility 50% 0.197% -> 0.160%, elephant 50% 0.145% -> 0.113% of the diagonal
//!   (docs/simplification.md, The peak polish). [`SimplifyOptions::polish_peaks`]` = false`
//!   turns it off.
//!
//! # Performance
//!
//! Evaluating a vertex is `O(k^3)` for valence `k` (the patch; `O(k^2)` for a convex hole) and
//! allocation-free; the initial evaluation of all vertices runs on rayon. Each removal
//! re-evaluates the `k` ring vertices (only the cost: the 3D acceptance checks run when a vertex
//! is popped) and re-keys them in an indexed heap, so the run is `O(n log n)`. The local
//! Delaunay test avoids trigonometry ([`predicates`]); NLD counts come from the tracked set.
//! [`SimplifyOptions::lazy_rekey`] defers the re-evaluations to pop time (faster, slightly
//! worse shape). A re-keying whose star is unchanged since its last evaluation (its cached
//! fingerprint matches) reuses the cached cost; evaluations work in the worker's scratch in
//! place (no copies). On a smooth mesh a removal re-evaluates exactly its ring (5.5 vertices
//! per removal on a 100k-face sphere), at about 13k instructions each, of which the local
//! move is 40%, the patch and the layout a fifth each (docs/simplification.md, speed round 6).
//! Measured: bench/simplify/results.md (1M-face sphere to 10%).
//! A mesh of more than [`SPLIT_ABOVE_VERTICES`] vertices without a shape bound first runs the
//! loop on independent pieces in parallel (median bisection; the band of faces between pieces
//! is left untouched; each piece's share of the removals follows its initial keys, as the
//! greedy loop would share them), then the loop on the stitched mesh finishes to the exact
//! target (`simplify/split.rs`; docs/simplification.md, speed round 7). The pieces depend on the
//! mesh only, so the output does not depend on the thread count.

pub mod bound;
pub mod cost;
mod exchange;
pub mod fit;
pub mod layout;
mod moved;
pub mod patch;
pub mod polish;
pub mod predicates;
pub mod queue;
pub mod relax;
mod report;
mod split;
mod worker;

pub use split::{SPLIT_ABOVE_VERTICES, SPLIT_PIECE_VERTICES};

pub use report::{Phase, Progress, SimplifyReport, TraceRow};

use crate::geom::DVec3;
use crate::mesh::{Mesh, ValidationError, VertexId};
use serde::Serialize;
use std::ops::ControlFlow;

/// How far to simplify.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Target {
    /// Stop at this many vertices.
    Vertices(usize),
    /// Stop at this fraction of the input's vertex count (rounded to the nearest count), in
    /// `[0, 1]`.
    Ratio(f64),
}

impl Default for Target {
    fn default() -> Self {
        Target::Ratio(0.5)
    }
}

impl Target {
    /// The vertex count this target means for a mesh of `n` vertices.
    pub fn count(&self, n: usize) -> usize {
        match *self {
            Target::Vertices(k) => k,
            Target::Ratio(r) => (r * n as f64).round().clamp(0.0, n as f64) as usize,
        }
    }
}

/// Options of [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct SimplifyOptions {
    /// How many vertices to keep.
    pub target: Target,
    /// Refuse any removal that would move the surface further than this fraction of the input's
    /// bounding-box diagonal from the input (estimated per face during the run, measured at the
    /// end, certified once above [`CERTIFY_ABOVE_SHARE`] of the bound). `None`: no bound.
    pub max_hausdorff_rel: Option<f64>,
    /// Edges whose dihedral angle (between face normals) exceeds this, in degrees, are feature
    /// edges: their corners are locked and their lines are kept. `None`: no features.
    pub feature_angle_deg: Option<f64>,
    /// Keep every boundary vertex (default `true`). `false` lets boundary vertices be removed
    /// too, along the boundary (each removal joins its two boundary neighbours; the boundary
    /// loops keep their number and no vertex leaves the boundary).
    pub lock_boundary: bool,
    /// Run [`Mesh::validate`] after every edit and recount the NLD edges at the end (slow: for
    /// tests).
    pub check_invariants: bool,
    /// Queue pops per trace row (0: only the first and last rows).
    pub trace_every: usize,
    /// Re-key lazily (default `false`): after an edit, a queued vertex of the changed ring keeps
    /// its old key, marked stale, and is re-evaluated only when it reaches the top of the queue
    /// (then pushed back with its fresh key). A removal changes about six stars, most of which
    /// change again before they come up, so this skips most evaluations: measured about 2x
    /// faster on a 1M-face sphere. The price is the greedy order: a vertex whose cost went
    /// *down* comes up at its old, larger key; on the shared meshes this raised the Hausdorff
    /// distance by up to 30% (bench/simplify/results.md), hence off by default.
    pub lazy_rekey: bool,
    /// Move the output vertices off the input surface after the removals, along their normals,
    /// to split the error on both sides of the input (default `true`; see [`fit`]). Not in the
    /// paper, which keeps the input vertices: `false`, with `relax_angles = false`, keeps every
    /// output vertex an input vertex, bit-identical. Boundary vertices and vertices on feature
    /// edges never move, and every move keeps the mesh Delaunay.
    pub fit_vertices: bool,
    /// Triangle quality floor, in degrees (default 10; 0 turns it off): a removal is refused
    /// when its patch has a triangle whose smallest angle is below both this floor and the
    /// smallest angle already in the star. So removals never make an angle worse than the
    /// floor, and never make a star sharper than it was (not in the paper; see the module
    /// docs, "Triangle quality"). Without a shape bound the floor is soft: a removal only the
    /// floor refuses is deferred to a penalised key and taken below the floor once every
    /// removal that keeps it costs more; the report's `min_angle_floor_deg` says what the
    /// removals kept and `floor_breaks` how many went below. Under a shape bound it is hard.
    pub min_angle_deg: f64,
    /// Slide the vertices of triangles sharper than [`relax::TARGET_DEG`] along the input
    /// surface after the removals, before the fit, to raise their stars' smallest angle
    /// (default `true`; see [`relax`]). Not in the paper. Every move keeps the vertex on the
    /// input surface, the mesh Delaunay and proper, and raises its star's smallest angle;
    /// boundary vertices and vertices on feature edges never move.
    pub relax_angles: bool,
    /// After the fit, move vertices to where the output is farthest from the input (default
    /// `true`; see the module docs, "Vertex exchange"): each exchange puts a vertex on an input
    /// vertex at such a place and removes the cheapest removable vertex elsewhere, so the count
    /// stays the target, the mesh stays Delaunay and its smallest angle does not drop; the step
    /// is kept only when it lowers the measured largest distance, and undone when the exact
    /// distance breaks `max_hausdorff_rel`. Then the same exchanges put vertices at the
    /// circumcentres of faces sharper than `min_angle_deg` (the angle lift; the report's
    /// `angle_lifts`), kept only when the exact distance did not grow. Not in the paper.
    pub exchange_vertices: bool,
    /// With `fit_vertices`, last (after the exchange and the angle lift), move the vertices
    /// around the farthest spots along their normals, each to the offset that lowers the
    /// largest distance of its star (default `true`; see [`polish`]): the least-squares fit
    /// leaves its largest distances on output edges that cut across a ridge or a valley.
    /// Every move passes the fit's checks (Delaunay, angle floor, no fold) and keeps `r`; the
    /// step is undone when the sampled distance ends above its start, and under
    /// `max_hausdorff_rel` when the exact distance at the end breaks the bound. It does not run
    /// above about 95 000 input faces, nor on an output with a CAD fan. Not in the paper.
    pub polish_peaks: bool,
    /// Keep more of a well-shaped input's triangle quality (default `true`; not in the paper):
    /// without a shape bound, when the output's smallest angle is below
    /// [`QUALITY_RETRY_SHARE`] of the input's (at most [`QUALITY_RETRY_MAX_DEG`]) and that is
    /// above `min_angle_deg`, the input is
    /// simplified again with the floor there, and the second output is kept when it reaches
    /// the target with no more NLD edges, has a larger smallest angle and is no farther from
    /// the input (within [`QUALITY_RETRY_TOLERANCE`]; `delta_r` no higher unless below the
    /// angle lift's 1e-3). Otherwise the first output stays. The report's
    /// `quality_retry_floor_deg` and `quality_retry_kept` say what ran. See the module docs,
    /// "The quality retry".
    pub quality_retry: bool,
    /// The removals of a mesh with more vertices than `split_above_vertices` (and than this)
    /// run first on independent pieces of at most this many vertices, in parallel, before the
    /// whole mesh's loop finishes (default [`SPLIT_PIECE_VERTICES`]; 0: never). The pieces
    /// depend on the mesh only, not on the thread count. Not used under `max_hausdorff_rel`.
    /// A tuning and testing knob.
    #[doc(hidden)]
    pub split_piece_vertices: usize,
    /// Meshes of at most this many vertices take the serial loop (default
    /// [`SPLIT_ABOVE_VERTICES`]); see `split_piece_vertices`. A tuning and testing knob.
    #[doc(hidden)]
    pub split_above_vertices: usize,
    /// The most runs again when the exact distance ends above `max_hausdorff_rel` (default
    /// [`BOUND_RETRIES`]; 0: the first run's output, above the bound or not). A testing knob:
    /// the fit's and the relaxation's undo paths are seen on a run that ends above the bound.
    #[doc(hidden)]
    pub bound_retries: usize,
    /// Feature edges added to those `feature_angle_deg` finds, as vertex pairs of the mesh
    /// simplified: the input's feature lines carried through the construction-first run
    /// ([`construct_first`]), where the angle measured again may miss some. Default none.
    #[doc(hidden)]
    pub feature_edges: Vec<(u32, u32)>,
    /// Under a shape bound the insertions are budgeted low (a storm is then run again on the
    /// input made Delaunay first); `true` gives the full budget, for the direct run again when
    /// that fails too. Default `false`.
    #[doc(hidden)]
    pub full_insertion_budget: bool,
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        Self {
            target: Target::default(),
            max_hausdorff_rel: None,
            feature_angle_deg: None,
            lock_boundary: true,
            check_invariants: false,
            trace_every: 100,
            lazy_rekey: false,
            fit_vertices: true,
            min_angle_deg: 10.0,
            relax_angles: true,
            exchange_vertices: true,
            polish_peaks: true,
            quality_retry: true,
            split_piece_vertices: SPLIT_PIECE_VERTICES,
            split_above_vertices: SPLIT_ABOVE_VERTICES,
            bound_retries: BOUND_RETRIES,
            feature_edges: Vec::new(),
            full_insertion_budget: false,
        }
    }
}

/// Why [`simplify`] failed. A run that merely stops short of its target is not an error: the
/// report says so.
#[derive(Debug, thiserror::Error)]
pub enum SimplifyError {
    /// The progress callback asked the run to stop ([`simplify_with_progress`]).
    #[error("cancelled")]
    Cancelled,
    /// An option is out of range.
    #[error("bad option {name}: {reason}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The input has faces and every one is degenerate ([`Mesh::is_all_degenerate`]): there
    /// is no surface. (A mesh without faces has nothing to do and runs.)
    #[error(
        "the mesh has no area: all {faces} faces are degenerate (corners on a line or repeated)"
    )]
    NoArea {
        /// How many faces it has.
        faces: usize,
    },
    /// `check_invariants` found a broken mesh after an edit (a bug).
    #[error("mesh invalid after step {step}: {error}")]
    Invariant {
        /// The queue pop after which the check failed.
        step: usize,
        /// What `validate` found.
        error: ValidationError,
    },
    /// The construction run first under a shape bound failed (see
    /// [`SimplifyReport::constructed_first`]).
    #[error("making the input Delaunay first: {0}")]
    Construct(#[from] crate::delaunay::ConstructError),
    /// `check_invariants` found the tracked NLD count wrong (a bug).
    #[error("tracked {tracked} NLD edges but {counted} are NLD")]
    NldMismatch {
        /// The worker's count.
        tracked: usize,
        /// The recount.
        counted: usize,
    },
}

/// Simplifies `mesh` in place to the target vertex count, keeping it (or making it) Delaunay;
/// see the [module docs](self) for the algorithm and every reading of the paper it makes.
///
/// # Errors
/// [`SimplifyError::BadOption`] for out-of-range options, [`SimplifyError::NoArea`] when every
/// face is degenerate, and the invariant errors when
/// `check_invariants` catches a bug. Not reaching the target is reported, not an error.
///
/// # Example
/// ```
/// use delmesh::generate::icosphere;
/// use delmesh::mesh::Mesh;
/// use delmesh::simplify::{simplify, SimplifyOptions, Target};
///
/// let mut mesh = Mesh::from_indexed(&icosphere(3)).unwrap();
/// let opts = SimplifyOptions { target: Target::Vertices(300), ..Default::default() };
/// let report = simplify(&mut mesh, &opts).unwrap();
/// assert!(report.reached);
/// assert_eq!(mesh.n_vertices(), 300);
/// assert_eq!(report.nld_after, 0);
/// ```
pub fn simplify(mesh: &mut Mesh, opts: &SimplifyOptions) -> Result<SimplifyReport, SimplifyError> {
    simplify_with_progress(mesh, opts, &mut |_| ControlFlow::Continue(()))
}

/// [`simplify`] with a progress callback, called at every trace row (every
/// [`SimplifyOptions::trace_every`] queue pops, and every 200 ms while the pieces run), at the
/// start of each later [`Phase`] and at the end. A callback that returns
/// [`ControlFlow::Break`] stops the run at its next report (a user's Ctrl-C in a front end that
/// cannot kill the process): the result is [`SimplifyError::Cancelled`] and `mesh` is left part
/// way, valid (every edit keeps it manifold) but neither the input nor a finished output.
///
/// A mesh far from the origin (more than 4 bounding-box diagonals) is worked on shifted near
/// it, by a shift that is exact both ways: the vertices the run keeps come back bit for bit.
///
/// # Errors
/// As [`simplify`], and [`SimplifyError::Cancelled`].
pub fn simplify_with_progress(
    mesh: &mut Mesh,
    opts: &SimplifyOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    check_options(opts)?;
    if mesh.is_all_degenerate() {
        return Err(SimplifyError::NoArea {
            faces: mesh.n_faces(),
        });
    }
    let (report, back) =
        crate::mesh::near_origin(mesh, |mesh| run_bounded_or_not(mesh, opts, progress));
    let mut report = report?;
    if let Some(back) = back {
        report.nld_after = back.nld;
        report.reached &= back.nld == 0;
        // The distance measured near the origin, plus the farthest the way back moved a vertex.
        report.hausdorff_rel += back.moved_rel;
        if let Some(bound) = opts.max_hausdorff_rel {
            report.above_bound |= report.hausdorff_rel > bound;
        }
        crate::delaunay::note_way_back(&mut report.stopped_short, back);
    }
    // Growing is the surprise a user needs explained: the Delaunay property comes first.
    if report.vertices_out > report.vertices_in {
        if let Some(why) = &mut report.stopped_short {
            why.push_str(&format!(
                "; the output has more vertices than the input: making it Delaunay took {} \
                 insertions where only {} removals passed",
                report.insertions, report.collapses
            ));
        }
    }
    Ok(report)
}

/// [`simplify_with_progress`] up to the report's words.
fn run_bounded_or_not(
    mesh: &mut Mesh,
    opts: &SimplifyOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    let Some(bound) = opts.max_hausdorff_rel else {
        return unbounded_run(mesh, opts, progress);
    };
    let input = mesh.clone();
    let report = bounded_run(mesh, &input, opts, bound, progress)?;
    // Under a tight bound the loop's insertions on a non-Delaunay input can feed on each other
    // (a perturbed UV sphere's pole fans under 1e-4: 35 031 vertices from 2 522, 4 105 NLD
    // edges left), where the construction's guarded flips and collapses converge. So when the
    // direct run leaves NLD edges or more vertices than the input, the input is also made
    // Delaunay first, and the better output kept.
    let failed = report.nld_after > 0 || report.vertices_out > report.vertices_in;
    if !(failed && report.nld_before > 0 && constructs_first_on_failure(opts)) {
        return Ok(report);
    }
    let better = |a: &SimplifyReport, b: &SimplifyReport| {
        (a.nld_after, a.vertices_out) < (b.nld_after, b.vertices_out)
    };
    let direct = std::mem::replace(mesh, input.clone());
    let other = construct_first(mesh, &input, opts, bound, &report, progress)?;
    let spent = report.time_ms + other.as_ref().map_or(0.0, |o| o.time_ms);
    match other {
        Some(other) if better(&other, &report) => Ok(SimplifyReport {
            time_ms: spent,
            ..other
        }),
        _ if report.nld_after > 0 && !opts.full_insertion_budget => {
            // Neither is Delaunay: the direct run again with the full budget, as before the
            // construction-first run existed.
            *mesh = input.clone();
            let full = SimplifyOptions {
                full_insertion_budget: true,
                ..opts.clone()
            };
            let again = bounded_run(mesh, &input, &full, bound, progress)?;
            if better(&again, &report) {
                Ok(SimplifyReport {
                    time_ms: spent + again.time_ms,
                    ..again
                })
            } else {
                *mesh = direct;
                Ok(SimplifyReport {
                    time_ms: spent + again.time_ms,
                    ..report
                })
            }
        }
        _ => {
            *mesh = direct;
            Ok(SimplifyReport {
                time_ms: spent,
                ..report
            })
        }
    }
}

/// The share of the input's smallest angle that the quality retry keeps
/// ([`SimplifyOptions::quality_retry`]). Measured on the shared meshes whose input is
/// well-shaped (docs/simplification.md, "The quality retry"): 0.75 kept fandisk's retries at
/// 13.9 and 11.2 degrees (the second run farther at 20%), 0.8 at 15.2 degrees both.
pub const QUALITY_RETRY_SHARE: f64 = 0.8;

/// The highest floor the quality retry asks for, in degrees: the benchmark's mark of a poor
/// triangle (bench/simplify/results.md, "< 15 deg %"). An output whose smallest angle is above it
/// is well-shaped whatever the input's was (an icosphere's 54-degree input would otherwise ask
/// for 43 degrees, and a second run that is never kept).
pub const QUALITY_RETRY_MAX_DEG: f64 = 15.0;

/// How much farther from the input (relative Hausdorff distance) the quality retry's output
/// may be and still be kept: the greedy order moves the distance by more than this between
/// nearby floors, so 1% is "no farther" at the precision the floor can choose.
pub const QUALITY_RETRY_TOLERANCE: f64 = 0.01;

/// [`worker::run`] without a shape bound, then the quality retry when it applies
/// ([`SimplifyOptions::quality_retry`]).
fn unbounded_run(
    mesh: &mut Mesh,
    opts: &SimplifyOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    // The run takes the input's arrays anyway; kept, they rebuild the input for the retry (the
    // same mesh as `mesh` when it was built from arrays), at no cost where none runs.
    let t0 = std::time::Instant::now();
    let input = mesh.to_indexed();
    let first = worker::run_on(mesh, &input, t0, opts, None, progress)?;
    let floor = (QUALITY_RETRY_SHARE * first.min_angle_before_deg).min(QUALITY_RETRY_MAX_DEG);
    // Only a floor above the option's can change the removals (0 turns the floor off).
    let applies = opts.quality_retry && opts.min_angle_deg > 0.0 && floor > opts.min_angle_deg;
    if !(applies && first.reached && first.min_angle_after_deg < floor) {
        return Ok(first);
    }
    let t1 = std::time::Instant::now();
    let Ok(rebuilt) = Mesh::from_indexed(&input) else {
        // (Not seen: the arrays of a built mesh build again.) No retry then.
        return Ok(first);
    };
    let first_mesh = std::mem::replace(mesh, rebuilt);
    let retry_opts = SimplifyOptions {
        min_angle_deg: floor,
        ..opts.clone()
    };
    let second = worker::run_on(mesh, &input, t1, &retry_opts, None, progress)?;
    let time_ms = first.time_ms + second.time_ms;
    let kept = retry_is_kept(&first, &second);
    if !kept {
        *mesh = first_mesh;
    }
    Ok(SimplifyReport {
        time_ms,
        quality_retry_floor_deg: Some(floor),
        quality_retry_kept: kept,
        ..if kept { second } else { first }
    })
}

/// Whether the quality retry's report `second` is kept over the first run's `first`: the target
/// reached with no more NLD edges, a larger smallest angle, no farther from the input than
/// [`QUALITY_RETRY_TOLERANCE`] allows, and `delta_r` no higher than the first's unless below
/// the angle lift's [`exchange::LIFT_DELTA_R`].
fn retry_is_kept(first: &SimplifyReport, second: &SimplifyReport) -> bool {
    let delta_r_kept = match (first.delta_r, second.delta_r) {
        (Some(a), Some(b)) => b <= a.max(exchange::LIFT_DELTA_R),
        (None, None) => true,
        _ => false,
    };
    second.reached
        && second.nld_after <= first.nld_after
        && second.min_angle_after_deg > first.min_angle_after_deg
        && second.hausdorff_rel <= first.hausdorff_rel * (1.0 + QUALITY_RETRY_TOLERANCE)
        && delta_r_kept
}

/// Whether a run that fails under `opts` is tried again on the input made Delaunay by the
/// construction first: under a shape bound (see [`construct_first`]).
pub(crate) fn constructs_first_on_failure(opts: &SimplifyOptions) -> bool {
    opts.max_hausdorff_rel.is_some()
}

/// Under `opts`, the direct run's insertions are budgeted low: a failure is run again from the
/// constructed input, and with the full budget when that fails too.
pub(crate) fn budgets_for_a_retry(opts: &SimplifyOptions) -> bool {
    constructs_first_on_failure(opts) && !opts.full_insertion_budget
}

/// [`worker::run`] on `mesh` (a copy of `input`) under the shape bound `bound`, run again from
/// `input` while the exact distance ends above it.
fn bounded_run(
    mesh: &mut Mesh,
    input: &Mesh,
    opts: &SimplifyOptions,
    bound: f64,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<SimplifyReport, SimplifyError> {
    // The shape bound's per-face estimate is not a proof: on non-Delaunay inputs (bunny.off,
    // decimated-knight.off) the exact distance at the end came out up to 30% above it. Then
    // the run starts again from the input with the removals' estimate held to a bound lowered
    // by the overshoot; the fit, the relaxation and the exchanges are still judged by `bound`.
    let mut report = worker::run(mesh, opts, None, progress)?;
    let mut removal_bound = bound;
    let mut time_ms = report.time_ms;
    let mut retries = 0;
    while above(report.hausdorff_rel, bound) && removal_bound > 0.0 && retries < opts.bound_retries
    {
        removal_bound *= BOUND_RETRY_MARGIN * bound / report.hausdorff_rel;
        *mesh = input.clone();
        report = worker::run(mesh, opts, Some(removal_bound), progress)?;
        time_ms += report.time_ms;
        retries += 1;
    }
    report.time_ms = time_ms;
    report.bound_retries = retries;
    report.above_bound = above(report.hausdorff_rel, bound);
    Ok(report)
}

/// Whether a measured distance (fraction of the diagonal) is above the shape bound by more than
/// rounding: an output equal to its input measures about 1e-16 (`--max-hausdorff 0`).
fn above(hausdorff_rel: f64, bound: f64) -> bool {
    hausdorff_rel > bound + 1e-12
}

/// Under a shape bound, an output whose sampled distance is above this share of the bound is
/// measured again by the certified distance ([`crate::metrics::certified_hausdorff`]), which
/// then decides: on the 40 outputs of the simplification benchmark (ours and three QEM tools'),
/// the sampled distance was at least 0.71 of the certified one, and on CAD fans far below any
/// bound the certified one costs seconds per measurement without converging.
pub const CERTIFY_ABOVE_SHARE: f64 = 0.5;

/// The fraction of the shape bound the construction may spend making the input Delaunay
/// before the simplification spends the rest (`construct_first`).
pub const CONSTRUCT_FIRST_SHARE: f64 = 0.5;

/// `mesh` (a copy of `input`) made Delaunay by the construction under `CONSTRUCT_FIRST_SHARE` of
/// `bound`, then simplified to the direct run's target under what is left of it, and measured
/// against the input; `None` when the construction leaves NLD edges. The report speaks of
/// the input: its counts, `nld_before`, and the construction's edits added to the run's.
fn construct_first(
    mesh: &mut Mesh,
    input: &Mesh,
    opts: &SimplifyOptions,
    bound: f64,
    direct: &SimplifyReport,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Option<SimplifyReport>, SimplifyError> {
    let t0 = std::time::Instant::now();
    // The construction never moves a boundary vertex, but knows nothing of feature edges: their
    // vertices are pinned (`ConstructOptions::pinned`), so every feature line stays, split at
    // most.
    let pinned: Vec<VertexId> = opts
        .feature_angle_deg
        .map(|deg| {
            let mut v: Vec<VertexId> = worker::feature_pairs(input, deg)
                .iter()
                .flat_map(|&(a, b)| [VertexId(a), VertexId(b)])
                .collect();
            v.sort_unstable_by_key(|x| x.0);
            v.dedup();
            v
        })
        .unwrap_or_default();
    let construct_opts = crate::delaunay::ConstructOptions {
        max_hausdorff_rel: CONSTRUCT_FIRST_SHARE * bound,
        check_invariants: opts.check_invariants,
        pinned,
        ..Default::default()
    };
    let built = crate::delaunay::construct_with_progress(mesh, &construct_opts, &mut |p| {
        progress(Progress {
            phase: Phase::Constructing,
            step: p.pops,
            vertices: p.vertices,
            target: direct.target,
            nld_edges: direct.nld_before,
        })
    })
    .map_err(|e| match e {
        crate::delaunay::ConstructError::Cancelled => SimplifyError::Cancelled,
        other => other.into(),
    })?;
    if built.nld_after > 0 {
        return Ok(None);
    }
    // The removals would find the features again on the constructed mesh, where flips and
    // collapses beside a feature line change its faces' normals: the input's lines are carried
    // over instead, as the chains of edges along each input feature edge (split at most), and
    // a line no chain follows any more refuses the run.
    let mut feature_edges = Vec::new();
    if let Some(deg) = opts.feature_angle_deg {
        let segments: Vec<[DVec3; 2]> = worker::feature_pairs(input, deg)
            .iter()
            .map(|&(a, b)| [input.position(VertexId(a)), input.position(VertexId(b))])
            .collect();
        match worker::edges_along(mesh, &segments) {
            Some(edges) => feature_edges = edges,
            None => return Ok(None),
        }
    }
    let diag_in = input.bounding_box_diagonal();
    let diag_built = mesh.bounding_box_diagonal();
    // The triangle inequality: within what is left, the output stays within `bound` of the
    // input (up to the measurements' sampling, which the final one below checks).
    let spent = built.hausdorff_rel.unwrap_or(CONSTRUCT_FIRST_SHARE * bound);
    let rest = ((bound - spent) * diag_in / diag_built).max(0.0);
    let construct_ms = t0.elapsed().as_secs_f64() * 1e3;
    let run_opts = SimplifyOptions {
        target: Target::Vertices(direct.target),
        max_hausdorff_rel: Some(rest),
        feature_edges,
        ..opts.clone()
    };
    let built_mesh_copy = mesh.clone();
    let mut report = bounded_run(mesh, &built_mesh_copy, &run_opts, rest, progress)?;
    let t1 = std::time::Instant::now();
    let cmp = crate::metrics::compare(
        &mesh.to_indexed(),
        &input.to_indexed(),
        &crate::metrics::CompareOptions::default(),
    );
    report.hausdorff_rel = cmp.hausdorff_rel;
    report.delta_r = cmp.delta_r;
    report.above_bound = above(cmp.hausdorff_rel, bound);
    report.measure_ms += t1.elapsed().as_secs_f64() * 1e3;
    report.time_ms += construct_ms;
    report.vertices_in = direct.vertices_in;
    report.nld_before = direct.nld_before;
    report.min_angle_before_deg = direct.min_angle_before_deg;
    report.insertions += built.insertions;
    report.collapses += built.collapses;
    report.flips += built.flips;
    report.constructed_first = true;
    Ok(Some(report))
}

/// The most runs again from the input when the exact distance ends above `max_hausdorff_rel`
/// (the default of [`SimplifyOptions::bound_retries`]).
pub const BOUND_RETRIES: usize = 3;
/// Each run again lowers the estimate's bound by the overshoot and this factor.
pub const BOUND_RETRY_MARGIN: f64 = 0.9;

/// Checks the options alone, as [`simplify`] does first (front ends call it before reading a
/// mesh).
///
/// # Errors
/// [`SimplifyError::BadOption`] naming the first option out of range.
pub fn check_options(opts: &SimplifyOptions) -> Result<(), SimplifyError> {
    if let Target::Ratio(r) = opts.target {
        if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
            return Err(SimplifyError::BadOption {
                name: "target",
                reason: format!("{r} is not in [0, 1]"),
            });
        }
    }
    if let Some(h) = opts.max_hausdorff_rel {
        if !(h.is_finite() && h >= 0.0) {
            return Err(SimplifyError::BadOption {
                name: "max_hausdorff_rel",
                reason: format!("{h} is not a finite non-negative number"),
            });
        }
    }
    if !(opts.min_angle_deg.is_finite() && (0.0..=30.0).contains(&opts.min_angle_deg)) {
        return Err(SimplifyError::BadOption {
            name: "min_angle_deg",
            reason: format!("{} is not in [0, 30]", opts.min_angle_deg),
        });
    }
    if let Some(a) = opts.feature_angle_deg {
        if !(a.is_finite() && a > 0.0 && a < 180.0) {
            return Err(SimplifyError::BadOption {
                name: "feature_angle_deg",
                reason: format!("{a} is not in (0, 180)"),
            });
        }
    }
    Ok(())
}
