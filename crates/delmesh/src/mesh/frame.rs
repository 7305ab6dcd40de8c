//! A mesh far from the origin is worked on near it. Georeferenced scans and parts placed in an
//! assembly sit millions of their own sizes from the origin, where sums of products of
//! coordinates (volumes about the origin, their gradients) lose most of their digits: the
//! bunny moved to UTM-like coordinates (4e6 m) came out of `simplify` with `delta_r` 0.0098
//! instead of 0.0002. [`near_origin`] shifts such a mesh by a vector chosen so that the shift
//! and its inverse are exact for every input coordinate: the vertices a run keeps come back
//! bit for bit.

use super::{Mesh, VertexId};
use crate::delaunay::single_precision;
use crate::geom::DVec3;
use crate::IndexedMesh;

/// An axis is shifted when its box centre is farther from 0 than this many bounding-box
/// diagonals (a loss of about two bits and more); nearer, the run is left as it is.
const FAR_DIAGONALS: f64 = 4.0;

/// The shift that brings `points` near the origin: per axis whose box centre is more than
/// [`FAR_DIAGONALS`] diagonals from 0, that centre rounded to a multiple of the spacing of
/// `f64`s at the axis' largest magnitude; 0 on the other axes.
///
/// Exact both ways: on a shifted axis every coordinate `x` has the shift's sign and
/// `|x| > 3.5 * extent >= |x - shift|`, and `x` and the shift are both multiples of the
/// spacing at `x`, so `x - shift` is a representable multiple of it and `(x - shift) + shift`
/// is `x` again.
pub(crate) fn origin_shift(points: impl IntoIterator<Item = DVec3>) -> DVec3 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let diag = (hi - lo).length();
    if !(diag.is_finite() && diag > 0.0) {
        return DVec3::ZERO;
    }
    let axis = |lo: f64, hi: f64| {
        let centre = 0.5 * lo + 0.5 * hi;
        if centre.abs() <= FAR_DIAGONALS * diag {
            return 0.0;
        }
        let largest = lo.abs().max(hi.abs());
        // The power of two at or below `largest`, times 2^-52: the spacing there.
        let spacing = f64::from_bits(largest.to_bits() & 0x7ff0_0000_0000_0000) * f64::EPSILON;
        (centre / spacing).round() * spacing
    };
    DVec3::new(axis(lo.x, hi.x), axis(lo.y, hi.y), axis(lo.z, hi.z))
}

/// `m` with `by` added to every position.
pub(crate) fn shifted(m: &IndexedMesh, by: DVec3) -> IndexedMesh {
    IndexedMesh {
        positions: m
            .positions
            .iter()
            .map(|p| (DVec3::from_array(*p) + by).to_array())
            .collect(),
        triangles: m.triangles.clone(),
    }
}

impl Mesh {
    /// [`origin_shift`] of the live vertices.
    pub(crate) fn origin_shift(&self) -> DVec3 {
        origin_shift(self.vertices().map(|v| self.position(v)))
    }

    /// Adds `by` to every live vertex's position.
    pub(crate) fn translate(&mut self, by: DVec3) {
        let live: Vec<_> = self.vertices().collect();
        for v in live {
            self.set_position(v, self.position(v) + by);
        }
    }
}

/// What the way back from near the origin did ([`near_origin`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BackInPlace {
    /// NLD edges of the mesh in its own coordinates, the ones its user gets.
    pub nld: usize,
    /// Of those, the edges the rounding back made NLD and no mend fixed.
    pub tipped: usize,
    /// The farthest a vertex moved from where the work left it (the rounding, a mend's
    /// nudge), as a fraction of the bounding-box diagonal before the work: no point of the
    /// surface moved farther.
    pub moved_rel: f64,
}

/// Runs `work` on `mesh` shifted by [`Mesh::origin_shift`], then shifts it back, whatever
/// `work` returned (an error leaves the mesh where it was found too); with what the way back
/// did, when the mesh was shifted.
///
/// The vertices `work` kept come back bit for bit; the ones it placed are rounded to the
/// coarser `f64`s out there, which can tip a nearly cocircular edge over `pi + 1e-9` (a
/// bunny's construction 4e6 from the origin: 1 edge) or back under it. The tipped edges are
/// mended as the single-precision output is (a flip within the rounding's distance, or a
/// vertex moved by a few `f64` steps; `delaunay::single_precision`), and the NLD edges counted
/// again where the user gets them.
pub(crate) fn near_origin<T>(
    mesh: &mut Mesh,
    work: impl FnOnce(&mut Mesh) -> T,
) -> (T, Option<BackInPlace>) {
    let shift = mesh.origin_shift();
    if shift == DVec3::ZERO {
        return (work(mesh), None);
    }
    let diag = mesh.bounding_box_diagonal();
    mesh.translate(-shift);
    let out = work(mesh);
    let was = single_precision::nld_pairs(mesh);
    let left: Vec<(VertexId, DVec3)> = mesh.vertices().map(|v| (v, mesh.position(v))).collect();
    mesh.translate(shift);
    let mended = single_precision::mend_f64_rounding(mesh, &was);
    // `x - shift` is exact out there, so the distances are the ones near the origin.
    let moved = left
        .iter()
        .map(|&(v, p)| ((mesh.position(v) - shift) - p).length())
        .fold(0.0, f64::max);
    let back = BackInPlace {
        nld: single_precision::nld_pairs(mesh).len(),
        tipped: mended.nld_left,
        moved_rel: moved / diag,
    };
    (out, Some(back))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron_at(offset: [f64; 3], size: f64) -> Mesh {
        let corners = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let positions = corners
            .iter()
            .map(|c| [0, 1, 2].map(|i| offset[i] + size * c[i] + 0.1 * size * (i as f64)))
            .collect();
        let m = IndexedMesh {
            positions,
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        Mesh::from_indexed(&m).expect("a tetrahedron")
    }

    #[test]
    fn a_mesh_near_the_origin_is_not_shifted() {
        for offset in [[0.0; 3], [3.0, -2.0, 1.0], [-6.0, 0.0, 0.0]] {
            assert_eq!(tetrahedron_at(offset, 1.0).origin_shift(), DVec3::ZERO);
        }
    }

    #[test]
    fn a_far_mesh_is_shifted_on_its_far_axes_and_back_bit_for_bit() {
        for (offset, size) in [
            ([512_345.0, 4_123_456.0, 0.5], 2.0),
            ([-7.3e9, 1e-3, 2.5e12], 0.37),
            ([1e15, 1e15, 1e15], 3.0),
        ] {
            let mut mesh = tetrahedron_at(offset, size);
            let before: Vec<DVec3> = mesh.vertices().map(|v| mesh.position(v)).collect();
            let shift = mesh.origin_shift();
            for i in 0..3 {
                assert_eq!(
                    shift[i] == 0.0,
                    offset[i].abs() < 100.0,
                    "{offset:?}: {shift}"
                );
            }
            let (inside, _) = near_origin(&mut mesh, |m| {
                m.vertices()
                    .map(|v| m.position(v))
                    .fold(0.0f64, |a, p| a.max(p.abs().max_element()))
            });
            assert!(
                inside < 4.0 * size,
                "{offset:?}: {inside} from 0 during the work"
            );
            let after: Vec<DVec3> = mesh.vertices().map(|v| mesh.position(v)).collect();
            assert_eq!(before, after, "{offset:?}");
        }
    }
}
