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
//! mesh units and the count is a pure number, so a literal difference depends on the unit the
//! mesh was saved in: for the paper's unit-box meshes (Table 1: volumes of 0.04 to 5) the count
//! dominates and the order is "most NLD edges first", for a mesh in millimetres the volume
//! dominates. We need an order that does not depend on the unit, and there are two:
//!
//! - NLD count first, then volume (the literal formula on a unit box). Measured on the shared
//!   meshes, this removes vertices next to NLD edges whatever volume that destroys, and where
//!   removal is refused it inserts; on `bunny.off` (976 NLD edges) and `cross.stl` (slivers) the
//!   insertions then feed on each other until the insertion budget runs out (29620 insertions on
//!   the bunny, 0 NLD never reached; see docs/simplification.md);
//! - **volume first, the NLD count breaking ties** (chosen). The subtraction is read as a bonus
//!   that matters only between vertices destroying the same volume -- in practice flat regions,
//!   where removal is free and a vertex with more NLD edges around it is the better one to
//!   remove. Conversion still happens: NLD edges disappear as the vertices around them are
//!   removed, and type-I vertices that cannot be removed get insertions.
//!
//! Both orders are scale-invariant; the chosen one is tested to be (the same mesh scaled by
//! 1000 gives the same result, `tests/simplify_reading.rs`).
//!
//! # The key: volume times the cube of the local move
//!
//! The queue orders by `volume * height^3` ([`Priority::key`]), `height` being the local move of
//! the removal ([`super::bound::local_move`]). This departs further from "cost = volume
//! destroyed" than the first key (`volume * height`): the volume is still a factor, and between
//! two removals of the same height the paper's order (less volume first) holds, but the height
//! now weighs three times as much as a length. Why: the volume of a star is about its area times
//! its height, so `volume * height` ~ `area * height^2` ranks a small tall detail (small area)
//! as cheap and removes it early, while the goal metric (the Hausdorff distance) is the height
//! alone; `volume * height^3` ~ `area * height^4` makes the height dominate and the area a
//! tie-break. Measured on the ten shared rows against the other readings tried (exponents 0.5,
//! 1, 2, 2.5, 3, 3.5, 4, 4.5, 5, 6, 10, the height alone, and the error already carried by the
//! star's faces added to the height, as in the shape bound of [`super::bound`]; table in
//! docs/simplification.md): from exponent 1 to 3 the geometric mean of the Hausdorff ratio to
//! the best QEM tool over the eight organic rows goes 1.71x -> 1.40x; exponents 3 to 5 are a
//! plateau (1.37-1.40x, rows moving by up to 20% between neighbours), and exponent 3 is kept as
//! the one that keeps the minimum angle (4 and 4.5 drop fertility below 6 degrees) and holds on
//! held-out ratios (35%, 10%: lower than exponent 1 on 9 of 10). Beyond 5 the volume stops
//! mattering and it gets worse again. The carried error made each key worse (mean 1.8-2.0x):
//! it spreads the removals away from already simplified regions,
//! as the carried volume did before. Still scale-invariant (lengths^6 keys, tested in
//! `tests/simplify_reading.rs`).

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

/// The priority of a vertex in the simplification queue: the volume destroyed times the cube of
/// the local move (see the [module docs](self)), the NLD count breaking ties. Smaller is popped
/// first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Priority {
    /// NLD edges among the edges of the vertex's star triangles.
    pub nld: u32,
    /// The volume its removal destroys (`f64::INFINITY` when no patch exists).
    pub volume: f64,
    /// How far the removal moves the surface locally ([`super::bound::local_move`]).
    pub height: f64,
}

impl Priority {
    /// The queue key: `volume * height^3` (infinite when there is no patch).
    #[inline]
    pub fn key(&self) -> f64 {
        if self.volume.is_finite() {
            self.volume * (self.height * self.height * self.height)
        } else {
            f64::INFINITY
        }
    }

    /// The ordering: smaller key first (total order on `f64`), then more NLD edges.
    pub fn cmp_key(&self, other: &Self) -> Ordering {
        self.key()
            .total_cmp(&other.key())
            .then_with(|| other.nld.cmp(&self.nld))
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
    fn volume_orders_and_nld_count_breaks_ties() {
        let a = Priority {
            nld: 2,
            volume: 10.0,
            height: 1.0,
        };
        let b = Priority {
            nld: 0,
            volume: 0.0,
            height: 1.0,
        };
        let c = Priority {
            nld: 3,
            volume: 0.0,
            height: 1.0,
        };
        // A smaller volume can lose to a larger one that moves the surface less.
        let tall = Priority {
            nld: 0,
            volume: 1.0,
            height: 2.0,
        };
        let flat = Priority {
            nld: 0,
            volume: 1.5,
            height: 0.5,
        };
        assert_eq!(flat.cmp_key(&tall), Ordering::Less);
        // The height weighs as its cube: eight times the volume at half the height goes first
        // (a wide low star before a small tall detail).
        let wide_low = Priority {
            nld: 0,
            volume: 7.9,
            height: 0.5,
        };
        let small_tall = Priority {
            nld: 0,
            volume: 1.0,
            height: 1.0,
        };
        assert_eq!(wide_low.cmp_key(&small_tall), Ordering::Less);
        assert!((small_tall.key() - 1.0).abs() < 1e-15 && (wide_low.key() - 0.9875).abs() < 1e-12);
        let none = Priority {
            nld: 0,
            volume: f64::INFINITY,
            height: 0.0,
        };
        assert_eq!(a.cmp_key(&none), Ordering::Less, "no patch comes last");
        assert_eq!(b.cmp_key(&a), Ordering::Less, "less volume first");
        assert_eq!(c.cmp_key(&b), Ordering::Less, "then more NLD edges");
        assert_eq!(c.cmp_key(&c), Ordering::Equal);
    }
}
