//! Round trips of every format and encoding, and the writers' refusals.

use std::path::Path;

use delmesh::io::{read_soup, write_mesh, write_ply_with_scalar, WriteError, WriteOptions};
use delmesh::{IndexedMesh, Soup};

/// A tetrahedron with awkward coordinates (thirds, tiny and huge magnitudes, negative zero).
fn awkward() -> IndexedMesh {
    IndexedMesh::new(
        vec![
            [0.1, 1.0 / 3.0, -2.0 / 7.0],
            [1e-300, 123456789.12345679, -0.0],
            [1e300, -5e-324, std::f64::consts::PI],
            [0.0, 1.0, 2.5],
        ],
        vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]],
    )
    .expect("valid mesh")
}

/// Coordinates that are exactly `f32`s, for binary STL.
fn f32_exact() -> IndexedMesh {
    IndexedMesh::new(
        vec![
            [0.5, 0.25, -1.0],
            [3.0, 1e-3f32 as f64, 0.0],
            [0.1f32 as f64, 2.0, 1e20f32 as f64],
            [0.0, 1.0, 7.0],
        ],
        vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]],
    )
    .expect("valid mesh")
}

fn to_mesh(s: &Soup) -> IndexedMesh {
    let tris = s
        .faces()
        .map(|f| {
            assert_eq!(f.len(), 3);
            [f[0], f[1], f[2]]
        })
        .collect();
    IndexedMesh::new(s.positions.clone(), tris).expect("reader guarantees valid indices")
}

/// STL duplicates corners: the expected soup positions are the triangles' corners in order.
fn corners(m: &IndexedMesh) -> Vec<[f64; 3]> {
    m.triangles
        .iter()
        .flatten()
        .map(|&i| m.positions[i as usize])
        .collect()
}

fn read(p: &Path) -> Soup {
    read_soup(p).unwrap_or_else(|e| panic!("{e}"))
}

fn opts(binary: bool) -> WriteOptions {
    WriteOptions {
        overwrite: true,
        binary,
        ..WriteOptions::default()
    }
}

#[test]
fn indexed_formats_round_trip_exactly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = awkward();
    for (name, binary) in [
        ("a.obj", true),
        ("a.off", true),
        ("a.ply", true),
        ("a.ply", false),
    ] {
        let p = dir.path().join(name);
        write_mesh(&p, &m, &opts(binary)).unwrap_or_else(|e| panic!("{e}"));
        let first = read(&p);
        let back = to_mesh(&first);
        for (a, b) in back.positions.iter().zip(&m.positions) {
            for k in 0..3 {
                assert_eq!(
                    a[k].to_bits(),
                    b[k].to_bits(),
                    "{name} binary={binary}: {a:?} vs {b:?}"
                );
            }
        }
        assert_eq!(back, m, "{name} binary={binary}");
        // Second generation is identical too.
        write_mesh(&p, &back, &opts(binary)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read(&p), first, "{name} binary={binary}");
    }
}

#[test]
fn stl_round_trips() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("a.stl");
    // ascii keeps full f64 precision
    let m = awkward();
    write_mesh(&p, &m, &opts(false)).unwrap_or_else(|e| panic!("{e}"));
    let s = read(&p);
    assert_eq!(s.positions, corners(&m));
    assert_eq!(s.n_faces(), 4);
    let bytes = std::fs::read(&p).expect("written");
    assert!(bytes.starts_with(b"solid"));
    // binary: exact for f32 values
    let m = f32_exact();
    write_mesh(&p, &m, &opts(true)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(std::fs::metadata(&p).expect("written").len(), 84 + 50 * 4);
    let s = read(&p);
    assert_eq!(s.positions, corners(&m));
    let again = to_mesh(&s);
    write_mesh(&p, &again, &opts(true)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read(&p), s);
}

#[test]
fn ply_with_scalar_reads_back_and_carries_the_property() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = awkward();
    let values = [0.0, 0.5, 1.0 / 3.0, 2.0];
    for binary in [true, false] {
        let p = dir.path().join(format!("d{binary}.ply"));
        write_ply_with_scalar(&p, &m, "distance", &values, &opts(binary))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(to_mesh(&read(&p)), m);
        let text = std::fs::read(&p).expect("written");
        let header_end = text
            .windows(10)
            .position(|w| w == b"end_header")
            .expect("header");
        assert!(String::from_utf8_lossy(&text[..header_end]).contains("property double distance"));
        if !binary {
            let body = String::from_utf8_lossy(&text[header_end..]).into_owned();
            let first_vertex = body.lines().nth(1).expect("a vertex line");
            assert!(first_vertex.ends_with(" 0.0"), "{first_vertex}");
        }
    }
    let p = dir.path().join("bad.ply");
    for (name, vals) in [
        ("x", &values[..]),
        ("two words", &values[..]),
        ("d", &values[..3]),
    ] {
        let e = write_ply_with_scalar(&p, &m, name, vals, &opts(true)).expect_err("refused");
        assert!(matches!(e, WriteError::Invalid { .. }), "{e}");
    }
    assert!(!p.exists());
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn write_refusals_leave_no_temporary_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = awkward();
    let out = dir.path().join("out.obj");
    write_mesh(&out, &m, &WriteOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let before = std::fs::read(&out).expect("written");

    // Existing file without overwrite.
    let e = write_mesh(&out, &f32_exact(), &WriteOptions::default()).expect_err("exists");
    assert!(matches!(e, WriteError::Exists { .. }), "{e}");
    assert!(e.to_string().contains("out.obj") && e.to_string().contains("refusing to overwrite"));

    // Protected input, even with overwrite, also when named differently.
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).expect("mkdir");
    let other_name = sub.join("..").join("out.obj");
    let protect = WriteOptions {
        overwrite: true,
        protected: vec![other_name],
        binary: true,
    };
    let e = write_mesh(&out, &m, &protect).expect_err("protected");
    assert!(matches!(e, WriteError::Protected { .. }), "{e}");
    assert!(e.to_string().contains("input"), "{e}");

    // Unknown extension.
    let e = write_mesh(&dir.path().join("out.xyz"), &m, &opts(true)).expect_err("ext");
    assert!(
        matches!(e, WriteError::UnknownExtension { .. }) && e.to_string().contains("out.xyz"),
        "{e}"
    );

    // A mesh with a bad index.
    let broken = IndexedMesh {
        positions: m.positions.clone(),
        triangles: vec![[0, 1, 9]],
    };
    let e = write_mesh(&dir.path().join("broken.off"), &broken, &opts(true)).expect_err("invalid");
    assert!(matches!(e, WriteError::Invalid { .. }), "{e}");

    // Directory that does not exist: refused before writing, naming the path and the directory.
    let e = write_mesh(&dir.path().join("nope/out.ply"), &m, &opts(true)).expect_err("no dir");
    assert!(
        matches!(e, WriteError::NoDirectory { .. })
            && e.to_string().contains("nope/out.ply")
            && e.to_string().contains("does not exist"),
        "{e}"
    );

    // A directory as the target: refused before a temporary file is made.
    let as_dir = dir.path().join("adir.obj");
    std::fs::create_dir(&as_dir).expect("mkdir");
    let e = write_mesh(&as_dir, &m, &opts(true)).expect_err("a directory");
    assert!(matches!(e, WriteError::Invalid { .. }), "{e}");
    std::fs::remove_dir(&as_dir).expect("rmdir");

    assert_eq!(
        std::fs::read(&out).expect("still there"),
        before,
        "refusals must not touch the file"
    );
    assert_eq!(
        entries(dir.path()),
        vec!["out.obj".to_string(), "sub".to_string()],
        "no temporary file left"
    );

    // With overwrite (and not protected) it is replaced.
    write_mesh(&out, &f32_exact(), &opts(true)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(to_mesh(&read(&out)), f32_exact());
    assert_eq!(
        entries(dir.path()),
        vec!["out.obj".to_string(), "sub".to_string()]
    );
}

#[test]
fn relative_path_in_current_directory_is_protected_by_its_absolute_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let abs = dir.path().join("in.off");
    write_mesh(&abs, &awkward(), &opts(true)).unwrap_or_else(|e| panic!("{e}"));
    // Compare a path with a `.` component against the plain one.
    let dotted = dir.path().join(".").join("in.off");
    let o = WriteOptions {
        overwrite: true,
        protected: vec![abs.clone()],
        binary: true,
    };
    let e = write_mesh(&dotted, &awkward(), &o).expect_err("protected");
    assert!(matches!(e, WriteError::Protected { .. }), "{e}");
}

#[test]
fn a_staged_file_lands_only_when_persisted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh_path, report_path) = (dir.path().join("m.off"), dir.path().join("r.json"));
    let m = awkward();
    // Staged, then dropped: neither the target nor a temporary file is left.
    let staged = delmesh::io::stage_mesh(&mesh_path, &m, &opts(true)).expect("staged");
    assert!(!mesh_path.exists(), "not in place before persist");
    drop(staged);
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
    // Both staged, then both persisted.
    let mesh = delmesh::io::stage_mesh(&mesh_path, &m, &opts(true)).expect("staged");
    let report = delmesh::io::stage(&report_path, &opts(true), |w| {
        use std::io::Write;
        w.write_all(b"{}\n")
    })
    .expect("staged");
    mesh.persist().expect("persisted");
    report.persist().expect("persisted");
    assert_eq!(
        entries(dir.path()),
        vec!["m.off".to_string(), "r.json".to_string()]
    );
    assert_eq!(read_soup(&mesh_path).expect("reads").positions, m.positions);
    // A target that appeared after staging is not replaced without overwrite.
    let keep = WriteOptions::default(); // no overwrite
    let again = delmesh::io::stage_mesh(&dir.path().join("n.off"), &m, &keep).expect("staged");
    std::fs::write(dir.path().join("n.off"), b"meanwhile").expect("write");
    assert!(matches!(again.persist(), Err(WriteError::Exists { .. })));
    assert_eq!(
        std::fs::read(dir.path().join("n.off")).expect("kept"),
        b"meanwhile"
    );
    // The checks alone: the same paths and answers as the writers'.
    let check = |p: &std::path::Path| delmesh::io::check_target(p, &keep);
    assert!(matches!(check(&mesh_path), Err(WriteError::Exists { .. })));
    assert!(matches!(
        check(&dir.path().join("nope").join("x.off")),
        Err(WriteError::NoDirectory { .. })
    ));
    assert!(check(&dir.path().join("fresh.off")).is_ok());
    assert!(delmesh::io::same_target(
        &dir.path().join(".").join("m.off"),
        &mesh_path
    ));
}

#[test]
fn a_directory_is_refused_before_any_work_and_a_symlink_stays_a_link() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sub = dir.path().join("r.json");
    std::fs::create_dir(&sub).expect("mkdir");
    let keep = WriteOptions::default(); // no overwrite
                                        // Refused by the checks a command makes before its work, with overwrite too.
    for o in [opts(true), keep.clone()] {
        let e = delmesh::io::check_target(&sub, &o).expect_err("a directory");
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
    #[cfg(unix)]
    {
        // Written through: the link stays, its target gets the new contents.
        let target = dir.path().join("target.off");
        std::fs::write(&target, b"old").expect("write");
        let link = dir.path().join("link.off");
        std::os::unix::fs::symlink(&target, &link).expect("symlink");
        let e = write_mesh(&link, &awkward(), &keep).expect_err("exists");
        assert!(matches!(e, WriteError::Exists { .. }), "{e}");
        write_mesh(&link, &awkward(), &opts(true)).unwrap_or_else(|e| panic!("{e}"));
        assert!(link
            .symlink_metadata()
            .expect("link")
            .file_type()
            .is_symlink());
        assert_eq!(
            read_soup(&target).expect("reads").positions,
            awkward().positions
        );
        // A link to nothing is refused rather than replaced.
        let dangling = dir.path().join("dangling.off");
        std::os::unix::fs::symlink(dir.path().join("missing.off"), &dangling).expect("symlink");
        let e = write_mesh(&dangling, &awkward(), &opts(true)).expect_err("dangling");
        assert!(e.to_string().contains("missing file"), "{e}");
        // A device is written in place, without overwrite, and stays a device.
        let null = std::path::Path::new("/dev/null");
        if null.exists() {
            delmesh::io::write_atomic(null, &keep, |w| {
                use std::io::Write;
                w.write_all(b"{}\n")
            })
            .unwrap_or_else(|e| panic!("{e}"));
            assert!(!null.metadata().expect("null").is_file());
        }
    }
}

#[test]
fn binary_stl_refuses_vertices_that_single_precision_would_merge() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A small tetrahedron far from the origin: 1e-4 apart at 1e4, below f32's 1e-3 spacing.
    let far = |d: f64| {
        IndexedMesh::new(
            vec![
                [1e4, 1e4, 1e4],
                [1e4 + d, 1e4, 1e4],
                [1e4, 1e4 + 1.0, 1e4],
                [1e4, 1e4, 1e4 + 1.0],
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .expect("valid mesh")
    };
    let path = dir.path().join("far.stl");
    let e = write_mesh(&path, &far(1e-4), &opts(true)).expect_err("merged in f32");
    assert!(
        matches!(e, WriteError::Invalid { .. }) && e.to_string().contains("vertices 0 and 1"),
        "{e}"
    );
    assert!(entries(dir.path()).is_empty(), "nothing written");
    // ASCII STL keeps every digit; a spacing f32 holds passes. (Read back welded, as a soup.)
    let distinct = |p: &std::path::Path| {
        let soup = read(p);
        let mut v: Vec<[u64; 3]> = soup.positions.iter().map(|q| q.map(f64::to_bits)).collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    };
    write_mesh(&path, &far(1e-4), &opts(false)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(distinct(&path), 4);
    write_mesh(&path, &far(0.5), &opts(true)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(distinct(&path), 4);
}
