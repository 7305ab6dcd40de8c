//! The cost of removing a vertex: the volume destroyed (paper section 3.3, Figure 6, Algorithm 2's
//! `calCost`), and the priority it feeds.
//!
//! # Reading of `calCost`
//!
//! Algorithm 2 sums, over the patch triangles `t`, `get_volume(t, vert)`: the volume of the
//! tetrahedron spanned by `t` and the removed vertex. The star and the patch share the hole
//! boundary, so these tetrahedra fill the region between the old surface and the new one. We add
//! their *absolute* volumes: a saddle's patch passes above the old surface on one side and below
//! it on the other, and signed volumes would cancel and call a large change free.
//!
//! The paper returns `volume - num_of_NLD`, where `num_of_NLD` counts the NLD edges of `Omega(v)`
//! (read here as every edge of the star's triangles: the spokes, whose NLD-ness the removal
//! destroys, and the link `D(v)`, whose NLD-ness makes `v` a type-I vertex). Volume is in cubic
//! mesh units and the count is a pure number, so a literal difference would make the order depend
//! on the unit the mesh was saved in. We read the subtraction as its evident intent, an order that
//! is *lexicographic*: more NLD edges around a vertex first, then less volume. It is what the
//! literal formula gives whenever the volumes are below one (the usual case for meshes scaled to
//! a unit box, as the paper's Table 1 volumes are), and it is invariant under scaling the mesh
//! (tested in `tests/simplify_reading.rs`).

use crate::geom::DVec3;
use std::cmp::Ordering;

/// The absolute volume between the star of `center` (the cone from `center` over `ring`) and a
/// patch of its hole (triangles of indices into `ring`): the sum over the patch triangles of the
/// absolute volume of the tetrahedron they span with `center`.
pub fn removal_volume(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
    patch
        .iter()
        .map(|t| {
            let (a, b, c) = (
                ring[t[0] as usize] - center,
                ring[t[1] as usize] - center,
                ring[t[2] as usize] - center,
            );
            (a.cross(b).dot(c) / 6.0).abs()
        })
        .sum()
}

/// The priority of a vertex in the simplification queue: the paper's `volume - num_of_NLD`, read
/// lexicographically (see the [module docs](self)). Smaller is popped first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Priority {
    /// NLD edges among the edges of the vertex's star triangles.
    pub nld: u32,
    /// The volume its removal destroys (`f64::INFINITY` when no patch exists).
    pub volume: f64,
}

impl Priority {
    /// The ordering: more NLD edges first, then less volume (total order on `f64`).
    pub fn cmp_key(&self, other: &Self) -> Ordering {
        other
            .nld
            .cmp(&self.nld)
            .then_with(|| self.volume.total_cmp(&other.volume))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_star_destroys_no_volume_and_a_tent_destroys_its_height() {
        let ring = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
        ];
        let patch = [[0, 1, 2], [0, 2, 3]];
        assert_eq!(removal_volume(DVec3::ZERO, &ring, &patch), 0.0);
        // A pyramid of height h over the unit-diagonal square (area 2): volume 2h/3.
        let h = 0.3;
        let v = removal_volume(DVec3::new(0.0, 0.0, h), &ring, &patch);
        assert!((v - 2.0 * h / 3.0).abs() < 1e-12, "{v}");
        // The sign of the bump does not matter.
        let w = removal_volume(DVec3::new(0.0, 0.0, -h), &ring, &patch);
        assert!((v - w).abs() < 1e-15);
    }

    #[test]
    fn saddle_volumes_do_not_cancel() {
        // Ring alternating up and down; the centre sits above one patch triangle and below the
        // other by the same amount, so the signed tetrahedron volumes cancel.
        let center = DVec3::new(0.0, 0.2, 0.5);
        let ring = [
            DVec3::new(1.0, 0.0, 0.5),
            DVec3::new(0.0, 1.0, -0.5),
            DVec3::new(-1.0, 0.0, 0.5),
            DVec3::new(0.0, -1.0, -0.5),
        ];
        let patch = [[0, 1, 2], [0, 2, 3]];
        let signed: f64 = patch
            .iter()
            .map(|t| {
                let (a, b, c) = (
                    ring[t[0] as usize] - center,
                    ring[t[1] as usize] - center,
                    ring[t[2] as usize] - center,
                );
                a.cross(b).dot(c) / 6.0
            })
            .sum();
        assert!(signed.abs() < 1e-15, "signed volumes cancel: {signed}");
        assert!(removal_volume(center, &ring, &patch) > 0.1);
    }

    #[test]
    fn nld_count_outranks_volume() {
        let a = Priority {
            nld: 2,
            volume: 10.0,
        };
        let b = Priority {
            nld: 0,
            volume: 0.0,
        };
        let c = Priority {
            nld: 0,
            volume: 1.0,
        };
        assert_eq!(a.cmp_key(&b), Ordering::Less, "more NLD edges come first");
        assert_eq!(b.cmp_key(&c), Ordering::Less, "then less volume");
        assert_eq!(c.cmp_key(&c), Ordering::Equal);
    }
}
