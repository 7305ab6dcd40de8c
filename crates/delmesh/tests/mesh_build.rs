//! Building, navigation, validation and compaction of the halfedge mesh.

mod common;

use common::*;
use delmesh::mesh::{BuildError, FaceId, Mesh, VertexId};
use delmesh::IndexedMesh;

#[test]
fn zoo_counts_and_validity() {
    // (V, E, F, chi, loops)
    let expected = [
        ("tetrahedron", (4, 6, 4, 2, 0)),
        ("octahedron", (6, 12, 8, 2, 0)),
        ("octa_sphere2", (66, 192, 128, 2, 0)),
        ("grid4x3", (20, 43, 24, 1, 1)),
        ("torus6x5", (30, 90, 60, 0, 0)),
        ("annulus8x2", (24, 56, 32, 0, 2)),
    ];
    for ((name, im), (ename, want)) in zoo().iter().zip(expected) {
        assert_eq!(*name, ename);
        let m = build(im);
        check(&m);
        assert_eq!(topo(&m), want, "{name}");
        assert_eq!(m.to_indexed(), *im, "{name}: round trip");
    }
}

#[test]
fn grid_counts_formula() {
    let m = build(&grid(4, 3));
    // E = horizontal nx(ny+1) = 16, vertical ny(nx+1) = 15, diagonals nx ny = 12: 43.
    // V - E + F = 20 - 43 + 24 = 1 (a disk).
    assert_eq!(m.n_edges(), 43);
    assert_eq!(m.euler_characteristic(), 1);
}

#[test]
fn navigation_on_octahedron() {
    let m = build(&octahedron());
    for v in m.vertices() {
        assert_eq!(m.valence(v), 4);
        assert!(!m.is_boundary_vertex(v));
        assert_eq!(m.vertex_faces(v).count(), 4);
        let link = m.link(v);
        assert_eq!(link.len(), 4);
        // the link is a closed cycle of halfedges opposite v, ccw
        for i in 0..4 {
            assert_eq!(m.head(link[i]), m.tail(link[(i + 1) % 4]));
            assert_ne!(m.tail(link[i]), v);
        }
        // one_ring in the order of the link tails
        let ring: Vec<VertexId> = m.one_ring(v).collect();
        let tails: Vec<VertexId> = link.iter().map(|&h| m.tail(h)).collect();
        assert_eq!(ring, tails);
        for h in m.outgoing_halfedges(v) {
            assert_eq!(m.tail(h), v);
            assert_eq!(m.find_halfedge(v, m.head(h)), Some(h));
            assert_eq!(m.next(m.prev(h)), h);
            assert_eq!(m.twin(m.twin(h)), h);
            assert_eq!(m.edge(h), h.edge());
        }
    }
    // 0 (+x) and 1 (-x) are not adjacent
    assert_eq!(m.find_halfedge(VertexId(0), VertexId(1)), None);
    for f in m.faces() {
        let [a, b, c] = m.face_vertices(f);
        let hs = m.face_halfedges(f);
        assert_eq!([m.tail(hs[0]), m.tail(hs[1]), m.tail(hs[2])], [a, b, c]);
        assert_eq!(m.opposite_vertex(hs[0]), Some(c));
        assert_eq!(m.face(hs[1]), Some(f));
    }
    for e in m.edges() {
        let [a, b] = m.edge_vertices(e);
        assert!(a.0 < b.0, "interior halfedge(0) runs low -> high");
        let [l, r] = m.opposite_vertices(e);
        assert!(l.is_some() && r.is_some() && l != r);
    }
}

#[test]
fn navigation_on_grid_boundary() {
    // 2 x 1 grid: vertices 0 1 2 / 3 4 5, faces [0,1,4],[0,4,3],[1,2,5],[1,5,4]
    let m = build(&grid(2, 1));
    assert_eq!(m.n_boundary_loops(), 1);
    let loops = m.boundary_loops();
    assert_eq!(loops[0].len(), 6);
    for v in m.vertices() {
        assert!(m.is_boundary_vertex(v));
        let h = m.vertex_halfedge(v);
        assert!(m.is_boundary_halfedge(h));
        // ccw from the boundary halfedge: boundary first, then the faces in fan order
        let faces: Vec<FaceId> = m.vertex_faces(v).collect();
        let outs: Vec<_> = m.outgoing_halfedges(v).collect();
        assert_eq!(outs.len(), m.valence(v));
        assert_eq!(faces.len(), outs.len() - 1);
        assert_eq!(m.link(v).len(), faces.len());
    }
    // vertex 1 (bottom middle): neighbours 0, 2, 4, 5; faces [0,1,4], [1,2,5], [1,5,4]
    let v1 = VertexId(1);
    assert_eq!(m.valence(v1), 4);
    // ccw around 1 starting from the boundary halfedge 1 -> 0
    let ring: Vec<u32> = m.one_ring(v1).map(|v| v.0).collect();
    assert_eq!(ring, vec![0, 2, 5, 4]);
    let faces: Vec<u32> = m.vertex_faces(v1).map(|f| f.0).collect();
    assert_eq!(faces, vec![2, 3, 0]);
    // boundary edge: one opposite vertex
    let e = m.find_halfedge(VertexId(0), VertexId(1)).map(|h| h.edge());
    let e = e.unwrap_or_else(|| panic!("edge 0-1 missing"));
    assert!(m.is_boundary_edge(e));
    let [a, b] = m.opposite_vertices(e);
    assert_eq!(a, Some(VertexId(4)));
    assert_eq!(b, None);
    assert!((m.bounding_box_diagonal() - 5f64.sqrt()).abs() < 1e-12);
    assert_eq!(m.scale(), m.bounding_box_diagonal());
}

#[test]
fn annulus_has_two_loops_torus_none() {
    let a = build(&annulus(8, 2));
    let loops = a.boundary_loops();
    assert_eq!(loops.len(), 2);
    assert_eq!(loops.iter().map(|l| l.len()).sum::<usize>(), 16);
    let t = build(&torus(6, 5));
    assert_eq!(t.n_boundary_loops(), 0);
    for v in t.vertices() {
        assert_eq!(t.valence(v), 6);
    }
}

fn soup(positions: usize, triangles: Vec<[u32; 3]>) -> IndexedMesh {
    IndexedMesh {
        positions: (0..positions)
            .map(|i| [i as f64, (i * i) as f64, 0.0])
            .collect(),
        triangles,
    }
}

#[test]
fn build_errors_name_the_bad_element() {
    assert_eq!(
        Mesh::from_indexed(&soup(3, vec![[0, 1, 2], [0, 2, 7]])).err(),
        Some(BuildError::IndexOutOfRange {
            face: 1,
            index: 7,
            n_vertices: 3
        })
    );
    assert_eq!(
        Mesh::from_indexed(&soup(3, vec![[0, 1, 2], [1, 1, 2]])).err(),
        Some(BuildError::DegenerateFace {
            face: 1,
            triangle: [1, 1, 2]
        })
    );
    // three faces on edge 0-1
    assert_eq!(
        Mesh::from_indexed(&soup(5, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]])).err(),
        Some(BuildError::NonManifoldEdge {
            a: 0,
            b: 1,
            faces: [0, 1, 2]
        })
    );
    // two faces both 0 -> 1
    assert_eq!(
        Mesh::from_indexed(&soup(4, vec![[0, 1, 2], [0, 1, 3]])).err(),
        Some(BuildError::InconsistentOrientation {
            a: 0,
            b: 1,
            faces: [0, 1]
        })
    );
    // a repeated triangle is an orientation conflict too
    assert!(matches!(
        Mesh::from_indexed(&soup(3, vec![[0, 1, 2], [1, 2, 0]])),
        Err(BuildError::InconsistentOrientation { .. })
    ));
    // bow tie: two triangles sharing only vertex 0 (two boundary loops through 0)
    assert_eq!(
        Mesh::from_indexed(&soup(5, vec![[0, 1, 2], [0, 3, 4]])).err(),
        Some(BuildError::NonManifoldVertex { vertex: 0 })
    );
    // two closed tetrahedra sharing a vertex: no boundary, two fans at vertex 0
    let mut tris: Vec<[u32; 3]> = tetrahedron().triangles.clone();
    for t in tetrahedron().triangles {
        tris.push(t.map(|i| if i == 0 { 0 } else { i + 3 }));
    }
    assert_eq!(
        Mesh::from_indexed(&soup(7, tris)).err(),
        Some(BuildError::NonManifoldVertex { vertex: 0 })
    );
    // a closed fan touching a disk at vertex 0: one boundary halfedge, still two fans
    let mut tris: Vec<[u32; 3]> = tetrahedron().triangles.clone();
    tris.push([0, 4, 5]);
    assert_eq!(
        Mesh::from_indexed(&soup(6, tris)).err(),
        Some(BuildError::NonManifoldVertex { vertex: 0 })
    );
    assert_eq!(
        Mesh::from_indexed(&soup(4, vec![[0, 1, 2]])).err(),
        Some(BuildError::UnreferencedVertex { vertex: 3 })
    );
    let mut s = soup(3, vec![[0, 1, 2]]);
    s.positions[2][1] = f64::NAN;
    assert!(matches!(
        Mesh::from_indexed(&s),
        Err(BuildError::NonFinitePosition { vertex: 2, .. })
    ));
    // the empty mesh is fine
    let m = Mesh::from_indexed(&IndexedMesh::default());
    assert!(m
        .as_ref()
        .is_ok_and(|m| m.n_vertices() == 0 && m.validate().is_ok()));
}

/// A pillow (two faces on one vertex triple, glued along all three edges) is a closed
/// component with no volume that every split or collapse broke into duplicate edges (found
/// by a fuzz sweep: construct and simplify returned invalid meshes): refused, alone or beside
/// another component.
#[test]
fn single_triangle_and_pillow() {
    let m = build(&soup(3, vec![[0, 1, 2]]));
    check(&m);
    assert_eq!(topo(&m), (3, 3, 1, 1, 1));
    assert_eq!(
        Mesh::from_indexed(&soup(3, vec![[0, 1, 2], [0, 2, 1]])).err(),
        Some(BuildError::DoubledFace { faces: [0, 1] })
    );
    let mut two = soup(7, vec![[3, 4, 5], [3, 5, 6], [3, 6, 4], [4, 6, 5]]);
    two.triangles.extend([[0, 1, 2], [0, 2, 1]]);
    two.positions[6][2] = 1.0;
    assert_eq!(
        Mesh::from_indexed(&two).err(),
        Some(BuildError::DoubledFace { faces: [4, 5] })
    );
}

#[test]
fn compact_without_tombstones_is_identity() {
    let mut m = build(&torus(6, 5));
    let before = m.clone();
    let maps = m.compact();
    assert_eq!(m, before);
    assert_eq!(maps.vertices.len(), 30);
    assert!(maps
        .vertices
        .iter()
        .enumerate()
        .all(|(i, v)| *v == Some(VertexId(i as u32))));
    assert!(maps.faces.iter().all(|f| f.is_some()));
    assert_eq!(maps.edges.iter().flatten().count(), 90);
}

/// The octahedron sphere of the zoo with every coordinate multiplied by `s`.
fn scaled_sphere(s: f64) -> IndexedMesh {
    let mut m = zoo()
        .into_iter()
        .find(|(name, _)| *name == "octa_sphere2")
        .expect("zoo has octa_sphere2")
        .1;
    for p in &mut m.positions {
        *p = p.map(|c| c * s);
    }
    m
}

#[test]
fn coordinates_beyond_the_computable_range_are_refused() {
    for s in [1e100, 1e200, 1e-100, 0.0] {
        let m = scaled_sphere(s);
        assert!(
            matches!(
                Mesh::from_indexed(&m),
                Err(BuildError::OutOfScale(
                    delmesh::error::IndexError::OutOfScale { .. }
                ))
            ),
            "scale {s}"
        );
        assert!(m.check_scale().is_err(), "scale {s}");
    }
    // The limits themselves (the sphere has |coordinate| 1 and a diagonal of 2 sqrt 3).
    for s in [delmesh::soup::MAX_COORDINATE, delmesh::soup::MIN_DIAGONAL] {
        let m = scaled_sphere(s);
        assert!(Mesh::from_indexed(&m).is_ok(), "scale {s}");
    }
    // A tiny mesh's diagonal is told as it is, not underflowed to 0.
    let tiny = scaled_sphere(1e-300)
        .check_scale()
        .expect_err("tiny")
        .to_string();
    assert!(tiny.contains("diagonal 3.464e-300"), "{tiny}");
    let message = scaled_sphere(1e200)
        .check_scale()
        .expect_err("out of range")
        .to_string();
    assert!(
        message.contains("1.000e200") && message.contains("rescale"),
        "{message}"
    );
}

#[test]
fn a_file_beyond_the_computable_range_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("huge.off");
    let m = scaled_sphere(1e200);
    let mut text = format!("OFF\n{} {} 0\n", m.positions.len(), m.triangles.len());
    for p in &m.positions {
        text += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in &m.triangles {
        text += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    std::fs::write(&path, text).expect("write");
    let err = delmesh::read_mesh(&path, &Default::default()).expect_err("out of range");
    assert!(matches!(err, delmesh::Error::ArraysInFile { .. }), "{err}");
    let message = err.to_string();
    assert!(
        message.starts_with(&path.display().to_string()),
        "{message}"
    );
    assert!(!message.contains('\n'), "{message}");
}
