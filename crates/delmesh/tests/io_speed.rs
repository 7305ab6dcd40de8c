//! Reading and writing speed on a generated ~1M-triangle mesh. Slow in debug builds, so ignored;
//! run with `cargo test --release -p delmesh --test io_speed -- --ignored --nocapture`.

use std::time::Instant;

use delmesh::io::{read_soup, write_mesh, WriteOptions};
use delmesh::IndexedMesh;

/// A wavy `n x n` grid: 2 (n-1)^2 triangles with non-round coordinates.
fn grid(n: u32) -> IndexedMesh {
    let mut positions = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (f64::from(i) / 7.0, f64::from(j) / 3.0);
            positions.push([x, y, (x * 0.37).sin() * (y * 0.21).cos()]);
        }
    }
    let mut triangles = Vec::with_capacity(2 * ((n - 1) * (n - 1)) as usize);
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let v = j * n + i;
            triangles.push([v, v + 1, v + n + 1]);
            triangles.push([v, v + n + 1, v + n]);
        }
    }
    IndexedMesh::new(positions, triangles).expect("valid grid")
}

#[test]
#[ignore = "speed measurement; run in release"]
fn read_and_write_a_million_faces() {
    let m = grid(708);
    let dir = tempfile::tempdir().expect("tempdir");
    eprintln!(
        "{} vertices, {} triangles",
        m.positions.len(),
        m.triangles.len()
    );
    for (name, binary) in [
        ("g.off", true),
        ("g.obj", true),
        ("g.ply", true),
        ("g_ascii.ply", false),
        ("g.stl", true),
        ("g_ascii.stl", false),
    ] {
        let p = dir.path().join(name);
        let t = Instant::now();
        let opts = WriteOptions {
            binary,
            ..WriteOptions::default()
        };
        write_mesh(&p, &m, &opts).unwrap_or_else(|e| panic!("{e}"));
        let written = t.elapsed();
        let t = Instant::now();
        let s = read_soup(&p).unwrap_or_else(|e| panic!("{e}"));
        let read = t.elapsed();
        assert_eq!(s.n_faces(), m.triangles.len());
        let mb = std::fs::metadata(&p).expect("written").len() as f64 / 1e6;
        eprintln!(
            "{name:12} {mb:7.1} MB  write {:7.1} ms  read {:7.1} ms",
            written.as_secs_f64() * 1e3,
            read.as_secs_f64() * 1e3
        );
    }
}
