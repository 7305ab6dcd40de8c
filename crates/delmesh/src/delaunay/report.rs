//! What a construction did, and the O(n) mesh statistics it is measured with.

use crate::geom::{is_nld, opposite_angle_sum, signed_volume, triangle_angles, triangle_area};
use crate::mesh::Mesh;
use serde::Serialize;

/// What [`construct`](super::construct) did and what the mesh looks like before and after.
///
/// Angles are in degrees; `*_rel` distances are fractions of the input's bounding-box
/// diagonal, and `*_change_rel` values are `(after - before) / before`.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct ConstructReport {
    /// Live vertices before.
    pub vertices_in: usize,
    /// Live vertices after.
    pub vertices_out: usize,
    /// Live faces before.
    pub faces_in: usize,
    /// Live faces after.
    pub faces_out: usize,
    /// Edges split (improved vertex inserting, paper section 3.2).
    pub insertions: usize,
    /// Narrow triangles collapsed (apex merged onto the split edge, paper section 3.2).
    pub collapses: usize,
    /// NLD edges flipped (a documented deviation): coplanar ones (the surface is unchanged)
    /// plus the near-coplanar ones counted in `near_coplanar_flips`.
    pub flips: usize,
    /// Of `flips`, those between non-coplanar triangles, taken because the flip moves the
    /// surface by less than the shape guard (measured against the input surface).
    pub near_coplanar_flips: usize,
    /// Of `collapses`, those of the sliver pass run once the queue is empty
    /// ([`super::ConstructOptions::collapse_slivers`]).
    pub sliver_collapses: usize,
    /// Entries taken off the queue, stale ones included.
    pub queue_pops: usize,
    /// NLD edges that could not be split: shorter than the split floor, degenerate triangles,
    /// or a refused edit. They are counted again in `nld_after` if still NLD at the end.
    pub stuck: usize,
    /// Narrow-triangle collapses refused by the shape guard (the edge was split instead).
    pub guard_refusals: usize,
    /// Interior edges whose opposite angles sum to more than `pi + 1e-9`, before.
    pub nld_before: usize,
    /// The same, after (0 when [`ConstructReport::is_complete`]).
    pub nld_after: usize,
    /// Smallest triangle angle before.
    pub min_angle_before_deg: f64,
    /// Smallest triangle angle after.
    pub min_angle_after_deg: f64,
    /// Fraction of triangles with an angle under 5 degrees, before.
    pub frac_below_5_before: f64,
    /// The same, after.
    pub frac_below_5_after: f64,
    /// The largest opposite-angle sum of an interior edge, after (at most 180 + 1e-9 rad
    /// worth when complete).
    pub max_angle_sum_after_deg: f64,
    /// Symmetric Hausdorff distance between output and input, over the input's bounding-box
    /// diagonal; `None` when not measured ([`ConstructOptions::measure_hausdorff`](super::ConstructOptions::measure_hausdorff)).
    pub hausdorff_rel: Option<f64>,
    /// The shape guard's own bound on the distance moved, accumulated per vertex, as a fraction
    /// of the diagonal: an estimate, always measured.
    pub guard_error_rel: f64,
    /// Relative volume change; `None` for open meshes or zero input volume.
    pub volume_change_rel: Option<f64>,
    /// Relative surface area change.
    pub area_change_rel: f64,
    /// The narrow-triangle threshold `delta` used, in mesh units (0 = collapses off).
    pub delta: f64,
    /// The split floor used: edges shorter than this are never split.
    pub split_floor: f64,
    /// Why the construction stopped before the queue was empty, if it did.
    pub stopped_short: Option<String>,
    /// Wall time of the construction itself, in milliseconds (without the before/after
    /// statistics and the Hausdorff measurement).
    pub time_ms: f64,
    /// Wall time of the statistics and the Hausdorff measurement, in milliseconds.
    pub measure_ms: f64,
}

impl ConstructReport {
    /// One line: `"N verts -> M verts, K NLD -> 0, in t ms"`, plus what stopped it short.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} verts -> {} verts, {} NLD -> {}, {} insertions, {} collapses, {} flips, in {:.1} ms",
            self.vertices_in,
            self.vertices_out,
            self.nld_before,
            self.nld_after,
            self.insertions,
            self.collapses,
            self.flips,
            self.time_ms
        );
        if let Some(h) = self.hausdorff_rel {
            s.push_str(&format!(", Hausdorff {:.2e} of bbox diagonal", h));
        }
        if let Some(why) = &self.stopped_short {
            s.push_str(&format!(" (stopped short: {why})"));
        }
        s
    }

    /// Whether the output is a Delaunay mesh: no bound was hit and no NLD edge is left.
    pub fn is_complete(&self) -> bool {
        self.stopped_short.is_none() && self.nld_after == 0
    }
}

/// Called every few thousand queue pops, for progress bars.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Queue pops so far.
    pub pops: usize,
    /// Entries in the queue (stale ones included).
    pub queue_len: usize,
    /// Live vertices now.
    pub vertices: usize,
}

/// O(n) statistics of a mesh, computed in one pass over faces and one over edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stats {
    pub nld: usize,
    pub min_angle_deg: f64,
    pub frac_below_5: f64,
    pub max_angle_sum_deg: f64,
    pub volume: f64,
    pub area: f64,
    pub closed: bool,
}

pub(crate) fn stats(mesh: &Mesh) -> Stats {
    let five = 5f64.to_radians();
    let (mut min_angle, mut below, mut volume, mut area) = (f64::INFINITY, 0usize, 0.0, 0.0);
    for f in mesh.faces() {
        let [a, b, c] = mesh.face_positions(f);
        let m = triangle_angles(a, b, c)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        min_angle = min_angle.min(m);
        below += usize::from(m < five);
        volume += signed_volume(a, b, c);
        area += triangle_area(a, b, c);
    }
    let (mut nld, mut max_sum) = (0usize, 0f64);
    let mut closed = true;
    for e in mesh.edges() {
        match edge_angle_sum(mesh, e) {
            Some(s) => {
                nld += usize::from(is_nld(s));
                max_sum = max_sum.max(s);
            }
            None => closed = false,
        }
    }
    let n = mesh.n_faces();
    Stats {
        nld,
        min_angle_deg: if n > 0 { min_angle.to_degrees() } else { 0.0 },
        frac_below_5: if n > 0 { below as f64 / n as f64 } else { 0.0 },
        max_angle_sum_deg: max_sum.to_degrees(),
        volume,
        area,
        closed,
    }
}

/// The opposite-angle sum of an interior edge; `None` on the boundary.
#[inline]
pub(crate) fn edge_angle_sum(mesh: &Mesh, e: crate::mesh::EdgeId) -> Option<f64> {
    let h = e.halfedge(0);
    let k = mesh.opposite_vertex(h)?;
    let g = mesh.opposite_vertex(h.twin())?;
    Some(opposite_angle_sum(
        mesh.position(mesh.tail(h)),
        mesh.position(mesh.head(h)),
        mesh.position(k),
        mesh.position(g),
    ))
}

/// `sin(alpha + beta)` below this proves an edge's sum is within 1e-7 rad of pi or beyond.
const CLEARLY_LD_SIN: f64 = 1e-7;

/// The opposite-angle sum of interior edge `e` if it is NLD, `None` if it is Delaunay or on
/// the boundary. Most edges are clearly Delaunay: `sin(alpha + beta) >= 1e-7` (from cross and
/// dot products, no `atan2`) proves the sum is below `pi - 1e-7`; only the others get the exact
/// [`opposite_angle_sum`], so the answer is always that of [`is_nld`].
#[inline]
pub(crate) fn nld_sum(mesh: &Mesh, e: crate::mesh::EdgeId) -> Option<f64> {
    let h = e.halfedge(0);
    let k = mesh.opposite_vertex(h)?;
    let g = mesh.opposite_vertex(h.twin())?;
    let (pi, pj) = (mesh.position(mesh.tail(h)), mesh.position(mesh.head(h)));
    let (pk, pg) = (mesh.position(k), mesh.position(g));
    let (u, w) = (pi - pk, pj - pk);
    let (u2, w2) = (pi - pg, pj - pg);
    let (ck, dk) = (u.cross(w).length(), u.dot(w));
    let (cg, dg) = (u2.cross(w2).length(), u2.dot(w2));
    let scale =
        (u.length_squared() * w.length_squared() * u2.length_squared() * w2.length_squared())
            .sqrt();
    if ck * dg + dk * cg >= CLEARLY_LD_SIN * scale {
        return None;
    }
    let sum = opposite_angle_sum(pi, pj, pk, pg);
    is_nld(sum).then_some(sum)
}
