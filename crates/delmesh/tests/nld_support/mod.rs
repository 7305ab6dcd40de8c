//! The NLD count of a triangle array, computed from the arrays alone (edges paired by their
//! vertex ids, angles by `geom`), so the tests do not trust the halfedge code or the reports they
//! check.
#![allow(dead_code)]

use delmesh::geom::{is_nld, opposite_angle_sum, DVec3};
use delmesh::IndexedMesh;
use std::collections::HashMap;

/// The interior edges (exactly two faces) whose opposite angles sum to more than pi + 1e-9.
pub fn count_nld(m: &IndexedMesh) -> usize {
    let mut apex: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for t in &m.triangles {
        for c in 0..3 {
            let (a, b, k) = (t[c], t[(c + 1) % 3], t[(c + 2) % 3]);
            apex.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let p = |v: u32| DVec3::from_array(m.positions[v as usize]);
    apex.iter()
        .filter(|(_, ks)| ks.len() == 2)
        .filter(|((a, b), ks)| is_nld(opposite_angle_sum(p(*a), p(*b), p(ks[0]), p(ks[1]))))
        .count()
}
