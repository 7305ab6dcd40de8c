//! Soup repair: tiny hand-made soups with exact expected reports, the output guarantee checked
//! by an independent validator, and a property test on shuffled and flipped closed meshes.
#![allow(clippy::unwrap_used)] // a test failing on an unexpected Err is the point

use std::collections::{HashMap, HashSet};

use delmesh::generate;
use delmesh::geom::{signed_volume, triangle_area, v3, DVec3};
use delmesh::soup::{repair, RepairOptions, RepairReport, SoupError};
use delmesh::{IndexedMesh, Soup};
use proptest::prelude::*;

/// Checks the repair guarantee independently of the implementation (hash maps, no sorting):
/// each undirected edge has 1 or 2 faces, each directed edge appears at most once, each vertex
/// is used and its faces form one fan. Returns the number of boundary edges.
fn check_manifold_oriented(m: &IndexedMesh) -> usize {
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    let mut undirected: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in m.triangles.iter().enumerate() {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "face {f} {t:?}"
        );
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            assert!(directed.insert((a, b)), "directed edge {a}->{b} used twice");
            undirected.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    for (e, fs) in &undirected {
        assert!(fs.len() <= 2, "edge {e:?} has faces {fs:?}");
    }
    // One fan per vertex: flood the faces around v through edges (v, w) with two faces.
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); m.positions.len()];
    for (f, t) in m.triangles.iter().enumerate() {
        for &v in t {
            around[v as usize].push(f);
        }
    }
    for (v, faces) in around.iter().enumerate() {
        assert!(!faces.is_empty(), "vertex {v} unreferenced");
        let mut seen = HashSet::from([faces[0]]);
        let mut stack = vec![faces[0]];
        while let Some(f) = stack.pop() {
            for &w in &m.triangles[f] {
                if w as usize == v {
                    continue;
                }
                let key = ((v as u32).min(w), (v as u32).max(w));
                for &g in &undirected[&key] {
                    if seen.insert(g) {
                        stack.push(g);
                    }
                }
            }
        }
        assert_eq!(seen.len(), faces.len(), "vertex {v} has more than one fan");
    }
    undirected.values().filter(|fs| fs.len() == 1).count()
}

fn volume(m: &IndexedMesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v3(m.positions[i as usize]));
            signed_volume(a, b, c)
        })
        .sum()
}

fn soup(positions: &[[f64; 3]], faces: &[&[u32]]) -> Soup {
    let mut s = Soup::new();
    s.positions = positions.to_vec();
    for f in faces {
        s.push_face(f);
    }
    s
}

fn defaults() -> RepairOptions {
    RepairOptions::default()
}

/// The report with only the input/output sizes and component counts filled in.
fn base(r: &RepairReport) -> RepairReport {
    RepairReport {
        input_vertices: r.input_vertices,
        input_faces: r.input_faces,
        output_vertices: r.output_vertices,
        output_faces: r.output_faces,
        components: r.components,
        closed_components: r.closed_components,
        vertex_map: r.vertex_map.clone(),
        vertex_origin: r.vertex_origin.clone(),
        ..RepairReport::default()
    }
}

const TET: [[f64; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
const TET_OUT: [&[u32]; 4] = [&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3]];

#[test]
fn clean_tetrahedron_is_untouched() {
    let (m, r) = repair(&soup(&TET, &TET_OUT), &defaults()).unwrap();
    assert!(r.is_clean(), "{:?}", r.lines());
    assert!(r.lines().is_empty());
    assert_eq!(
        m.triangles,
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    );
    assert_eq!((r.components, r.closed_components), (1, 1));
    assert!((volume(&m) - 1.0 / 6.0).abs() < 1e-15);
}

#[test]
fn weld_merges_duplicated_positions_of_two_triangles() {
    // Two triangles sharing the edge (1,0,0)-(0,1,0), stored STL-style with six corners; one
    // copy of the origin-side corner is written as -0.0.
    let p = [
        [0., 0., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [1., 0., -0.0],
        [1., 1., 0.],
        [0., 1., 0.],
    ];
    let s = soup(&p, &[&[0, 1, 2], &[3, 4, 5]]);
    let opts = RepairOptions {
        weld: true,
        ..defaults()
    };
    let (m, r) = repair(&s, &opts).unwrap();
    assert_eq!(r.welded_vertices, 2);
    assert_eq!(
        r,
        RepairReport {
            welded_vertices: 2,
            ..base(&r)
        }
    );
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    assert_eq!(check_manifold_oriented(&m), 4);
    // Without welding the triangles stay apart (and nothing else is wrong).
    let (m, r) = repair(&s, &defaults()).unwrap();
    assert!(r.is_clean());
    assert_eq!(m.positions.len(), 6);
}

#[test]
fn one_flipped_face_is_flipped_back() {
    // A closed tetrahedron with its last face reversed: the majority keeps its orientation.
    let faces: [&[u32]; 4] = [&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 3, 2]];
    let (m, r) = repair(&soup(&TET, &faces), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            flipped_faces: 1,
            ..base(&r)
        }
    );
    assert_eq!(m.triangles[3], [1, 2, 3]);
    check_manifold_oriented(&m);
    assert!(volume(&m) > 0.0);
    // On an open strip of two faces the tie goes to the first face.
    let p = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [1., 1., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 2], &[1, 2, 3]]), &defaults()).unwrap();
    assert_eq!(r.flipped_faces, 1);
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    // With orientation off the conflict is an error naming the edge.
    let err = repair(
        &soup(&p, &[&[0, 1, 2], &[1, 2, 3]]),
        &RepairOptions {
            orient: false,
            ..defaults()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        SoupError::InconsistentOrientation {
            count: 1,
            first: vec![[1, 2]]
        }
    );
}

#[test]
fn inside_out_tetrahedron_is_turned_outward() {
    let faces: [&[u32]; 4] = [&[0, 1, 2], &[0, 3, 1], &[0, 2, 3], &[1, 3, 2]];
    let (m, r) = repair(&soup(&TET, &faces), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            outward_flipped_components: 1,
            ..base(&r)
        }
    );
    assert!((volume(&m) - 1.0 / 6.0).abs() < 1e-15);
    check_manifold_oriented(&m);
    // An open component is never turned: there is no outside.
    let open: [&[u32]; 3] = [&[0, 1, 2], &[0, 3, 1], &[0, 2, 3]];
    let (_, r) = repair(&soup(&TET, &open), &defaults()).unwrap();
    assert_eq!(r.outward_flipped_components, 0);
    assert_eq!(r.closed_components, 0);
}

#[test]
fn duplicate_face_in_reverse_order_is_dropped() {
    let mut faces = TET_OUT.to_vec();
    faces.push(&[3, 2, 1]);
    let (m, r) = repair(&soup(&TET, &faces), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            dropped_duplicate_faces: 1,
            ..base(&r)
        }
    );
    assert_eq!(m.triangles.len(), 4);
    check_manifold_oriented(&m);
    // Kept: without the step, the repeated face makes a non-manifold edge.
    let err = repair(
        &soup(&TET, &faces),
        &RepairOptions {
            drop_duplicates: false,
            ..defaults()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, SoupError::NonManifoldEdges { count: 3, .. }),
        "{err}"
    );
}

#[test]
fn face_with_repeated_index_is_dropped_and_unreferenced_vertex_removed() {
    let mut p = TET.to_vec();
    p.push([5., 5., 5.]);
    let mut faces = TET_OUT.to_vec();
    faces.insert(1, &[0, 1, 1]);
    let (m, r) = repair(&soup(&p, &faces), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            dropped_degenerate_faces: 1,
            dropped_unreferenced_vertices: 1,
            ..base(&r)
        }
    );
    assert_eq!((m.positions.len(), m.triangles.len()), (4, 4));
    check_manifold_oriented(&m);
    let err = repair(
        &soup(&p, &faces),
        &RepairOptions {
            drop_degenerate: false,
            ..defaults()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        SoupError::DegenerateFaces {
            count: 1,
            first: vec![1]
        }
    );
    assert!(err.to_string().contains("--repair"));
    // Unreferenced vertices kept when asked.
    let (m, _) = repair(
        &soup(&p, &TET_OUT),
        &RepairOptions {
            drop_unreferenced: false,
            ..defaults()
        },
    )
    .unwrap();
    assert_eq!(m.positions.len(), 5);
}

#[test]
fn zero_area_triangle_with_distinct_indices_is_kept() {
    let p = [[0., 0., 0.], [1., 0., 0.], [2., 0., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 2]]), &defaults()).unwrap();
    assert!(r.is_clean());
    assert_eq!(m.triangles.len(), 1);
}

#[test]
fn only_degenerate_faces_is_no_faces() {
    let p = [[0., 0., 0.], [1., 0., 0.]];
    let err = repair(&soup(&p, &[&[0, 1, 1], &[0, 0, 0], &[0, 1]]), &defaults()).unwrap_err();
    assert_eq!(
        err,
        SoupError::NoFaces {
            faces: 3,
            degenerate: 3
        }
    );
    let err = repair(&Soup::new(), &defaults()).unwrap_err();
    assert!(matches!(err, SoupError::NoFaces { faces: 0, .. }));
}

/// Checks that triangles tile a planar polygon: each agrees with its normal and the areas add up.
fn check_tiling(m: &IndexedMesh, normal: DVec3, area: f64) {
    let mut total = 0.0;
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| v3(m.positions[i as usize]));
        let n = (b - a).cross(c - a);
        assert!(n.dot(normal) > 0.0, "triangle {t:?} is reversed or flat");
        total += triangle_area(a, b, c);
    }
    assert!((total - area).abs() < 1e-12, "area {total} != {area}");
}

#[test]
fn quad_is_split_into_two_triangles() {
    let p = [[0., 0., 0.], [2., 0., 0.], [2., 1., 0.], [0., 1., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 2, 3]]), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            triangulated_polygons: 1,
            ..base(&r)
        }
    );
    assert_eq!(m.triangles.len(), 2);
    check_tiling(&m, DVec3::Z, 2.0);
    check_manifold_oriented(&m);
}

#[test]
fn concave_l_hexagon_is_ear_clipped_inside_the_polygon() {
    // An L (area 3) whose blind fan from vertex 0 would cover the notch: starting at the
    // reflex corner's neighbour makes the fan fold.
    //   5---4
    //   |   |
    //   |   3---2
    //   |       |
    //   0-------1      -> rotated so that vertex 0 is next to the reflex corner (3).
    let l = [
        [0., 0., 0.],
        [2., 0., 0.],
        [2., 1., 0.],
        [1., 1., 0.],
        [1., 2., 0.],
        [0., 2., 0.],
    ];
    for start in 0..6 {
        let poly: Vec<u32> = (0..6).map(|k| ((start + k) % 6) as u32).collect();
        let (m, r) = repair(&soup(&l, &[&poly]), &defaults()).unwrap();
        assert_eq!(r.triangulated_polygons, 1);
        assert_eq!(r.fan_fallback_polygons, 0);
        assert_eq!(m.triangles.len(), 4);
        check_tiling(&m, DVec3::Z, 3.0);
        check_manifold_oriented(&m);
        // The same L tilted out of the xy plane and reversed: the Newell plane still works.
        let tilted: Vec<[f64; 3]> = l.iter().map(|q| [q[0], q[1] * 0.6, q[1] * 0.8]).collect();
        let rev: Vec<u32> = poly.iter().rev().copied().collect();
        let (m, _) = repair(&soup(&tilted, &[&rev]), &defaults()).unwrap();
        check_tiling(&m, -DVec3::new(0.0, -0.8, 0.6), 3.0);
    }
}

#[test]
fn three_faces_on_one_edge_is_an_error_or_one_face_dropped() {
    // Three fins on the edge 0-1.
    let p = [
        [0., 0., 0.],
        [1., 0., 0.],
        [0.5, 1., 0.],
        [0.5, -1., 0.],
        [0.5, 0., 1.],
    ];
    let faces: [&[u32]; 3] = [&[0, 1, 2], &[1, 0, 3], &[0, 1, 4]];
    let err = repair(&soup(&p, &faces), &defaults()).unwrap_err();
    assert_eq!(
        err,
        SoupError::NonManifoldEdges {
            count: 1,
            first: vec![[0, 1]]
        }
    );
    let msg = err.to_string();
    assert!(msg.contains("[0, 1]") && msg.contains("--repair"), "{msg}");
    let opts = RepairOptions {
        make_manifold: true,
        ..defaults()
    };
    let (m, r) = repair(&soup(&p, &faces), &opts).unwrap();
    assert_eq!(
        r,
        RepairReport {
            nonmanifold_edges: 1,
            dropped_nonmanifold_faces: 1,
            dropped_unreferenced_vertices: 1,
            ..base(&r)
        }
    );
    // The first face and the one running the other way are kept.
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 0, 3]]);
    check_manifold_oriented(&m);
}

#[test]
fn bowtie_vertex_is_an_error_or_split() {
    // Two closed tetrahedra sharing only vertex 0.
    let p = [
        [0., 0., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [-1., 0., 0.],
        [0., -1., 0.],
        [0., 0., -1.],
    ];
    let faces: [&[u32]; 8] = [
        &[0, 2, 1],
        &[0, 1, 3],
        &[0, 3, 2],
        &[1, 2, 3],
        &[0, 5, 4],
        &[0, 4, 6],
        &[0, 6, 5],
        &[4, 5, 6],
    ];
    let err = repair(&soup(&p, &faces), &defaults()).unwrap_err();
    assert_eq!(
        err,
        SoupError::NonManifoldVertices {
            count: 1,
            first: vec![0]
        }
    );
    let opts = RepairOptions {
        make_manifold: true,
        ..defaults()
    };
    let (m, r) = repair(&soup(&p, &faces), &opts).unwrap();
    assert_eq!(r.nonmanifold_vertices, 1);
    assert_eq!(r.split_vertices, 1);
    assert_eq!((r.components, r.closed_components), (2, 2));
    // The second tetrahedron is listed inside out.
    assert_eq!(r.outward_flipped_components, 1);
    assert_eq!(m.positions.len(), 8);
    assert_eq!(m.positions[7], m.positions[0]);
    assert_eq!(check_manifold_oriented(&m), 0);
    assert!(volume(&m) > 0.0);
}

#[test]
fn moebius_strip_is_non_orientable() {
    // A strip of 5 quads (10 triangles) whose ends are glued with a half twist.
    let n = 5;
    let mut p = Vec::new();
    for i in 0..n {
        let u = std::f64::consts::TAU * i as f64 / n as f64;
        // Centre line point plus s times a unit vector that turns by u / 2 about the tangent.
        for s in [-0.3, 0.3] {
            let (c, h) = ((u / 2.0).cos(), (u / 2.0).sin());
            p.push([(1.0 + s * c) * u.cos(), (1.0 + s * c) * u.sin(), s * h]);
        }
    }
    let mut tris: Vec<[u32; 3]> = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad joins the bottom edge to the top one: the half twist.
        let (c, d) = if i + 1 < n {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        tris.push([a as u32, c as u32, d as u32]);
        tris.push([a as u32, d as u32, b as u32]);
    }
    let s = Soup::from_triangles(p, &tris);
    let err = repair(&s, &defaults()).unwrap_err();
    assert!(
        matches!(err, SoupError::NonOrientable { face } if face < 10),
        "{err}"
    );
}

#[test]
fn polygon_with_consecutive_repeat_is_shortened() {
    let p = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 1, 2, 0]]), &defaults()).unwrap();
    assert_eq!(r.shortened_polygons, 1);
    assert_eq!(r.triangulated_polygons, 0);
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
}

#[test]
fn out_of_range_index_is_an_error_not_a_panic() {
    let mut s = soup(&TET, &TET_OUT);
    s.push_face(&[0, 1, 9]);
    let err = repair(&s, &defaults()).unwrap_err();
    assert_eq!(
        err,
        SoupError::IndexOutOfRange {
            face: 4,
            index: 9,
            vertices: 4
        }
    );
}

#[test]
fn all_steps_on_generated_meshes_keep_them() {
    for kind in generate::Kind::all() {
        let m = generate::generate(*kind, &generate::GenerateOptions::default());
        let s = Soup::from_triangles(m.positions.clone(), &m.triangles);
        let (out, r) = repair(&s, &RepairOptions::all()).unwrap();
        assert!(r.is_clean(), "{kind:?}: {:?}", r.lines());
        assert_eq!(out, m);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn shuffled_and_flipped_closed_meshes_repair_outward(
        seed in any::<u64>(),
        kind in 0usize..8,
        flips in proptest::collection::vec(any::<bool>(), 64),
    ) {
        let k = generate::Kind::all()[kind];
        let m = generate::generate(k, &generate::GenerateOptions { faces: 300, seed, perturb: 0.3 });
        // A seeded permutation (splitmix) and a flip pattern.
        let mut order: Vec<usize> = (0..m.triangles.len()).collect();
        let mut x = seed;
        for i in (1..order.len()).rev() {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            order.swap(i, (z ^ (z >> 31)) as usize % (i + 1));
        }
        let tris: Vec<[u32; 3]> = order
            .iter()
            .enumerate()
            .map(|(i, &f)| {
                let t = m.triangles[f];
                if flips[i % flips.len()] { [t[0], t[2], t[1]] } else { t }
            })
            .collect();
        let (out, r) = repair(&Soup::from_triangles(m.positions.clone(), &tris), &defaults()).unwrap();
        prop_assert_eq!(out.triangles.len(), m.triangles.len());
        prop_assert_eq!(check_manifold_oriented(&out), 0);
        let (v0, v1) = (volume(&m), volume(&out));
        prop_assert!(v1 > 0.0 && (v1 - v0).abs() < 1e-9 * v0.abs());
        prop_assert_eq!(r.closed_components, 1);
    }
}

#[test]
fn duplicate_polygon_in_another_rotation_and_direction_is_dropped() {
    let p = [[0., 0., 0.], [2., 0., 0.], [2., 1., 0.], [0., 1., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 2, 3], &[2, 1, 0, 3]]), &defaults()).unwrap();
    assert_eq!(
        r,
        RepairReport {
            triangulated_polygons: 1,
            dropped_duplicate_faces: 1,
            ..base(&r)
        }
    );
    assert_eq!(m.triangles.len(), 2);
}

#[test]
fn self_intersecting_polygon_falls_back_to_a_fan_and_says_so() {
    // A figure-eight quad: its Newell normal vanishes, so there is no plane to clip in.
    let p = [[0., 0., 0.], [1., 1., 0.], [1., 0., 0.], [0., 1., 0.]];
    let (m, r) = repair(&soup(&p, &[&[0, 1, 2, 3]]), &defaults()).unwrap();
    assert_eq!(r.fan_fallback_polygons, 1);
    assert_eq!(r.triangulated_polygons, 1);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert!(r.lines().iter().any(|l| l.contains("fan")));
}

#[test]
fn the_vertex_maps_follow_welds_and_drops() {
    // Vertex 0 is used by no face, vertex 5 repeats vertex 2's position (welded into it).
    let p = [
        [9., 9., 9.],
        [0., 0., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [1., 0., 0.],
    ];
    let s = soup(&p, &[&[1, 3, 2], &[1, 5, 4], &[1, 4, 3], &[5, 3, 4]]);
    let opts = RepairOptions {
        weld: true,
        ..defaults()
    };
    let (m, r) = repair(&s, &opts).unwrap();
    assert_eq!(m.positions.len(), 4);
    assert_eq!(r.vertex_map.len(), 6);
    assert_eq!(r.vertex_map[0], u32::MAX, "dropped");
    assert_eq!(r.vertex_map[5], r.vertex_map[2], "welded");
    for (f, &o) in r.vertex_map.iter().enumerate() {
        if o != u32::MAX {
            assert_eq!(m.positions[o as usize], p[f], "soup vertex {f}");
        }
    }
    assert_eq!(r.vertex_origin.len(), m.positions.len());
    for (o, &f) in r.vertex_origin.iter().enumerate() {
        assert_eq!(m.positions[o], p[f as usize], "output vertex {o}");
        assert_eq!(r.vertex_map[f as usize], o as u32);
    }
}
