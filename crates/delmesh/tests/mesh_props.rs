//! Property tests: random sequences of edits on the fixtures keep the mesh valid and its
//! topology (Euler characteristic, boundary loops) unchanged; refused edits change nothing, and
//! every `can_*` agrees with its edit.

mod common;

use common::*;
use delmesh::mesh::{EdgeId, EditError, FaceId, HalfedgeId, Mesh, VertexId};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Op {
    Flip(u32),
    Split(u32, f64),
    Collapse(u32, f64),
    CollapseTriangle(u32, u8, f64),
    RemoveVertex(u32, u8),
}

fn op() -> impl Strategy<Value = Op> {
    let t = prop_oneof![4 => 0.02f64..0.98, 1 => Just(0.0), 1 => Just(f64::NAN)];
    prop_oneof![
        any::<u32>().prop_map(Op::Flip),
        (any::<u32>(), t.clone()).prop_map(|(e, t)| Op::Split(e, t)),
        (any::<u32>(), 0.0f64..1.0).prop_map(|(h, s)| Op::Collapse(h, s)),
        (any::<u32>(), 0u8..3, t).prop_map(|(f, k, t)| Op::CollapseTriangle(f, k, t)),
        (any::<u32>(), any::<u8>()).prop_map(|(v, k)| Op::RemoveVertex(v, k)),
    ]
}

/// Applies `op`; returns whether the edit was applied. Checks can_* agreement and that a
/// refusal leaves the mesh identical.
fn apply(m: &mut Mesh, op: &Op) -> bool {
    let before = m.clone();
    let (can, did): (Result<(), EditError>, Result<(), EditError>) = match *op {
        Op::Flip(e) => {
            let e = EdgeId(e % (m.edge_capacity() as u32 + 1));
            (m.can_flip(e), m.flip(e))
        }
        Op::Split(e, t) => {
            let e = EdgeId(e % (m.edge_capacity() as u32 + 1));
            (m.can_split(e, t), m.split_edge(e, t).map(|_| ()))
        }
        Op::Collapse(h, s) => {
            let h = HalfedgeId(h % (2 * m.edge_capacity() as u32 + 1));
            if !m.is_live_halfedge(h) {
                return false;
            }
            let p = m.position(m.tail(h)).lerp(m.position(m.head(h)), s);
            (m.can_collapse(h, p), m.collapse_edge(h, p).map(|_| ()))
        }
        Op::CollapseTriangle(f, k, t) => {
            let f = FaceId(f % (m.face_capacity() as u32 + 1));
            if !m.is_live_face(f) {
                return false;
            }
            let base = m.face_halfedges(f)[k as usize];
            (
                m.can_collapse_triangle(f, base, t),
                m.collapse_triangle(f, base, t).map(|_| ()),
            )
        }
        Op::RemoveVertex(v, k) => {
            let v = VertexId(v % (m.vertex_capacity() as u32 + 1));
            let ring: Vec<VertexId> = m.one_ring(v).collect();
            let n = ring.len();
            let patch: Vec<[VertexId; 3]> = if n >= 3 {
                let s = k as usize % n;
                (1..n - 1)
                    .map(|i| [ring[s], ring[(s + i) % n], ring[(s + i + 1) % n]])
                    .collect()
            } else {
                Vec::new()
            };
            (
                m.can_remove_vertex(v, &patch),
                m.remove_vertex(v, &patch).map(|_| ()),
            )
        }
    };
    // Debug strings: errors may carry a NaN parameter, which is not equal to itself
    assert_eq!(
        format!("{can:?}"),
        format!("{did:?}"),
        "can_* disagrees with the edit for {op:?}"
    );
    if did.is_err() {
        assert_eq!(*m, before, "refused {op:?} changed the mesh");
    }
    did.is_ok()
}

fn run(fixture: usize, ops: &[Op]) -> Result<(), TestCaseError> {
    let zoo = zoo();
    let (name, im) = &zoo[fixture % zoo.len()];
    let mut m = build(im);
    let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
    for op in ops {
        apply(&mut m, op);
        if let Err(e) = m.validate() {
            return Err(TestCaseError::fail(format!(
                "{name}: {op:?} broke the mesh: {e}"
            )));
        }
        prop_assert_eq!(m.euler_characteristic(), chi, "{}: {:?}", name, op);
        prop_assert_eq!(m.n_boundary_loops(), loops, "{}: {:?}", name, op);
    }
    let indexed = m.to_indexed();
    let rebuilt = Mesh::from_indexed(&indexed);
    prop_assert!(
        rebuilt.is_ok(),
        "{}: rebuild failed {:?}",
        name,
        rebuilt.err()
    );
    let maps = m.compact();
    prop_assert!(m.validate().is_ok());
    prop_assert_eq!(m.to_indexed(), indexed);
    prop_assert_eq!(maps.vertices.iter().flatten().count(), m.n_vertices());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(192))]

    #[test]
    fn random_edits_keep_the_mesh_valid(fixture in 0usize..6, ops in prop::collection::vec(op(), 1..60)) {
        run(fixture, &ops)?;
    }
}

/// A deterministic long run (splits, then collapses) on each fixture: edits actually apply.
#[test]
fn long_mixed_run_applies_edits() {
    for fixture in 0..zoo().len() {
        let zoo = zoo();
        let mut m = build(&zoo[fixture].1);
        let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
        let mut applied = 0;
        let mut x: u32 = 12345;
        for i in 0..400u32 {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            let op = match i % 5 {
                0 => Op::Split(x >> 8, 0.4),
                1 => Op::Flip(x >> 8),
                2 => Op::Collapse(x >> 8, 0.5),
                3 => Op::CollapseTriangle(x >> 8, (x % 3) as u8, 0.5),
                _ => Op::RemoveVertex(x >> 8, (x % 7) as u8),
            };
            if apply(&mut m, &op) {
                applied += 1;
            }
            check(&m);
            assert_eq!(m.euler_characteristic(), chi);
            assert_eq!(m.n_boundary_loops(), loops);
        }
        eprintln!(
            "{}: {applied} of 400 edits applied, now {:?}",
            zoo[fixture].0,
            topo(&m)
        );
        assert!(
            applied > 20,
            "{}: only {applied} edits applied",
            zoo[fixture].0
        );
    }
}
