//! What a simplification run did: [`SimplifyReport`], its trace (the paper's Figure 11) and the
//! progress callback's payload.

use serde::Serialize;

/// One row of the trace: the state after `step` queue pops (paper Figure 11 plots `vertices`
/// and `nld_edges` against the step).
#[derive(Serialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceRow {
    /// Queue pops so far.
    pub step: usize,
    /// Live vertices.
    pub vertices: usize,
    /// NLD edges.
    pub nld_edges: usize,
}

/// What a run is doing when it reports [`Progress`]: the phases in their order. On large CAD
/// meshes the phases after the removals take seconds each, with the vertex count unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Phase {
    /// Under a shape bound, when the direct run left NLD edges: the input made Delaunay first
    /// (`step` counts the construction's queue pops, `nld_edges` is the input's count).
    Constructing,
    /// The removal loop (and its insertions), the pieces' loops included.
    Removing,
    /// The tangential relaxation (`SimplifyOptions::relax_angles`).
    Relaxing,
    /// The vertex fit (`SimplifyOptions::fit_vertices`).
    Fitting,
    /// The vertex exchange (`SimplifyOptions::exchange_vertices`).
    Exchanging,
    /// The peak polish (`SimplifyOptions::polish_peaks`).
    Polishing,
    /// The final exact measurement against the input (NLD edges, `delta_r`, Hausdorff).
    Measuring,
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Phase::Constructing => "making the input Delaunay",
            Phase::Removing => "removing",
            Phase::Relaxing => "relaxing angles",
            Phase::Fitting => "fitting vertices",
            Phase::Exchanging => "exchanging vertices",
            Phase::Polishing => "polishing peaks",
            Phase::Measuring => "measuring",
        })
    }
}

/// The progress callback's payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// The phase the run is in (each later phase is reported once, when it starts).
    pub phase: Phase,
    /// Queue pops so far.
    pub step: usize,
    /// Live vertices.
    pub vertices: usize,
    /// The target vertex count.
    pub target: usize,
    /// NLD edges.
    pub nld_edges: usize,
}

/// What [`super::simplify`] did.
#[derive(Serialize, Clone, Debug)]
pub struct SimplifyReport {
    /// Vertices of the input.
    pub vertices_in: usize,
    /// Vertices of the output.
    pub vertices_out: usize,
    /// The target vertex count.
    pub target: usize,
    /// Whether the output has exactly `target` vertices and no NLD edge.
    pub reached: bool,
    /// Why the run stopped before reaching the target (`None` when it reached it).
    pub stopped_short: Option<String>,
    /// Vertices removed (improved vertex collapsing).
    pub collapses: usize,
    /// Vertices inserted on NLD edges (improved vertex inserting).
    pub insertions: usize,
    /// NLD edges between coplanar triangles flipped instead of split (the construction's
    /// coplanar flip; the surface does not move).
    pub flips: usize,
    /// The quality floor the removals kept, in degrees: no removal made a triangle sharper
    /// than both this and its star's own sharpest. [`super::SimplifyOptions::min_angle_deg`],
    /// or lower when the soft floor took removals below it (then the sharpest angle of their
    /// patches; see `floor_breaks`) or, as a last resort when every vertex was blocked above
    /// the target, the floor was halved (twice, then turned off). Never lower than the option
    /// under a shape bound (`max_hausdorff_rel`), where the floor is hard. The output's own
    /// smallest angle is `min_angle_after_deg` (the relaxation usually raises it again).
    pub min_angle_floor_deg: f64,
    /// Removals the soft quality floor deferred (queued at a penalised key instead of refused).
    pub floor_deferrals: usize,
    /// Removals taken below the quality floor (deferred ones that came back up).
    pub floor_breaks: usize,
    /// Queue pops.
    pub steps: usize,
    /// Vertex evaluations that refused removal because no Delaunay patch passed the 3D checks
    /// (a vertex refused, changed and refused again counts twice).
    pub refused_patch: usize,
    /// Vertex evaluations that refused removal by the shape bound (`max_hausdorff_rel`).
    pub refused_hausdorff: usize,
    /// Vertices that could never be removed: boundary vertices (when locked) and feature corners.
    pub locked: usize,
    /// NLD edges of the input.
    pub nld_before: usize,
    /// NLD edges of the output (interior edges whose opposite angles sum above `pi + 1e-9`).
    pub nld_after: usize,
    /// Smallest triangle angle of the input, in degrees.
    pub min_angle_before_deg: f64,
    /// Smallest triangle angle of the output, in degrees.
    pub min_angle_after_deg: f64,
    /// `|r_out - r_in| / r_in` for `r` = surface area / volume (paper section 4.1, Table 1);
    /// `None` for meshes with a boundary, whose volume is not defined.
    pub delta_r: Option<f64>,
    /// Symmetric Hausdorff distance between input and output, as a fraction of the input's
    /// bounding-box diagonal, measured at the end: sampled ([`crate::metrics::compare`]'s
    /// estimate, a lower bound), and under a shape bound, once that is above
    /// [`super::CERTIFY_ABOVE_SHARE`] of the bound, certified
    /// ([`crate::metrics::certified_hausdorff`]: its upper bound where it converged).
    pub hausdorff_rel: f64,
    /// Wall time of the simplification itself, in milliseconds, relaxation and vertex fitting
    /// included.
    pub time_ms: f64,
    /// Wall time of the removal loop, in milliseconds (part of `time_ms`): from the input's
    /// set-up to the end of the loop, the pieces' phase included.
    pub loop_ms: f64,
    /// How many independent pieces the removals first ran on, in parallel, before the whole
    /// mesh's loop (see [`super::SimplifyOptions::split_piece_vertices`]); 0: the whole
    /// mesh's loop alone.
    pub pieces: usize,
    /// Wall time of the pieces' phase (partition, pieces' loops, stitching), in milliseconds
    /// (part of `loop_ms`; 0 without pieces).
    pub pieces_ms: f64,
    /// Vertex exchanges kept ([`super::SimplifyOptions::exchange_vertices`]): each inserted a
    /// vertex where the output was farthest from the input and removed the cheapest removable
    /// vertex elsewhere; 0 without it or when no round lowered the distance.
    pub exchanges: usize,
    /// Wall time of the exchange step, in milliseconds (part of `time_ms`).
    pub exchange_ms: f64,
    /// Vertices moved by the peak polish ([`super::SimplifyOptions::polish_peaks`]); 0
    /// without it or when it was undone.
    pub polish_moved: usize,
    /// Wall time of the peak polish, in milliseconds (part of `time_ms`).
    pub polish_ms: f64,
    /// Whether the peak polish was undone: the simplifier's sampled distance ended above its
    /// start, or the output was above `max_hausdorff_rel` with it.
    pub polish_reverted: bool,
    /// Angle lifts kept (with [`super::SimplifyOptions::exchange_vertices`] and a quality
    /// floor): exchanges that replaced a face sharper than the floor by inserting a vertex at
    /// its circumcentre and removed the cheapest removable vertex elsewhere; 0 when no face
    /// was below the floor, none could be lifted, or the lift was undone because the output
    /// ended farther from the input.
    pub angle_lifts: usize,
    /// Wall time of the angle lift, in milliseconds (part of `time_ms`).
    pub lift_ms: f64,
    /// Runs made again from the input, with the shape bound's estimate lowered, because the
    /// exact distance at the end was above `max_hausdorff_rel` (at most
    /// [`super::BOUND_RETRIES`]; `time_ms` counts every run). This report is the last run's.
    pub bound_retries: usize,
    /// The floor (degrees) of the quality retry, when one ran
    /// ([`super::SimplifyOptions::quality_retry`]): the run again from the input with the
    /// floor at [`super::QUALITY_RETRY_SHARE`] of the input's smallest angle, because the first
    /// output lost more than that. `None` when none ran.
    pub quality_retry_floor_deg: Option<f64>,
    /// Whether this report and the output are the quality retry's (kept when it reached the
    /// target with no more NLD edges, a larger smallest angle, and no more distance or
    /// `delta_r`; see [`super::SimplifyOptions::quality_retry`]). `time_ms` counts both runs.
    pub quality_retry_kept: bool,
    /// Whether `hausdorff_rel` is still above `max_hausdorff_rel` after the runs again (the
    /// Delaunay property's insertions alone can move the surface that far).
    pub above_bound: bool,
    /// Whether the output comes from the input made Delaunay by the construction first (the
    /// paper's Algorithm 1, under half the shape bound), then simplified under the rest: tried
    /// under `max_hausdorff_rel` when the direct run left NLD edges or more vertices than the
    /// input, and kept when it leaves fewer NLD edges, or as few and fewer vertices. The
    /// counts (`insertions`, `collapses`, `flips`, `time_ms`) include the construction's.
    pub constructed_first: bool,
    /// Vertices moved off their input position by the vertex fitting
    /// ([`super::SimplifyOptions::fit_vertices`]); 0 without it or when it was undone.
    pub fit_moved: usize,
    /// Wall time of the vertex fitting, in milliseconds (part of `time_ms`).
    pub fit_ms: f64,
    /// Whether the fit was undone: its own distance estimate got worse, or the exact Hausdorff
    /// distance measured at the end exceeded `max_hausdorff_rel`.
    pub fit_reverted: bool,
    /// Whether the fit found the output already on the input (every input vertex within 1e-7
    /// of the bounding-box diagonal of the output, and four points of every output face as
    /// close to the input: CAD parts whose removals were all coplanar) and skipped itself and
    /// the exchange.
    pub fit_on_input: bool,
    /// Vertices moved by the tangential relaxation ([`super::SimplifyOptions::relax_angles`]);
    /// 0 without it or when it was undone.
    pub relax_moved: usize,
    /// Wall time of the relaxation, in milliseconds (part of `time_ms`).
    pub relax_ms: f64,
    /// Smallest triangle angle just before the relaxation, in degrees (after the removals;
    /// without the relaxation both fields hold that angle).
    pub relax_min_angle_before_deg: f64,
    /// Smallest triangle angle just after the relaxation, in degrees (before the fit).
    pub relax_min_angle_after_deg: f64,
    /// Whether the relaxation was undone because the exact Hausdorff distance measured at the
    /// end exceeded `max_hausdorff_rel` even without the fit.
    pub relax_reverted: bool,
    /// Wall time of the final measurements (NLD recount, angles, r, Hausdorff), in milliseconds.
    pub measure_ms: f64,
    /// The trace: one row every `trace_every` pops, plus the first and the last.
    pub trace: Vec<TraceRow>,
}

impl SimplifyReport {
    /// A one-line summary: `"N verts -> M verts (target T), K NLD -> L, in t ms"`, followed by
    /// why it stopped short when it did.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} verts -> {} verts (target {}), {} NLD -> {}, in {:.0} ms",
            self.vertices_in,
            self.vertices_out,
            self.target,
            self.nld_before,
            self.nld_after,
            self.time_ms
        );
        if self.constructed_first {
            s.push_str(&format!(
                "; the input was made Delaunay first ({} insertions, {} collapses and {} flips in all)",
                self.insertions, self.collapses, self.flips
            ));
        }
        if let Some(floor) = self.quality_retry_floor_deg {
            s.push_str(&format!(
                "; simplified again with a {floor:.1}-degree quality floor ({})",
                if self.quality_retry_kept {
                    "kept"
                } else {
                    "not kept: the first output was as good"
                }
            ));
        }
        if let Some(why) = &self.stopped_short {
            s.push_str("; stopped short: ");
            s.push_str(why);
        }
        if self.above_bound {
            s.push_str(&format!(
                "; above the shape bound: Hausdorff {:.3e} of the diagonal after {} runs",
                self.hausdorff_rel,
                self.bound_retries + 1
            ));
        }
        s
    }
}
