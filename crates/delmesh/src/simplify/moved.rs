//! Where a post-pass (the tangential relaxation, the vertex fit) moved vertices from, so that
//! the simplifier can undo the pass bit for bit.

use crate::geom::DVec3;
use crate::mesh::{Mesh, VertexId};

/// The positions before a pass of every vertex it moved.
#[derive(Clone, Debug, Default)]
pub(super) struct MovedFrom(Vec<(VertexId, DVec3)>);

impl MovedFrom {
    /// From the pass's per-vertex-slot record (`None`: the vertex was never moved).
    pub(super) fn collect(mesh: &Mesh, before: &[Option<DVec3>]) -> Self {
        Self(
            mesh.vertices()
                .filter_map(|v| before[v.index()].map(|p| (v, p)))
                .collect(),
        )
    }

    /// How many of the recorded vertices are not where they were (a vertex can come back).
    pub(super) fn count_moved(&self, mesh: &Mesh) -> usize {
        self.0
            .iter()
            .filter(|&&(v, p)| mesh.position(v) != p)
            .count()
    }

    /// Puts every recorded vertex back and forgets them.
    pub(super) fn restore(&mut self, mesh: &mut Mesh) {
        for &(v, p) in &self.0 {
            mesh.set_position(v, p);
        }
        self.0.clear();
    }
}
