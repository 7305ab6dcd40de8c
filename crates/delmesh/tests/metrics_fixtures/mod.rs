//! Hand-made meshes for the metrics tests.
#![allow(dead_code)]

use delmesh::IndexedMesh;

pub fn mesh(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> IndexedMesh {
    IndexedMesh {
        positions,
        triangles,
    }
}

/// The tetrahedron (0, e_x, e_y, e_z), oriented outwards.
pub fn tetrahedron() -> IndexedMesh {
    mesh(
        vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

/// The unit cube [0, 1]^3 as 12 triangles, oriented outwards; vertex `x + 2y + 4z`.
pub fn unit_cube() -> IndexedMesh {
    let positions = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|[a, b, c, d]| [[*a, *b, *c], [*a, *c, *d]])
        .collect();
    mesh(positions, triangles)
}

/// Applies `f` to every position.
pub fn map_positions(m: &IndexedMesh, mut f: impl FnMut([f64; 3]) -> [f64; 3]) -> IndexedMesh {
    mesh(
        m.positions.iter().map(|&p| f(p)).collect(),
        m.triangles.clone(),
    )
}

/// An `n x n` grid of unit squares in the plane z = 0, split along one diagonal, counter-
/// clockwise seen from +z.
pub fn grid(n: u32) -> IndexedMesh {
    let id = |i: u32, j: u32| i * (n + 1) + j;
    let positions = (0..=n)
        .flat_map(|i| (0..=n).map(move |j| [j as f64, i as f64, 0.0]))
        .collect();
    let mut triangles = Vec::new();
    for i in 0..n {
        for j in 0..n {
            triangles.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    mesh(positions, triangles)
}

/// A flat annulus between radii 1 and 2 with `m` segments.
pub fn annulus(m: u32) -> IndexedMesh {
    let mut positions = Vec::new();
    for k in 0..m {
        let t = std::f64::consts::TAU * k as f64 / m as f64;
        positions.push([t.cos(), t.sin(), 0.0]);
        positions.push([2.0 * t.cos(), 2.0 * t.sin(), 0.0]);
    }
    let mut triangles = Vec::new();
    for k in 0..m {
        let (i0, o0, i1, o1) = (2 * k, 2 * k + 1, 2 * ((k + 1) % m), 2 * ((k + 1) % m) + 1);
        triangles.push([i0, o0, o1]);
        triangles.push([i0, o1, i1]);
    }
    mesh(positions, triangles)
}

/// A closed torus (major radius `big`, minor `small`) of `2 n m` triangles, oriented outwards.
pub fn torus(n: u32, m: u32, big: f64, small: f64) -> IndexedMesh {
    delmesh::generate::torus(big, small, n, m)
}

/// A closed UV sphere of radius `radius` about `centre`, `rings` >= 2 latitude bands and
/// `segments` >= 3 longitudes, oriented outwards.
pub fn uv_sphere(rings: u32, segments: u32, radius: f64, centre: [f64; 3]) -> IndexedMesh {
    use std::f64::consts::{PI, TAU};
    let mut positions = vec![[centre[0], centre[1], centre[2] + radius]];
    for r in 1..rings {
        let phi = PI * r as f64 / rings as f64;
        for s in 0..segments {
            let t = TAU * s as f64 / segments as f64;
            positions.push([
                centre[0] + radius * phi.sin() * t.cos(),
                centre[1] + radius * phi.sin() * t.sin(),
                centre[2] + radius * phi.cos(),
            ]);
        }
    }
    let south = positions.len() as u32;
    positions.push([centre[0], centre[1], centre[2] - radius]);
    let ring = |r: u32, s: u32| 1 + (r - 1) * segments + (s % segments);
    let mut triangles = Vec::new();
    for s in 0..segments {
        triangles.push([0, ring(1, s), ring(1, s + 1)]);
        triangles.push([south, ring(rings - 1, s + 1), ring(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (
                ring(r, s),
                ring(r + 1, s),
                ring(r + 1, s + 1),
                ring(r, s + 1),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    mesh(positions, triangles)
}

/// A deterministic pseudo-random number in [0, 1) from an integer (splitmix64).
pub fn hash01(mut x: u64) -> f64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Moves every vertex by up to `amount` in each coordinate, deterministically.
pub fn jitter(m: &IndexedMesh, amount: f64) -> IndexedMesh {
    let mut k = 0u64;
    map_positions(m, |p| {
        k += 3;
        [
            p[0] + amount * (2.0 * hash01(k) - 1.0),
            p[1] + amount * (2.0 * hash01(k + 1) - 1.0),
            p[2] + amount * (2.0 * hash01(k + 2) - 1.0),
        ]
    })
}
