//! Generators: topology (closed, manifold, oriented, Euler characteristic), geometry (volumes,
//! slivers, NLD edges), determinism and face counts.
#![allow(clippy::unwrap_used)] // a test failing on an unexpected Err is the point

use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;

use delmesh::generate::{self, GenerateOptions, Kind};
use delmesh::geom::{is_nld, opposite_angle_sum, signed_volume, triangle_angles, v3};
use delmesh::IndexedMesh;

/// Checks that every edge has exactly two faces using it in opposite directions, that no two
/// vertices share a position and every vertex is used; returns `V - E + F`.
fn check_closed(m: &IndexedMesh) -> i64 {
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for (f, t) in m.triangles.iter().enumerate() {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "face {f} {t:?}"
        );
        for k in 0..3 {
            let e = (t[k], t[(k + 1) % 3]);
            assert!((e.0 as usize) < m.positions.len());
            assert!(directed.insert(e), "directed edge {e:?} twice");
        }
    }
    for &(a, b) in &directed {
        assert!(directed.contains(&(b, a)), "edge {a}->{b} has no twin");
    }
    let mut used = vec![false; m.positions.len()];
    for t in &m.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "unreferenced vertex");
    let distinct: HashSet<[u64; 3]> = m
        .positions
        .iter()
        .map(|p| p.map(|c| (c + 0.0).to_bits()))
        .collect();
    assert_eq!(distinct.len(), m.positions.len(), "duplicate positions");
    m.positions.len() as i64 - (directed.len() / 2) as i64 + m.triangles.len() as i64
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

/// Interior edges whose opposite angles sum to more than pi.
fn nld_edges(m: &IndexedMesh) -> usize {
    let mut apex: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            apex.insert((t[k], t[(k + 1) % 3]), t[(k + 2) % 3]);
        }
    }
    let p = |i: u32| v3(m.positions[i as usize]);
    apex.iter()
        .filter(|(&(a, b), _)| a < b)
        .filter(|(&(a, b), &k)| {
            apex.get(&(b, a))
                .is_some_and(|&g| is_nld(opposite_angle_sum(p(a), p(b), p(k), p(g))))
        })
        .count()
}

/// Triangles whose smallest angle is under 5 degrees.
fn slivers(m: &IndexedMesh) -> usize {
    m.triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| v3(m.positions[i as usize]));
            triangle_angles(a, b, c)
                .iter()
                .fold(f64::MAX, |x, &y| x.min(y))
                < 5f64.to_radians()
        })
        .count()
}

fn chi(kind: Kind) -> i64 {
    match kind {
        Kind::Torus | Kind::PerturbedTorus | Kind::CadBoxWithHole => 0,
        _ => 2,
    }
}

#[test]
fn names_round_trip() {
    assert_eq!(Kind::all().len(), 8);
    for &k in Kind::all() {
        assert_eq!(Kind::from_name(k.name()), Some(k));
    }
    assert_eq!(
        Kind::from_name("cad-box-with-hole"),
        Some(Kind::CadBoxWithHole)
    );
    assert_eq!(Kind::from_name("uv-sphere"), Some(Kind::UvSphere));
    assert_eq!(Kind::from_name("sphere"), None);
}

#[test]
fn every_kind_is_closed_manifold_outward_with_the_right_euler_characteristic() {
    for faces in [100, 5000] {
        for &k in Kind::all() {
            let m = generate::generate(
                k,
                &GenerateOptions {
                    faces,
                    ..GenerateOptions::default()
                },
            );
            assert_eq!(check_closed(&m), chi(k), "{k:?} at {faces}");
            assert!(volume(&m) > 0.0, "{k:?} at {faces}");
            let n = m.triangles.len() as f64;
            let want = faces as f64;
            // The families' structure sets the granularity (icospheres have 20 n^2 faces).
            let tolerance = if faces < 1000 { 0.25 } else { 0.05 };
            assert!(
                (n - want).abs() <= tolerance * want,
                "{k:?}: {n} faces for {faces}"
            );
        }
    }
}

#[test]
fn direct_constructors_are_closed_too() {
    for s in 0..4 {
        let m = generate::icosphere(s);
        assert_eq!(m.triangles.len(), 20 * 4usize.pow(s));
        assert_eq!(check_closed(&m), 2);
    }
    assert_eq!(check_closed(&generate::uv_sphere(3, 2)), 2);
    assert_eq!(check_closed(&generate::uv_sphere(7, 5)), 2);
    assert_eq!(check_closed(&generate::torus(2.0, 0.5, 5, 3)), 0);
    assert_eq!(check_closed(&generate::cad_cylinder(3, 1)), 2);
    assert_eq!(check_closed(&generate::cad_cylinder(13, 4)), 2);
    for n in [8, 9, 10, 11, 37] {
        let m = generate::cad_box_with_hole(n);
        assert_eq!(m.triangles.len(), 4 * n as usize + 16);
        assert_eq!(check_closed(&m), 0);
        assert!(volume(&m) > 0.0);
    }
    // Silly arguments are clamped, not a panic.
    assert_eq!(check_closed(&generate::torus(f64::NAN, -1.0, 0, 0)), 0);
    assert_eq!(check_closed(&generate::cad_box_with_hole(0)), 0);
    let m = generate::generate(
        Kind::PerturbedIcosphere,
        &GenerateOptions {
            faces: 0,
            seed: 0,
            perturb: f64::INFINITY,
        },
    );
    assert_eq!(check_closed(&m), 2);
}

#[test]
fn volumes_approach_the_analytic_ones() {
    let sphere = 4.0 / 3.0 * PI;
    let mut last_error = f64::MAX;
    for s in 1..6 {
        let err = sphere - volume(&generate::icosphere(s));
        assert!(err > 0.0 && err < last_error, "subdivision {s}: {err}");
        last_error = err;
    }
    assert!(last_error / sphere < 2e-3, "{last_error}");
    let t = volume(&generate::torus(1.0, 0.3, 300, 100));
    let want = 2.0 * PI * PI * 1.0 * 0.3 * 0.3;
    assert!((t - want).abs() / want < 1e-3, "{t} vs {want}");
    let c = volume(&generate::cad_cylinder(1000, 1));
    assert!((c - 2.0 * PI).abs() / (2.0 * PI) < 1e-4, "{c}");
    let b = volume(&generate::cad_box_with_hole(1000));
    let want = 4.0 - PI * 0.25;
    assert!((b - want).abs() / want < 1e-4, "{b} vs {want}");
}

#[test]
fn cad_meshes_are_full_of_slivers() {
    for k in [Kind::CadCylinder, Kind::CadBoxWithHole] {
        let m = generate::generate(k, &GenerateOptions::default());
        let n = slivers(&m);
        assert!(
            n as f64 > 0.9 * m.triangles.len() as f64,
            "{k:?}: {n} of {}",
            m.triangles.len()
        );
    }
    // A smooth icosphere has none.
    assert_eq!(
        slivers(&generate::generate(
            Kind::Icosphere,
            &GenerateOptions::default()
        )),
        0
    );
}

#[test]
fn perturbed_meshes_have_nld_edges_and_keep_their_volume() {
    for (plain, perturbed) in [
        (Kind::Icosphere, Kind::PerturbedIcosphere),
        (Kind::UvSphere, Kind::PerturbedUvSphere),
        (Kind::Torus, Kind::PerturbedTorus),
    ] {
        let opts = GenerateOptions::default();
        let (a, b) = (
            generate::generate(plain, &opts),
            generate::generate(perturbed, &opts),
        );
        assert_eq!(a.triangles, b.triangles);
        let edges = 3 * b.triangles.len() / 2;
        let (nld_a, nld_b) = (nld_edges(&a), nld_edges(&b));
        let (va, vb) = (volume(&a), volume(&b));
        eprintln!("{perturbed:?}: {nld_b} NLD edges of {edges} (unperturbed {nld_a}); volume {va} -> {vb}");
        assert!(
            nld_b > edges / 40 && nld_b > 10 * nld_a.max(1),
            "{perturbed:?}: {nld_b} NLD edges of {edges} (unperturbed {nld_a})"
        );
        assert!((vb - va).abs() / va < 0.01, "{perturbed:?}: {va} -> {vb}");
        // No triangle turned over.
        for (ta, tb) in a.triangles.iter().zip(&b.triangles) {
            let n = |m: &IndexedMesh, t: &[u32; 3]| {
                let [x, y, z] = t.map(|i| v3(m.positions[i as usize]));
                (y - x).cross(z - x)
            };
            assert!(
                n(&a, ta).dot(n(&b, tb)) > 0.0,
                "{perturbed:?}: {ta:?} folded"
            );
        }
    }
}

#[test]
fn perturbation_is_deterministic_for_a_seed() {
    let opts = |seed| GenerateOptions {
        faces: 2000,
        seed,
        perturb: 0.3,
    };
    for k in [Kind::PerturbedIcosphere, Kind::PerturbedTorus] {
        let (a, b, c) = (
            generate::generate(k, &opts(7)),
            generate::generate(k, &opts(7)),
            generate::generate(k, &opts(8)),
        );
        assert_eq!(a, b);
        assert_ne!(a.positions, c.positions);
    }
    let base = generate::icosphere(2);
    assert_eq!(generate::perturb(&base, 0.0, 3), base);
}

#[test]
fn a_million_faces_is_near_the_target() {
    let opts = GenerateOptions {
        faces: 1_000_000,
        ..GenerateOptions::default()
    };
    for k in [
        Kind::PerturbedIcosphere,
        Kind::UvSphere,
        Kind::CadBoxWithHole,
    ] {
        let m = generate::generate(k, &opts);
        let n = m.triangles.len() as f64;
        assert!((n - 1e6).abs() < 0.02e6, "{k:?}: {n}");
    }
}

#[test]
fn height_fields_are_jittered_grids_with_one_boundary_loop() {
    let (nx, ny) = (12, 7);
    let flat = generate::height_field(nx, ny, [2.0, 1.0], 0.0, |_, _| 0.0);
    let jittered = generate::height_field(nx, ny, [2.0, 1.0], 0.3, |x, y| x * y);
    for m in [&flat, &jittered] {
        assert_eq!(m.positions.len(), ((nx + 1) * (ny + 1)) as usize);
        assert_eq!(m.triangles.len(), (2 * nx * ny) as usize);
        let mesh = delmesh::mesh::Mesh::from_indexed(m).expect("a manifold grid");
        assert_eq!(mesh.euler_characteristic(), 1);
        // Every triangle faces up (+z) on the plane: the jitter folds nothing over.
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| v3(m.positions[i as usize]));
            assert!((b - a).cross(c - a).z > 0.0);
        }
    }
    let (hx, hy) = (2.0 / nx as f64, 1.0 / ny as f64);
    let mut moved = 0;
    for (p, q) in flat.positions.iter().zip(&jittered.positions) {
        assert!((p[0] - q[0]).abs() <= 0.3 * hx && (p[1] - q[1]).abs() <= 0.3 * hy);
        assert_eq!(q[2], q[0] * q[1]);
        moved += usize::from(p[0] != q[0]);
    }
    // Interior vertices move, boundary ones do not.
    assert_eq!(moved, ((nx - 1) * (ny - 1)) as usize);
    // The same mesh every time.
    assert_eq!(
        jittered,
        generate::height_field(nx, ny, [2.0, 1.0], 0.3, |x, y| x * y)
    );
}
