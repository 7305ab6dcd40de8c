//! Test meshes for the heat and render tests: spheres from `delmesh::generate`, plus grids,
//! strips and deliberately flipped edges made here.
#![allow(dead_code)]

use std::collections::HashMap;

use delmesh::IndexedMesh;

/// An icosahedron subdivided `k` times (each triangle into four), projected on the sphere of
/// radius `r` at the origin: `20 * 4^k` triangles, counter-clockwise from outside.
pub fn icosphere(k: u32, r: f64) -> IndexedMesh {
    // The library's generator, scaled: one sphere recipe for the whole project.
    let mut mesh = delmesh::generate::icosphere(k);
    for p in &mut mesh.positions {
        *p = p.map(|c| c * r);
    }
    mesh
}

/// An `n x n`-cell grid on `[0, 1]^2` in the plane z = 0, each cell split along alternating
/// diagonals; `2 n^2` triangles, counter-clockwise seen from +z.
pub fn grid(n: u32) -> IndexedMesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push([
                f64::from(i) / f64::from(n),
                f64::from(j) / f64::from(n),
                0.0,
            ]);
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// Flips up to `count` interior edges, each in a different pair of triangles that no earlier
/// flip touched; returns the new mesh and how many edges were flipped. On an icosphere (whose
/// opposite angles are near 60 degrees) every flipped edge becomes non-locally-Delaunay.
pub fn flip_edges(mesh: &IndexedMesh, count: usize) -> (IndexedMesh, usize) {
    let mut owner: HashMap<(u32, u32), usize> = HashMap::new();
    let mut out = mesh.clone();
    let mut touched = vec![false; mesh.triangles.len()];
    let mut flipped = 0;
    for (f, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if let Some(&g) = owner.get(&(b, a)) {
                if flipped < count && !touched[f] && !touched[g] {
                    let c = t[(k + 2) % 3];
                    let tg = mesh.triangles[g];
                    let d = tg.iter().copied().find(|&x| x != a && x != b).unwrap_or(a);
                    // Triangles (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
                    out.triangles[f] = [c, a, d];
                    out.triangles[g] = [d, b, c];
                    touched[f] = true;
                    touched[g] = true;
                    flipped += 1;
                }
            } else {
                owner.insert((a, b), f);
            }
        }
    }
    (out, flipped)
}

/// The exact geodesic distance on the sphere of radius `r` centred at the origin.
pub fn sphere_geodesic(p: [f64; 3], q: [f64; 3], r: f64) -> f64 {
    let c = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) / (r * r);
    r * c.clamp(-1.0, 1.0).acos()
}

/// The mean of `|d - exact| / exact` over the vertices with `exact > 1e-9`.
pub fn mean_relative_error(d: &[f64], exact: &[f64]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (a, e) in d.iter().zip(exact) {
        if *e > 1e-9 {
            s += (a - e).abs() / e;
            n += 1;
        }
    }
    s / n.max(1) as f64
}

/// A strip of `nx x ny` unit cells in the plane z = 0, split like [`grid`]: long and thin, so
/// that heat from one end underflows before the other.
pub fn strip(nx: u32, ny: u32) -> IndexedMesh {
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push([f64::from(i), f64::from(j), 0.0]);
        }
    }
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}
