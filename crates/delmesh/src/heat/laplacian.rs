//! The cotan Laplacian and the lumped mass matrix of a triangle mesh (paper section 4.1, eq. 7).

use rayon::prelude::*;

use super::HeatError;
use crate::geom::{v3, DVec3};
use crate::IndexedMesh;

/// The cotan Laplacian `L` and lumped mass matrix `M` of an [`IndexedMesh`].
///
/// # Conventions
/// - `L` is **positive semi-definite**: `L_ij = -w_ij` for an edge `ij`, `L_ii = sum_j w_ij`,
///   with `w_ij = (cot a_ij + cot b_ij) / 2` (`a`, `b` the angles opposite the edge; a boundary
///   edge has only one). `L 1 = 0`, and `x^T L x = sum_edges w_ij (x_i - x_j)^2 >= 0` for a mesh
///   whose weights are positive (it stays PSD with negative weights too, being the P1 finite
///   element stiffness matrix). The paper's eq. 7 is `Delta u = -M^{-1} L u`.
/// - `M` is diagonal, `M_ii` one third of the area of the triangles around vertex `i`.
/// - An edge shared by more than two triangles (non-manifold) sums all its opposite cotangents.
///
/// `L` is stored as the **lower triangle** of a compressed sparse column matrix: column `j`
/// holds the diagonal `j` first, then its neighbours `i > j` in increasing order.
#[derive(Clone, Debug, PartialEq)]
pub struct CotanLaplacian {
    /// `#V`.
    pub n_vertices: usize,
    /// Column starts, `#V + 1` entries.
    pub col_ptr: Vec<usize>,
    /// Row of each stored entry.
    pub row_idx: Vec<usize>,
    /// Value of each stored entry.
    pub values: Vec<f64>,
    /// The lumped mass `M_ii`, `#V` entries (0 for a vertex in no triangle).
    pub mass: Vec<f64>,
    /// How many edges have a negative weight `cot a + cot b < 0` (for a boundary edge, `cot a
    /// < 0`): a non-Delaunay mesh has them; a Delaunay one has none. Where they sit the
    /// discrete maximum principle fails and diffusion can go negative.
    pub negative_weights: usize,
    /// The number of distinct edges.
    pub n_edges: usize,
    /// Edges in exactly one triangle.
    pub boundary_edges: usize,
    /// Whether each vertex ends a boundary edge.
    pub is_boundary_vertex: Vec<bool>,
    /// The mean length of the distinct edges.
    pub mean_edge_length: f64,
}

/// Per-triangle geometry computed once in parallel: corner cotangents and area.
struct TriGeom {
    cot: [f64; 3],
    area: f64,
}

/// Checks the mesh arrays and every triangle, returning the first bad one.
pub(crate) fn check_mesh(mesh: &IndexedMesh) -> Result<(), HeatError> {
    if mesh.triangles.is_empty() {
        return Err(HeatError::EmptyMesh);
    }
    mesh.check_arrays()?;
    Ok(mesh.check_scale()?)
}

fn corners(mesh: &IndexedMesh, t: &[u32; 3]) -> [DVec3; 3] {
    [
        v3(mesh.positions[t[0] as usize]),
        v3(mesh.positions[t[1] as usize]),
        v3(mesh.positions[t[2] as usize]),
    ]
}

/// The cotangent at `apex` of triangle (`apex`, `b`, `c`), with the doubled area passed in so
/// that the three corners share one cross product.
#[inline]
fn cot(apex: DVec3, b: DVec3, c: DVec3, doubled_area: f64) -> f64 {
    (b - apex).dot(c - apex) / doubled_area
}

/// Assembles the cotan Laplacian and lumped mass matrix.
///
/// # Errors
/// [`HeatError::EmptyMesh`] without triangles, [`HeatError::Input`]
/// for bad arrays, and [`HeatError::DegenerateTriangle`] for the first
/// triangle with a repeated vertex, zero area or a non-finite cotangent.
///
/// # Performance
/// O(F log F): the per-triangle cotangents and the sort of the `3F` half-edge keys run on
/// rayon; the scatter into the diagonal is one sequential O(F) pass. The result does not depend
/// on the thread count (the sort breaks ties by value, so sums are taken in a fixed order).
pub fn cotan_laplacian(mesh: &IndexedMesh) -> Result<CotanLaplacian, HeatError> {
    check_mesh(mesh)?;
    let n = mesh.positions.len();
    let geoms: Vec<Option<TriGeom>> =
        mesh.triangles
            .par_iter()
            .map(|t| {
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    return None;
                }
                let [a, b, c] = corners(mesh, t);
                let doubled = (b - a).cross(c - a).length();
                let cot = [
                    cot(a, b, c, doubled),
                    cot(b, c, a, doubled),
                    cot(c, a, b, doubled),
                ];
                (doubled > 0.0 && doubled.is_finite() && cot.iter().all(|x| x.is_finite()))
                    .then_some(TriGeom {
                        cot,
                        area: 0.5 * doubled,
                    })
            })
            .collect();
    if let Some(triangle) = geoms.par_iter().position_first(|g| g.is_none()) {
        return Err(HeatError::DegenerateTriangle {
            triangle,
            vertices: mesh.triangles[triangle],
        });
    }

    // One (edge key, half cotangent) per triangle corner: the corner's opposite edge.
    let mut half: Vec<(u64, f64)> = mesh
        .triangles
        .par_iter()
        .zip(geoms.par_iter())
        .flat_map_iter(|(t, g)| {
            let cot = g.as_ref().map_or([0.0; 3], |g| g.cot);
            (0..3).map(move |k| {
                let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                let key = (u64::from(i.min(j)) << 32) | u64::from(i.max(j));
                (key, 0.5 * cot[k])
            })
        })
        .collect();
    // Ties broken by value: the sum over a non-manifold edge is then order-independent.
    half.par_sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));

    let mut edges: Vec<(u32, u32, f64)> = Vec::with_capacity(half.len() / 2 + 1);
    let mut is_boundary_vertex = vec![false; n];
    let (mut boundary_edges, mut negative_weights) = (0usize, 0usize);
    let mut length_sum = 0.0;
    let mut run = 0;
    while run < half.len() {
        let key = half[run].0;
        let mut end = run;
        let mut w = 0.0;
        while end < half.len() && half[end].0 == key {
            w += half[end].1;
            end += 1;
        }
        let (i, j) = ((key >> 32) as u32, key as u32);
        if end - run == 1 {
            boundary_edges += 1;
            is_boundary_vertex[i as usize] = true;
            is_boundary_vertex[j as usize] = true;
        }
        if w < 0.0 {
            negative_weights += 1;
        }
        length_sum += (v3(mesh.positions[i as usize]) - v3(mesh.positions[j as usize])).length();
        edges.push((i, j, w));
        run = end;
    }

    // Keys sort by (min, max): the edges already come in column order with rising rows.
    let mut diag = vec![0.0; n];
    let mut col_count = vec![1usize; n];
    for &(i, j, w) in &edges {
        diag[i as usize] += w;
        diag[j as usize] += w;
        col_count[i as usize] += 1;
    }
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    for c in &col_count {
        col_ptr.push(col_ptr[col_ptr.len() - 1] + c);
    }
    let nnz = col_ptr[n];
    let mut row_idx = Vec::with_capacity(nnz);
    let mut values = Vec::with_capacity(nnz);
    let mut e = 0;
    for (col, &d) in diag.iter().enumerate() {
        row_idx.push(col);
        values.push(d);
        while e < edges.len() && edges[e].0 as usize == col {
            row_idx.push(edges[e].1 as usize);
            values.push(-edges[e].2);
            e += 1;
        }
    }

    let mut mass = vec![0.0; n];
    for (t, g) in mesh.triangles.iter().zip(&geoms) {
        let third = g.as_ref().map_or(0.0, |g| g.area / 3.0);
        for &v in t {
            mass[v as usize] += third;
        }
    }

    Ok(CotanLaplacian {
        n_vertices: n,
        col_ptr,
        row_idx,
        values,
        mass,
        negative_weights,
        n_edges: edges.len(),
        boundary_edges,
        is_boundary_vertex,
        mean_edge_length: length_sum / edges.len().max(1) as f64,
    })
}

impl CotanLaplacian {
    /// `L x`, using the symmetric lower-triangle storage.
    ///
    /// # Errors
    /// [`HeatError::LengthMismatch`] when `x` does not have `#V` entries.
    pub fn apply(&self, x: &[f64]) -> Result<Vec<f64>, HeatError> {
        if x.len() != self.n_vertices {
            return Err(HeatError::LengthMismatch {
                expected: self.n_vertices,
                got: x.len(),
            });
        }
        let mut y = vec![0.0; self.n_vertices];
        for col in 0..self.n_vertices {
            for k in self.col_ptr[col]..self.col_ptr[col + 1] {
                let (row, v) = (self.row_idx[k], self.values[k]);
                y[row] += v * x[col];
                if row != col {
                    y[col] += v * x[row];
                }
            }
        }
        Ok(y)
    }

    /// The diagonal entry `L_ii`.
    pub fn diagonal(&self, i: usize) -> f64 {
        self.values[self.col_ptr[i]]
    }
}
