#!/usr/bin/env python3
"""Writes the bad-input corpus in bad/ (small files, each with one defect).

Run from this directory: python3 make_bad.py. tests/io_bad_inputs.rs lists what each file
must be rejected for."""
import struct, os

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bad")
os.makedirs(OUT, exist_ok=True)

def put(name, data):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data)

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
# OBJ
put("empty.obj", b"")
put("obj_zero_index.obj", TRI + "f 0 1 2\n")
put("obj_index_too_large.obj", TRI + "f 1 2 4\n")
put("obj_negative_beyond.obj", TRI + "f -1 -2 -4\n")
put("obj_two_indices.obj", TRI + "f 1 2\n")
put("obj_nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
put("obj_inf.obj", "v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n")
put("obj_short_vertex.obj", "v 0 0\n")
put("obj_garbage_coord.obj", "v 0 zero 0\n")
put("obj_non_utf8.obj", TRI.encode() + b"\xff\xfe\x00garbage\n")
put("obj_binary_garbage.obj", bytes(range(256)) * 2)
put("obj_index_overflow.obj", TRI + "f 1 2 99999999999\n")
put("obj_index_not_int.obj", TRI + "f 1 2 x\n")
# OFF
put("empty.off", b"")
put("off_no_header.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
put("off_only_comments.off", "# nothing\n\n")
put("off_index_range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")
put("off_two_vertex_face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")
put("off_face_short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n")
put("off_nan.off", "OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n")
put("off_inf.off", "OFF\n3 1 0\n0 0 0\n1 0 -inf\n0 1 0\n3 0 1 2\n")
put("off_lying_counts.off", "OFF\n3000000000 1 0\n0 0 0\n1 0 0\n")
put("off_count_overflow.off", "OFF\n5000000000 1 0\n0 0 0\n")
put("off_negative_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n")
put("off_missing_faces.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
put("off_non_utf8.off", b"OFF\n3 1 0\n0 0 0\n1 \xe9 0\n0 1 0\n3 0 1 2\n")
put("off_4d.off", "4OFF\n3 1 0\n0 0 0 0\n1 0 0 0\n0 1 0 0\n3 0 1 2\n")
# PLY
HDR = "ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
def bin_ply(nv, nf, verts, faces, fmt="binary_little_endian", e="<"):
    b = HDR.format(fmt=fmt, nv=nv, nf=nf).encode()
    for v in verts:
        b += struct.pack(e + "3f", *v)
    for f in faces:
        b += struct.pack(e + "B", len(f)) + struct.pack(e + "%di" % len(f), *f)
    return b
V3 = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
put("empty.ply", b"")
put("ply_not_ply.ply", "plywood\n")
put("ply_no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 0\n")
put("ply_no_format.ply", "ply\nelement vertex 0\nend_header\n")
put("ply_bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n")
put("ply_no_z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n")
put("ply_ascii_index_range.ply", HDR.format(fmt="ascii", nv=3, nf=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n")
put("ply_ascii_two_indices.ply", HDR.format(fmt="ascii", nv=3, nf=1) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n")
put("ply_ascii_nan.ply", HDR.format(fmt="ascii", nv=3, nf=1) + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n")
put("ply_ascii_truncated.ply", HDR.format(fmt="ascii", nv=3, nf=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n")
put("ply_ascii_non_utf8.ply", HDR.format(fmt="ascii", nv=3, nf=1).encode() + b"0 0 0\n1 \xff 0\n0 1 0\n3 0 1 2\n")
put("ply_bin_truncated.ply", bin_ply(3, 1, V3, []))
put("ply_bin_truncated_vertices.ply", bin_ply(3, 1, V3[:2], []))
put("ply_bin_lying_count.ply", bin_ply(2000000000, 1, V3, [(0, 1, 2)]))
put("ply_bin_index_range.ply", bin_ply(3, 1, V3, [(0, 1, 3)]))
put("ply_bin_negative_index.ply", bin_ply(3, 1, V3, [(0, -1, 2)]))
put("ply_bin_inf.ply", bin_ply(3, 1, [(0, 0, 0), (float("inf"), 0, 0), (0, 1, 0)], [(0, 1, 2)]))
put("ply_be_nan.ply", bin_ply(3, 1, [(0, 0, 0), (float("nan"), 0, 0), (0, 1, 0)], [(0, 1, 2)], "binary_big_endian", ">"))
put("ply_vertex_count_overflow.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\nproperty uchar x\nproperty uchar y\nproperty uchar z\nend_header\n".encode() + b"\0" * 64)
# STL
def stl_bin(n_header, tris, header=b"binary"):
    b = header.ljust(80, b" ") + struct.pack("<I", n_header)
    for t in tris:
        b += struct.pack("<3f", 0, 0, 0)
        for v in t:
            b += struct.pack("<3f", *v)
        b += b"\0\0"
    return b
T = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
put("empty.stl", b"")
put("stl_too_short.stl", b"\x01\x02garbage")
put("stl_truncated.stl", stl_bin(12, [T, T, T]))
put("stl_trailing_bytes.stl", stl_bin(1, [T, T]))
put("stl_bin_nan.stl", stl_bin(1, [[(0, 0, 0), (float("nan"), 0, 0), (0, 1, 0)]]))
put("stl_solid_truncated_binary.stl", stl_bin(5, [T, T], header=b"solid fake header"))
ASCII = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex {v}\nendloop\nendfacet\nendsolid s\n"
put("stl_ascii_nan.stl", ASCII.format(v="0 nan 0"))
put("stl_ascii_inf.stl", ASCII.format(v="0 1 1e400"))
put("stl_ascii_garbage.stl", ASCII.format(v="0 1 0").replace("outer loop", "outer space"))
put("stl_ascii_two_vertices.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid s\n")
put("stl_ascii_unterminated.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n")
put("stl_ascii_non_utf8.stl", ASCII.format(v="0 1 0").encode().replace(b"vertex 1 0 0", b"vertex 1 \xff 0"))
# unknown extension
put("mesh.xyz", TRI + "f 1 2 3\n")
