//! Mesh generators for the demo, the tests and the benchmarks.
//!
//! Three families, matching the kinds of input the paper (`shared/paper.md`) is about:
//!
//! - smooth closed surfaces: [`icosphere`] (near-equilateral), [`uv_sphere`] (narrow triangles
//!   at the poles) and [`torus`] (genus 1);
//! - the same surfaces with their vertices slid in the tangent plane by [`perturb`], which
//!   creates many non-locally-Delaunay (NLD) edges while the shape barely changes;
//! - CAD-style tessellations, [`cad_cylinder`] and [`cad_box_with_hole`], made of the long thin
//!   slivers that CAD exporters produce (caps fanned from one rim vertex, walls as long quads).
//!
//! Every generated mesh is closed, manifold, consistently oriented outward (positive signed
//! volume) and has no duplicate vertex; `tests/generate_meshes.rs` checks all of it.

use std::f64::consts::{PI, TAU};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geom::{doubled_area_vector, v3, DVec3};
use crate::IndexedMesh;

mod cad;

pub use cad::{cad_box_with_hole, cad_cylinder};

/// The most faces [`generate`] makes.
pub const MAX_FACES: usize = 20_000_000;
/// The fewest faces [`generate`] aims at.
pub const MIN_FACES: usize = 20;

/// The kinds of mesh [`generate`] makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A geodesic sphere: near-equilateral triangles.
    Icosphere,
    /// A latitude-longitude sphere: narrow triangles at the poles.
    UvSphere,
    /// A torus (genus 1), major radius 1, minor radius 0.3.
    Torus,
    /// An icosphere with its vertices slid in the tangent plane.
    PerturbedIcosphere,
    /// A UV sphere with its vertices slid in the tangent plane.
    PerturbedUvSphere,
    /// A torus with its vertices slid in the tangent plane.
    PerturbedTorus,
    /// A CAD-style closed cylinder: fan caps and long side quads.
    CadCylinder,
    /// A CAD-style box with a cylindrical through-hole (genus 1).
    CadBoxWithHole,
}

const ALL: [Kind; 8] = [
    Kind::Icosphere,
    Kind::UvSphere,
    Kind::Torus,
    Kind::PerturbedIcosphere,
    Kind::PerturbedUvSphere,
    Kind::PerturbedTorus,
    Kind::CadCylinder,
    Kind::CadBoxWithHole,
];

impl Kind {
    /// The kind with this kebab-case name, e.g. `"perturbed-icosphere"`.
    pub fn from_name(name: &str) -> Option<Kind> {
        ALL.iter().copied().find(|k| k.name() == name)
    }

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Icosphere => "icosphere",
            Kind::UvSphere => "uv-sphere",
            Kind::Torus => "torus",
            Kind::PerturbedIcosphere => "perturbed-icosphere",
            Kind::PerturbedUvSphere => "perturbed-uv-sphere",
            Kind::PerturbedTorus => "perturbed-torus",
            Kind::CadCylinder => "cad-cylinder",
            Kind::CadBoxWithHole => "cad-box-with-hole",
        }
    }

    /// Every kind, in declaration order.
    pub fn all() -> &'static [Kind] {
        &ALL
    }
}

/// Options of [`generate`].
#[derive(Clone, Debug, PartialEq)]
pub struct GenerateOptions {
    /// The approximate number of faces wanted, clamped to `MIN_FACES..=MAX_FACES`.
    pub faces: usize,
    /// The seed of the perturbed kinds.
    pub seed: u64,
    /// The perturbed kinds' tangent noise, as a fraction of each vertex's mean incident edge
    /// length.
    pub perturb: f64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        Self {
            faces: 5000,
            seed: 1,
            perturb: 0.3,
        }
    }
}

/// Makes a mesh of the given kind with about `opts.faces` faces.
///
/// Never panics: the face count is clamped to `MIN_FACES..=MAX_FACES`, and a non-finite or
/// negative `perturb` counts as 0. The count is matched as closely as each family's structure
/// allows: within a few percent from a few thousand faces on, coarser below (an icosphere
/// has `20 n^2` faces, so 100 gives 80).
///
/// # Performance
/// O(faces); 1M faces take well under a second in release.
pub fn generate(kind: Kind, opts: &GenerateOptions) -> IndexedMesh {
    let faces = opts.faces.clamp(MIN_FACES, MAX_FACES) as f64;
    let amount = if opts.perturb.is_finite() {
        opts.perturb.max(0.0)
    } else {
        0.0
    };
    let sphere = || geodesic_sphere(((faces / 20.0).sqrt().round() as u32).max(1));
    // faces = segments^2 - 2 segments when rings = segments / 2.
    let uv = || {
        let s = ((1.0 + (1.0 + faces).sqrt()).round() as u32).max(4);
        uv_sphere(s, s / 2)
    };
    // faces = 2 segments rings with segments = 3 rings, the radius ratio.
    let tor = || {
        let rings = ((faces / 6.0).sqrt().round() as u32).max(3);
        torus(1.0, 0.3, 3 * rings, rings)
    };
    match kind {
        Kind::Icosphere => sphere(),
        Kind::UvSphere => uv(),
        Kind::Torus => tor(),
        Kind::PerturbedIcosphere => perturb(&sphere(), amount, opts.seed),
        Kind::PerturbedUvSphere => perturb(&uv(), amount, opts.seed),
        Kind::PerturbedTorus => perturb(&tor(), amount, opts.seed),
        // 4 segments - 4 faces with one row of side quads.
        Kind::CadCylinder => cad_cylinder(((faces + 4.0) / 4.0).round() as u32, 1),
        // 4 segments + 16 faces.
        Kind::CadBoxWithHole => cad_box_with_hole(((faces - 16.0) / 4.0).round() as u32),
    }
}

/// The unit icosphere with `20 * 4^subdivisions` faces (`subdivisions` clamped to 0..=10):
/// each icosahedron face split into a regular grid, then projected onto the sphere.
pub fn icosphere(subdivisions: u32) -> IndexedMesh {
    geodesic_sphere(1 << subdivisions.min(10))
}

/// The 12 vertices and 20 outward faces of the icosahedron inscribed in the unit sphere.
fn icosahedron() -> (Vec<DVec3>, [[u32; 3]; 20]) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let p = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (p.iter().map(|&q| v3(q).normalize()).collect(), f)
}

/// A geodesic sphere of frequency `n` (clamped to 1..=1024): `20 n^2` faces.
fn geodesic_sphere(n: u32) -> IndexedMesh {
    let n = n.clamp(1, 1024);
    let (corners, faces) = icosahedron();
    // Edge-interior vertices are shared by two faces: number them per icosahedron edge, from
    // its smaller corner, so both faces find the same ids.
    let mut edge_ids: Vec<((u32, u32), u32)> = Vec::with_capacity(30);
    for f in &faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if !edge_ids.iter().any(|e| e.0 == key) {
                edge_ids.push((key, edge_ids.len() as u32));
            }
        }
    }
    let ni = n as usize;
    let n_vertices = 12 + 30 * (ni - 1) + 20 * (ni - 1) * ni.saturating_sub(2) / 2;
    let mut pos: Vec<DVec3> = Vec::with_capacity(n_vertices);
    pos.extend_from_slice(&corners);
    for &((a, b), _) in &edge_ids {
        let (pa, pb) = (corners[a as usize], corners[b as usize]);
        for k in 1..n {
            pos.push(pa.lerp(pb, k as f64 / n as f64));
        }
    }
    let edge_vertex = |a: u32, b: u32, k: u32| -> u32 {
        // The vertex k steps from a towards b.
        let key = (a.min(b), a.max(b));
        let e = edge_ids.iter().find(|e| e.0 == key).map_or(0, |e| e.1);
        let from_min = if a < b { k } else { n - k };
        12 + e * (n - 1) + from_min - 1
    };
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(20 * ni * ni);
    let mut grid: Vec<u32> = vec![0; (ni + 1) * (ni + 2) / 2];
    for f in &faces {
        let [a, b, c] = *f;
        let (pa, pb, pc) = (
            corners[a as usize],
            corners[b as usize],
            corners[c as usize],
        );
        // Grid point (i, j) = a + i/n (b - a) + j/n (c - a), with i + j <= n.
        let at = |i: u32, j: u32| (i * (2 * n + 3 - i) / 2 + j) as usize;
        for i in 0..=n {
            for j in 0..=n - i {
                let id = if i == 0 && j == 0 {
                    a
                } else if i == n {
                    b
                } else if j == n {
                    c
                } else if j == 0 {
                    edge_vertex(a, b, i)
                } else if i == 0 {
                    edge_vertex(a, c, j)
                } else if i + j == n {
                    edge_vertex(b, c, j)
                } else {
                    let p =
                        pa + (pb - pa) * (i as f64 / n as f64) + (pc - pa) * (j as f64 / n as f64);
                    pos.push(p);
                    (pos.len() - 1) as u32
                };
                grid[at(i, j)] = id;
            }
        }
        for i in 0..n {
            for j in 0..n - i {
                let (p, q, r) = (grid[at(i, j)], grid[at(i + 1, j)], grid[at(i, j + 1)]);
                tris.push([p, q, r]);
                if i + j + 1 < n {
                    let s = grid[at(i + 1, j + 1)];
                    tris.push([q, s, r]);
                }
            }
        }
    }
    IndexedMesh {
        positions: pos.iter().map(|p| p.normalize().to_array()).collect(),
        triangles: tris,
    }
}

/// The unit latitude-longitude sphere: `segments` (clamped to 3..=8192) meridians, `rings` (clamped
/// to 2..=8192) latitude bands, a vertex at each pole; `2 segments (rings - 1)` faces. The triangles at the
/// poles are narrow, the more so the more segments.
pub fn uv_sphere(segments: u32, rings: u32) -> IndexedMesh {
    let (s, r) = (segments.clamp(3, 1 << 13), rings.clamp(2, 1 << 13));
    let mut positions = Vec::with_capacity((s * (r - 1) + 2) as usize);
    positions.push([0.0, 0.0, 1.0]);
    for i in 1..r {
        let theta = PI * i as f64 / r as f64;
        for j in 0..s {
            let phi = TAU * j as f64 / s as f64;
            positions.push([
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let south = (positions.len() - 1) as u32;
    let ring = |i: u32, j: u32| 1 + (i - 1) * s + j % s;
    let mut triangles = Vec::with_capacity((2 * s * (r - 1)) as usize);
    for j in 0..s {
        triangles.push([0, ring(1, j), ring(1, j + 1)]);
    }
    for i in 1..r - 1 {
        for j in 0..s {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    for j in 0..s {
        triangles.push([south, ring(r - 1, j + 1), ring(r - 1, j)]);
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// A torus around the z axis: `segments` (clamped to 3..=8192) steps around the major circle of
/// radius `major`, `rings` (clamped to 3..=8192) around the tube of radius `minor`; `2 segments rings` faces.
/// A non-finite or non-positive `major` becomes 1; a non-finite or non-positive `minor`, or
/// one not below `major` (a self-intersecting torus), becomes `major / 4`.
pub fn torus(major: f64, minor: f64, segments: u32, rings: u32) -> IndexedMesh {
    let big = if major.is_finite() && major > 0.0 {
        major
    } else {
        1.0
    };
    let small = if minor.is_finite() && minor > 0.0 && minor < big {
        minor
    } else {
        big / 4.0
    };
    let (s, r) = (segments.clamp(3, 1 << 13), rings.clamp(3, 1 << 13));
    let mut positions = Vec::with_capacity((s * r) as usize);
    for i in 0..s {
        let u = TAU * i as f64 / s as f64;
        for j in 0..r {
            let w = TAU * j as f64 / r as f64;
            let rho = big + small * w.cos();
            positions.push([rho * u.cos(), rho * u.sin(), small * w.sin()]);
        }
    }
    let at = |i: u32, j: u32| (i % s) * r + j % r;
    let mut triangles = Vec::with_capacity((2 * s * r) as usize);
    for i in 0..s {
        for j in 0..r {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// A height field `z(x, y)` over `[0, size[0]] x [0, size[1]]`: `nx x ny` quads (each at least
/// 1), each split along the same diagonal, one boundary loop. Interior vertices are moved in
/// the plane by up to `jitter` times the spacing, by a fixed xorshift sequence, so the mesh is
/// the same every time (`jitter` 0: a regular grid). For tests and benchmarks of surfaces with
/// a boundary and uneven detail.
pub fn height_field(
    nx: u32,
    ny: u32,
    size: [f64; 2],
    jitter: f64,
    z: impl Fn(f64, f64) -> f64,
) -> IndexedMesh {
    let (nx, ny) = (nx.max(1), ny.max(1));
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (hx, hy) = (size[0] / nx as f64, size[1] / ny as f64);
    let mut positions = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            let (mut x, mut y) = (i as f64 * hx, j as f64 * hy);
            if i > 0 && i < nx && j > 0 && j < ny {
                x += 2.0 * jitter * hx * next();
                y += 2.0 * jitter * hy * next();
            }
            positions.push([x, y, z(x, y)]);
        }
    }
    let at = |i: u32, j: u32| j * (nx + 1) + i;
    let mut triangles = Vec::with_capacity((2 * nx * ny) as usize);
    for j in 0..ny {
        for i in 0..nx {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    IndexedMesh {
        positions,
        triangles,
    }
}

/// Slides every vertex in its tangent plane (the plane normal to its area-weighted vertex
/// normal) by seeded noise: a uniformly random direction, and a length of `amount` times the
/// vertex's mean incident edge length. The surface barely changes (on 5000 faces with
/// `amount = 0.3` the volume changes by less than 0.01%) but many edges become NLD (about 6% of
/// an icosphere's, 20% of a UV sphere's or torus's, where the unperturbed meshes have none).
///
/// A move that would turn a triangle over (its normal against the original) is halved for the
/// triangle's vertices, up to 20 times and then undone, so that the result has no fold-over.
/// Deterministic for a seed. A non-finite or negative `amount` counts as 0; triangles with an
/// index out of range are ignored.
pub fn perturb(mesh: &IndexedMesh, amount: f64, seed: u64) -> IndexedMesh {
    let amount = if amount.is_finite() {
        amount.max(0.0)
    } else {
        0.0
    };
    let nv = mesh.positions.len();
    let p: Vec<DVec3> = mesh.positions.iter().map(|&q| v3(q)).collect();
    let tris: Vec<[usize; 3]> = mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&i| (i as usize) < nv))
        .map(|t| t.map(|i| i as usize))
        .collect();
    let mut normal = vec![DVec3::ZERO; nv];
    let mut length_sum = vec![0.0f64; nv];
    let mut degree = vec![0u32; nv];
    for t in &tris {
        let n = doubled_area_vector(p[t[0]], p[t[1]], p[t[2]]);
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            normal[a] += n;
            // Each interior edge is seen from both faces: both ends count it twice, evenly.
            let l = (p[a] - p[b]).length();
            length_sum[a] += l;
            length_sum[b] += l;
            degree[a] += 1;
            degree[b] += 1;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let offset: Vec<DVec3> = (0..nv)
        .map(|v| {
            // Draw for every vertex, used or not, so that the stream does not depend on them.
            let angle = TAU * rng.random::<f64>();
            let n = normal[v].normalize_or_zero();
            if degree[v] == 0 || n == DVec3::ZERO {
                return DVec3::ZERO;
            }
            let mean = length_sum[v] / degree[v] as f64;
            let u = n.any_orthonormal_vector();
            let w = n.cross(u);
            (u * angle.cos() + w * angle.sin()) * (amount * mean)
        })
        .collect();
    let mut scale = vec![1.0f64; nv];
    let moved =
        |scale: &[f64]| -> Vec<DVec3> { (0..nv).map(|v| p[v] + offset[v] * scale[v]).collect() };
    let mut q = moved(&scale);
    for round in 0..=20 {
        let mut any = false;
        for t in &tris {
            let before = doubled_area_vector(p[t[0]], p[t[1]], p[t[2]]);
            let after = doubled_area_vector(q[t[0]], q[t[1]], q[t[2]]);
            if before.dot(after) <= 0.0 && before != DVec3::ZERO {
                any = true;
                for &v in t {
                    scale[v] = if round == 20 { 0.0 } else { scale[v] * 0.5 };
                }
            }
        }
        if !any {
            break;
        }
        q = moved(&scale);
    }
    IndexedMesh {
        positions: q.iter().map(|x| x.to_array()).collect(),
        triangles: mesh.triangles.clone(),
    }
}
