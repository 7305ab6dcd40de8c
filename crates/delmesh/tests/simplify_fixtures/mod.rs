//! Fixtures of the simplification tests: small generated meshes by category, and the shared
//! meshes (skipped visibly when absent).
#![allow(dead_code)]

use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;

/// The library's generated mesh of `kind` with about `faces` faces (default seed and noise).
pub fn generated(kind: delmesh::generate::Kind, faces: usize) -> IndexedMesh {
    delmesh::generate::generate(
        kind,
        &delmesh::generate::GenerateOptions {
            faces,
            ..Default::default()
        },
    )
}

/// A UV sphere of radius 1 with `rings` latitude bands and `segments` longitudes (closed,
/// genus 0): the library's generator, argument order of these tests.
pub fn uv_sphere(rings: u32, segments: u32) -> IndexedMesh {
    delmesh::generate::uv_sphere(segments, rings)
}

/// A torus grid (genus 1): `n` around the tube's centre line, `m` around the tube.
pub fn torus(n: u32, m: u32, big: f64, small: f64) -> IndexedMesh {
    delmesh::generate::torus(big, small, n, m)
}

/// A planar grid of `nx x ny` quads split into triangles, slightly bumped (boundary, one loop).
pub fn bumpy_grid(nx: u32, ny: u32) -> IndexedMesh {
    delmesh::generate::height_field(nx, ny, [1.0, 1.0], 0.0, |x, y| {
        0.05 * (3.0 * x).sin() * (2.0 * y).cos()
    })
}

#[path = "../common/mod.rs"]
mod common;
#[allow(unused_imports)] // not every test binary that includes the fixtures uses each
pub use common::{build, octahedron, tetrahedron};

/// Moves every vertex by a deterministic pseudo-random offset of at most `amount` per axis.
pub fn jitter(m: &IndexedMesh, amount: f64, seed: u64) -> IndexedMesh {
    let mut out = m.clone();
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for p in &mut out.positions {
        for c in p.iter_mut() {
            *c += amount * next();
        }
    }
    out
}

#[path = "../shared_support/mod.rs"]
mod shared_support;
/// The shared meshes folder, or `None` (after printing a SKIP line) when absent.
#[allow(unused_imports)]
// not every test binary that includes the fixtures reads shared meshes
pub use shared_support::meshes_dir as shared_meshes;
/// The shared mesh `name`, or `None` (after printing a SKIP line) when absent.
#[allow(unused_imports)]
pub use shared_support::shared as shared_mesh;

/// Reads a shared mesh as the CLI does ([`delmesh::read_mesh`] with the default repair: STL
/// corners welded, polygons triangulated, degenerate and repeated faces dropped), so that the
/// tests see the inputs users get.
pub fn read_shared(path: &std::path::Path) -> IndexedMesh {
    let options = delmesh::soup::RepairOptions::default();
    let (mesh, _) =
        delmesh::read_mesh(path, &options).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    mesh
}

/// The NLD edges of a mesh, recounted by the metrics module.
pub fn nld(m: &Mesh) -> usize {
    delmesh::metrics::compute(&m.to_indexed()).nld_edges
}

/// `(#V, #F, boundary loops, Euler characteristic)`.
pub fn topology(m: &Mesh) -> (usize, usize, usize, i64) {
    (
        m.n_vertices(),
        m.n_faces(),
        m.n_boundary_loops(),
        m.euler_characteristic(),
    )
}

/// Asserts what every simplification promises: the target met exactly, no NLD edge, a valid
/// mesh, and the boundary loops and Euler characteristic of the input (`loops`, `chi`).
pub fn assert_simplified(
    name: &str,
    mesh: &Mesh,
    r: &delmesh::simplify::SimplifyReport,
    loops: usize,
    chi: i64,
) {
    assert!(r.reached, "{name}: {}", r.summary());
    assert_eq!(mesh.n_vertices(), r.target, "{name}");
    assert_eq!(nld(mesh), 0, "{name}: NLD edges left");
    mesh.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(mesh.n_boundary_loops(), loops, "{name}: boundary loops");
    assert_eq!(
        mesh.euler_characteristic(),
        chi,
        "{name}: Euler characteristic"
    );
}

/// Distance between two points.
pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (DVec3::from_array(a) - DVec3::from_array(b)).length()
}

/// Writes a benchmark output for the external measurement (replacing an earlier run's file).
pub fn write_off(m: &delmesh::IndexedMesh, path: &str) {
    let opts = delmesh::io::WriteOptions {
        overwrite: true,
        ..Default::default()
    };
    if let Err(e) = delmesh::io::write_mesh(std::path::Path::new(path), m, &opts) {
        eprintln!("cannot write {path}: {e}");
    }
}

/// The unit cube with each face a grid of `n x n` squares, each split in two (closed, genus 0,
/// outward): every removal inside a face or along an edge is coplanar.
pub fn grid_cube(n: u32) -> IndexedMesh {
    let mut index = std::collections::HashMap::new();
    let mut positions = Vec::new();
    let mut id = |p: [u32; 3]| {
        *index.entry(p).or_insert_with(|| {
            positions.push(p.map(|c| c as f64 / n as f64));
            positions.len() as u32 - 1
        })
    };
    let mut triangles = Vec::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0, n] {
            for u in 0..n {
                for v in 0..n {
                    let at = |du: u32, dv: u32| {
                        let mut p = [0; 3];
                        p[a] = side;
                        p[b] = u + du;
                        p[c] = v + dv;
                        p
                    };
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut id);
                    // Counter-clockwise in (b, c) faces +a: reversed on the side at 0.
                    if side == n {
                        triangles.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
                    } else {
                        triangles.extend([[q[0], q[2], q[1]], [q[0], q[3], q[2]]]);
                    }
                }
            }
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}
