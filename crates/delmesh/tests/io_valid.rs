//! Valid but unusual files read with exact counts and values.

use delmesh::io::{parse_soup, Format};
use delmesh::Soup;

fn read(bytes: &[u8], format: Format) -> Soup {
    match parse_soup(bytes, format, "test") {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn faces(s: &Soup) -> Vec<Vec<u32>> {
    s.faces().map(<[u32]>::to_vec).collect()
}

#[test]
fn obj_with_all_face_forms_negative_indices_crlf_and_ignored_statements() {
    let text = "# comment\r\nmtllib a.mtl\r\no thing\r\nv 0 0 0 1\r\nv 1 0 0 1 0.5 0.5 0.5\r\nv 1 1 0\r\nv 0 1 0\r\n\r\nvt 0 0\r\nvt 1 0\r\nvn 0 0 1\r\ng group\r\nusemtl m\r\ns off\r\nf 1/1/1 2/2/1 3/1/1 4//1\r\nf -4/1 -2/2 -1/1\r\nl 1 2\r\n";
    let s = read(text.as_bytes(), Format::Obj);
    assert_eq!(
        s.positions.len(),
        4,
        "never one vertex per texture coordinate"
    );
    assert_eq!(s.positions[1], [1.0, 0.0, 0.0]);
    assert_eq!(faces(&s), vec![vec![0, 1, 2, 3], vec![0, 2, 3]]);
}

#[test]
fn off_with_comments_counts_on_header_and_colours() {
    let text = "# leading comment\nOFF 4 2 0\n# vertices\n0 0 0\n1 0 0\n\n1 1 0 # inline\n0 1 0\n3 0 1 2 0.5 0.5 0.5\n4 0 1 2 3\n";
    let s = read(text.as_bytes(), Format::Off);
    assert_eq!(s.positions.len(), 4);
    assert_eq!(faces(&s), vec![vec![0, 1, 2], vec![0, 1, 2, 3]]);
    let noff = "NOFF\n3 1 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
    let s = read(noff.as_bytes(), Format::Off);
    assert_eq!(s.positions[2], [0.0, 1.0, 0.0]);
}

#[test]
fn off_zero_faces_is_an_empty_soup() {
    let s = read(b"OFF\n1 0 0\n1 2 3\n", Format::Off);
    assert_eq!((s.positions.len(), s.n_faces()), (1, 0));
}

/// Big endian, double/short/uchar coordinates mixed with extra properties, a uchar/int face list
/// with an extra list and scalar, and extra elements before and after: all skipped correctly.
#[test]
fn ply_big_endian_with_extra_properties_and_elements() {
    let mut f = b"ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\nobj_info x\r\n\
element material 2\r\nproperty list ushort float coeffs\r\nproperty uchar id\r\n\
element vertex 3\r\nproperty double x\r\nproperty uchar flag\r\nproperty short y\r\nproperty list uint8 uint16 junk\r\nproperty float z\r\n\
element face 2\r\nproperty uchar red\r\nproperty list uchar int vertex_indices\r\nproperty list int double texcoord\r\n\
element edge 1\r\nproperty int a\r\nproperty int b\r\nend_header\r\n"
        .to_vec();
    // materials: 1 coeff + id, 0 coeffs + id
    f.extend_from_slice(&1u16.to_be_bytes());
    f.extend_from_slice(&2.5f32.to_be_bytes());
    f.push(7);
    f.extend_from_slice(&0u16.to_be_bytes());
    f.push(8);
    for (x, y, z, junk) in [
        (0.5f64, -3i16, 1.25f32, 2u8),
        (1.0, 0, 0.0, 0),
        (0.0, 7, -2.0, 1),
    ] {
        f.extend_from_slice(&x.to_be_bytes());
        f.push(9);
        f.extend_from_slice(&y.to_be_bytes());
        f.push(junk);
        for j in 0..junk {
            f.extend_from_slice(&u16::from(j).to_be_bytes());
        }
        f.extend_from_slice(&z.to_be_bytes());
    }
    for (face, tex) in [(vec![0i32, 1, 2], 2i32), (vec![2, 1, 0, 1], 0)] {
        f.push(255);
        f.push(face.len() as u8);
        for i in face {
            f.extend_from_slice(&i.to_be_bytes());
        }
        f.extend_from_slice(&tex.to_be_bytes());
        for _ in 0..tex {
            f.extend_from_slice(&0.5f64.to_be_bytes());
        }
    }
    f.extend_from_slice(&[0; 8]);
    let s = read(&f, Format::Ply);
    assert_eq!(
        s.positions,
        vec![[0.5, -3.0, 1.25], [1.0, 0.0, 0.0], [0.0, 7.0, -2.0]]
    );
    assert_eq!(faces(&s), vec![vec![0, 1, 2], vec![2, 1, 0, 1]]);
}

#[test]
fn ply_little_endian_char_and_uint_types() {
    let mut f = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty char x\nproperty uint y\nproperty ushort z\nelement face 1\nproperty list uint uint vertex_index\nend_header\n".to_vec();
    for (x, y, z) in [(-1i8, 0u32, 0u16), (1, 4_000_000_000, 0), (0, 1, 65535)] {
        f.push(x as u8);
        f.extend_from_slice(&y.to_le_bytes());
        f.extend_from_slice(&z.to_le_bytes());
    }
    for v in [3u32, 0, 1, 2] {
        f.extend_from_slice(&v.to_le_bytes());
    }
    let s = read(&f, Format::Ply);
    assert_eq!(s.positions[1], [1.0, 4.0e9, 0.0]);
    assert_eq!(s.positions[2], [0.0, 1.0, 65535.0]);
    assert_eq!(faces(&s), vec![vec![0, 1, 2]]);
}

#[test]
fn ply_ascii_rows_split_over_lines() {
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1\n0 0\n0 1 0\n3 0\n1 2\n";
    let s = read(text.as_bytes(), Format::Ply);
    assert_eq!(s.positions[1], [1.0, 0.0, 0.0]);
    assert_eq!(faces(&s), vec![vec![0, 1, 2]]);
}

fn binary_stl(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut f = vec![b' '; 80];
    f[..header.len()].copy_from_slice(header);
    f.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        f.extend_from_slice(&[0; 12]);
        for c in t.iter().flatten() {
            f.extend_from_slice(&c.to_le_bytes());
        }
        f.extend_from_slice(&[0; 2]);
    }
    f
}

#[test]
fn stl_binary_starting_with_solid_and_facet_normal_text() {
    // Even "facet normal" in the header does not make it ascii: the length decides.
    let tris = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]],
    ];
    let s = read(
        &binary_stl(b"solid facet normal outer loop", &tris),
        Format::Stl,
    );
    assert_eq!(
        s.positions.len(),
        6,
        "3 new positions per triangle, no welding"
    );
    assert_eq!(s.positions[5], [0.0, 0.0, 1.5]);
    assert_eq!(faces(&s), vec![vec![0, 1, 2], vec![3, 4, 5]]);
}

#[test]
fn stl_ascii_mixed_case_several_solids_crlf() {
    let text = "  SOLID a b c\r\n facet normal 0 0 1\r\n  outer loop\r\n   vertex 0 0 0\r\n   vertex 1 0 0\r\n   vertex 0 1 0\r\n  endloop\r\n endfacet\r\nendsolid a\r\nsolid\r\nFACET NORMAL 0 0 0 OUTER LOOP VERTEX 1 1 1 VERTEX 2 2 2 VERTEX 3 3 3e-3 ENDLOOP ENDFACET\r\nendsolid\r\n";
    let s = read(text.as_bytes(), Format::Stl);
    assert_eq!(s.positions.len(), 6);
    assert_eq!(s.positions[5], [3.0, 3.0, 3e-3]);
    assert_eq!(s.n_faces(), 2);
}

#[test]
fn stl_empty_binary_is_an_empty_soup() {
    let s = read(&binary_stl(b"", &[]), Format::Stl);
    assert_eq!((s.positions.len(), s.n_faces()), (0, 0));
}

#[test]
fn format_from_path() {
    use std::path::Path;
    assert_eq!(Format::from_path(Path::new("a/b.OBJ")), Some(Format::Obj));
    assert_eq!(Format::from_path(Path::new("x.Ply")), Some(Format::Ply));
    assert_eq!(
        Format::from_path(Path::new("x.stl")).map(Format::name),
        Some("STL")
    );
    assert_eq!(Format::from_path(Path::new("x.off.gz")), None);
    assert_eq!(Format::from_path(Path::new("off")), None);
}

/// Files from Windows editors (a UTF-8 byte-order mark) and from classic Mac OS (lines ending in
/// a lone CR) read like any other: the mark was refused, and a CR-only OBJ came out as one line.
#[test]
fn byte_order_marks_and_lone_carriage_returns_are_read() {
    let bom = |text: &str| [&b"\xEF\xBB\xBF"[..], text.as_bytes()].concat();
    let off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    for (text, format) in [
        (off, Format::Off),
        (obj, Format::Obj),
        (ply, Format::Ply),
        (stl, Format::Stl),
    ] {
        for bytes in [bom(text), text.replace('\n', "\r").into_bytes()] {
            let s = read(&bytes, format);
            assert_eq!((s.positions.len(), s.n_faces()), (3, 1), "{format}");
            assert_eq!(s.positions[1], [1.0, 0.0, 0.0], "{format}");
        }
    }
}
