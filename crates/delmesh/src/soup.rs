//! Polygon soups and the clean triangle arrays built from them.

mod repair;

pub use repair::*;

use crate::error::IndexError;

/// A polygon soup as read from a file: positions and polygons of any size, with every index
/// already checked to be in range by the reader, and every coordinate finite.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Soup {
    /// Vertex positions, `#V x 3`.
    pub positions: Vec<[f64; 3]>,
    /// The polygons' vertex indices, one polygon after another.
    pub indices: Vec<u32>,
    /// `offsets[f]..offsets[f + 1]` is polygon `f` in `indices`; `offsets[0] == 0`.
    pub offsets: Vec<u32>,
}

impl Soup {
    /// An empty soup.
    pub fn new() -> Self {
        Self {
            positions: Vec::new(),
            indices: Vec::new(),
            offsets: vec![0],
        }
    }

    /// The number of polygons.
    pub fn n_faces(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The vertex indices of polygon `f`.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.indices[self.offsets[f] as usize..self.offsets[f + 1] as usize]
    }

    /// Iterates over the polygons.
    pub fn faces(&self) -> impl Iterator<Item = &[u32]> + '_ {
        self.offsets
            .windows(2)
            .map(move |w| &self.indices[w[0] as usize..w[1] as usize])
    }

    /// Appends a polygon. The caller guarantees its indices are in range.
    pub fn push_face(&mut self, face: &[u32]) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.indices.extend_from_slice(face);
        self.offsets.push(self.indices.len() as u32);
    }

    /// A soup of triangles.
    pub fn from_triangles(positions: Vec<[f64; 3]>, triangles: &[[u32; 3]]) -> Self {
        let mut soup = Self {
            positions,
            ..Self::new()
        };
        for t in triangles {
            soup.push_face(t);
        }
        soup
    }
}

/// The largest coordinate magnitude delmesh computes with. Volumes are cubes of coordinates
/// and the simplifier's keys sixth powers of lengths: a sphere scaled by 1e100 came out of
/// `simplify` with a 90-degree smallest angle and no `delta_r`, and at 1e200 the distance
/// measure's boxes overflowed and it took minutes; 1e-40 to 1e40 gave the unscaled output's
/// figures (docs/metrics.md, "Scale").
pub const MAX_COORDINATE: f64 = 1e30;
/// The smallest bounding-box diagonal delmesh computes with (squared areas and the keys
/// underflow below: a sphere scaled by 1e-100 had no removal at all).
pub const MIN_DIAGONAL: f64 = 1e-30;

/// A triangle mesh as flat arrays (libigl's `(V, F)`): what readers produce after repair, what
/// writers consume, and what metrics measure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IndexedMesh {
    /// Vertex positions, `#V x 3`.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as vertex indices, `#F x 3`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl IndexedMesh {
    /// Builds from arrays, checking that every index is in range.
    ///
    /// # Errors
    /// [`IndexError`] naming the first bad row.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, IndexError> {
        let mesh = Self {
            positions,
            triangles,
        };
        mesh.check_arrays()?;
        Ok(mesh)
    }

    /// Checks that the coordinates are within [`MAX_COORDINATE`] and the bounding-box diagonal
    /// at least [`MIN_DIAGONAL`] (what the algorithms can compute with; the arrays themselves
    /// are [`Self::check_arrays`]'s). Non-finite coordinates count as out of range. A mesh
    /// without vertices passes.
    ///
    /// # Errors
    /// [`IndexError::OutOfScale`].
    pub fn check_scale(&self) -> Result<(), IndexError> {
        if self.positions.is_empty() {
            return Ok(());
        }
        let finite = self.positions.iter().flatten().all(|c| c.is_finite());
        let largest = if finite {
            self.positions
                .iter()
                .flatten()
                .fold(0.0f64, |m, c| m.max(c.abs()))
        } else {
            f64::NAN
        };
        let diagonal =
            crate::mesh::bbox_diagonal(self.positions.iter().map(|p| crate::geom::v3(*p)));
        if largest <= MAX_COORDINATE && diagonal >= MIN_DIAGONAL {
            Ok(())
        } else {
            Err(IndexError::OutOfScale { largest, diagonal })
        }
    }

    /// Checks the arrays themselves: every coordinate finite (checked first), every index in
    /// `0..#V`. Every front end (construction of an `IndexedMesh`, writers, heat, render)
    /// reports the same error for the same defect.
    ///
    /// # Errors
    /// [`IndexError`] naming the first bad row.
    ///
    /// # Performance
    /// `O(#V + #F)`, in parallel; the *first* bad row is found whatever the thread count.
    pub fn check_arrays(&self) -> Result<(), IndexError> {
        use rayon::prelude::*;
        let n = self.positions.len();
        if let Some(row) = self
            .positions
            .par_iter()
            .position_first(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(IndexError::NonFinite {
                row,
                value: self.positions[row],
            });
        }
        match self
            .triangles
            .par_iter()
            .position_first(|t| t.iter().any(|&i| i as usize >= n))
        {
            Some(row) => Err(IndexError::OutOfRange {
                row,
                triangle: self.triangles[row],
                vertices: n,
            }),
            None => Ok(()),
        }
    }
}
