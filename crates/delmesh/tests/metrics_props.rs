//! Property tests: `compute` and `compare` accept any arrays without panicking, and their
//! counts obey the identities that hold for every input.

mod metrics_fixtures;

use delmesh::metrics::{compare, compute, CompareOptions};
use delmesh::IndexedMesh;
use metrics_fixtures::*;
use proptest::prelude::*;

fn arrays() -> impl Strategy<Value = IndexedMesh> {
    (1usize..12).prop_flat_map(|n| {
        (
            prop::collection::vec(prop::array::uniform3(-2.0f64..2.0), n),
            // Indices up to n + 1: some out of range, some repeated.
            prop::collection::vec(prop::array::uniform3(0u32..(n as u32 + 2)), 0..24),
        )
            .prop_map(|(positions, triangles)| mesh(positions, triangles))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn any_arrays_give_consistent_counts(m in arrays()) {
        let r = compute(&m);
        prop_assert_eq!(r.vertices, m.positions.len());
        prop_assert_eq!(r.faces, m.triangles.len());
        let valid = r.faces - r.invalid_triangles;
        let used = r.vertices - r.isolated_vertices;
        prop_assert_eq!(r.euler_characteristic, used as i64 - r.edges as i64 + valid as i64);
        prop_assert!(r.boundary_edges + r.non_manifold_edges <= r.edges);
        prop_assert!(r.nld_edges <= r.edges - r.boundary_edges - r.non_manifold_edges);
        prop_assert!(r.inconsistent_edges <= r.edges - r.boundary_edges - r.non_manifold_edges);
        prop_assert!(r.components <= used);
        prop_assert!((0.0..=1.0).contains(&r.nld_fraction));
        prop_assert!(r.area >= 0.0);
        if r.manifold {
            prop_assert!(r.genus.is_some());
            prop_assert_eq!(r.non_manifold_vertices, 0);
        } else {
            prop_assert!(r.genus.is_none());
        }
        if r.closed {
            prop_assert_eq!(r.boundary_edges, 0);
            prop_assert!(r.volume.is_some());
        } else {
            prop_assert!(r.volume.is_none());
        }
        // Each valid triangle has three corner edges; each edge has at least one.
        prop_assert!(r.edges <= 3 * valid);
        let c = compare(&m, &m, &CompareOptions { samples: 50, seed: 9 });
        prop_assert!(c.hausdorff <= 1e-12 * r.bbox_diagonal.max(1.0), "{}", c.hausdorff);
    }
}

#[test]
fn non_finite_coordinates_do_not_panic() {
    let mut m = unit_cube();
    m.positions[3] = [f64::NAN, 0.0, f64::INFINITY];
    let r = compute(&m);
    assert_eq!(r.faces, 12);
    assert_eq!(r.edges, 18);
    let c = compare(
        &m,
        &unit_cube(),
        &CompareOptions {
            samples: 100,
            seed: 1,
        },
    );
    // The triangles at the bad vertex are left out of the sampling and of the hierarchy.
    assert!(c.hausdorff.is_finite());
    assert!(serde_json::to_string(&c).is_ok());
}
