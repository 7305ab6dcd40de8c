//! Small mesh fixtures for the mesh tests, by category: closed (tetrahedron, octahedron,
//! subdivided octahedron sphere), boundary (planar grid, annulus), genus 1 (torus grid).
#![allow(dead_code)]

use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;
use std::collections::HashMap;

/// Orients each triangle of a star-shaped-about-the-origin closed mesh outward.
fn orient_outward(positions: &[[f64; 3]], tris: &mut [[u32; 3]]) {
    for t in tris.iter_mut() {
        let p = t.map(|i| DVec3::from_array(positions[i as usize]));
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        if n.dot(p[0] + p[1] + p[2]) < 0.0 {
            t.swap(1, 2);
        }
    }
}

pub fn tetrahedron() -> IndexedMesh {
    let positions = vec![
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let mut triangles = vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]];
    orient_outward(&positions, &mut triangles);
    IndexedMesh {
        positions,
        triangles,
    }
}

pub fn octahedron() -> IndexedMesh {
    let positions = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let mut triangles = Vec::new();
    for x in [0u32, 1] {
        for y in [2u32, 3] {
            for z in [4u32, 5] {
                triangles.push([x, y, z]);
            }
        }
    }
    orient_outward(&positions, &mut triangles);
    IndexedMesh {
        positions,
        triangles,
    }
}

/// The octahedron subdivided `levels` times (each triangle into four), projected on the unit
/// sphere: `8 * 4^levels` faces.
pub fn octa_sphere(levels: u32) -> IndexedMesh {
    let mut m = octahedron();
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(m.triangles.len() * 2);
        let mut tris = Vec::with_capacity(m.triangles.len() * 4);
        let positions = &mut m.positions;
        let mut midpoint = |a: u32, b: u32| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let p = (DVec3::from_array(positions[a as usize])
                    + DVec3::from_array(positions[b as usize]))
                .normalize();
                positions.push(p.to_array());
                positions.len() as u32 - 1
            })
        };
        for &[a, b, c] in &m.triangles {
            let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
            tris.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        m.triangles = tris;
    }
    m
}

/// A planar `nx` x `ny` grid of unit squares in z = 0, each split into two triangles, ccw seen
/// from +z: `(nx+1)(ny+1)` vertices, `2 nx ny` faces, one boundary loop.
pub fn grid(nx: u32, ny: u32) -> IndexedMesh {
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push([i as f64, j as f64, 0.0]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// A torus (genus 1) as an `n` x `m` grid wrapped both ways: `n m` vertices, `2 n m` faces.
pub fn torus(n: u32, m: u32) -> IndexedMesh {
    let id = |i: u32, j: u32| (j % m) * n + (i % n);
    let (big, small) = (3.0, 1.0);
    let mut positions = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let u = i as f64 / n as f64 * std::f64::consts::TAU;
            let v = j as f64 / m as f64 * std::f64::consts::TAU;
            let r = big + small * v.cos();
            positions.push([r * u.cos(), r * u.sin(), small * v.sin()]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// A planar annulus, radii 1..2, `n_theta` sectors and `n_r` rings of quads (two triangles
/// each), ccw seen from +z: two boundary loops.
pub fn annulus(n_theta: u32, n_r: u32) -> IndexedMesh {
    let id = |i: u32, j: u32| j * n_theta + (i % n_theta);
    let mut positions = Vec::new();
    for j in 0..=n_r {
        let r = 1.0 + j as f64 / n_r as f64;
        for i in 0..n_theta {
            let a = i as f64 / n_theta as f64 * std::f64::consts::TAU;
            positions.push([r * a.cos(), r * a.sin(), 0.0]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n_r {
        for i in 0..n_theta {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

pub fn build(m: &IndexedMesh) -> Mesh {
    match Mesh::from_indexed(m) {
        Ok(mesh) => mesh,
        Err(e) => panic!("fixture failed to build: {e}"),
    }
}

/// All fixtures with a name, for tests that loop over categories.
pub fn zoo() -> Vec<(&'static str, IndexedMesh)> {
    vec![
        ("tetrahedron", tetrahedron()),
        ("octahedron", octahedron()),
        ("octa_sphere2", octa_sphere(2)),
        ("grid4x3", grid(4, 3)),
        ("torus6x5", torus(6, 5)),
        ("annulus8x2", annulus(8, 2)),
    ]
}

/// Topology summary: (V, E, F, Euler characteristic, boundary loops).
pub fn topo(m: &Mesh) -> (usize, usize, usize, i64, usize) {
    (
        m.n_vertices(),
        m.n_edges(),
        m.n_faces(),
        m.euler_characteristic(),
        m.n_boundary_loops(),
    )
}

/// Panics (test failure) with the validation error if the mesh is broken.
pub fn check(m: &Mesh) {
    if let Err(e) = m.validate() {
        panic!("validate failed: {e}");
    }
}
