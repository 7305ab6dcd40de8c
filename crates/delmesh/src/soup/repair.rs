//! Soup repair: from a polygon soup as read from a file to a clean, consistently oriented,
//! manifold triangle mesh, or a clear error naming what is wrong.
//!
//! This is the polygon-soup layer that cleans input before the halfedge mesh is built (the
//! paper, `shared/paper.md`, assumes a manifold triangle mesh as its input). The steps, in
//! order, each switched by a field of [`RepairOptions`] and counted in [`RepairReport`]:
//!
//! 1. **weld** vertices with bitwise-equal positions (after turning `-0.0` into `0.0`), by a
//!    hash map: O(#V);
//! 2. **drop degenerate** polygons: consecutive repeated corners are merged first
//!    (`a b b c` -> `a b c`), then a polygon left with fewer than three corners or with a
//!    repeated vertex is dropped. Zero-area triangles with three distinct vertices are *kept*:
//!    the Delaunay construction collapses them later;
//! 3. **drop duplicate** faces: the same vertex set in any order or orientation, keeping the
//!    first; polygons are compared before triangulation, triangles after it (sorting, O(n log n));
//! 4. **triangulate** polygons of more than three corners by ear clipping in the plane of their
//!    Newell normal (see `triangulate`), falling back to a fan, reported, only when clipping
//!    gets stuck;
//! 5. **non-manifold edges** (an undirected edge used by more than two faces) are an error, or
//!    with `make_manifold` every such edge keeps two faces -- its first face and the first later
//!    face that uses the edge in the opposite direction (else the second face) -- and the other
//!    faces are dropped;
//! 6. **orient** every edge-connected component by a breadth-first search over its edges so
//!    that each interior edge is used once in each direction; each component keeps the
//!    orientation of the majority of its faces (ties: its first face), so the fewest faces are
//!    flipped. A component that cannot be oriented (a Moebius strip) is an error;
//! 7. **non-manifold vertices** (a vertex whose faces form more than one fan, as in a bowtie)
//!    are an error, or with `make_manifold` such a vertex is split into one vertex per fan
//!    (union-find over face corners);
//! 8. every **closed** component whose signed volume is negative is reversed, so that normals
//!    point outward (part of `orient`);
//! 9. **drop unreferenced** vertices, keeping the order of the others.
//!
//! # Guarantee
//! With every step on (`weld` aside, which only decides which positions count as one vertex),
//! a successful [`repair`] returns a triangle mesh in which every undirected edge has one or two
//! faces, every directed edge is used at most once (so faces agree in orientation), the faces
//! around every vertex form a single fan, every closed component has positive signed volume,
//! and every vertex is used by a face. The `tests/soup_repair.rs` suite checks this.
//!
//! # Performance
//! O(n) apart from the polygons' own triangulation, no per-face allocation except for polygons
//! of more than three corners. Measured in release on a busy 2-core machine: a 1M-triangle
//! indexed soup in 0.15-0.18 s; the same as an STL-style soup (3M corners, welded, half the
//! faces flipped) in 0.3-0.4 s.
//!
//! Edges and triangles are grouped by a bucket sort on their smallest vertex (O(n), no
//! comparison sort of millions of items); welding uses a compact open-addressing table; the
//! duplicate-polygon check uses `rustc-hash` (rustc's small, well-kept Fx hasher: the keys are
//! our own, so no denial-of-service-resistant hash is needed).

use rustc_hash::FxHashMap;

use super::{IndexedMesh, Soup};
use crate::geom::{signed_volume, v3};

mod triangulate;

const NONE: u32 = u32::MAX;
/// How many offending elements an error names.
const SHOWN: usize = 5;

/// Which repair steps [`repair`] runs.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct RepairOptions {
    /// Merge vertices with bitwise-equal positions (off by default; the STL reader forces it,
    /// since STL stores every triangle's corners separately).
    pub weld: bool,
    /// Drop polygons with a repeated vertex or fewer than three corners; off: such a polygon is
    /// an error.
    pub drop_degenerate: bool,
    /// Drop faces that repeat an earlier face's vertex set, in any order.
    pub drop_duplicates: bool,
    /// Drop vertices no face uses.
    pub drop_unreferenced: bool,
    /// Orient faces consistently per component and closed components outward; off: an edge
    /// used twice in the same direction is an error.
    pub orient: bool,
    /// Drop faces at non-manifold edges and split non-manifold vertices instead of failing.
    pub make_manifold: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        Self {
            weld: false,
            drop_degenerate: true,
            drop_duplicates: true,
            drop_unreferenced: true,
            orient: true,
            make_manifold: false,
        }
    }
}

impl RepairOptions {
    /// Every step on, including `weld` and `make_manifold`: what `--repair` asks for.
    pub fn all() -> Self {
        Self {
            weld: true,
            make_manifold: true,
            ..Self::default()
        }
    }
}

/// What [`repair`] did. Counts of faces refer to polygons before triangulation except where
/// said otherwise.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RepairReport {
    /// Vertices in the soup.
    pub input_vertices: usize,
    /// Polygons in the soup.
    pub input_faces: usize,
    /// Vertices in the output mesh.
    pub output_vertices: usize,
    /// Triangles in the output mesh.
    pub output_faces: usize,
    /// Vertices merged into an earlier vertex with the same position.
    pub welded_vertices: usize,
    /// Polygons that lost consecutive repeated corners but were kept (`a b b c` -> `a b c`).
    pub shortened_polygons: usize,
    /// Polygons dropped for a repeated vertex or fewer than three corners.
    pub dropped_degenerate_faces: usize,
    /// Faces dropped as repeats of an earlier face (polygons, plus triangles of triangulated
    /// polygons that repeat an earlier triangle).
    pub dropped_duplicate_faces: usize,
    /// Vertices dropped because no face used them.
    pub dropped_unreferenced_vertices: usize,
    /// Triangles flipped to agree with their component's majority orientation.
    pub flipped_faces: usize,
    /// Polygons of more than three corners that were triangulated.
    pub triangulated_polygons: usize,
    /// Of those, polygons on which ear clipping got stuck and a fan was used for the rest.
    pub fan_fallback_polygons: usize,
    /// Non-manifold vertices that were split.
    pub nonmanifold_vertices: usize,
    /// New vertices created by the splits (a vertex with k fans adds k - 1).
    pub split_vertices: usize,
    /// Non-manifold edges found (and made manifold).
    pub nonmanifold_edges: usize,
    /// Triangles dropped to make those edges manifold.
    pub dropped_nonmanifold_faces: usize,
    /// Edge-connected components of the output.
    pub components: usize,
    /// Of those, components without boundary.
    pub closed_components: usize,
    /// Closed components reversed because their signed volume was negative.
    pub outward_flipped_components: usize,
    /// For each soup vertex (the file's numbering), its index in the output mesh, or
    /// `u32::MAX` when it was dropped (used by no face). Welded vertices map to the one they
    /// were merged into, a split non-manifold vertex to the fan that kept its index. Front ends
    /// that take vertex indices (heat sources) translate them with it. Not in the JSON.
    #[serde(skip)]
    pub vertex_map: Vec<u32>,
    /// For each output vertex, the soup vertex it comes from (the inverse of `vertex_map`; the
    /// copies that split a non-manifold vertex name that vertex too). Not in the JSON.
    #[serde(skip)]
    pub vertex_origin: Vec<u32>,
}

impl RepairReport {
    /// Whether the soup needed no change at all (triangulating polygons counts as a change).
    pub fn is_clean(&self) -> bool {
        self.lines().is_empty()
    }

    /// One human-readable line per repair that was done; empty when nothing was.
    pub fn lines(&self) -> Vec<String> {
        let items: [(usize, &str); 13] = [
            (
                self.welded_vertices,
                "vertices welded (identical positions)",
            ),
            (
                self.shortened_polygons,
                "polygons shortened (consecutive repeated corners merged)",
            ),
            (
                self.dropped_degenerate_faces,
                "degenerate faces dropped (repeated vertex or < 3 corners)",
            ),
            (self.dropped_duplicate_faces, "duplicate faces dropped"),
            (self.triangulated_polygons, "polygons triangulated"),
            (
                self.fan_fallback_polygons,
                "polygons triangulated as a fan (ear clipping got stuck)",
            ),
            (
                self.dropped_nonmanifold_faces,
                "faces dropped at non-manifold edges",
            ),
            (
                self.flipped_faces,
                "faces flipped to agree with their neighbours",
            ),
            (
                self.outward_flipped_components,
                "closed components turned outward (negative volume)",
            ),
            (
                self.nonmanifold_vertices,
                "non-manifold vertices split into one vertex per fan",
            ),
            (self.split_vertices, "vertices added by those splits"),
            (
                self.dropped_unreferenced_vertices,
                "unreferenced vertices dropped",
            ),
            (self.nonmanifold_edges, "non-manifold edges made manifold"),
        ];
        items
            .iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, what)| format!("{n} {what}"))
            .collect()
    }
}

/// A soup could not be made into a manifold, consistently oriented triangle mesh. Vertex and
/// face ids are those of the input soup (for welded vertices, the first of the merged ones).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SoupError {
    /// Nothing is left to build a mesh from.
    #[error(
        "no faces left: the soup has {faces} faces, {degenerate} of them degenerate (repeated vertex or fewer than 3 corners)"
    )]
    NoFaces {
        /// Faces in the soup.
        faces: usize,
        /// Of those, degenerate ones.
        degenerate: usize,
    },
    /// A polygon refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the soup has {vertices} vertices")]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// The bad index.
        index: u32,
        /// How many vertices there are.
        vertices: usize,
    },
    /// Degenerate polygons while `drop_degenerate` is off.
    #[error("{count} degenerate faces (repeated vertex or fewer than 3 corners), first: {}; use --repair to drop them", show(.first))]
    DegenerateFaces {
        /// How many.
        count: usize,
        /// The first few faces.
        first: Vec<usize>,
    },
    /// Undirected edges used by more than two faces.
    #[error("{count} non-manifold edges (used by more than two faces), first: {}; use --repair to drop the extra faces", show(.first))]
    NonManifoldEdges {
        /// How many.
        count: usize,
        /// The first few edges, as vertex pairs.
        first: Vec<[u32; 2]>,
    },
    /// Vertices whose faces form more than one fan.
    #[error("{count} non-manifold vertices (faces forming more than one fan, e.g. a bowtie), first: {}; use --repair to split them", show(.first))]
    NonManifoldVertices {
        /// How many.
        count: usize,
        /// The first few vertices.
        first: Vec<u32>,
    },
    /// A component that no choice of face orientations makes consistent (a Moebius strip).
    #[error("the component of face {face} is not orientable (e.g. a Moebius strip); it cannot be repaired")]
    NonOrientable {
        /// A face on the conflicting cycle.
        face: usize,
    },
    /// Edges used twice in the same direction while `orient` is off.
    #[error("{count} edges used twice in the same direction (inconsistent orientation), first: {}; use --repair to orient the faces", show(.first))]
    InconsistentOrientation {
        /// How many.
        count: usize,
        /// The first few edges, as vertex pairs in their shared direction.
        first: Vec<[u32; 2]>,
    },
    /// More elements than the 32-bit ids can address.
    #[error("the soup is too large: {count} {what} (at most {max})")]
    TooLarge {
        /// What overflowed.
        what: &'static str,
        /// How many there are.
        count: usize,
        /// The limit.
        max: usize,
    },
}

fn show<T: std::fmt::Debug>(items: &[T]) -> String {
    let parts: Vec<String> = items.iter().map(|x| format!("{x:?}")).collect();
    parts.join(", ")
}

/// Repairs a soup into a manifold, consistently oriented triangle mesh; see the module doc for
/// the steps and the guarantee.
///
/// # Errors
/// [`SoupError::NoFaces`] when no face survives; [`SoupError::DegenerateFaces`],
/// [`SoupError::NonManifoldEdges`], [`SoupError::NonManifoldVertices`] and
/// [`SoupError::InconsistentOrientation`] when the step that would fix them is off;
/// [`SoupError::NonOrientable`] for a non-orientable component; [`SoupError::IndexOutOfRange`]
/// and [`SoupError::TooLarge`] for a malformed soup.
///
/// # Performance
/// O(n) time and memory (see the module doc for measurements).
///
/// # Example
/// ```
/// use delmesh::soup::{repair, RepairOptions};
/// use delmesh::Soup;
/// // A quad given as one polygon, plus an unused vertex.
/// let mut soup = Soup::new();
/// soup.positions = vec![[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.], [9., 9., 9.]];
/// soup.push_face(&[0, 1, 2, 3]);
/// let (mesh, report) = repair(&soup, &RepairOptions::default()).unwrap();
/// assert_eq!(mesh.triangles.len(), 2);
/// assert_eq!(report.triangulated_polygons, 1);
/// assert_eq!(report.dropped_unreferenced_vertices, 1);
/// ```
pub fn repair(soup: &Soup, opts: &RepairOptions) -> Result<(IndexedMesh, RepairReport), SoupError> {
    let mut report = RepairReport {
        input_vertices: soup.positions.len(),
        input_faces: soup.n_faces(),
        ..RepairReport::default()
    };
    if soup.positions.len() >= NONE as usize {
        return Err(SoupError::TooLarge {
            what: "vertices",
            count: soup.positions.len(),
            max: NONE as usize - 1,
        });
    }

    // 1. Weld. `remap`: soup vertex -> working vertex; `orig`: working vertex -> soup vertex.
    let (mut positions, remap, mut orig) = if opts.weld {
        weld(&soup.positions)
    } else {
        let n = soup.positions.len() as u32;
        (soup.positions.clone(), (0..n).collect(), (0..n).collect())
    };
    report.welded_vertices = soup.positions.len() - positions.len();

    // 2.-4. Faces: degenerate, duplicate polygons, triangulation.
    let (mut tris, mut origin) = collect_triangles(soup, &remap, &positions, opts, &mut report)?;

    // 3. Duplicate triangles.
    if opts.drop_duplicates {
        let dropped = drop_duplicate_triangles(&mut tris, &mut origin, positions.len());
        report.dropped_duplicate_faces += dropped;
    }
    if tris.is_empty() {
        return Err(SoupError::NoFaces {
            faces: soup.n_faces(),
            degenerate: report.dropped_degenerate_faces,
        });
    }
    if tris.len() >= 1 << 30 {
        return Err(SoupError::TooLarge {
            what: "triangles",
            count: tris.len(),
            max: (1 << 30) - 1,
        });
    }

    // 5. Non-manifold edges.
    let mut edges = edge_entries(&tris, positions.len());
    let drop = nonmanifold_edges(&tris, &edges, &orig, opts.make_manifold, &mut report)?;
    if let Some(drop) = drop {
        let mut k = 0;
        tris.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        let mut k = 0;
        origin.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        edges = edge_entries(&tris, positions.len());
    }

    // 6. Orientation, components and closedness.
    let comps = if opts.orient {
        Some(orient(&mut tris, &edges, &origin, &mut report)?)
    } else {
        check_orientation(&tris, &edges, &orig)?;
        None
    };

    // 7. Non-manifold vertices.
    split_fans(
        &mut tris,
        &edges,
        &mut positions,
        &mut orig,
        opts.make_manifold,
        &mut report,
    )?;

    // 8. Outward.
    if let Some(comps) = comps {
        outward(&mut tris, &positions, &comps, &mut report);
    }

    // 9. Unreferenced vertices. `kept_as[w]`: working vertex -> output vertex.
    let mut kept_as: Option<Vec<u32>> = None;
    if opts.drop_unreferenced {
        let mut used = vec![NONE; positions.len()];
        for t in &tris {
            for &v in t {
                used[v as usize] = 0;
            }
        }
        let mut kept = 0u32;
        let mut new_positions = Vec::with_capacity(positions.len());
        for (v, u) in used.iter_mut().enumerate() {
            if *u == 0 {
                *u = kept;
                kept += 1;
                new_positions.push(positions[v]);
            }
        }
        report.dropped_unreferenced_vertices = positions.len() - new_positions.len();
        for t in &mut tris {
            for v in t.iter_mut() {
                *v = used[*v as usize];
            }
        }
        positions = new_positions;
        kept_as = Some(used);
    }
    report.vertex_map = remap
        .iter()
        .map(|&w| match &kept_as {
            Some(used) => used[w as usize],
            None => w,
        })
        .collect();
    report.vertex_origin = match &kept_as {
        Some(used) => {
            let mut origin = vec![NONE; positions.len()];
            for (w, &k) in used.iter().enumerate() {
                if k != NONE {
                    origin[k as usize] = orig[w];
                }
            }
            origin
        }
        None => orig,
    };

    report.output_vertices = positions.len();
    report.output_faces = tris.len();
    Ok((
        IndexedMesh {
            positions,
            triangles: tris,
        },
        report,
    ))
}

/// Merges bitwise-equal positions, keeping the first occurrence's order.
///
/// An open-addressing table of `u32` ids (load <= 1/2) rather than a general hash map: 4 bytes
/// a slot keep the table in cache far better, which matters for the 3 corners per triangle of
/// an STL file.
fn weld(positions: &[[f64; 3]]) -> (Vec<[f64; 3]>, Vec<u32>, Vec<u32>) {
    let n = positions.len();
    let bits = (2 * n).next_power_of_two().max(16).trailing_zeros();
    let mut table = vec![NONE; 1 << bits];
    let mask = (1usize << bits) - 1;
    let mut keys: Vec<[u64; 3]> = Vec::with_capacity(n);
    let mut unique = Vec::with_capacity(n);
    let mut orig = Vec::with_capacity(n);
    let mut remap = Vec::with_capacity(n);
    for (i, p) in positions.iter().enumerate() {
        // `-0.0 == 0.0`, so this turns -0.0 into +0.0 and leaves everything else alone.
        let key = p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
        let mut h = key[0].wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h = (h ^ key[1]).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h = (h ^ key[2]).wrapping_mul(0x94D0_49BB_1331_11EB);
        let mut slot = (h >> (64 - bits)) as usize;
        let id = loop {
            let s = table[slot];
            if s == NONE {
                let id = unique.len() as u32;
                table[slot] = id;
                keys.push(key);
                unique.push(*p);
                orig.push(i as u32);
                break id;
            }
            if keys[s as usize] == key {
                break s;
            }
            slot = (slot + 1) & mask;
        };
        remap.push(id);
    }
    (unique, remap, orig)
}

/// Remaps, cleans and triangulates the soup's polygons; returns the triangles and, per
/// triangle, the soup face it came from.
fn collect_triangles(
    soup: &Soup,
    remap: &[u32],
    positions: &[[f64; 3]],
    opts: &RepairOptions,
    report: &mut RepairReport,
) -> Result<(Vec<[u32; 3]>, Vec<u32>), SoupError> {
    let n_faces = soup.n_faces();
    if n_faces >= NONE as usize {
        return Err(SoupError::TooLarge {
            what: "faces",
            count: n_faces,
            max: NONE as usize - 1,
        });
    }
    let capacity = soup.indices.len().saturating_sub(2 * n_faces);
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(capacity);
    let mut origin: Vec<u32> = Vec::with_capacity(capacity);
    let mut seen_polygons: FxHashMap<Vec<u32>, ()> = FxHashMap::default();
    let mut buf: Vec<u32> = Vec::new();
    let mut sorted: Vec<u32> = Vec::new();
    let mut scratch = triangulate::Scratch::default();
    let (mut degenerate, mut first_degenerate) = (0usize, Vec::new());
    let nv = remap.len();

    for f in 0..n_faces {
        let (lo, hi) = (soup.offsets[f] as usize, soup.offsets[f + 1] as usize);
        let face = soup.indices.get(lo..hi).unwrap_or(&[]);
        buf.clear();
        for &i in face {
            let Some(&w) = remap.get(i as usize) else {
                return Err(SoupError::IndexOutOfRange {
                    face: f,
                    index: i,
                    vertices: nv,
                });
            };
            buf.push(w);
        }
        // Merge consecutive repeats, cyclically.
        let before = buf.len();
        buf.dedup();
        while buf.len() > 1 && buf.first() == buf.last() {
            buf.pop();
        }
        let shortened = buf.len() != before;
        sorted.clear();
        sorted.extend_from_slice(&buf);
        sorted.sort_unstable();
        let repeated = sorted.windows(2).any(|w| w[0] == w[1]);
        if buf.len() < 3 || repeated || (shortened && !opts.drop_degenerate) {
            if opts.drop_degenerate {
                report.dropped_degenerate_faces += 1;
            } else {
                degenerate += 1;
                if first_degenerate.len() < SHOWN {
                    first_degenerate.push(f);
                }
            }
            continue;
        }
        if shortened {
            report.shortened_polygons += 1;
        }
        if buf.len() == 3 {
            tris.push([buf[0], buf[1], buf[2]]);
            origin.push(f as u32);
            continue;
        }
        if opts.drop_duplicates && seen_polygons.insert(sorted.clone(), ()).is_some() {
            report.dropped_duplicate_faces += 1;
            continue;
        }
        if !triangulate::triangulate_polygon(positions, &buf, &mut tris, &mut scratch) {
            report.fan_fallback_polygons += 1;
        }
        report.triangulated_polygons += 1;
        origin.resize(tris.len(), f as u32);
    }
    if degenerate > 0 {
        return Err(SoupError::DegenerateFaces {
            count: degenerate,
            first: first_degenerate,
        });
    }
    Ok((tris, origin))
}

/// Sorts `items` that all come with a bucket in `0..n_buckets`, bucket by bucket: a counting
/// sort on the bucket, then a small sort inside each bucket. Buckets are vertices here, so they
/// hold a handful of items and the whole sort is O(n) -- several times faster than a
/// comparison sort of millions of items.
fn bucket_sort<T: Ord + Copy + Default>(
    n_buckets: usize,
    len: usize,
    items: impl Fn(&mut dyn FnMut(usize, T)),
) -> Vec<T> {
    let mut start = vec![0usize; n_buckets + 1];
    items(&mut |b, _| start[b + 1] += 1);
    for b in 0..n_buckets {
        start[b + 1] += start[b];
    }
    let mut out = vec![T::default(); len];
    let mut fill = start.clone();
    items(&mut |b, x| {
        out[fill[b]] = x;
        fill[b] += 1;
    });
    for w in start.windows(2) {
        if w[1] - w[0] > 1 {
            out[w[0]..w[1]].sort_unstable();
        }
    }
    out
}

/// Drops triangles whose vertex set repeats an earlier triangle's; returns how many.
fn drop_duplicate_triangles(
    tris: &mut Vec<[u32; 3]>,
    origin: &mut Vec<u32>,
    n_vertices: usize,
) -> usize {
    let keys: Vec<([u32; 3], u32)> = bucket_sort(n_vertices, tris.len(), |emit| {
        for (i, t) in tris.iter().enumerate() {
            let mut k = *t;
            k.sort_unstable();
            emit(k[0] as usize, (k, i as u32));
        }
    });
    let mut drop = vec![false; tris.len()];
    let mut n = 0;
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            drop[w[1].1 as usize] = true;
            n += 1;
        }
    }
    if n > 0 {
        let mut k = 0;
        tris.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        let mut k = 0;
        origin.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
    }
    n
}

/// One entry per triangle side: `(min << 32 | max, t << 2 | k)` for side `k` (from corner `k`
/// to corner `k + 1`) of triangle `t`, sorted, so that the faces of an edge are adjacent and in
/// face order.
fn edge_entries(tris: &[[u32; 3]], n_vertices: usize) -> Vec<(u64, u32)> {
    bucket_sort(n_vertices, 3 * tris.len(), |emit| {
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                emit(a.min(b) as usize, (key, ((t as u32) << 2) | k as u32));
            }
        }
    })
}

/// Iterates over the groups of equal keys in sorted edge entries.
fn groups(edges: &[(u64, u32)]) -> impl Iterator<Item = &[(u64, u32)]> {
    edges.chunk_by(|x, y| x.0 == y.0)
}

fn key_pair(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

/// Whether side `k` of triangle `t` runs from the smaller vertex to the larger.
fn is_forward(tris: &[[u32; 3]], entry: u32) -> bool {
    let (t, k) = ((entry >> 2) as usize, (entry & 3) as usize);
    tris[t][k] < tris[t][(k + 1) % 3]
}

/// Finds edges with more than two faces; with `fix`, returns which faces to drop.
fn nonmanifold_edges(
    tris: &[[u32; 3]],
    edges: &[(u64, u32)],
    orig: &[u32],
    fix: bool,
    report: &mut RepairReport,
) -> Result<Option<Vec<bool>>, SoupError> {
    let (mut count, mut first) = (0usize, Vec::new());
    let mut drop: Vec<bool> = Vec::new();
    let mut alive: Vec<u32> = Vec::new();
    for g in groups(edges).filter(|g| g.len() > 2) {
        count += 1;
        if first.len() < SHOWN {
            let [a, b] = key_pair(g[0].0);
            first.push([orig[a as usize], orig[b as usize]]);
        }
        if !fix {
            continue;
        }
        if drop.is_empty() {
            drop = vec![false; tris.len()];
        }
        alive.clear();
        alive.extend(g.iter().map(|e| e.1).filter(|&e| !drop[(e >> 2) as usize]));
        if alive.len() <= 2 {
            continue;
        }
        let dir0 = is_forward(tris, alive[0]);
        let partner = alive[1..]
            .iter()
            .position(|&e| is_forward(tris, e) != dir0)
            .map_or(1, |p| p + 1);
        for (i, &e) in alive.iter().enumerate() {
            if i != 0 && i != partner {
                drop[(e >> 2) as usize] = true;
                report.dropped_nonmanifold_faces += 1;
            }
        }
    }
    if count == 0 {
        return Ok(None);
    }
    if !fix {
        return Err(SoupError::NonManifoldEdges { count, first });
    }
    report.nonmanifold_edges = count;
    Ok(if report.dropped_nonmanifold_faces > 0 {
        Some(drop)
    } else {
        None
    })
}

/// Components of the faces: `comp[t]`, and per component whether it is closed.
struct Components {
    comp: Vec<u32>,
    closed: Vec<bool>,
}

/// The face across each side: `nbr[3t + k] = (s << 1) | same`, where `same` says the two faces
/// run through the edge in the same direction; `NONE` on the boundary.
fn neighbours(tris: &[[u32; 3]], edges: &[(u64, u32)]) -> Vec<u32> {
    let mut nbr = vec![NONE; 3 * tris.len()];
    for g in groups(edges) {
        if let [(_, e1), (_, e2)] = *g {
            let same = (is_forward(tris, e1) == is_forward(tris, e2)) as u32;
            let (t1, k1, t2, k2) = (e1 >> 2, e1 & 3, e2 >> 2, e2 & 3);
            nbr[(3 * t1 + k1) as usize] = (t2 << 1) | same;
            nbr[(3 * t2 + k2) as usize] = (t1 << 1) | same;
        }
    }
    nbr
}

/// Orients each component consistently by breadth-first search, with the majority of its faces.
fn orient(
    tris: &mut [[u32; 3]],
    edges: &[(u64, u32)],
    origin: &[u32],
    report: &mut RepairReport,
) -> Result<Components, SoupError> {
    let nbr = neighbours(tris, edges);
    let n = tris.len();
    let mut comp = vec![NONE; n];
    let mut flip = vec![false; n];
    let mut flipped_per_comp: Vec<usize> = Vec::new();
    let mut size_per_comp: Vec<usize> = Vec::new();
    let mut queue: Vec<u32> = Vec::new();
    for seed in 0..n {
        if comp[seed] != NONE {
            continue;
        }
        let c = size_per_comp.len() as u32;
        comp[seed] = c;
        queue.clear();
        queue.push(seed as u32);
        let (mut size, mut flipped) = (0usize, 0usize);
        let mut head = 0;
        while head < queue.len() {
            let t = queue[head] as usize;
            head += 1;
            size += 1;
            flipped += flip[t] as usize;
            for k in 0..3 {
                let x = nbr[3 * t + k];
                if x == NONE {
                    continue;
                }
                let (s, same) = ((x >> 1) as usize, x & 1 == 1);
                let want = flip[t] ^ same;
                if comp[s] == NONE {
                    comp[s] = c;
                    flip[s] = want;
                    queue.push(s as u32);
                } else if flip[s] != want {
                    return Err(SoupError::NonOrientable {
                        face: origin[s] as usize,
                    });
                }
            }
        }
        size_per_comp.push(size);
        flipped_per_comp.push(flipped);
    }
    // Keep the majority's orientation.
    let invert: Vec<bool> = size_per_comp
        .iter()
        .zip(&flipped_per_comp)
        .map(|(&size, &flipped)| 2 * flipped > size)
        .collect();
    for (t, tri) in tris.iter_mut().enumerate() {
        if flip[t] ^ invert[comp[t] as usize] {
            tri.swap(1, 2);
            report.flipped_faces += 1;
        }
    }
    let mut closed = vec![true; size_per_comp.len()];
    for g in groups(edges).filter(|g| g.len() == 1) {
        closed[comp[(g[0].1 >> 2) as usize] as usize] = false;
    }
    report.components = closed.len();
    report.closed_components = closed.iter().filter(|&&c| c).count();
    Ok(Components { comp, closed })
}

/// With `orient` off: fails if two faces run through an edge in the same direction.
fn check_orientation(
    tris: &[[u32; 3]],
    edges: &[(u64, u32)],
    orig: &[u32],
) -> Result<(), SoupError> {
    let (mut count, mut first) = (0usize, Vec::new());
    for g in groups(edges) {
        if let [(key, e1), (_, e2)] = *g {
            let f = is_forward(tris, e1);
            if f == is_forward(tris, e2) {
                count += 1;
                if first.len() < SHOWN {
                    let [a, b] = key_pair(key);
                    let (a, b) = (orig[a as usize], orig[b as usize]);
                    first.push(if f { [a, b] } else { [b, a] });
                }
            }
        }
    }
    if count > 0 {
        return Err(SoupError::InconsistentOrientation { count, first });
    }
    Ok(())
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = parent[x as usize];
    }
    x
}

/// Finds vertices whose faces form several fans; with `fix`, gives each extra fan a copy of the
/// vertex.
fn split_fans(
    tris: &mut [[u32; 3]],
    edges: &[(u64, u32)],
    positions: &mut Vec<[f64; 3]>,
    orig: &mut Vec<u32>,
    fix: bool,
    report: &mut RepairReport,
) -> Result<(), SoupError> {
    // Union-find over corners 3t + c: two corners at the same vertex are in one fan when their
    // faces share an edge through that vertex.
    let mut parent: Vec<u32> = (0..3 * tris.len() as u32).collect();
    let corner = |t: u32, v: u32, tris: &[[u32; 3]]| -> u32 {
        let c = tris[t as usize].iter().position(|&x| x == v).unwrap_or(0);
        3 * t + c as u32
    };
    for g in groups(edges) {
        if let [(key, e1), (_, e2)] = *g {
            let (t1, t2) = (e1 >> 2, e2 >> 2);
            for v in key_pair(key) {
                let (a, b) = (corner(t1, v, tris), corner(t2, v, tris));
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                if ra != rb {
                    parent[ra.max(rb) as usize] = ra.min(rb);
                }
            }
        }
    }
    let nv = positions.len();
    let mut first_root = vec![NONE; nv];
    let mut vertex_of_root = vec![NONE; parent.len()];
    let mut is_bad = vec![false; nv];
    let (mut count, mut first) = (0usize, Vec::new());
    for c in 0..parent.len() as u32 {
        let (t, k) = ((c / 3) as usize, (c % 3) as usize);
        let v = tris[t][k];
        let r = find(&mut parent, c);
        if first_root[v as usize] == NONE {
            first_root[v as usize] = r;
            vertex_of_root[r as usize] = v;
        } else if vertex_of_root[r as usize] == NONE {
            if !is_bad[v as usize] {
                is_bad[v as usize] = true;
                count += 1;
                if first.len() < SHOWN {
                    first.push(orig[v as usize]);
                }
            }
            if fix {
                vertex_of_root[r as usize] = positions.len() as u32;
                positions.push(positions[v as usize]);
                orig.push(orig[v as usize]);
                report.split_vertices += 1;
            } else {
                // Mark the fan as seen so that it is counted once.
                vertex_of_root[r as usize] = v;
            }
        }
        if fix {
            tris[t][k] = vertex_of_root[r as usize];
        }
    }
    if count > 0 && !fix {
        return Err(SoupError::NonManifoldVertices { count, first });
    }
    report.nonmanifold_vertices = count;
    Ok(())
}

/// Reverses every closed component with negative signed volume.
fn outward(
    tris: &mut [[u32; 3]],
    positions: &[[f64; 3]],
    comps: &Components,
    report: &mut RepairReport,
) {
    let nc = comps.closed.len();
    // The volume relative to a point of the component keeps the sum well conditioned far from
    // the origin.
    let mut reference = vec![None; nc];
    let mut volume = vec![0.0f64; nc];
    for (t, tri) in tris.iter().enumerate() {
        let c = comps.comp[t] as usize;
        if !comps.closed[c] {
            continue;
        }
        let o = *reference[c].get_or_insert(v3(positions[tri[0] as usize]));
        let [a, b, d] = tri.map(|v| v3(positions[v as usize]) - o);
        volume[c] += signed_volume(a, b, d);
    }
    let reverse: Vec<bool> = volume.iter().map(|&v| v < 0.0).collect();
    report.outward_flipped_components = reverse.iter().filter(|&&r| r).count();
    if report.outward_flipped_components == 0 {
        return;
    }
    for (t, tri) in tris.iter_mut().enumerate() {
        if reverse[comps.comp[t] as usize] {
            tri.swap(1, 2);
        }
    }
}
