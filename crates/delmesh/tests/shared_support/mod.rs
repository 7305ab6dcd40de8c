//! The public test meshes in `../shared/meshes` (beside the repository), for the tests that use
//! them: where they are, and reading one the way the CLI does. Absent meshes are skipped with a
//! visible SKIP line, never reported as passing silently.
#![allow(dead_code)]

use delmesh::soup::RepairOptions;
use delmesh::IndexedMesh;
use std::path::{Path, PathBuf};

/// The shared meshes folder, or `None` after printing a SKIP line.
pub fn meshes_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("SKIP: {} absent, shared-mesh tests skipped", dir.display());
        None
    }
}

/// Every mesh file of the shared folder (not its README), sorted by name.
pub fn mesh_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| !n.ends_with(".md"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// A mesh file read as the CLI reads it (`delmesh::read_mesh`: STL welded, default repair).
/// A shared mesh that does not read is a test failure, named.
pub fn read(path: &Path) -> IndexedMesh {
    match delmesh::read_mesh(path, &RepairOptions::default()) {
        Ok((mesh, _)) => mesh,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// The shared mesh `name`, or `None` after printing a SKIP line when it is absent.
pub fn shared(name: &str) -> Option<IndexedMesh> {
    let path = meshes_dir()?.join(name);
    if !path.is_file() {
        eprintln!("SKIP: {} absent", path.display());
        return None;
    }
    Some(read(&path))
}
