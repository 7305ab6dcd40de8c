//! Exact metrics of hand-made meshes, by category: closed, with boundary, non-manifold, empty.

mod metrics_fixtures;

use delmesh::metrics::{compute, CompareOptions, Metrics, Report};
use delmesh::IndexedMesh;
use metrics_fixtures::*;
use std::f64::consts::PI;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[track_caller]
fn assert_close(a: f64, b: f64, tol: f64) {
    assert!(close(a, b, tol), "{a} != {b} (tol {tol})");
}

/// Checks the counts that any valid manifold fixture must satisfy.
#[track_caller]
fn assert_consistent(m: &Metrics) {
    assert_eq!(
        m.euler_characteristic,
        (m.vertices - m.isolated_vertices) as i64 - m.edges as i64
            + (m.faces - m.invalid_triangles) as i64
    );
    assert!(m.nld_edges <= m.edges - m.boundary_edges);
}

#[test]
fn tetrahedron_is_a_closed_genus_zero_delaunay_surface() {
    let m = compute(&tetrahedron());
    assert_consistent(&m);
    assert_eq!((m.vertices, m.faces, m.edges), (4, 4, 6));
    assert_eq!(
        (m.boundary_edges, m.boundary_loops, m.components),
        (0, 0, 1)
    );
    assert_eq!(m.euler_characteristic, 2);
    assert_eq!(m.genus, Some(0));
    assert!(m.closed && m.manifold);
    assert_eq!(m.nld_edges, 0);
    assert_eq!(m.nld_fraction, 0.0);
    assert_eq!(m.negative_cotan_weights, 0);
    // Edges of the slanted face see 90 + 60 degrees.
    assert_close(m.max_angle_sum, 5.0 * PI / 6.0, 1e-14);
    assert_close(m.max_angle_sum_deg, 150.0, 1e-12);
    assert_close(m.min_angle_deg, 45.0, 1e-12);
    assert_close(m.max_angle_deg, 90.0, 1e-12);
    assert_close(m.mean_min_angle_deg, (3.0 * 45.0 + 60.0) / 4.0, 1e-12);
    assert_eq!(m.frac_min_angle_below_30, 0.0);
    let q_right = 3f64.sqrt() * (2f64.sqrt() - 1.0);
    assert_close(m.min_quality, q_right, 1e-12);
    assert_close(m.mean_quality, (3.0 * q_right + 1.0) / 4.0, 1e-12);
    let area = 1.5 + 3f64.sqrt() / 2.0;
    assert_close(m.area, area, 1e-14);
    assert_close(m.volume.expect("closed"), 1.0 / 6.0, 1e-14);
    assert_close(m.r.expect("closed"), 6.0 * area, 1e-14);
    assert_close(m.bbox_diagonal, 3f64.sqrt(), 1e-14);
    assert_close(m.min_edge_length, 1.0, 1e-14);
    assert_close(m.mean_edge_length, (3.0 + 3.0 * 2f64.sqrt()) / 6.0, 1e-14);
}

#[test]
fn unit_cube_has_volume_one_area_six_and_r_six() {
    let m = compute(&unit_cube());
    assert_consistent(&m);
    assert_eq!((m.vertices, m.faces, m.edges), (8, 12, 18));
    assert_eq!(m.euler_characteristic, 2);
    assert_eq!(m.genus, Some(0));
    assert!(m.closed && m.manifold);
    assert_eq!(m.components, 1);
    assert_eq!(m.volume, Some(1.0));
    assert_eq!(m.area, 6.0);
    assert_eq!(m.r, Some(6.0));
    // Face diagonals sit exactly on the threshold (90 + 90): Delaunay, zero cotan weight.
    assert_eq!(m.nld_edges, 0);
    assert_eq!(m.negative_cotan_weights, 0);
    assert_close(m.max_angle_sum, PI, 1e-15);
    assert_close(m.min_angle_deg, 45.0, 1e-12);
}

#[test]
fn volume_is_translation_invariant_and_flips_sign_with_orientation() {
    let cube = unit_cube();
    for shift in [[1e3, -2e3, 5e2], [-7.25, 0.5, 1e5], [1e6, 1e6, 1e6]] {
        let moved = map_positions(&cube, |p| {
            [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]]
        });
        let m = compute(&moved);
        assert_close(m.volume.expect("closed"), 1.0, 1e-12);
        assert_close(m.area, 6.0, 1e-12);
    }
    let mut inside_out = cube.clone();
    for t in &mut inside_out.triangles {
        t.swap(1, 2);
    }
    let m = compute(&inside_out);
    assert!(m.closed && m.manifold);
    assert_eq!(m.volume, Some(-1.0));
}

/// Area and volume the plain way: serial, about the origin, written out here.
fn naive_area_volume(m: &IndexedMesh) -> (f64, f64) {
    let (mut area, mut volume) = (0.0, 0.0);
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        area += 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let bxc = [
            b[1] * c[2] - b[2] * c[1],
            b[2] * c[0] - b[0] * c[2],
            b[0] * c[1] - b[1] * c[0],
        ];
        volume += (a[0] * bxc[0] + a[1] * bxc[1] + a[2] * bxc[2]) / 6.0;
    }
    (area, volume)
}

#[test]
fn area_and_volume_agree_with_a_naive_serial_sum() {
    for m in [
        jitter(&uv_sphere(60, 90, 1.0, [0.1, -0.2, 0.3]), 0.004),
        jitter(&torus(200, 80, 3.0, 1.0), 0.01),
        tetrahedron(),
    ] {
        let (area, volume) = naive_area_volume(&m);
        let got = compute(&m);
        assert!(got.closed, "fixture must be closed");
        assert_close(got.area, area, 1e-12);
        assert_close(got.volume.expect("closed"), volume, 1e-12);
    }
}

#[test]
fn sphere_and_torus_have_their_genus() {
    let s = compute(&uv_sphere(10, 16, 1.0, [0.0; 3]));
    assert_consistent(&s);
    assert_eq!((s.euler_characteristic, s.genus), (2, Some(0)));
    assert!(s.closed && s.manifold);
    let t = compute(&torus(30, 12, 3.0, 1.0));
    assert_consistent(&t);
    assert_eq!((t.euler_characteristic, t.genus), (0, Some(1)));
    assert!(t.closed && t.manifold);
    // Torus volume 2 pi^2 R r^2, approached from below by the inscribed polyhedron.
    let exact = 2.0 * PI * PI * 3.0;
    let v = t.volume.expect("closed");
    assert!(v < exact && v > 0.9 * exact, "{v} vs {exact}");
}

/// The quad (A, B, C, D) = ((0,0), (1,-0.3), (2,0), (1,0.3)): its long diagonal AC sees two
/// obtuse angles (NLD), its short diagonal BD two acute ones.
fn kite(long_diagonal: bool) -> IndexedMesh {
    let positions = vec![[0., 0., 0.], [1., -0.3, 0.], [2., 0., 0.], [1., 0.3, 0.]];
    let triangles = if long_diagonal {
        vec![[0, 1, 2], [0, 2, 3]]
    } else {
        vec![[0, 1, 3], [1, 2, 3]]
    };
    mesh(positions, triangles)
}

#[test]
fn kite_counts_its_long_diagonal_as_nld_and_its_flip_as_delaunay() {
    let m = compute(&kite(true));
    assert_consistent(&m);
    assert_eq!((m.edges, m.boundary_edges, m.boundary_loops), (5, 4, 1));
    assert_eq!((m.euler_characteristic, m.genus), (1, Some(0)));
    assert!(!m.closed && m.manifold);
    assert_eq!(m.volume, None);
    assert_eq!(m.r, None);
    assert_eq!(m.nld_edges, 1);
    assert_eq!(m.nld_fraction, 1.0);
    assert_close(m.max_angle_sum, 2.0 * PI - 4.0 * 0.3f64.atan(), 1e-14);
    assert_eq!(m.negative_cotan_weights, 1);

    let f = compute(&kite(false));
    assert_eq!(f.nld_edges, 0);
    assert_eq!(f.nld_fraction, 0.0);
    assert_close(f.max_angle_sum, 4.0 * 0.3f64.atan(), 1e-14);
    assert_eq!(f.negative_cotan_weights, 0);
    // Same area either way.
    assert_close(f.area, 0.6, 1e-14);
    assert_close(m.area, 0.6, 1e-14);
}

#[test]
fn obtuse_boundary_angle_gives_a_negative_cotan_weight_but_no_nld_edge() {
    // A single triangle with a 120-degree apex: its opposite boundary edge has cot < 0.
    let t = mesh(
        vec![[0., 0., 0.], [2., 0., 0.], [1., 1.0 / 3f64.sqrt(), 0.]],
        vec![[0, 1, 2]],
    );
    let m = compute(&t);
    assert_eq!(m.nld_edges, 0);
    assert_eq!(m.negative_cotan_weights, 1);
    assert_eq!(m.max_angle_sum, 0.0);
    assert_close(m.max_angle_deg, 120.0, 1e-12);
    assert_close(m.min_angle_deg, 30.0, 1e-12);
    assert_eq!(m.frac_min_angle_below_30, 0.0);
}

#[test]
fn open_grid_has_one_boundary_loop() {
    let n = 7;
    let m = compute(&grid(n));
    assert_consistent(&m);
    let n = n as usize;
    assert_eq!(m.vertices, (n + 1) * (n + 1));
    assert_eq!(m.faces, 2 * n * n);
    assert_eq!(m.boundary_edges, 4 * n);
    assert_eq!(m.boundary_loops, 1);
    assert_eq!(
        (m.euler_characteristic, m.genus, m.components),
        (1, Some(0), 1)
    );
    assert!(m.manifold && !m.closed);
    assert_eq!(m.nld_edges, 0);
    assert_close(m.area, (n * n) as f64, 1e-14);
}

#[test]
fn annulus_has_two_boundary_loops() {
    let m = compute(&annulus(24));
    assert_consistent(&m);
    assert_eq!((m.vertices, m.faces, m.edges), (48, 48, 96));
    assert_eq!((m.boundary_edges, m.boundary_loops), (48, 2));
    assert_eq!((m.euler_characteristic, m.genus), (0, Some(0)));
    assert!(m.manifold && !m.closed);
}

#[test]
fn two_disjoint_tetrahedra_are_two_components() {
    let a = tetrahedron();
    let mut positions = a.positions.clone();
    positions.extend(a.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut triangles = a.triangles.clone();
    triangles.extend(a.triangles.iter().map(|t| t.map(|i| i + 4)));
    let m = compute(&mesh(positions, triangles));
    assert_consistent(&m);
    assert_eq!(m.components, 2);
    assert_eq!((m.euler_characteristic, m.genus), (4, Some(0)));
    assert!(m.closed && m.manifold);
    assert_close(m.volume.expect("closed"), 2.0 / 6.0, 1e-14);
}

#[test]
fn three_faces_on_one_edge_are_non_manifold_without_panicking() {
    let m = compute(&mesh(
        vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [0., -1., 0.],
            [0., 0., 1.],
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    ));
    assert!(!m.manifold && !m.closed);
    assert_eq!(m.non_manifold_edges, 1);
    assert_eq!(m.genus, None);
    assert_eq!(m.volume, None);
    // NLD is only over edges with exactly two faces; there are none.
    assert_eq!(m.nld_edges, 0);
    assert_eq!(m.nld_fraction, 0.0);
    assert_eq!((m.edges, m.boundary_edges), (7, 6));
    assert_eq!(m.components, 1);
    assert!(!m.summary().is_empty());
}

#[test]
fn bow_tie_vertex_and_misoriented_pair_are_non_manifold() {
    // Two triangles touching at vertex 0 only.
    let m = compute(&mesh(
        vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [-1., 0., 0.],
            [-1., -1., 0.],
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    ));
    assert!(!m.manifold);
    assert_eq!(m.non_manifold_vertices, 1);
    assert_eq!((m.non_manifold_edges, m.inconsistent_edges), (0, 0));
    assert_eq!(m.components, 1);
    assert_eq!(m.boundary_loops, 1);
    assert_eq!(m.genus, None);

    // The kite with one face reversed: its diagonal is traversed twice in the same direction.
    let mut k = kite(true);
    k.triangles[1] = [2, 0, 3];
    let m = compute(&k);
    assert!(!m.manifold);
    assert_eq!(m.inconsistent_edges, 1);
    assert_eq!(m.non_manifold_vertices, 0);
    // Angles do not depend on orientation: still one NLD edge.
    assert_eq!(m.nld_edges, 1);
}

#[test]
fn cube_with_a_misoriented_face_is_not_closed() {
    let mut cube = unit_cube();
    cube.triangles[0].swap(1, 2);
    let m = compute(&cube);
    assert!(!m.closed && !m.manifold);
    assert_eq!(m.boundary_edges, 0);
    assert_eq!(m.inconsistent_edges, 3);
    assert_eq!(m.volume, None);
}

#[test]
fn invalid_triangles_and_isolated_vertices_are_counted_and_skipped() {
    let mut t = tetrahedron();
    t.positions.push([9., 9., 9.]); // isolated
    t.triangles.push([0, 1, 99]); // out of range
    t.triangles.push([2, 2, 3]); // repeated index
    let m = compute(&t);
    assert_eq!((m.vertices, m.faces), (5, 6));
    assert_eq!((m.isolated_vertices, m.invalid_triangles), (1, 2));
    assert!(!m.manifold && !m.closed);
    assert_eq!(m.edges, 6);
    assert_eq!(m.euler_characteristic, 2);
    // The isolated vertex does not stretch the box.
    assert_close(m.bbox_diagonal, 3f64.sqrt(), 1e-14);
}

#[test]
fn empty_mesh_gives_zeros_and_no_volume() {
    for m in [
        IndexedMesh::default(),
        mesh(vec![[0., 0., 0.], [1., 2., 3.]], vec![]),
    ] {
        let m = compute(&m);
        assert_eq!(
            (m.faces, m.edges, m.components, m.boundary_loops),
            (0, 0, 0, 0)
        );
        assert!(!m.closed);
        assert!(m.manifold);
        assert_eq!(m.genus, Some(0));
        assert_eq!(m.volume, None);
        assert_eq!(m.r, None);
        assert_eq!(m.area, 0.0);
        assert_eq!(m.min_angle_deg, 0.0);
        assert_eq!(m.bbox_diagonal, 0.0);
        assert_eq!(m.mean_edge_length, 0.0);
        assert_eq!(m.euler_characteristic, 0);
        let json = Report {
            metrics: m,
            comparison: None,
            certified: None,
        }
        .to_json()
        .expect("serialises");
        assert!(!json.contains("NaN"));
    }
}

#[test]
fn right_isoceles_and_equilateral_triangles() {
    let r = compute(&mesh(
        vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]],
        vec![[0, 1, 2]],
    ));
    assert_close(r.min_angle_deg, 45.0, 1e-12);
    assert_close(r.max_angle_deg, 90.0, 1e-12);
    assert_eq!(r.frac_min_angle_below_5, 0.0);
    assert_eq!(r.frac_min_angle_below_15, 0.0);
    assert_eq!(r.frac_min_angle_below_30, 0.0);
    assert_close(r.min_quality, 3f64.sqrt() * (2f64.sqrt() - 1.0), 1e-12);
    assert_eq!((r.boundary_edges, r.boundary_loops), (3, 1));

    let e = compute(&mesh(
        vec![[0., 0., 0.], [1., 0., 0.], [0.5, 3f64.sqrt() / 2.0, 0.]],
        vec![[0, 1, 2]],
    ));
    assert_close(e.min_quality, 1.0, 1e-12);
    assert_close(e.mean_quality, 1.0, 1e-12);
    assert_close(e.min_angle_deg, 60.0, 1e-12);
    assert_close(e.mean_min_angle_deg, 60.0, 1e-12);
}

#[test]
fn angle_fractions_count_slivers() {
    // Two triangles: a 2-degree sliver and a right isoceles one, sharing no edge.
    let t = (2f64).to_radians().tan();
    let m = compute(&mesh(
        vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [1., t, 0.],
            [5., 0., 0.],
            [6., 0., 0.],
            [5., 1., 0.],
        ],
        vec![[0, 1, 2], [3, 4, 5]],
    ));
    assert_close(m.min_angle_deg, 2.0, 1e-10);
    assert_eq!(m.frac_min_angle_below_5, 0.5);
    assert_eq!(m.frac_min_angle_below_15, 0.5);
    assert_eq!(m.frac_min_angle_below_30, 0.5);
    assert_close(m.mean_min_angle_deg, 23.5, 1e-10);
    assert_eq!(m.components, 2);
}

#[test]
fn report_json_has_the_documented_top_level_keys() {
    let cube = unit_cube();
    let scaled = map_positions(&cube, |p| p.map(|c| 2.0 * c));
    let report = Report::new(
        &scaled,
        Some(&cube),
        &CompareOptions {
            samples: 1000,
            seed: 1,
        },
    );
    let v: serde_json::Value =
        serde_json::from_str(&report.to_json().expect("serialises")).expect("valid JSON");
    for key in [
        "vertices",
        "faces",
        "edges",
        "boundary_edges",
        "boundary_loops",
        "euler_characteristic",
        "genus",
        "components",
        "closed",
        "manifold",
        "nld_edges",
        "nld_fraction",
        "max_angle_sum",
        "max_angle_sum_deg",
        "negative_cotan_weights",
        "min_angle_deg",
        "mean_min_angle_deg",
        "max_angle_deg",
        "frac_min_angle_below_5",
        "frac_min_angle_below_15",
        "frac_min_angle_below_30",
        "min_quality",
        "mean_quality",
        "volume",
        "area",
        "r",
        "bbox_diagonal",
        "mean_edge_length",
        "min_edge_length",
        "isolated_vertices",
        "invalid_triangles",
        "non_manifold_edges",
        "inconsistent_edges",
        "non_manifold_vertices",
        "delta_r",
        "volume_change_rel",
        "area_change_rel",
        "hausdorff",
        "hausdorff_rel",
        "mean_distance",
        "mean_distance_rel",
        "samples_per_surface",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["volume"], 8.0);
    assert_eq!(v["r"], 3.0);
    assert_eq!(v["delta_r"], 0.5);
    assert_eq!(v["volume_change_rel"], 7.0);
    assert_eq!(v["area_change_rel"], 3.0);
    assert_eq!(v["closed"], true);
    let alone = serde_json::to_value(Report {
        metrics: compute(&cube),
        comparison: None,
        certified: None,
    })
    .expect("serialises");
    assert!(alone.get("hausdorff").is_none());
    assert_eq!(alone["genus"], 0);
}

/// Edge counts, NLD edges and negative cotan weights the plain way: a map per edge.
fn naive_edges(m: &IndexedMesh) -> (usize, usize, usize, usize, f64) {
    use delmesh::geom::{cot_at, is_nld, opposite_angle_sum, DVec3};
    use std::collections::HashMap;
    let p = |i: u32| DVec3::from_array(m.positions[i as usize]);
    let mut map: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (u, v, o) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            map.entry((u.min(v), u.max(v))).or_default().push(o);
        }
    }
    let (mut boundary, mut nld, mut negative, mut max_sum) = (0, 0, 0, 0.0f64);
    for (&(u, v), opp) in &map {
        match opp.as_slice() {
            [o] => {
                boundary += 1;
                negative += usize::from(cot_at(p(*o), p(u), p(v)) < 0.0);
            }
            [o1, o2] => {
                let s = opposite_angle_sum(p(u), p(v), p(*o1), p(*o2));
                nld += usize::from(is_nld(s));
                max_sum = max_sum.max(s);
                negative +=
                    usize::from(cot_at(p(*o1), p(u), p(v)) + cot_at(p(*o2), p(u), p(v)) < 0.0);
            }
            _ => {}
        }
    }
    (map.len(), boundary, nld, negative, max_sum)
}

#[test]
fn edge_counts_agree_with_a_naive_edge_map() {
    let mut holed = jitter(&uv_sphere(30, 40, 1.0, [0.0; 3]), 0.03);
    // Remove every 17th face: boundaries, and bow-ties where two holes touch.
    holed.triangles = holed
        .triangles
        .iter()
        .enumerate()
        .filter(|(f, _)| f % 17 != 0)
        .map(|(_, t)| *t)
        .collect();
    for m in [
        holed,
        jitter(&grid(40), 0.3),
        jitter(&torus(50, 20, 3.0, 1.0), 0.05),
    ] {
        let (edges, boundary, nld, negative, max_sum) = naive_edges(&m);
        let got = compute(&m);
        assert_eq!(got.edges, edges);
        assert_eq!(got.boundary_edges, boundary);
        assert!(nld > 0, "fixture should have NLD edges");
        assert_eq!(got.nld_edges, nld);
        assert_eq!(got.negative_cotan_weights, negative);
        assert_close(got.max_angle_sum, max_sum, 1e-15);
        assert_consistent(&got);
    }
}
