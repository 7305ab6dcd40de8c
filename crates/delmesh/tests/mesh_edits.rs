//! Hand-made edit cases with exact expected counts, and every refusal.

mod common;

use common::*;
use delmesh::geom::DVec3;
use delmesh::mesh::{EdgeId, EditError, FaceId, HalfedgeId, Mesh, VertexId};

/// Runs a refused edit on `m` and checks the mesh is bit-identical afterwards.
fn refused<T: std::fmt::Debug>(
    m: &mut Mesh,
    edit: impl FnOnce(&mut Mesh) -> Result<T, EditError>,
) -> EditError {
    let before = m.clone();
    let r = edit(m);
    assert_eq!(*m, before, "a refused edit changed the mesh");
    match r {
        Ok(x) => panic!("edit unexpectedly succeeded: {x:?}"),
        Err(e) => e,
    }
}

/// Checks validity and that Euler characteristic and boundary loops are unchanged.
fn same_topology(m: &Mesh, chi: i64, loops: usize) {
    check(m);
    assert_eq!(m.euler_characteristic(), chi);
    assert_eq!(m.n_boundary_loops(), loops);
}

fn he(m: &Mesh, a: u32, b: u32) -> HalfedgeId {
    match m.find_halfedge(VertexId(a), VertexId(b)) {
        Some(h) => h,
        None => panic!("no halfedge {a} -> {b}"),
    }
}

fn edge(m: &Mesh, a: u32, b: u32) -> EdgeId {
    he(m, a, b).edge()
}

// Octahedron ids: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z.

#[test]
fn flip_octahedron_edge_and_refusals() {
    let mut m = build(&octahedron());
    let e = edge(&m, 0, 2);
    assert_eq!(m.can_flip(e), Ok(()));
    m.flip(e).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 2, 0);
    assert_eq!(topo(&m), (6, 12, 8, 2, 0));
    let [a, b] = m.edge_vertices(e);
    let mut ends = [a.0, b.0];
    ends.sort();
    assert_eq!(ends, [4, 5], "the edge now joins the poles");
    assert_eq!(m.valence(VertexId(0)), 3);
    assert_eq!(m.valence(VertexId(2)), 3);
    assert_eq!(m.valence(VertexId(4)), 5);
    // edge (+x, -y) has apexes +z, -z, which are now adjacent
    let e2 = edge(&m, 0, 3);
    assert_eq!(
        refused(&mut m, |m| m.flip(e2)),
        EditError::EdgeExists {
            a: m.opposite_vertex(e2.halfedge(0)).unwrap_or(VertexId(99)),
            b: m.opposite_vertex(e2.halfedge(1)).unwrap_or(VertexId(99)),
        }
    );
    // flipping back restores the valences
    m.flip(e).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 2, 0);
    assert!(m.vertices().all(|v| m.valence(v) == 4));
}

#[test]
fn flip_refusals_tetrahedron_boundary_dead_nonconvex() {
    let mut t = build(&tetrahedron());
    for e in t.edges().collect::<Vec<_>>() {
        assert!(matches!(
            refused(&mut t, |m| m.flip(e)),
            EditError::EdgeExists { .. }
        ));
    }
    let mut g = build(&grid(1, 1));
    let b = edge(&g, 0, 1);
    assert_eq!(
        refused(&mut g, |m| m.flip(b)),
        EditError::BoundaryEdge { edge: b }
    );
    assert!(matches!(
        refused(&mut g, |m| m.flip(EdgeId(1000))),
        EditError::NotLive { .. }
    ));
    // unit square 0 (0,0) 1 (1,0) 2 (0,1) 3 (1,1), diagonal 0-3; pull 0 inside: reflex at 0
    g.set_position(VertexId(0), DVec3::new(0.8, 0.8, 0.0));
    let d = edge(&g, 0, 3);
    assert_eq!(
        refused(&mut g, |m| m.flip_with(d, true)),
        EditError::NonConvex { edge: d }
    );
    assert_eq!(g.flip_with(d, false), Ok(()));
    same_topology(&g, 1, 1);
    // collinear new diagonal: square with vertex 0 on the segment 1-2 -> degenerate faces
    let mut g = build(&grid(1, 1));
    g.set_position(VertexId(3), DVec3::new(1.0, 1.0, 0.0));
    g.set_position(VertexId(0), DVec3::new(0.5, 0.5, 0.0));
    let d = edge(&g, 0, 3);
    assert!(matches!(
        refused(&mut g, |m| m.flip(d)),
        EditError::DegenerateTriangle { .. }
    ));
}

#[test]
fn split_interior_edge_ids_and_counts() {
    let mut m = build(&octahedron());
    let e = edge(&m, 0, 2);
    let [a, b] = m.edge_vertices(e);
    let (pa, pb) = (m.position(a), m.position(b));
    let v = m.split_edge(e, 0.25).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 2, 0);
    assert_eq!(topo(&m), (7, 15, 10, 2, 0));
    assert_eq!(v, VertexId(6));
    assert_eq!(m.position(v), pa.lerp(pb, 0.25));
    assert_eq!(m.valence(v), 4);
    // the old edge survives as (a, m); e1 = 12 is (m, b), e2 = 13 (m, c), e3 = 14 (m, d)
    assert_eq!(m.edge_vertices(e), [a, v]);
    assert_eq!(m.edge_vertices(EdgeId(12)), [v, b]);
    assert_eq!(m.tail(EdgeId(13).halfedge(0)), v);
    assert_eq!(m.tail(EdgeId(14).halfedge(0)), v);
    assert_eq!(m.face_capacity(), 10);
    assert!(m.vertex_faces(v).all(|f| !m.is_degenerate_face(f)));
}

#[test]
fn split_boundary_edge_keeps_the_loop() {
    let mut m = build(&grid(1, 1));
    let e = edge(&m, 0, 1);
    let v = m.split_edge(e, 0.5).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 1, 1);
    assert_eq!(topo(&m), (5, 7, 3, 1, 1));
    assert!(m.is_boundary_vertex(v));
    assert!(m.is_boundary_halfedge(m.vertex_halfedge(v)));
    assert_eq!(m.boundary_loops()[0].len(), 5);
    assert_eq!(m.valence(v), 3);
    // the other direction: split the boundary edge through its faceless side
    let e = edge(&m, 1, 3);
    m.split_edge(e, 0.5).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 1, 1);
    assert_eq!(m.boundary_loops()[0].len(), 6);
}

#[test]
fn split_refusals_and_degenerate_face() {
    let mut m = build(&octahedron());
    let e = edge(&m, 0, 2);
    for t in [0.0, 1.0, -0.5, 1.5, f64::NAN, f64::INFINITY] {
        let err = refused(&mut m, |m| m.split_edge(e, t));
        assert!(matches!(err, EditError::BadParameter { .. }), "t = {t}");
        assert!(m.can_split(e, t).is_err());
    }
    assert!(matches!(
        refused(&mut m, |m| m.split_edge(EdgeId(99), 0.5)),
        EditError::NotLive { .. }
    ));
    // a point that rounds onto an endpoint
    let mut far = build(&grid(1, 1));
    far.set_position(VertexId(0), DVec3::new(1e20, 0.0, 0.0));
    far.set_position(VertexId(1), DVec3::new(1e20 + 1e5, 0.0, 0.0));
    let e01 = edge(&far, 0, 1);
    assert!(matches!(
        refused(&mut far, |m| m.split_edge(e01, 1e-30)),
        EditError::BadParameter { .. }
    ));
    // splitting an edge of a zero-area face is legal
    let flat = delmesh::IndexedMesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        triangles: vec![[0, 1, 2]],
    };
    let mut f = build(&flat);
    assert!(f.is_degenerate_face(FaceId(0)));
    let e02 = edge(&f, 2, 0);
    f.split_edge(e02, 0.5).unwrap_or_else(|e| panic!("{e}"));
    same_topology(&f, 1, 1);
    assert_eq!(topo(&f), (4, 5, 2, 1, 1));
}

#[test]
fn collapse_octahedron_edge() {
    let mut m = build(&octahedron());
    let h = he(&m, 0, 2);
    let p = (m.position(VertexId(0)) + m.position(VertexId(2))) * 0.5;
    let v = m.collapse_edge(h, p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v, VertexId(2), "the head survives");
    assert!(!m.is_live_vertex(VertexId(0)));
    assert_eq!(m.position(v), p);
    same_topology(&m, 2, 0);
    assert_eq!(topo(&m), (5, 9, 6, 2, 0));
    assert_eq!(m.valence(v), 4);
    assert_eq!(m.valence(VertexId(4)), 3);
    // keep collapsing whatever is allowed: never below a tetrahedron
    loop {
        let cand = m
            .halfedges()
            .find(|&h| m.can_collapse(h, m.position(m.head(h))).is_ok());
        let Some(h) = cand else { break };
        m.collapse_edge(h, m.position(m.head(h)))
            .unwrap_or_else(|e| panic!("{e}"));
        same_topology(&m, 2, 0);
    }
    assert_eq!(topo(&m), (4, 6, 4, 2, 0));
}

#[test]
fn collapse_tetrahedron_refused_by_link_condition() {
    let mut m = build(&tetrahedron());
    for h in m.halfedges().collect::<Vec<_>>() {
        let p = m.position(m.head(h));
        assert_eq!(
            refused(&mut m, |m| m.collapse_edge(h, p)),
            EditError::LinkCondition { edge: h.edge() }
        );
    }
}

#[test]
fn collapse_geometry_refusals() {
    let mut m = build(&octahedron());
    let h = he(&m, 0, 2);
    // far on the other side: turns faces over
    assert!(matches!(
        refused(&mut m, |m| m.collapse_edge(h, DVec3::new(-3.0, -3.0, 0.0))),
        EditError::FlipsTriangle { .. }
    ));
    assert!(matches!(
        refused(&mut m, |m| m
            .collapse_edge(h, DVec3::new(f64::NAN, 0.0, 0.0))),
        EditError::BadPosition { .. }
    ));
    assert!(matches!(
        refused(&mut m, |m| m.collapse_edge(HalfedgeId(500), DVec3::ZERO)),
        EditError::NotLive { .. }
    ));
    // grid 2x2: vertex 4 (1,1) into 5 (2,1) placed on the bottom line y = 0: the faces
    // (0, 1, 4) and (1, 2, 5) become collinear
    let mut g = build(&grid(2, 2));
    let h = he(&g, 4, 5);
    assert!(matches!(
        refused(&mut g, |m| m.collapse_edge(h, DVec3::new(1.5, 0.0, 0.0))),
        EditError::DegenerateTriangle { .. }
    ));
    g.collapse_edge(h, g.position(VertexId(5)))
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&g, 1, 1);
    assert_eq!(topo(&g), (8, 13, 6, 1, 1));
}

#[test]
fn collapse_boundary_cases() {
    // boundary edge 1 -> 2 along the bottom of a 2x2 grid
    let mut g = build(&grid(2, 2));
    let h = he(&g, 1, 2);
    let v = g
        .collapse_edge(h, g.position(VertexId(2)))
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&g, 1, 1);
    assert_eq!(topo(&g), (8, 14, 7, 1, 1));
    assert_eq!(g.boundary_loops()[0].len(), 7);
    assert!(g.is_boundary_halfedge(g.vertex_halfedge(v)));
    // interior edge 1 - 4 of a 2x1 grid joins two boundary vertices: pinch, refused
    let mut g = build(&grid(2, 1));
    let h = he(&g, 1, 4);
    assert_eq!(
        refused(&mut g, |m| m.collapse_edge(h, DVec3::new(1.0, 0.5, 0.0))),
        EditError::LinkCondition { edge: h.edge() }
    );
    // a lone triangle: every edge is an ear
    let mut t = build(&delmesh::IndexedMesh {
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        triangles: vec![[0, 1, 2]],
    });
    for h in t.halfedges().collect::<Vec<_>>() {
        let p = t.position(t.head(h));
        assert_eq!(
            refused(&mut t, |m| m.collapse_edge(h, p)),
            EditError::LinkCondition { edge: h.edge() }
        );
    }
    // annulus with a three-edge inner loop: collapsing one of its edges would leave two edges
    let mut a = build(&annulus(3, 1));
    let h = he(&a, 1, 0);
    let err = refused(&mut a, |m| m.collapse_edge(h, m.position(VertexId(0))));
    assert!(
        matches!(
            err,
            EditError::TopologyChange { .. } | EditError::LinkCondition { .. }
        ),
        "{err:?}"
    );
    // annulus with a five-edge inner loop: allowed, loop shrinks to four
    let mut a = build(&annulus(5, 2));
    let (chi, loops) = (a.euler_characteristic(), a.n_boundary_loops());
    let h = he(&a, 1, 0);
    a.collapse_edge(h, a.position(VertexId(0)))
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&a, chi, loops);
    let mut lens: Vec<usize> = a.boundary_loops().iter().map(|l| l.len()).collect();
    lens.sort();
    assert_eq!(lens, vec![4, 5]);
}

/// The ring of `v` as vertex ids, ccw.
fn ring(m: &Mesh, v: u32) -> Vec<VertexId> {
    m.one_ring(VertexId(v)).collect()
}

#[test]
fn remove_vertex_octahedron_and_bad_patches() {
    let mut m = build(&octahedron());
    let r = ring(&m, 4);
    assert_eq!(r.len(), 4);
    let bad = |reason_like: &str, e: EditError| match e {
        EditError::BadPatch { reason } => assert!(reason.contains(reason_like), "{reason}"),
        other => panic!("expected BadPatch, got {other:?}"),
    };
    // wrong count
    let e = refused(&mut m, |m| {
        m.remove_vertex(VertexId(4), &[[r[0], r[1], r[2]]])
    });
    bad("valence - 2", e);
    // outside vertex (-z = 5)
    let e = refused(&mut m, |m| {
        m.remove_vertex(
            VertexId(4),
            &[[r[0], r[1], r[2]], [r[0], r[2], VertexId(5)]],
        )
    });
    bad("not on the one-ring", e);
    // wrong orientation
    let e = refused(&mut m, |m| {
        m.remove_vertex(VertexId(4), &[[r[0], r[2], r[1]], [r[0], r[3], r[2]]])
    });
    bad("oriented against", e);
    // the same triangle twice
    let e = refused(&mut m, |m| {
        m.remove_vertex(VertexId(4), &[[r[0], r[1], r[2]], [r[0], r[1], r[2]]])
    });
    bad("used twice", e);
    // a triangle repeating a vertex
    let e = refused(&mut m, |m| {
        m.remove_vertex(VertexId(4), &[[r[0], r[1], r[1]], [r[0], r[2], r[3]]])
    });
    bad("repeats", e);
    // two triangles not sharing their interior edge
    let e = refused(&mut m, |m| {
        m.remove_vertex(VertexId(4), &[[r[0], r[1], r[2]], [r[1], r[2], r[3]]])
    });
    assert!(matches!(e, EditError::BadPatch { .. }));

    let patch = [[r[0], r[1], r[2]], [r[0], r[2], r[3]]];
    assert_eq!(m.can_remove_vertex(VertexId(4), &patch), Ok(()));
    let faces = m
        .remove_vertex(VertexId(4), &patch)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 2, 0);
    assert_eq!(topo(&m), (5, 9, 6, 2, 0));
    assert_eq!(faces.len(), 2);
    assert_eq!(m.face_vertices(faces[0]), patch[0]);
    assert_eq!(m.face_vertices(faces[1]), patch[1]);
    assert!(!m.is_live_vertex(VertexId(4)));
    assert_eq!(m.face_capacity(), 8, "face ids are reused");
    assert_eq!(m.edge_capacity(), 12, "edge ids are reused");
}

#[test]
fn remove_vertex_existing_edge_tetrahedron_boundary() {
    let mut m = build(&octahedron());
    m.flip(edge(&m, 0, 2)).unwrap_or_else(|e| panic!("{e}")); // creates the edge +z -z
                                                              // -x (1) has ring +y, +z, -y, -z in some ccw order; +z -z is now an edge
    let r = ring(&m, 1);
    assert_eq!(r.len(), 4);
    let i = r.iter().position(|&v| v == VertexId(4)).unwrap_or(99);
    let rot: Vec<VertexId> = (0..4).map(|k| r[(i + k) % 4]).collect();
    assert_eq!(rot[2], VertexId(5));
    let e = refused(&mut m, |m| {
        m.remove_vertex(
            VertexId(1),
            &[[rot[0], rot[1], rot[2]], [rot[0], rot[2], rot[3]]],
        )
    });
    assert!(matches!(e, EditError::EdgeExists { .. }), "{e:?}");
    // the other diagonal is fine
    let patch = [[rot[1], rot[2], rot[3]], [rot[1], rot[3], rot[0]]];
    m.remove_vertex(VertexId(1), &patch)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&m, 2, 0);
    assert_eq!(topo(&m), (5, 9, 6, 2, 0));

    let mut t = build(&tetrahedron());
    let r = ring(&t, 0);
    assert!(matches!(
        refused(&mut t, |m| m
            .remove_vertex(VertexId(0), &[[r[0], r[1], r[2]]])),
        EditError::TopologyChange { .. }
    ));
    let mut g = build(&grid(2, 2));
    // interior grid vertex 4: fan patch from ring[0]
    let r = ring(&g, 4);
    let patch: Vec<[VertexId; 3]> = (1..r.len() - 1).map(|k| [r[0], r[k], r[k + 1]]).collect();
    // ring[0] and the opposite ring vertices: a fan from r[0] uses chords r0-r2, r0-r3, r0-r4
    match g.remove_vertex(VertexId(4), &patch) {
        Ok(faces) => {
            same_topology(&g, 1, 1);
            assert_eq!(faces.len(), 4);
            assert_eq!(topo(&g), (8, 13, 6, 1, 1));
        }
        Err(e) => assert!(matches!(e, EditError::EdgeExists { .. }), "{e:?}"),
    }
}

/// The fan patch of `v`'s hole from its first ring vertex (for a boundary vertex, the one across
/// its boundary halfedge): it covers the new edge `r_0 -> r_1` of an open fan.
fn fan_patch(m: &Mesh, v: u32) -> Vec<[VertexId; 3]> {
    let r = ring(m, v);
    (1..r.len().saturating_sub(1))
        .map(|k| [r[0], r[k], r[k + 1]])
        .collect()
}

fn boundary_loop_lengths(m: &Mesh) -> Vec<usize> {
    let mut lens: Vec<usize> = m.boundary_loops().iter().map(|l| l.len()).collect();
    lens.sort();
    lens
}

#[test]
fn remove_boundary_vertex_keeps_the_loop_one_vertex_shorter() {
    // 2x2 grid: vertex 1 (bottom middle) has 3 faces and boundary neighbours 0 and 2.
    let mut g = build(&grid(2, 2));
    assert_eq!(topo(&g), (9, 16, 8, 1, 1));
    let r = ring(&g, 1);
    let mut ends = [r[0], r[1]];
    ends.sort();
    assert_eq!(
        ends,
        [VertexId(0), VertexId(2)],
        "the ring starts at the boundary neighbours"
    );
    let patch = fan_patch(&g, 1);
    assert_eq!(g.can_remove_vertex(VertexId(1), &patch), Ok(()));
    let faces = g
        .remove_vertex(VertexId(1), &patch)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&g, 1, 1);
    assert_eq!(topo(&g), (8, 14, 7, 1, 1));
    assert_eq!(faces.len(), 2);
    assert_eq!(boundary_loop_lengths(&g), vec![7]);
    let new_edge = g
        .find_halfedge(r[0], r[1])
        .unwrap_or_else(|| panic!("no r0 -> r1"));
    assert!(!g.is_boundary_halfedge(new_edge));
    assert!(g.is_boundary_halfedge(new_edge.twin()));
    assert!(g.is_boundary_halfedge(g.vertex_halfedge(r[1])));
    // Then a corner (2 faces) and, on the square left of a quad, its last removable vertex.
    let mut q = build(&grid(1, 1));
    let patch = fan_patch(&q, 0);
    q.remove_vertex(VertexId(0), &patch)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&q, 1, 1);
    assert_eq!(topo(&q), (3, 3, 1, 1, 1));
    // Every vertex of the last triangle has one face: refused, unchanged.
    for v in q.vertices().collect::<Vec<_>>() {
        let e = refused(&mut q, |m| m.remove_vertex(v, &[]));
        assert!(matches!(e, EditError::TopologyChange { .. }), "{e:?}");
    }
}

#[test]
fn remove_boundary_vertex_refuses_to_close_a_three_edge_loop() {
    // A tetrahedron without one face: the open loop has three edges, so removing one of its
    // vertices would need the loop's third edge twice.
    let mut t = tetrahedron();
    t.triangles.pop();
    let mut m = build(&t);
    assert_eq!(m.n_boundary_loops(), 1);
    let v = m
        .vertices()
        .find(|&v| m.is_boundary_vertex(v) && m.valence(v) == 3)
        .unwrap_or_else(|| panic!("no boundary vertex of valence 3"));
    let patch = fan_patch(&m, v.0);
    let e = refused(&mut m, |m| m.remove_vertex(v, &patch));
    assert!(matches!(e, EditError::EdgeExists { .. }), "{e:?}");
}

#[test]
fn collapse_triangle_on_grid() {
    // 3x3 grid: face (5, 6, 10), base 5 -> 6, apex 10 interior; across the base is (1, 6, 5)
    let mut g = build(&grid(3, 3));
    let base = he(&g, 5, 6);
    let Some(f) = g.face(base) else {
        panic!("no face")
    };
    assert_eq!(g.opposite_vertex(base), Some(VertexId(10)));
    let before = topo(&g);
    let v = g
        .collapse_triangle(f, base, 0.5)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&g, 1, 1);
    assert_eq!(topo(&g), before, "interior base: counts unchanged");
    assert_eq!(g.position(v), DVec3::new(1.5, 1.0, 0.0));
    assert!(!g.is_live_vertex(VertexId(10)));
    assert!(!g.is_live_face(f));
    assert_eq!(g.valence(v), 4 + 4 - 2 + 1 - 1 + 1);

    // boundary base 1 -> 2 with interior apex 6: one edge and face fewer
    let mut g = build(&grid(3, 3));
    let base = he(&g, 1, 2);
    let Some(f) = g.face(base) else {
        panic!("no face")
    };
    assert_eq!(g.opposite_vertex(base), Some(VertexId(6)));
    let v = g
        .collapse_triangle(f, base, 0.3)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&g, 1, 1);
    assert_eq!(topo(&g), (16, 32, 17, 1, 1));
    assert!(g.is_boundary_vertex(v));
    assert_eq!(
        g.boundary_loops()[0].len(),
        13,
        "the apex joins the boundary"
    );
}

#[test]
fn collapse_triangle_refusals() {
    let mut g = build(&grid(2, 2));
    // face (1, 2, 5): base 1 -> 2 on the boundary, apex 5 on the boundary: pinch
    let base = he(&g, 1, 2);
    let Some(f) = g.face(base) else {
        panic!("no face")
    };
    assert_eq!(
        refused(&mut g, |m| m.collapse_triangle(f, base, 0.5)),
        EditError::LinkCondition { edge: base.edge() }
    );
    let other = he(&g, 0, 1);
    assert!(matches!(
        refused(&mut g, |m| m.collapse_triangle(f, other, 0.5)),
        EditError::NotInFace { .. }
    ));
    let base = he(&g, 4, 5);
    let Some(f) = g.face(base) else {
        panic!("no face")
    };
    for t in [0.0, 1.0, f64::NAN] {
        assert!(matches!(
            refused(&mut g, |m| m.collapse_triangle(f, base, t)),
            EditError::BadParameter { .. }
        ));
    }
    assert!(matches!(
        refused(&mut g, |m| m.collapse_triangle(FaceId(77), base, 0.5)),
        EditError::NotLive { .. }
    ));
    // octahedron: face (+x, +y, +z) base +x -> +y, apex +z, across apex -z: +z -z not adjacent,
    // allowed; on the tetrahedron the two apexes are always adjacent: refused
    let mut t = build(&tetrahedron());
    let f = FaceId(0);
    let base = t.face_halfedge(f);
    assert_eq!(
        refused(&mut t, |m| m.collapse_triangle(f, base, 0.5)),
        EditError::LinkCondition { edge: base.edge() }
    );
    let mut o = build(&octahedron());
    let base = he(&o, 0, 2);
    let Some(f) = o.face(base) else {
        panic!("no face")
    };
    o.collapse_triangle(f, base, 0.5)
        .unwrap_or_else(|e| panic!("{e}"));
    same_topology(&o, 2, 0);
    assert_eq!(topo(&o), (6, 12, 8, 2, 0));
}

#[test]
fn compact_after_edits_keeps_the_mesh() {
    let mut m = build(&octa_sphere(1));
    let h = m
        .halfedges()
        .find(|&h| m.can_collapse(h, m.position(m.head(h))).is_ok());
    let Some(h) = h else {
        panic!("nothing collapsible")
    };
    let dead = m.tail(h);
    let p = m.position(m.head(h));
    m.collapse_edge(h, p).unwrap_or_else(|e| panic!("{e}"));
    let e = m.edges().next().unwrap_or(EdgeId(0));
    let nv = m.split_edge(e, 0.5).unwrap_or_else(|e| panic!("{e}"));
    let before = m.to_indexed();
    let (cap_v, cap_e, cap_f) = (m.vertex_capacity(), m.edge_capacity(), m.face_capacity());
    let maps = m.compact();
    check(&m);
    assert_eq!(m.to_indexed(), before);
    assert_eq!(maps.vertices.len(), cap_v);
    assert_eq!(maps.edges.len(), cap_e);
    assert_eq!(maps.faces.len(), cap_f);
    assert_eq!(maps.vertices[dead.index()], None);
    assert_eq!(
        maps.vertices[nv.index()],
        Some(VertexId(m.n_vertices() as u32 - 1))
    );
    assert_eq!(maps.vertices.iter().flatten().count(), m.n_vertices());
    assert_eq!(maps.edges.iter().flatten().count(), m.n_edges());
    assert_eq!(maps.faces.iter().flatten().count(), m.n_faces());
    assert_eq!(m.vertex_capacity(), m.n_vertices());
    assert_eq!(m.edge_capacity(), m.n_edges());
    assert_eq!(m.face_capacity(), m.n_faces());
    // maps are increasing on live elements
    let live: Vec<u32> = maps.vertices.iter().flatten().map(|v| v.0).collect();
    assert!(live.windows(2).all(|w| w[0] + 1 == w[1]));
}
