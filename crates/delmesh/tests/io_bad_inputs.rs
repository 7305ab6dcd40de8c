//! The bad-input corpus (`tests/data/bad/`, made by `tests/data/make_bad.py`): every file must
//! be rejected with one line naming the file, a location and the expected problem.

use std::path::{Path, PathBuf};

use delmesh::io::{read_soup, Location};

/// `N`: no location; `L`: a line; `B`: a byte offset.
const EXPECTED: &[(&str, &str, char)] = &[
    ("empty.obj", "empty file", 'N'),
    ("empty.off", "empty file", 'N'),
    ("empty.ply", "empty file", 'N'),
    ("empty.stl", "empty file", 'N'),
    ("mesh.xyz", "unknown mesh file extension", 'N'),
    ("obj_binary_garbage.obj", "not UTF-8", 'L'),
    (
        "obj_garbage_coord.obj",
        "expected a number, found \"zero\"",
        'L',
    ),
    ("obj_index_not_int.obj", "expected an integer", 'L'),
    ("obj_index_overflow.obj", "does not fit in 32 bits", 'L'),
    (
        "obj_index_too_large.obj",
        "face index 4 is out of range (the file has 3 vertices)",
        'L',
    ),
    ("obj_inf.obj", "y is inf, not a finite number", 'L'),
    ("obj_nan.obj", "x is NaN, not a finite number", 'L'),
    (
        "obj_negative_beyond.obj",
        "face index -4 is out of range",
        'L',
    ),
    ("obj_non_utf8.obj", "not UTF-8", 'L'),
    ("obj_short_vertex.obj", "it needs 3", 'L'),
    ("obj_two_indices.obj", "face has 2 vertices", 'L'),
    (
        "obj_zero_index.obj",
        "face index 0 is out of range (OBJ indices start at 1)",
        'L',
    ),
    ("off_4d.off", "unsupported OFF variant", 'L'),
    (
        "off_count_overflow.off",
        "vertex count 5000000000 does not fit in 32 bits",
        'L',
    ),
    (
        "off_face_short.off",
        "says it has 4 vertices but lists 3",
        'L',
    ),
    ("off_index_range.off", "face index 3 is out of range", 'L'),
    ("off_inf.off", "z is -inf", 'L'),
    (
        "off_lying_counts.off",
        "file ends after 2 of the 3000000000 vertices",
        'L',
    ),
    (
        "off_missing_faces.off",
        "file ends after 1 of the 2 faces",
        'L',
    ),
    ("off_nan.off", "y is NaN", 'L'),
    ("off_negative_index.off", "face index is negative", 'L'),
    ("off_no_header.off", "expected the OFF header", 'L'),
    ("off_non_utf8.off", "not UTF-8", 'L'),
    ("off_only_comments.off", "no OFF header", 'N'),
    ("off_two_vertex_face.off", "face has 2 vertices", 'L'),
    (
        "ply_ascii_index_range.ply",
        "face index 5 is out of range",
        'L',
    ),
    ("ply_ascii_nan.ply", "is NaN", 'L'),
    ("ply_ascii_non_utf8.ply", "not UTF-8", 'L'),
    (
        "ply_ascii_truncated.ply",
        "file ends inside face 0 of 1",
        'L',
    ),
    ("ply_ascii_two_indices.ply", "face has 2 vertices", 'L'),
    ("ply_bad_type.ply", "unknown PLY type \"quad\"", 'L'),
    ("ply_be_nan.ply", "is NaN", 'B'),
    (
        "ply_bin_index_range.ply",
        "face index 3 is out of range",
        'B',
    ),
    ("ply_bin_inf.ply", "is inf", 'B'),
    (
        "ply_bin_lying_count.ply",
        "header says 2000000000 'vertex' rows",
        'B',
    ),
    (
        "ply_bin_negative_index.ply",
        "face index -1 is negative",
        'B',
    ),
    ("ply_bin_truncated.ply", "binary PLY body truncated", 'B'),
    (
        "ply_bin_truncated_vertices.ply",
        "header says 3 'vertex' rows",
        'B',
    ),
    ("ply_no_end_header.ply", "no 'end_header'", 'L'),
    ("ply_no_format.ply", "no 'format'", 'L'),
    ("ply_no_z.ply", "no 'z' property", 'L'),
    ("ply_not_ply.ply", "not a PLY file", 'L'),
    (
        "ply_vertex_count_overflow.ply",
        "header says 5000000000 'vertex' rows",
        'B',
    ),
    (
        "stl_ascii_garbage.stl",
        "expected 'loop', found \"space\"",
        'L',
    ),
    ("stl_ascii_inf.stl", "z is inf", 'L'),
    ("stl_ascii_nan.stl", "y is NaN", 'L'),
    ("stl_ascii_non_utf8.stl", "not UTF-8", 'L'),
    ("stl_ascii_two_vertices.stl", "face has 2 vertices", 'L'),
    (
        "stl_ascii_unterminated.stl",
        "file ends inside a vertex",
        'L',
    ),
    ("stl_bin_nan.stl", "non-finite coordinate NaN", 'B'),
    (
        "stl_solid_truncated_binary.stl",
        "header says 5 triangles, file holds 2",
        'B',
    ),
    ("stl_too_short.stl", "too short for binary STL", 'N'),
    (
        "stl_trailing_bytes.stl",
        "50 bytes after the 1 triangles",
        'B',
    ),
    (
        "stl_truncated.stl",
        "header says 12 triangles, file holds 3",
        'B',
    ),
];

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

#[test]
fn every_bad_file_is_rejected_with_a_located_one_line_message() {
    for &(file, problem, kind) in EXPECTED {
        let path = bad_dir().join(file);
        assert!(path.exists(), "{file} missing: run tests/data/make_bad.py");
        let err = match read_soup(&path) {
            Ok(s) => panic!(
                "{file} was accepted: {} positions, {} faces",
                s.positions.len(),
                s.n_faces()
            ),
            Err(e) => e,
        };
        let msg = err.to_string();
        assert!(
            !msg.contains('\n') && !msg.contains('\r'),
            "{file}: message has a line break: {msg:?}"
        );
        assert!(
            msg.contains(file),
            "{file}: message does not name the file: {msg}"
        );
        assert!(
            msg.contains(problem),
            "{file}: expected {problem:?} in {msg}"
        );
        match (kind, err.location) {
            ('N', Location::None) => {}
            ('L', Location::Line(l)) => assert!(msg.contains(&format!(": line {l}: ")), "{msg}"),
            ('B', Location::Byte(b)) => assert!(msg.contains(&format!(": byte {b}: ")), "{msg}"),
            (k, loc) => panic!("{file}: expected location kind {k}, got {loc:?} in {msg}"),
        }
    }
}

#[test]
fn the_corpus_and_the_table_agree() {
    let mut on_disk: Vec<String> = std::fs::read_dir(bad_dir())
        .expect("tests/data/bad exists")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = EXPECTED.iter().map(|e| e.0.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
    assert!(listed.len() >= 30);
}

#[test]
fn specific_locations() {
    let loc = |f: &str| {
        read_soup(&bad_dir().join(f))
            .expect_err("bad file")
            .location
    };
    assert_eq!(loc("obj_zero_index.obj"), Location::Line(4));
    assert_eq!(loc("off_index_range.off"), Location::Line(6));
    // 84-byte header + 3 whole triangles.
    assert_eq!(loc("stl_truncated.stl"), Location::Byte(84 + 3 * 50));
    assert_eq!(loc("stl_bin_nan.stl"), Location::Byte(84 + 24));
}

/// Data a reader would otherwise drop without a word: faces beyond an OFF header's count (the
/// mesh came back open), and words after an OBJ vertex's numbers.
#[test]
fn data_beyond_what_a_file_declares_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases: [(&str, &str, &str, usize); 3] = [
        (
            "fewer.off",
            "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
            "more data after the 3 faces",
            10,
        ),
        (
            "junk.obj",
            "v 0 0 0 abc\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "found \"abc\"",
            1,
        ),
        // A comment or blank lines after the last face are fine; a w and colours are too.
        (
            "ok.off",
            "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n# end\n",
            "",
            0,
        ),
    ];
    for (name, text, says, line) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).expect("write");
        match read_soup(&path) {
            Err(e) => {
                assert!(!says.is_empty(), "{name}: {e}");
                assert!(e.to_string().contains(says), "{name}: {e}");
                assert_eq!(e.location, Location::Line(line), "{name}");
            }
            Ok(_) => assert!(says.is_empty(), "{name} was accepted"),
        }
    }
    let path = dir.path().join("colours.obj");
    std::fs::write(&path, "v 0 0 0 1 0.5 0.5 0.5\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    assert_eq!(read_soup(&path).expect("w and colours").positions.len(), 3);
}

/// Every prefix and many one-byte corruptions of small valid files: never a panic, and what
/// parses keeps the readers' promises.
#[test]
fn prefixes_and_corruptions_never_panic() {
    use delmesh::io::{parse_soup, Format};
    let dir = tempfile::tempdir().expect("tempdir");
    let m = delmesh::IndexedMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
    )
    .expect("valid");
    let mut files = Vec::new();
    for (name, binary) in [
        ("a.obj", true),
        ("a.off", true),
        ("a.ply", true),
        ("b.ply", false),
        ("a.stl", true),
        ("b.stl", false),
    ] {
        let p = dir.path().join(name);
        let opts = delmesh::io::WriteOptions {
            binary,
            ..Default::default()
        };
        delmesh::io::write_mesh(&p, &m, &opts).unwrap_or_else(|e| panic!("{e}"));
        let format = Format::from_path(&p).expect("known");
        files.push((std::fs::read(&p).expect("written"), format));
    }
    let check = |bytes: &[u8], format: Format| match parse_soup(bytes, format, "t") {
        Ok(s) => {
            assert!(s.positions.iter().flatten().all(|c| c.is_finite()));
            assert!(s
                .faces()
                .all(|f| f.len() >= 3 && f.iter().all(|&i| (i as usize) < s.positions.len())));
        }
        Err(e) => assert!(!e.to_string().contains('\n')),
    };
    for (bytes, format) in &files {
        for len in 0..bytes.len() {
            check(&bytes[..len], *format);
        }
        for at in 0..bytes.len() {
            for b in [0u8, 0xff, b'9', b'-', b' ', b'\n'] {
                let mut c = bytes.clone();
                c[at] = b;
                check(&c, *format);
            }
        }
    }
}
