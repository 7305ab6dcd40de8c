//! Every public test mesh reads and has the vertex/face counts of its README table.

mod shared_support;
use shared_support::meshes_dir;

use std::collections::HashMap;

#[test]
fn shared_meshes_match_their_readme() {
    let Some(dir) = meshes_dir() else {
        eprintln!("SKIP: ../shared/meshes absent");
        return;
    };
    let readme = std::fs::read_to_string(dir.join("README.md")).expect("README readable");
    let mut checked = 0;
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | file | vertices | faces | ...
        let (Some(file), Some(v), Some(f)) = (cells.get(1), cells.get(2), cells.get(3)) else {
            continue;
        };
        let (Ok(nv), Ok(nf)) = (v.parse::<usize>(), f.parse::<usize>()) else {
            continue;
        };
        let path = dir.join(file);
        let soup = delmesh::io::read_soup(&path).unwrap_or_else(|e| panic!("{e}"));
        // The README counts triangles: a polygon of n corners counts n - 2 (halftunnel.off is
        // quads).
        let triangles: usize = soup.faces().map(|f| f.len() - 2).sum();
        assert_eq!(triangles, nf, "{file}: faces ({} polygons)", soup.n_faces());
        let distinct = if file.to_ascii_lowercase().ends_with(".stl") {
            assert_eq!(
                soup.positions.len(),
                3 * soup.n_faces(),
                "{file}: STL gives 3 positions per triangle"
            );
            let mut seen: HashMap<[u64; 3], ()> = HashMap::new();
            for p in &soup.positions {
                seen.insert(p.map(f64::to_bits), ());
            }
            seen.len()
        } else {
            soup.positions.len()
        };
        assert_eq!(distinct, nv, "{file}: vertices");
        eprintln!("{file}: {nv} vertices, {nf} faces: ok");
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} table rows checked");
}
