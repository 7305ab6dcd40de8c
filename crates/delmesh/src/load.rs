//! Reading a file all the way to a clean [`IndexedMesh`]: parse, then repair the soup.

use std::path::Path;

use crate::error::Error;
use crate::io::{self, Format};
use crate::soup::{self, RepairOptions, RepairReport};
use crate::IndexedMesh;

/// Reads a mesh file and repairs its soup into a manifold, consistently oriented mesh.
///
/// STL files are always welded on identical positions, since STL stores every triangle's
/// corners separately.
///
/// # Errors
/// [`Error::Read`] when the file cannot be parsed (the message names the file and the line or
/// byte), [`Error::SoupInFile`] when its faces cannot be made into a manifold mesh,
/// [`Error::ArraysInFile`] when its coordinates are out of range ([`IndexedMesh::check_scale`]).
pub fn read_mesh(
    path: &Path,
    options: &RepairOptions,
) -> Result<(IndexedMesh, RepairReport), Error> {
    let soup = io::read_soup(path)?;
    let mut options = options.clone();
    if Format::from_path(path) == Some(Format::Stl) {
        options.weld = true;
    }
    let (mesh, report) = soup::repair(&soup, &options).map_err(|source| Error::SoupInFile {
        path: path.display().to_string(),
        source,
    })?;
    mesh.check_scale().map_err(|source| Error::ArraysInFile {
        path: path.display().to_string(),
        source,
    })?;
    Ok((mesh, report))
}
