//! Slivers on the CAD-like shared meshes (issue 3's goal: a smaller fraction of triangles
//! under 5 degrees than the input on cross.stl and rounded_cube.stl), plus an ignored
//! diagnostic that says what the slivers are and where they lie.

mod nld_support;
use nld_support::count_nld;

mod shared_support;
use shared_support::shared;

use delmesh::delaunay::{construct, ConstructOptions, ConstructReport, Delta};
use delmesh::generate::{generate, GenerateOptions, Kind};
use delmesh::geom::{angle_between, doubled_area_vector, triangle_angles, DVec3};
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;
use std::collections::HashMap;

/// Construction with `opts`, checked: valid, complete, 0 NLD recounted, topology kept,
/// Hausdorff within 0.1% of the diagonal.
fn run(name: &str, input: &IndexedMesh, opts: &ConstructOptions) -> ConstructReport {
    let mut m = Mesh::from_indexed(input).unwrap_or_else(|e| panic!("{name}: {e}"));
    let chi = m.euler_characteristic();
    let r = construct(&mut m, opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name}: {}; {} sliver collapses; under 5 deg {:.3}% -> {:.3}%; min angle {:.2} -> {:.2}",
        r.summary(),
        r.sliver_collapses,
        100.0 * r.frac_below_5_before,
        100.0 * r.frac_below_5_after,
        r.min_angle_before_deg,
        r.min_angle_after_deg
    );
    m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(r.is_complete(), "{name}: {}", r.summary());
    assert_eq!(count_nld(&m.to_indexed()), 0, "{name}");
    assert_eq!(m.euler_characteristic(), chi, "{name}");
    let h = r.hausdorff_rel.expect("measured by default");
    assert!(h <= 1e-3, "{name}: Hausdorff {h}");
    r
}

fn defaults() -> ConstructOptions {
    ConstructOptions {
        check_invariants: false,
        ..Default::default()
    }
}

/// Issue 3's goal on the CAD-like shared meshes: fewer triangles under 5 degrees than the
/// input, at most twice the input vertices, fewer vertices than Liu 2015's splitting, and a
/// smallest angle no worse.
#[test]
fn cad_like_shared_meshes_lose_slivers() {
    // (file, Liu 2015's output vertex count from the issue)
    for (name, liu) in [("cross.stl", 12541), ("rounded_cube.stl", 31833)] {
        let Some(input) = shared(name) else { continue };
        let r = run(name, &input, &defaults());
        assert!(
            r.frac_below_5_after < r.frac_below_5_before,
            "{name}: {} -> {} of triangles under 5 degrees",
            r.frac_below_5_before,
            r.frac_below_5_after
        );
        assert!(r.sliver_collapses > 0, "{name}: {}", r.summary());
        assert!(
            r.vertices_out <= 2 * r.vertices_in,
            "{name}: {}",
            r.summary()
        );
        assert!(r.vertices_out < liu, "{name}: {}", r.summary());
        assert!(r.min_angle_after_deg >= r.min_angle_before_deg, "{name}");
    }
}

/// The sliver pass on a generated mesh (no shared files needed): a UV sphere is already
/// Delaunay, and its pole needles are collapsed without the smallest angle dropping; with the
/// pass off, or in exact mode, nothing is collapsed.
#[test]
fn sliver_pass_collapses_uv_sphere_pole_needles() {
    let input = generate(
        Kind::UvSphere,
        &GenerateOptions {
            faces: 5000,
            ..Default::default()
        },
    );
    let r = run("uv sphere 5k", &input, &defaults());
    assert!(r.sliver_collapses > 0, "{}", r.summary());
    assert_eq!(r.collapses, r.sliver_collapses, "{}", r.summary());
    assert!(r.vertices_out < r.vertices_in);
    assert!(r.frac_below_5_after < r.frac_below_5_before);
    assert!(r.min_angle_after_deg >= r.min_angle_before_deg);
    for opts in [
        ConstructOptions {
            collapse_slivers: false,
            ..defaults()
        },
        ConstructOptions {
            delta: Delta::Absolute(0.0),
            ..defaults()
        },
    ] {
        let r = run("uv sphere 5k, no pass", &input, &opts);
        assert_eq!(r.sliver_collapses, 0);
        assert_eq!(r.vertices_out, r.vertices_in);
        assert_eq!(r.frac_below_5_after, r.frac_below_5_before);
    }
}

/// The shape guard holds as measured (symmetric Hausdorff, sampled by `metrics::compare`) on
/// the 4k-face perturbed UV sphere, where it used to overshoot (5.65e-4 for a 5e-4 guard)
/// before near-coplanar flips sampled the point where the two diagonals pass each other.
#[test]
fn near_coplanar_flip_guard_holds_on_perturbed_uv_sphere() {
    let input = generate(
        Kind::PerturbedUvSphere,
        &GenerateOptions {
            faces: 4000,
            ..Default::default()
        },
    );
    let opts = defaults();
    let r = run("perturbed uv sphere 4k", &input, &opts);
    assert!(r.near_coplanar_flips > 0);
    let h = r.hausdorff_rel.expect("measured");
    assert!(h <= opts.max_hausdorff_rel, "Hausdorff {h} over the guard");
}

/// One sliver (a triangle with an angle under 5 degrees) and its surroundings.
#[derive(Debug, Clone, Copy)]
struct Sliver {
    /// Largest angle, degrees: near 180 = a cap, else a needle.
    max_angle: f64,
    /// Shortest edge over the mean input edge.
    short_rel: f64,
    /// Largest dihedral angle (degrees) to a neighbour across its edges.
    max_dihedral: f64,
    /// Dihedral across the shortest edge (needles) or the longest edge (caps).
    key_dihedral: f64,
}

fn slivers(m: &IndexedMesh, mean: f64) -> (usize, Vec<Sliver>) {
    let p = |v: u32| DVec3::from_array(m.positions[v as usize]);
    let mut across: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in m.triangles.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            across.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let normal = |f: usize| {
        let t = m.triangles[f];
        doubled_area_vector(p(t[0]), p(t[1]), p(t[2]))
    };
    let mut out = Vec::new();
    for (f, t) in m.triangles.iter().enumerate() {
        let ang = triangle_angles(p(t[0]), p(t[1]), p(t[2])).map(f64::to_degrees);
        if ang.iter().all(|&a| a >= 5.0) {
            continue;
        }
        let mut dihedral = [0.0; 3];
        let mut len = [0.0; 3];
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            len[c] = (p(a) - p(b)).length();
            if let Some(fs) = across.get(&(a.min(b), a.max(b))) {
                for &g in fs {
                    if g != f {
                        dihedral[c] = angle_between(normal(f), normal(g)).to_degrees();
                    }
                }
            }
        }
        let max_angle = ang.iter().copied().fold(0.0, f64::max);
        let (short, long) = (0..3).fold((0, 0), |(s, l), c| {
            (
                if len[c] < len[s] { c } else { s },
                if len[c] > len[l] { c } else { l },
            )
        });
        out.push(Sliver {
            max_angle,
            short_rel: len[short] / mean,
            max_dihedral: dihedral.iter().copied().fold(0.0, f64::max),
            key_dihedral: if max_angle > 150.0 {
                dihedral[long]
            } else {
                dihedral[short]
            },
        });
    }
    (m.triangles.len(), out)
}

fn mean_edge(m: &IndexedMesh) -> f64 {
    let p = |v: u32| DVec3::from_array(m.positions[v as usize]);
    let (mut s, mut n) = (0.0, 0);
    for t in &m.triangles {
        for c in 0..3 {
            s += (p(t[c]) - p(t[(c + 1) % 3])).length();
            n += 1;
        }
    }
    s / n as f64
}

fn describe(label: &str, m: &IndexedMesh, mean: f64) {
    let (n, s) = slivers(m, mean);
    let caps = s.iter().filter(|x| x.max_angle > 150.0).count();
    let flat = s.iter().filter(|x| x.max_dihedral < 0.5).count();
    let hist = |f: &dyn Fn(&Sliver) -> f64, edges: &[f64]| {
        let mut h = vec![0usize; edges.len() + 1];
        for x in &s {
            let v = f(x);
            h[edges.iter().take_while(|&&e| v >= e).count()] += 1;
        }
        h
    };
    eprintln!(
        "{label}: {} of {n} triangles under 5 deg ({:.3}%): {caps} caps (max angle > 150), {} needles; {flat} on flat patches (all dihedrals < 0.5 deg)",
        s.len(),
        100.0 * s.len() as f64 / n as f64,
        s.len() - caps
    );
    let d = [0.5, 2.0, 10.0, 30.0, 60.0];
    eprintln!(
        "  max dihedral bins {d:?}: {:?}",
        hist(&|x| x.max_dihedral, &d)
    );
    eprintln!(
        "  key-edge dihedral (needle: short edge, cap: long edge) bins {d:?}: {:?}",
        hist(&|x| x.key_dihedral, &d)
    );
    let l = [0.05, 0.1, 0.2, 0.5, 1.0];
    eprintln!(
        "  shortest edge / mean input edge bins {l:?}: {:?}",
        hist(&|x| x.short_rel, &l)
    );
    let a = [30.0, 90.0, 120.0, 150.0, 170.0];
    eprintln!("  max angle bins {a:?}: {:?}", hist(&|x| x.max_angle, &a));
}

/// What the slivers of the CAD-like meshes are, before and after construction.
/// `cargo test -p delmesh --test delaunay_slivers -- --ignored --nocapture`
#[test]
#[ignore]
fn diagnose_slivers() {
    for name in ["rounded_cube.stl", "cross.stl"] {
        let Some(input) = shared(name) else { return };
        let mean = mean_edge(&input);
        describe(&format!("{name} input"), &input, mean);
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let opts = ConstructOptions {
            check_invariants: false,
            ..Default::default()
        };
        let r = construct(&mut m, &opts).expect("runs");
        eprintln!(
            "{name}: {} ({} sliver collapses, min angle {:.2} -> {:.2})",
            r.summary(),
            r.sliver_collapses,
            r.min_angle_before_deg,
            r.min_angle_after_deg
        );
        describe(&format!("{name} output"), &m.to_indexed(), mean);
    }
}

/// The largest distance from `from` to the surface `to`, sampled on a barycentric grid of
/// every triangle (`n` steps per edge; vertices, edge points and interior points).
fn one_sided(from: &IndexedMesh, to: &IndexedMesh, n: usize) -> f64 {
    let surface = delmesh::metrics::SurfaceDistance::new(to);
    let p = |v: u32| DVec3::from_array(from.positions[v as usize]);
    let mut worst: f64 = 0.0;
    for t in &from.triangles {
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                worst = worst.max(surface.distance(a + (b - a) * u + (c - a) * v));
            }
        }
    }
    worst
}

/// Which direction of the Hausdorff distance exceeds the shape guard on the 4k-face perturbed
/// UV sphere (issue 3), with the construction's passes turned off one at a time.
/// `cargo test -p delmesh --test delaunay_slivers -- --ignored --nocapture`
#[test]
#[ignore]
fn diagnose_guard_directions() {
    let input = generate(
        Kind::PerturbedUvSphere,
        &GenerateOptions {
            faces: 4000,
            ..Default::default()
        },
    );
    let base = ConstructOptions {
        check_invariants: false,
        ..Default::default()
    };
    for (label, opts) in [
        ("default", base.clone()),
        (
            "no sliver pass",
            ConstructOptions {
                collapse_slivers: false,
                ..base.clone()
            },
        ),
        (
            "no near-coplanar flips",
            ConstructOptions {
                flip_near_coplanar: false,
                ..base.clone()
            },
        ),
    ] {
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let r = construct(&mut m, &opts).expect("runs");
        let out = m.to_indexed();
        let diag = m.bounding_box_diagonal();
        eprintln!(
            "{label}: {}; output->input {:.3e} / {:.3e}, input->output {:.3e} / {:.3e} of the diagonal (sampled on a 3-step / 12-step barycentric grid); guard estimate {:.3e}",
            r.summary(),
            one_sided(&out, &input, 3) / diag,
            one_sided(&out, &input, 12) / diag,
            one_sided(&input, &out, 3) / diag,
            one_sided(&input, &out, 12) / diag,
            r.guard_error_rel
        );
    }
}
