//! The heat-method solver: two sparse Cholesky factorizations, any number of source sets.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Side};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::laplacian::{check_mesh, cotan_laplacian, CotanLaplacian};
use super::HeatError;
use crate::geom::{v3, DVec3};
use crate::IndexedMesh;

/// The boundary condition of the heat flow `(M + t L) u = delta`.
///
/// The Poisson step always uses the natural (Neumann) condition. Crane et al. (2013, section
/// 3.2.3) observe that the Neumann solution makes isolines meet the boundary at right angles
/// and the Dirichlet one bends them along it, and recommend the average of the two.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Boundary {
    /// Zero normal derivative (the cotan Laplacian's natural condition). One factorization.
    Neumann,
    /// `u = 0` on the boundary vertices. A source on the boundary is an error
    /// ([`HeatError::SourceOnDirichletBoundary`]): no heat could leave it.
    Dirichlet,
    /// `u = (u_Neumann + u_Dirichlet) / 2`, Crane et al.'s recommendation; the default. It needs
    /// a second factorization only when the mesh has a boundary. When a source lies on the
    /// boundary the Dirichlet part carries no heat from it, so that solve uses Neumann alone.
    #[default]
    Average,
}

/// The accepted range of [`HeatOptions::t_coef`]. Beyond it the step is no longer a heat
/// step of the mesh's scale: at 1e-300 every heat value underflowed and every distance came
/// out 0, at 1e20 the distances went negative, at 1e300 the factorization failed (a
/// 252-vertex icosphere, session 12).
pub const T_COEF_RANGE: (f64, f64) = (1e-4, 1e4);

/// Options of the heat method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatOptions {
    /// `m` in the time step `t = m h^2`, `h` the mean edge length. Default 1 (Crane et al.'s
    /// choice). Larger values smooth the distance; smaller ones approach the exact geodesic on
    /// fine meshes but resolve it worse on coarse ones.
    pub t_coef: f64,
    /// The boundary condition of the heat step.
    pub boundary: Boundary,
}

impl Default for HeatOptions {
    fn default() -> Self {
        Self {
            t_coef: 1.0,
            boundary: Boundary::default(),
        }
    }
}

/// Where heat starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A vertex.
    Vertex(u32),
    /// A point inside a triangle, by barycentric coordinates (non-negative, summing to 1, in
    /// the order of the triangle's vertices). The initial condition is the barycentric split of
    /// a unit delta over the triangle's three vertices, and the distance is shifted so that its
    /// linear interpolation at the point equals that of the exact in-plane distances from the
    /// point to the triangle's corners (0 at a corner).
    Point {
        /// The triangle index.
        triangle: u32,
        /// Barycentric coordinates.
        barycentric: [f64; 3],
    },
}

impl Source {
    /// The surface point of `mesh` nearest to `point`, as a [`Source::Point`] (for sources given
    /// by coordinates, e.g. `delmesh heat --source-point X,Y,Z`, or to place "the same" source on
    /// a mesh before and after remeshing).
    ///
    /// # Errors
    /// [`HeatError::EmptyMesh`] when there is no triangle, [`HeatError::NonFinitePoint`] for a
    /// `point` not finite or beyond [`crate::soup::MAX_COORDINATE`],
    /// [`HeatError::DegenerateTriangle`] when the nearest triangle has no area.
    pub fn nearest_point(mesh: &IndexedMesh, point: DVec3) -> Result<Source, HeatError> {
        let within = |c: f64| c.is_finite() && c.abs() <= crate::soup::MAX_COORDINATE;
        if !point.to_array().into_iter().all(within) {
            return Err(HeatError::NonFinitePoint {
                point: point.to_array(),
            });
        }
        let surface = crate::metrics::SurfaceDistance::new(mesh);
        let (q, _, triangle) = surface.closest_point(point).ok_or(HeatError::EmptyMesh)?;
        let t = mesh.triangles[triangle as usize];
        let [a, b, c] = t.map(|i| DVec3::from_array(mesh.positions[i as usize]));
        let barycentric = crate::geom::barycentric_in_triangle(q, a, b, c).ok_or(
            HeatError::DegenerateTriangle {
                triangle: triangle as usize,
                vertices: t,
            },
        )?;
        Ok(Source::Point {
            triangle,
            barycentric,
        })
    }
}

/// A heat-method geodesic distance solver that factors once and answers many source sets.
///
/// Holds the Cholesky factors of `M + t L` (and of its Dirichlet version when
/// [`Boundary::Dirichlet`]/[`Boundary::Average`] and the mesh has a boundary) and of the
/// regularized Poisson matrix `L + eps I`, plus the per-triangle gradients. See the module doc
/// for the method.
pub struct HeatSolver {
    n: usize,
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    /// The gradients of the three hat functions, per triangle (constant inside it).
    grads: Vec<[DVec3; 3]>,
    areas: Vec<f64>,
    heat_neumann: HeatFactor,
    /// Neumann heat factors with time steps `t * 16^k`, k = 1.., built on first need (see
    /// [`HeatSolver::distance`] on underflow).
    long_steps: Vec<OnceLock<Result<HeatFactor, HeatError>>>,
    symbolic: SymbolicLlt<usize>,
    lap: CotanLaplacian,
    is_isolated: Vec<bool>,
    timings: HeatTimings,
    heat_dirichlet: Option<HeatFactor>,
    poisson: Llt<usize, f64>,
    is_boundary_vertex: Vec<bool>,
    /// Connected component of each vertex (a vertex in no triangle is alone).
    component: Vec<u32>,
    n_components: usize,
    boundary: Boundary,
    t: f64,
    mean_edge_length: f64,
    negative_weights: usize,
}

impl std::fmt::Debug for HeatSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HeatSolver")
            .field("n_vertices", &self.n)
            .field("n_triangles", &self.triangles.len())
            .field("n_components", &self.n_components)
            .field("boundary", &self.boundary)
            .field("t", &self.t)
            .finish_non_exhaustive()
    }
}

/// Where the time went in [`HeatSolver::new`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeatTimings {
    /// Assembling `L` and `M`, the gradients and the components.
    pub assembly: Duration,
    /// The symbolic analysis (fill-reducing ordering, elimination tree, supernodes).
    pub symbolic: Duration,
    /// The numeric factorizations.
    pub numeric: Duration,
}

/// Below this a heat value is treated as underflowed: far above the subnormal range (2.2e-308),
/// where doubles lose relative precision and the gradient direction would be noise.
const TINY_HEAT: f64 = 1e-280;

/// How many longer time steps (each 16 times the last) to try where the heat underflows.
const LONG_STEP_LEVELS: usize = 4;

/// Relative size of the Poisson regularization against the mean diagonal of `L`.
const POISSON_EPS: f64 = 1e-8;

fn factor(
    symbolic: &SymbolicLlt<usize>,
    pattern: SymbolicSparseColMatRef<'_, usize>,
    values: &[f64],
    matrix: &'static str,
) -> Result<Llt<usize, f64>, HeatError> {
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(HeatError::Factorization {
            matrix,
            reason: format!("entry {k} of the matrix is not finite"),
        });
    }
    Llt::try_new_with_symbolic(
        symbolic.clone(),
        SparseColMatRef::new(pattern, values),
        Side::Lower,
    )
    .map_err(|e| HeatError::Factorization {
        matrix,
        reason: format!("{e:?}"),
    })
}

/// A factorization failure on a mesh with negative cotan weights says so: those (the NLD
/// edges of a non-Delaunay mesh) are what can make `M + tL` indefinite, and
/// [`crate::delaunay::construct`] removes them.
fn name_negative_weights(e: HeatError, negative_weights: usize) -> HeatError {
    match e {
        HeatError::Factorization { matrix, reason } if negative_weights > 0 => {
            HeatError::Factorization {
                matrix,
                reason: format!(
                    "{reason}; the mesh has {negative_weights} edges with negative cotan \
                     weights: it is not Delaunay (construct makes a mesh Delaunay)"
                ),
            }
        }
        e => e,
    }
}

/// The scaled heat matrices' largest entry is about `2^HEAT_SCALE_LOG2` (see [`HeatFactor`]).
const HEAT_SCALE_LOG2: f64 = 600.0;

/// A Cholesky factor of `s (M + t L)`, `s` a power of 4.
///
/// The factor of the heat matrix decays like the heat itself, `exp(-d / sqrt(t))` over `d`
/// edges, so on a large mesh its supernodal updates run deep into the subnormal range, where
/// floating-point arithmetic is many times slower: on a 1.3M-face icosphere the heat
/// factorization took 6.3 s against 3.0 s for the Poisson one of the same pattern. Scaling the
/// matrix so that its largest entry is about `2^600` lifts those values back into the normal
/// range. Because `s = 4^k`, every product, quotient and square root of the factorization and
/// of the solve (whose right-hand side is scaled by `s` too) is the unscaled one times an exact
/// power of two: the results are bit for bit those without scaling wherever no value was
/// subnormal, and more accurate where one was. Entries stay below `2^600` (a Cholesky factor of
/// a positive definite matrix is bounded by the square root of its largest diagonal entry), far
/// from overflow.
struct HeatFactor {
    llt: Llt<usize, f64>,
    scale: f64,
}

impl HeatFactor {
    fn new(
        symbolic: &SymbolicLlt<usize>,
        pattern: SymbolicSparseColMatRef<'_, usize>,
        mut values: Vec<f64>,
        matrix: &'static str,
    ) -> Result<HeatFactor, HeatError> {
        let max = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // An even exponent, so that the factor scales by an exact power of two as well; at
        // most 2^600, so that the scaled right-hand side (source weights) cannot overflow.
        let k = if max > 0.0 && max.is_finite() {
            ((HEAT_SCALE_LOG2 - max.log2().ceil()).clamp(-1000.0, HEAT_SCALE_LOG2) as i32) & !1
        } else {
            0
        };
        let scale = 2f64.powi(k);
        values.iter_mut().for_each(|v| *v *= scale);
        let llt = factor(symbolic, pattern, &values, matrix)?;
        Ok(HeatFactor { llt, scale })
    }

    /// Solves `(M + t L) x = rhs` in place.
    fn solve(&self, rhs: &mut [f64]) {
        rhs.iter_mut().for_each(|v| *v *= self.scale);
        HeatSolver::solve(&self.llt, rhs);
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[parent[x as usize] as usize];
        parent[x as usize] = p;
        x = p;
    }
    x
}

/// Component labels 0..k in order of first appearance by vertex index.
fn components(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for t in triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut label = vec![u32::MAX; n];
    let mut comp = vec![0u32; n];
    let mut count = 0u32;
    for (v, c) in comp.iter_mut().enumerate() {
        let r = find(&mut parent, v as u32) as usize;
        if label[r] == u32::MAX {
            label[r] = count;
            count += 1;
        }
        *c = label[r];
    }
    (comp, count as usize)
}

impl HeatSolver {
    /// Assembles `L` and `M` and factors the heat and Poisson matrices.
    ///
    /// # Errors
    /// - [`HeatError::InvalidTimeCoefficient`] unless `opts.t_coef` is in [`T_COEF_RANGE`];
    /// - the mesh errors of [`cotan_laplacian`] (empty, non-finite, bad index, degenerate);
    /// - [`HeatError::Factorization`] when a matrix is not numerically positive definite
    ///   (e.g. from nearly degenerate triangles whose cotangents overflow).
    ///
    /// # Performance
    /// One symbolic analysis (AMD ordering; faer picks the supernodal factorization for surface
    /// meshes) shared by both matrices, which have the same pattern, then two or three numeric
    /// supernodal Cholesky factorizations run side by side with `rayon::join` (each also
    /// parallel inside faer). The heat matrices are scaled by a power of 4 first to keep their
    /// factorization out of the slow subnormal range (see `HeatFactor`; results unchanged).
    /// Memory is that of the factors, roughly `O(V log V)` entries for a surface mesh (77M
    /// values, 0.6 GB, each, for 655k vertices).
    pub fn new(mesh: &IndexedMesh, opts: &HeatOptions) -> Result<HeatSolver, HeatError> {
        if !(T_COEF_RANGE.0..=T_COEF_RANGE.1).contains(&opts.t_coef) {
            return Err(HeatError::InvalidTimeCoefficient {
                t_coef: opts.t_coef,
            });
        }
        check_mesh(mesh)?;
        let start = Instant::now();
        let lap = cotan_laplacian(mesh)?;
        let assembled = start.elapsed();
        let n = lap.n_vertices;
        let h = lap.mean_edge_length;
        let t = opts.t_coef * h * h;

        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &lap.col_ptr, None, &lap.row_idx);
        let symbolic =
            SymbolicLlt::try_new(pattern, Side::Lower).map_err(|e| HeatError::Factorization {
                matrix: "symbolic analysis",
                reason: format!("{e:?}"),
            })?;
        let analysed = start.elapsed();

        let is_isolated: Vec<bool> = lap.mass.iter().map(|&m| m == 0.0).collect();
        let used = is_isolated.iter().filter(|&&i| !i).count().max(1);
        let mean_diag = (0..n)
            .filter(|&i| !is_isolated[i])
            .map(|i| lap.diagonal(i))
            .sum::<f64>()
            / used as f64;

        let needs_dirichlet = opts.boundary != Boundary::Neumann && lap.boundary_edges > 0;

        // L is singular: the constants of each connected component are in its kernel, and a
        // Cholesky factorization needs a positive definite matrix. Shifting by eps I (eps tiny
        // against L's diagonal) makes it definite; the right-hand side sums to zero on every
        // component, so the shift only adds a near-constant per component, which the final
        // shift to "0 at the source" removes.
        let eps = POISSON_EPS * mean_diag;
        let poisson_values: Vec<f64> = (0..n)
            .flat_map(|col| {
                let range = lap.col_ptr[col]..lap.col_ptr[col + 1];
                let iso = is_isolated[col];
                lap.values[range]
                    .iter()
                    .enumerate()
                    .map(move |(k, &v)| match (k == 0, iso) {
                        (true, true) => 1.0,
                        (true, false) => v + eps,
                        _ => v,
                    })
            })
            .collect();
        // The factorizations are independent and share the symbolic analysis: run them side
        // by side (each is itself parallel, but its supernodal tree leaves cores idle).
        let (heat, poisson) = rayon::join(
            || {
                let neumann = || {
                    let v = heat_matrix(&lap, t, &is_isolated, None);
                    HeatFactor::new(&symbolic, pattern, v, "heat (M + tL)")
                };
                let dirichlet = || {
                    needs_dirichlet.then(|| {
                        let v = heat_matrix(&lap, t, &is_isolated, Some(&lap.is_boundary_vertex));
                        HeatFactor::new(&symbolic, pattern, v, "Dirichlet heat (M + tL)")
                    })
                };
                rayon::join(neumann, dirichlet)
            },
            || factor(&symbolic, pattern, &poisson_values, "Poisson (L + eps I)"),
        );
        let named = |e| name_negative_weights(e, lap.negative_weights);
        let heat_neumann = heat.0.map_err(named)?;
        let heat_dirichlet = heat.1.transpose().map_err(named)?;
        let poisson = poisson.map_err(named)?;
        let factored = start.elapsed();

        let (grads, areas): (Vec<[DVec3; 3]>, Vec<f64>) = mesh
            .triangles
            .par_iter()
            .map(|t| {
                let p = [
                    v3(mesh.positions[t[0] as usize]),
                    v3(mesh.positions[t[1] as usize]),
                    v3(mesh.positions[t[2] as usize]),
                ];
                let n2 = (p[1] - p[0]).cross(p[2] - p[0]);
                let doubled = n2.length();
                let normal = n2 / doubled;
                // grad of the hat function of corner k: N x (opposite edge, ccw) / 2A.
                let g = [0, 1, 2].map(|k| normal.cross(p[(k + 2) % 3] - p[(k + 1) % 3]) / doubled);
                (g, 0.5 * doubled)
            })
            .unzip();
        let (component, n_components) = components(n, &mesh.triangles);
        let timings = HeatTimings {
            assembly: assembled + (start.elapsed() - factored),
            symbolic: analysed - assembled,
            numeric: factored - analysed,
        };

        Ok(HeatSolver {
            n,
            positions: mesh.positions.clone(),
            triangles: mesh.triangles.clone(),
            grads,
            areas,
            heat_neumann,
            long_steps: (0..LONG_STEP_LEVELS).map(|_| OnceLock::new()).collect(),
            symbolic,
            is_isolated,
            timings,
            heat_dirichlet,
            poisson,
            is_boundary_vertex: lap.is_boundary_vertex.clone(),
            negative_weights: lap.negative_weights,
            lap,
            component,
            n_components,
            boundary: opts.boundary,
            t,
            mean_edge_length: h,
        })
    }

    /// `#V`.
    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// The time step `t = m h^2`.
    pub fn time_step(&self) -> f64 {
        self.t
    }

    /// The mean edge length `h`.
    pub fn mean_edge_length(&self) -> f64 {
        self.mean_edge_length
    }

    /// The number of edges with a negative cotan weight (see
    /// [`CotanLaplacian::negative_weights`]).
    pub fn negative_cotan_weights(&self) -> usize {
        self.negative_weights
    }

    /// Where the time of [`HeatSolver::new`] went.
    pub fn timings(&self) -> HeatTimings {
        self.timings
    }

    /// The Neumann heat factor with time step `t * 16^level`, factored on first use.
    fn long_step(&self, level: usize) -> Result<&HeatFactor, HeatError> {
        let cell = &self.long_steps[level - 1];
        let llt = cell.get_or_init(|| {
            let n = self.n;
            let pattern = SymbolicSparseColMatRef::new_checked(
                n,
                n,
                &self.lap.col_ptr,
                None,
                &self.lap.row_idx,
            );
            let t = self.t * 16f64.powi(level as i32);
            let values = heat_matrix(&self.lap, t, &self.is_isolated, None);
            HeatFactor::new(&self.symbolic, pattern, values, "long-step heat (M + tL)")
                .map_err(|e| name_negative_weights(e, self.negative_weights))
        });
        llt.as_ref().map_err(Clone::clone)
    }

    /// The number of connected components (a vertex in no triangle counts as one).
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    fn check_sources(&self, sources: &[Source]) -> Result<(), HeatError> {
        if sources.is_empty() {
            return Err(HeatError::NoSources);
        }
        for (index, s) in sources.iter().enumerate() {
            match *s {
                Source::Vertex(v) => {
                    if v as usize >= self.n {
                        return Err(HeatError::VertexOutOfRange {
                            index,
                            vertex: v,
                            n_vertices: self.n,
                        });
                    }
                }
                Source::Point {
                    triangle,
                    barycentric: b,
                } => {
                    if triangle as usize >= self.triangles.len() {
                        return Err(HeatError::TriangleOutOfRange {
                            index,
                            triangle,
                            n_triangles: self.triangles.len(),
                        });
                    }
                    let ok = b.iter().all(|x| x.is_finite() && *x >= -1e-12)
                        && (b.iter().sum::<f64>() - 1.0).abs() <= 1e-9;
                    if !ok {
                        return Err(HeatError::BadBarycentric {
                            index,
                            barycentric: b,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The (vertex, weight) pairs of the sources' deltas.
    fn deltas(&self, sources: &[Source]) -> Vec<(usize, f64)> {
        let mut d = Vec::with_capacity(3 * sources.len());
        for s in sources {
            match *s {
                Source::Vertex(v) => d.push((v as usize, 1.0)),
                Source::Point {
                    triangle,
                    barycentric,
                } => {
                    let t = self.triangles[triangle as usize];
                    for k in 0..3 {
                        d.push((t[k] as usize, barycentric[k]));
                    }
                }
            }
        }
        d
    }

    fn solve(llt: &Llt<usize, f64>, rhs: &mut [f64]) {
        let n = rhs.len();
        llt.solve_in_place(MatMut::from_column_major_slice_mut(rhs, n, 1));
    }

    /// Geodesic distance from the nearest of `sources` to every vertex.
    ///
    /// Vertices in a connected component that holds no source get `f64::INFINITY`; a vertex in
    /// no triangle gets 0 if it is a source and infinity otherwise. Values next to a source can
    /// be slightly negative (the method's discretization error is not clamped away).
    ///
    /// # Errors
    /// [`HeatError::NoSources`], [`HeatError::VertexOutOfRange`],
    /// [`HeatError::TriangleOutOfRange`], [`HeatError::BadBarycentric`],
    /// [`HeatError::SourceOnDirichletBoundary`] with [`Boundary::Dirichlet`], and
    /// [`HeatError::Factorization`] when the heat underflows far from the sources and the
    /// longer time step's matrix `M + tL`, factored on first use, is not positive definite: a
    /// mesh with negative cotan weights (NLD edges) can make it so (a fuzz sweep found a
    /// 143-vertex mesh with 42 NLD edges); [`crate::delaunay::construct`] removes them.
    ///
    /// # Performance
    /// Two or three triangular solve pairs plus O(F) work, parallel over triangles.
    pub fn distance(&self, sources: &[Source]) -> Result<Vec<f64>, HeatError> {
        self.check_sources(sources)?;
        let deltas = self.deltas(sources);
        let n = self.n;

        // 1. Heat flow.
        let mut delta = vec![0.0; n];
        for &(v, w) in &deltas {
            delta[v] += w;
        }
        let on_boundary = deltas
            .iter()
            .find(|&&(v, w)| w > 0.0 && self.is_boundary_vertex[v]);
        let use_dirichlet = match (self.boundary, &self.heat_dirichlet) {
            (Boundary::Neumann, _) | (_, None) => None,
            (Boundary::Dirichlet, Some(llt)) => {
                if let Some(&(v, _)) = on_boundary {
                    let index = source_index_of(sources, &self.triangles, v);
                    return Err(HeatError::SourceOnDirichletBoundary { index, vertex: v });
                }
                Some((llt, false))
            }
            (Boundary::Average, Some(llt)) => on_boundary.is_none().then_some((llt, true)),
        };
        let u = match use_dirichlet {
            None => {
                let mut u = delta.clone();
                self.heat_neumann.solve(&mut u);
                u
            }
            Some((llt, average)) => {
                let mut ud: Vec<f64> = delta
                    .iter()
                    .zip(&self.is_boundary_vertex)
                    .map(|(&d, &b)| if b { 0.0 } else { d })
                    .collect();
                llt.solve(&mut ud);
                if average {
                    let mut un = delta.clone();
                    self.heat_neumann.solve(&mut un);
                    un.iter().zip(&ud).map(|(a, b)| 0.5 * (a + b)).collect()
                } else {
                    ud
                }
            }
        };

        // 2. Normalized negative gradient per triangle. Far from the sources the heat decays
        //    like exp(-d / sqrt(t)) and underflows on large meshes (about 700 edges away at
        //    m = 1): there we take the direction from a longer time step, which reaches farther
        //    (our addition to Crane et al.; it leaves every triangle with normal heat values as
        //    it was).
        let has_source = {
            let mut h = vec![false; self.n_components];
            for &(v, w) in &deltas {
                if w > 0.0 {
                    h[self.component[v] as usize] = true;
                }
            }
            h
        };
        let fixed_zero =
            |v: usize| matches!(use_dirichlet, Some((_, false))) && self.is_boundary_vertex[v];
        let underflowed = |u: &[f64], t: &[u32; 3]| {
            has_source[self.component[t[0] as usize] as usize]
                && t.iter()
                    .any(|&v| u[v as usize] < TINY_HEAT && !fixed_zero(v as usize))
        };
        let direction = |u: &[f64], t: &[u32; 3], g: &[DVec3; 3]| {
            // Scaled by the largest heat first: heat around 1e-160 would underflow in length().
            let s = t.iter().map(|&v| u[v as usize].abs()).fold(0.0, f64::max);
            if !(s > 0.0 && s.is_finite()) {
                // No heat (a source-free component): no flow.
                return None;
            }
            let grad = g[0] * (u[t[0] as usize] / s)
                + g[1] * (u[t[1] as usize] / s)
                + g[2] * (u[t[2] as usize] / s);
            // Equal heat at the three corners (a face opposite a source on a symmetric mesh)
            // leaves only rounding in `grad`: no direction, rather than noise made unit length.
            let noise = 64.0 * f64::EPSILON * g.iter().map(|x| x.length()).fold(0.0, f64::max);
            let len = grad.length();
            (len > noise && len.is_finite()).then(|| -grad / len)
        };
        let mut field: Vec<Option<DVec3>> = self
            .triangles
            .par_iter()
            .zip(self.grads.par_iter())
            .map(|(t, g)| (!underflowed(&u, t)).then(|| direction(&u, t, g)).flatten())
            .collect();
        let mut pending: Vec<usize> = (0..self.triangles.len())
            .filter(|&f| underflowed(&u, &self.triangles[f]))
            .collect();
        let mut level = 1;
        while !pending.is_empty() && level <= LONG_STEP_LEVELS {
            let mut ul = delta.clone();
            self.long_step(level)?.solve(&mut ul);
            pending.retain(|&f| {
                let t = &self.triangles[f];
                if underflowed(&ul, t) {
                    return true;
                }
                field[f] = direction(&ul, t, &self.grads[f]);
                false
            });
            level += 1;
        }

        // 3. Integrated divergence: (L phi)_i = sum over triangles of A grad(phi_i) . X (the
        //    weak form; L is PSD).
        let contrib: Vec<[f64; 3]> = field
            .par_iter()
            .zip(self.grads.par_iter())
            .zip(self.areas.par_iter())
            .map(|((x, g), &area)| match x {
                Some(x) => [0, 1, 2].map(|k| area * g[k].dot(*x)),
                None => [0.0; 3],
            })
            .collect();
        let mut phi = vec![0.0; n];
        for (t, c) in self.triangles.iter().zip(&contrib) {
            for k in 0..3 {
                phi[t[k] as usize] += c[k];
            }
        }

        // 4. Poisson solve.
        Self::solve(&self.poisson, &mut phi);

        // 5. Shift each component so that its sources sit at 0: a vertex source's value
        //    becomes 0; a point source's linear interpolation becomes the barycentric mean of
        //    its (in-plane, exact) distances to the triangle's corners, which the distance
        //    cone's interpolant takes there.
        let mut shift_sum = vec![0.0; self.n_components];
        let mut shift_weight = vec![0.0; self.n_components];
        for s in sources {
            let (c, value) = match *s {
                Source::Vertex(v) => (self.component[v as usize], phi[v as usize]),
                Source::Point {
                    triangle,
                    barycentric: b,
                } => {
                    let t = self.triangles[triangle as usize];
                    let p = t.map(|v| v3(self.positions[v as usize]));
                    let x = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
                    let interp: f64 = (0..3).map(|k| b[k] * phi[t[k] as usize]).sum();
                    let cone: f64 = (0..3).map(|k| b[k] * (p[k] - x).length()).sum();
                    (self.component[t[0] as usize], interp - cone)
                }
            };
            shift_sum[c as usize] += value;
            shift_weight[c as usize] += 1.0;
        }
        let shift: Vec<Option<f64>> = shift_sum
            .iter()
            .zip(&shift_weight)
            .map(|(&s, &w)| (w > 0.0).then(|| s / w))
            .collect();
        let dist = phi
            .iter()
            .zip(&self.component)
            .map(|(&p, &c)| match shift[c as usize] {
                Some(s) => p - s,
                None => f64::INFINITY,
            })
            .collect();
        Ok(dist)
    }
}

/// The index of the first source that puts weight on vertex `v` (for error messages).
fn source_index_of(sources: &[Source], triangles: &[[u32; 3]], v: usize) -> usize {
    sources
        .iter()
        .position(|s| match *s {
            Source::Vertex(x) => x as usize == v,
            Source::Point {
                triangle,
                barycentric,
            } => (0..3)
                .any(|k| triangles[triangle as usize][k] as usize == v && barycentric[k] > 0.0),
        })
        .unwrap_or(0)
}

/// The values of `M + t L` on `L`'s pattern; with `dirichlet`, the rows and columns of the
/// flagged vertices become identity rows (same pattern, so the symbolic analysis is shared).
fn heat_matrix(
    lap: &CotanLaplacian,
    t: f64,
    is_isolated: &[bool],
    dirichlet: Option<&[bool]>,
) -> Vec<f64> {
    let fixed = |v: usize| dirichlet.is_some_and(|d| d[v]);
    let mut out = Vec::with_capacity(lap.values.len());
    for (col, &isolated) in is_isolated.iter().enumerate().take(lap.n_vertices) {
        for k in lap.col_ptr[col]..lap.col_ptr[col + 1] {
            let row = lap.row_idx[k];
            let v = if row == col {
                if isolated || fixed(col) {
                    1.0
                } else {
                    lap.mass[col] + t * lap.values[k]
                }
            } else if fixed(row) || fixed(col) {
                0.0
            } else {
                t * lap.values[k]
            };
            out.push(v);
        }
    }
    out
}

/// Geodesic distance from `sources` in one call: builds a [`HeatSolver`] and asks it once.
///
/// Use [`HeatSolver`] directly to answer several source sets on one mesh: the factorization
/// is most of the cost.
///
/// # Errors
/// Those of [`HeatSolver::new`] and [`HeatSolver::distance`].
pub fn heat_distance(
    mesh: &IndexedMesh,
    sources: &[Source],
    opts: &HeatOptions,
) -> Result<Vec<f64>, HeatError> {
    HeatSolver::new(mesh, opts)?.distance(sources)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The power-of-4 scaling of the heat factor changes no bit of a solve where nothing is
    /// subnormal (an octahedron, scaled by far more than 1).
    #[test]
    fn scaled_heat_factor_solves_bit_for_bit_like_the_plain_one() {
        let mesh = IndexedMesh {
            positions: vec![
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
            ],
            triangles: vec![
                [0, 2, 4],
                [2, 1, 4],
                [1, 3, 4],
                [3, 0, 4],
                [2, 0, 5],
                [1, 2, 5],
                [3, 1, 5],
                [0, 3, 5],
            ],
        };
        let lap = cotan_laplacian(&mesh).expect("laplacian");
        let n = lap.n_vertices;
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &lap.col_ptr, None, &lap.row_idx);
        let symbolic = SymbolicLlt::try_new(pattern, Side::Lower).expect("symbolic");
        let t = 0.37 * lap.mean_edge_length.powi(2);
        let values = heat_matrix(&lap, t, &vec![false; n], None);
        let plain = factor(&symbolic, pattern, &values, "plain").expect("plain");
        let scaled = HeatFactor::new(&symbolic, pattern, values, "scaled").expect("scaled");
        assert!(scaled.scale > 1e100, "scale {}", scaled.scale);
        let rhs = [1.0, 0.0, 0.3, 0.0, 0.0, 0.7];
        let (mut a, mut b) = (rhs, rhs);
        HeatSolver::solve(&plain, &mut a);
        scaled.solve(&mut b);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{a:?} vs {b:?}");
    }
}
