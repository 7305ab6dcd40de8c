//! Keeping a Delaunay mesh Delaunay in single precision (binary STL stores `f32` coordinates).
//!
//! An edge whose opposite angles sum to pi within about 1e-7 (a cocircular quad: the grids on
//! a CAD part's flat faces, the insertions of the construction on a sphere) can come out of
//! the rounding above `pi + 1e-9`, the NLD threshold. Measured on the shared meshes written as
//! binary STL by the CLI: the construction of bunny.off (1 NLD edge) and of
//! decimated-knight.off (2), the simplification of fandisk.off to 20% (1), and of cross.stl to
//! 50% and 20% under `--max-hausdorff 0.001` (1 each); every other run of the 13 meshes (the
//! construction, 50% and 20%) came out Delaunay.
//!
//! [`round_to_f32`] rounds every position to the nearest `f32`; then it works through the edges
//! the rounding made NLD, as Lawson's flips do, with a worklist:
//! - an edge whose two faces are coplanar within [`FLAT_RAD`], or whose flip moves the surface
//!   no further than the rounding itself may have (the quad's two diagonals within
//!   [`ROUNDING_GAP_ULPS`] `f32` steps of each other), is flipped, and the four edges around
//!   its quad are checked again;
//! - any other is mended by moving one of its four vertices to a nearby `f32` position
//!   (nearest first: one unit in the last place up or down per coordinate, then two, up to
//!   [`MAX_STEPS`]) where that edge and every edge of the moved vertex's faces are locally
//!   Delaunay, no face of it degenerate, so that no other edge is tipped.
//!
//! Moves of one step mended the shared-mesh cases above (when moves came before flips); the
//! construction of camelhead.off with `--no-flip` (2 edges) and `--delta 0` (1), whose tens of
//! thousands of insertions leave edges short enough for the rounding to matter more, needed
//! more. A flip elsewhere would change the surface, so a curved edge that no move mends is
//! left NLD and counted.
//!
//! The flip within the rounding is for the grids of cocircular quads on curved surfaces: a UV
//! sphere's or torus's quads, a CAD cylinder's side. After the rounding their edges are tilted
//! by 1e-6 to 2e-6 rad, above [`FLAT_RAD`], and a flip moves the surface by less than an `f32`
//! step. With only the flat flip and eight passes over the NLD edges, the 20 000-face UV sphere's
//! construction kept 131 edges NLD and the generated CAD cylinders 2 to 475 (45 runs of five
//! generators at 2 000 to 100 000 faces, `construct` and `simplify` to 50% and 20%); now none
//! does, the files within 0.0000% of the `f64` outputs. Flat faces are flipped before a move is
//! tried, since moves are searched at up to 2 900 positions per edge: on the 1M-face CAD cylinder
//! (fans of 0.0003-degree slivers on its caps) the rounding took 150 s before and about 4 s now,
//! 600 000 flips, and leaves 1 468 edges NLD instead of 10 923, at the fans' apexes, where
//! single precision puts rim points on a line (degenerate or folded faces, which neither a flip
//! nor a move of four steps mends).
//!
//! The same mend serves the way back from near the origin (`mesh::near_origin`), whose
//! rounding to the coarser `f64`s far out can tip edges the same way: there the grid is the
//! `f64`s, and a nudge moves a vertex by `f64` steps ([`mend_f64_rounding`]).

use crate::geom::{v3, DVec3};
use crate::mesh::{EdgeId, Mesh, VertexId};
use rustc_hash::FxHashSet as HashSet;

use super::report::nld_sum;

/// The most `f32` steps per coordinate a vertex is moved to mend an edge.
pub const MAX_STEPS: i32 = 4;
/// The most flips per edge of the mesh: Lawson's flips end on a flat face, but a curved grid
/// of cocircular quads is only nearly flat, so the budget makes sure the mend ends.
pub const FLIPS_PER_EDGE: usize = 8;
/// The largest angle between the normals of an NLD edge's two faces for which it is flipped
/// (radians): the flip then moves the surface by at most about `FLAT_RAD / 4` of the edge's
/// length, a few `f32` steps.
pub const FLAT_RAD: f64 = 1e-6;
/// The largest distance between the two diagonals of an NLD edge's quad, in `f32` steps of
/// its largest coordinate, for which the edge is flipped ([`flip_is_within_rounding`]): the
/// rounding moved each vertex by up to half a step per coordinate.
pub const ROUNDING_GAP_ULPS: f64 = 2.0;

/// What [`round_to_f32`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct F32Rounding {
    /// Vertices moved a few `f32` steps beyond their rounding to restore a locally Delaunay
    /// edge.
    pub nudged: usize,
    /// Edges flipped: their faces coplanar, or the flip within the rounding's distance.
    pub flipped: usize,
    /// Edges the rounding made NLD that stay NLD.
    pub nld_left: usize,
}

/// The edges that were NLD before the rounding, by their ends: left as they are.
pub(crate) type Pairs = HashSet<(u32, u32)>;

fn ends(mesh: &Mesh, e: EdgeId) -> (u32, u32) {
    let [a, b] = mesh.edge_vertices(e);
    (a.0.min(b.0), a.0.max(b.0))
}

/// Rounds every vertex position of `mesh` to `f32` precision and mends the edges the rounding
/// made NLD: a vertex moved by a few `f32` steps, or a flat edge flipped (see the
/// [module docs](self)). Edges that were NLD before are neither mended nor counted: a mesh that
/// was not Delaunay keeps what it had.
pub fn round_to_f32(mesh: &mut Mesh) -> F32Rounding {
    let was = nld_pairs(mesh);
    let vertices: Vec<VertexId> = mesh.vertices().collect();
    for &v in &vertices {
        let p = mesh.position(v).to_array().map(|c| c as f32 as f64);
        mesh.set_position(v, v3(p));
    }
    mend(mesh, &was, Grid::F32)
}

/// The edges of `mesh` that are NLD now, by their ends.
pub(crate) fn nld_pairs(mesh: &Mesh) -> Pairs {
    mesh.edges()
        .filter(|&e| edge_is_nld(mesh, e))
        .map(|e| ends(mesh, e))
        .collect()
}

/// Mends the edges that a rounding of `mesh`'s positions to other `f64`s made NLD (the way
/// back from near the origin, `mesh::near_origin`) as [`round_to_f32`] does, moving vertices
/// by `f64` steps; `was` are the edges NLD before the rounding.
pub(crate) fn mend_f64_rounding(mesh: &mut Mesh, was: &Pairs) -> F32Rounding {
    mend(mesh, was, Grid::F64)
}

/// The positions a rounding left the vertices on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Grid {
    F32,
    F64,
}

impl Grid {
    /// The next position on the grid above (`up`) or below `c`, a position on it.
    fn step(self, c: f64, up: bool) -> f64 {
        match self {
            Grid::F32 => f64::from(f32_step(c as f32, up)),
            Grid::F64 => f64_step(c, up),
        }
    }
}

/// Works through the edges a rounding to `grid` made NLD (those not in `was`), as Lawson's
/// flips do: see the [module docs](self).
fn mend(mesh: &mut Mesh, was: &Pairs, grid: Grid) -> F32Rounding {
    let tipped = |mesh: &Mesh| -> Vec<EdgeId> {
        mesh.edges()
            .filter(|&e| edge_is_nld(mesh, e) && !was.contains(&ends(mesh, e)))
            .collect()
    };
    let mut outcome = F32Rounding::default();
    // A worklist, as in Lawson's flips: a nudge leaves every edge of the moved vertex's faces
    // locally Delaunay, so only a flip can tip others, the four around its quad.
    let mut work = tipped(mesh);
    let mut queued = vec![false; mesh.edge_capacity()];
    for &e in &work {
        queued[e.index()] = true;
    }
    let budget = FLIPS_PER_EDGE * mesh.n_edges();
    while let Some(e) = work.pop() {
        queued[e.index()] = false;
        if !edge_is_nld(mesh, e) || was.contains(&ends(mesh, e)) {
            continue;
        }
        // A flat edge is flipped first: the surface stays where the rounding put it.
        if outcome.flipped < budget
            && (is_flat(mesh, e) || flip_is_within_rounding(mesh, e, grid))
            && mesh.flip(e).is_ok()
        {
            outcome.flipped += 1;
            let h = e.halfedge(0);
            for around in [h, h.twin()] {
                for side in [mesh.next(around), mesh.prev(around)] {
                    let f = side.edge();
                    if !queued[f.index()] {
                        queued[f.index()] = true;
                        work.push(f);
                    }
                }
            }
        } else if nudge_for(mesh, e, was, grid) {
            outcome.nudged += 1;
        }
    }
    outcome.nld_left = tipped(mesh).len();
    outcome
}

/// Whether the two faces of interior edge `e` are coplanar within [`FLAT_RAD`].
fn is_flat(mesh: &Mesh, e: EdgeId) -> bool {
    let h = e.halfedge(0);
    let (Some(f), Some(g)) = (mesh.face(h), mesh.face(h.twin())) else {
        return false;
    };
    let normal = |f| {
        let [a, b, c] = mesh.face_positions(f);
        crate::geom::doubled_area_vector(a, b, c).normalize_or_zero()
    };
    let (n, m) = (normal(f), normal(g));
    n != DVec3::ZERO && m != DVec3::ZERO && n.cross(m).length() <= FLAT_RAD && n.dot(m) > 0.0
}

/// Whether flipping interior edge `e` moves the surface by no more than the rounding itself
/// may have: the two diagonals of its quad pass within [`ROUNDING_GAP_ULPS`] `f32` steps of the
/// quad's largest coordinate of each other, and its faces are not folded. A curved grid of
/// cocircular quads (a UV sphere's, a cylinder's) has edges tilted by 1e-6 to 2e-6 rad after
/// the rounding, above [`FLAT_RAD`], whose flip moves the surface by less than one step.
fn flip_is_within_rounding(mesh: &Mesh, e: EdgeId, grid: Grid) -> bool {
    let [i, j] = mesh.edge_vertices(e);
    let [Some(k), Some(g)] = mesh.opposite_vertices(e) else {
        return false;
    };
    let [pi, pj, pk, pg] = [i, j, k, g].map(|v| mesh.position(v));
    let folded = crate::geom::doubled_area_vector(pi, pj, pk)
        .dot(crate::geom::doubled_area_vector(pj, pi, pg))
        <= 0.0;
    let across = (pj - pi).cross(pg - pk);
    let scale = [pi, pj, pk, pg]
        .iter()
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    let on_grid = match grid {
        Grid::F32 => f64::from(scale as f32),
        Grid::F64 => scale,
    };
    let step = grid.step(on_grid, true) - on_grid;
    let gap = (pk - pi).dot(across).abs();
    !folded && across.length() > 0.0 && gap <= ROUNDING_GAP_ULPS * step * across.length()
}

/// Whether interior edge `e` is NLD by the metrics' test.
fn edge_is_nld(mesh: &Mesh, e: EdgeId) -> bool {
    nld_sum(mesh, e).is_some()
}

/// The next `f32` above (`up`) or below `c`, for a finite `c` (`f32::next_up` needs a newer
/// Rust than the crate's 1.85).
fn f32_step(c: f32, up: bool) -> f32 {
    if c == 0.0 {
        let tiny = f32::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    let bits = c.to_bits();
    f32::from_bits(if (c > 0.0) == up { bits + 1 } else { bits - 1 })
}

/// The next `f64` above (`up`) or below `c`, for a finite `c`.
fn f64_step(c: f64, up: bool) -> f64 {
    if c == 0.0 {
        let tiny = f64::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    let bits = c.to_bits();
    f64::from_bits(if (c > 0.0) == up { bits + 1 } else { bits - 1 })
}

/// The grid positions `r` steps from `p`, a position on it (the largest coordinate offset `r`
/// steps; every offset from `-r` to `r` in the others).
fn shell(p: DVec3, r: i32, grid: Grid) -> impl Iterator<Item = DVec3> {
    let p = p.to_array();
    let steps = move |c: f64, k: i32| (0..k.unsigned_abs()).fold(c, |x, _| grid.step(x, k > 0));
    let side = -r..=r;
    side.clone()
        .flat_map(move |i| side.clone().map(move |j| (i, j)))
        .flat_map(move |(i, j)| (-r..=r).map(move |k| [i, j, k]))
        .filter(move |o| o.iter().any(|c| c.abs() == r))
        .map(move |o| v3(std::array::from_fn(|a| steps(p[a], o[a]))))
}

/// Moves one vertex of NLD edge `e` (its ends, then its apexes) to the nearest grid position
/// found, at most [`MAX_STEPS`] steps away per coordinate, where `e` and every edge of the
/// vertex's faces are locally Delaunay (but the ones in `was`) and none of its faces is
/// degenerate. Whether one was moved.
fn nudge_for(mesh: &mut Mesh, e: EdgeId, was: &Pairs, grid: Grid) -> bool {
    let [i, j] = mesh.edge_vertices(e);
    let [k, g] = mesh.opposite_vertices(e);
    let corners: Vec<VertexId> = [Some(i), Some(j), k, g].into_iter().flatten().collect();
    for r in 1..=MAX_STEPS {
        for &v in &corners {
            let home = mesh.position(v);
            for p in shell(home, r, grid) {
                mesh.set_position(v, p);
                if !edge_is_nld(mesh, e) && star_is_sound(mesh, v, was) {
                    return true;
                }
            }
            mesh.set_position(v, home);
        }
    }
    false
}

/// Whether every face at `v` is proper and every edge of those faces locally Delaunay (but
/// the ones in `was`): the edges whose opposite angles a move of `v` changes.
fn star_is_sound(mesh: &Mesh, v: VertexId, was: &Pairs) -> bool {
    mesh.vertex_faces(v).all(|f| {
        let [a, b, c] = mesh.face_positions(f);
        !mesh.is_degenerate_triangle(a, b, c)
            && mesh.face_halfedges(f).iter().all(|h| {
                let e = h.edge();
                !edge_is_nld(mesh, e) || was.contains(&ends(mesh, e))
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IndexedMesh;

    /// A flat 6 x 6 grid of unit squares, each split by a diagonal whose opposite angles sum
    /// to exactly pi (a cocircular quad); its coordinates are integers, exact in `f32`.
    fn cocircular_grid() -> Mesh {
        let grid = crate::generate::height_field(6, 6, [6.0, 6.0], 0.0, |_, _| 0.0);
        Mesh::from_indexed(&grid).expect("grid builds")
    }

    /// Turns the grid in its plane and tilts it (by `shift`), so that every coordinate of every
    /// vertex rounds differently.
    fn place(mesh: &mut Mesh, shift: usize) {
        let offset = DVec3::new(1.0 + 0.013 * shift as f64, 7.3, -2.1);
        let (s, c) = (0.3f64 + 0.01 * shift as f64).sin_cos();
        for v in mesh.vertices().collect::<Vec<_>>() {
            let q = mesh.position(v);
            let turned = DVec3::new(c * q.x - s * q.y, s * q.x + c * q.y, 0.0);
            let p = DVec3::new(turned.x, turned.y * 0.8, turned.y * 0.6) + offset;
            mesh.set_position(v, p);
        }
    }

    #[test]
    fn rounding_keeps_a_cocircular_grid_delaunay() {
        // The grid moved to positions whose f32 rounding is uneven: every diagonal is a
        // cocircular quad's, so the rounding alone turns some of them NLD.
        let mut found = false;
        for shift in 0..64 {
            let mut mesh = cocircular_grid();
            place(&mut mesh, shift);
            assert_eq!(
                mesh.edges().filter(|&e| edge_is_nld(&mesh, e)).count(),
                0,
                "the f64 grid is Delaunay"
            );
            let mut plain = mesh.clone();
            for v in plain.vertices().collect::<Vec<_>>() {
                let p = plain.position(v).to_array().map(|c| c as f32 as f64);
                plain.set_position(v, v3(p));
            }
            let broken = plain.edges().filter(|&e| edge_is_nld(&plain, e)).count();
            let out = round_to_f32(&mut mesh);
            assert_eq!(out.nld_left, 0, "shift {shift}: {out:?}");
            let after = mesh.edges().filter(|&e| edge_is_nld(&mesh, e)).count();
            assert_eq!(after, 0);
            mesh.validate().expect("valid");
            for v in mesh.vertices() {
                let p = mesh.position(v);
                assert!(p.to_array().iter().all(|&c| c == c as f32 as f64), "{p}");
            }
            if broken > 0 {
                found = true;
                assert!(
                    out.nudged + out.flipped > 0,
                    "shift {shift}: {broken} broken, none mended"
                );
            }
        }
        assert!(found, "no shift made the rounding break a diagonal");
    }

    #[test]
    fn a_step_is_the_next_f32() {
        for c in [1.0f32, -1.0, 0.3, -7.25e-3, 1e30, 0.0] {
            let (up, down) = (f32_step(c, true), f32_step(c, false));
            assert!(down < c && c < up, "{c}");
            // Nothing in between: the midpoints round to one of the ends.
            for (a, b) in [(down, c), (c, up)] {
                let mid = (f64::from(a) + f64::from(b)) / 2.0;
                assert!(mid as f32 == a || mid as f32 == b);
            }
        }
    }

    #[test]
    fn edges_nld_before_the_rounding_are_left_alone() {
        // One vertex of the grid moved off its square (an NLD edge in f64), then the grid
        // placed so that the rounding tips other edges: those are mended, the NLD one is left.
        let mut mesh = cocircular_grid();
        let v = VertexId(2 * 7 + 3);
        let p = mesh.position(v) + DVec3::new(0.25, 0.125, 0.0);
        mesh.set_position(v, p);
        place(&mut mesh, 0);
        let nld = |mesh: &Mesh| -> Vec<(u32, u32)> {
            let mut pairs: Vec<(u32, u32)> = mesh
                .edges()
                .filter(|&e| edge_is_nld(mesh, e))
                .map(|e| ends(mesh, e))
                .collect();
            pairs.sort_unstable();
            pairs
        };
        let before = nld(&mesh);
        assert!(!before.is_empty(), "the moved vertex makes an NLD edge");
        let out = round_to_f32(&mut mesh);
        assert!(out.nudged + out.flipped > 0, "{out:?}");
        assert_eq!(out.nld_left, 0, "{out:?}");
        assert_eq!(nld(&mesh), before, "the NLD edges are the ones before");
    }

    /// A UV sphere's quads are cocircular and curved: after the rounding the edges between
    /// them are tilted by 1e-6 to 2e-6 rad, beyond [`FLAT_RAD`]; they are flipped within the
    /// rounding's distance, and the surface stays within it.
    #[test]
    fn rounding_keeps_a_uv_sphere_delaunay_within_its_own_distance() {
        let sphere = crate::generate::uv_sphere(96, 48);
        let mut mesh = Mesh::from_indexed(&sphere).expect("sphere builds");
        assert_eq!(mesh.edges().filter(|&e| edge_is_nld(&mesh, e)).count(), 0);
        let out = round_to_f32(&mut mesh);
        assert_eq!(out.nld_left, 0, "{out:?}");
        assert_eq!(mesh.edges().filter(|&e| edge_is_nld(&mesh, e)).count(), 0);
        assert!(
            out.flipped > 0,
            "{out:?}: no edge needed the flip within the rounding"
        );
        mesh.validate().expect("valid");
        // Every face's corners stay on the unit sphere to f32 precision.
        for v in mesh.vertices() {
            assert!((mesh.position(v).length() - 1.0).abs() < 4.0 * f64::from(f32::EPSILON));
        }
    }

    #[test]
    fn a_mesh_already_in_single_precision_is_left_as_it_is() {
        let mut mesh = cocircular_grid();
        let before: IndexedMesh = mesh.to_indexed();
        let out = round_to_f32(&mut mesh);
        assert_eq!(out, F32Rounding::default());
        assert_eq!(mesh.to_indexed().positions, before.positions);
    }
}
