//! Slivers on the CAD-like shared meshes (issue 3's goal: a smaller fraction of triangles
//! under 5 degrees than the input on cross.stl and rounded_cube.stl), plus an ignored
//! diagnostic that says what the slivers are and where they lie.

use delmesh::delaunay::{construct, ConstructOptions};
use delmesh::geom::{angle_between, doubled_area_vector, triangle_angles, DVec3};
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;
use std::collections::HashMap;
use std::path::PathBuf;

fn meshes_dir() -> Option<PathBuf> {
    let local = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    [local, PathBuf::from("/work/shared/meshes")]
        .into_iter()
        .find(|p| p.is_dir())
}

/// A shared mesh as the CLI reads it (STL welded), or `None` with a visible SKIP.
fn shared(name: &str) -> Option<IndexedMesh> {
    let Some(dir) = meshes_dir() else {
        eprintln!("SKIP: ../shared/meshes absent");
        return None;
    };
    let path = dir.join(name);
    if !path.is_file() {
        eprintln!("SKIP: {} absent", path.display());
        return None;
    }
    let soup = delmesh::io::read_soup(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let opts = delmesh::soup::RepairOptions {
        weld: name.ends_with(".stl"),
        ..Default::default()
    };
    let (m, _) = delmesh::soup::repair(&soup, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    Some(m)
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
