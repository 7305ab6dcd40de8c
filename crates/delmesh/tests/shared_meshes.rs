//! Every public test mesh in ../shared/meshes, end to end: read, repair, measure, build the
//! halfedge mesh; counts checked against the folder's README and volume/area against a plain
//! independent summation.

mod shared_support;
use shared_support::meshes_dir as shared_dir;

use delmesh::geom::v3;
use delmesh::mesh::Mesh;
use delmesh::soup::RepairOptions;

/// (file, vertices, faces, Euler characteristic, boundary loops, NLD edges) from the README.
/// halftunnel.off is stored as quads: the README split them along the other diagonal, so its
/// NLD count is checked as an upper bound.
const EXPECTED: &[(&str, usize, usize, i64, usize, usize)] = &[
    ("3holes.off", 3596, 7200, -4, 0, 245),
    ("bumpy.off", 1250, 2496, 2, 0, 0),
    ("bunny.off", 3485, 6966, 2, 0, 976),
    ("camelhead.off", 11381, 22704, 1, 1, 4881),
    ("cheburashka.off", 6669, 13334, 2, 0, 1284),
    ("cross.stl", 638, 1316, -20, 0, 144),
    ("decimated-knight.off", 502, 1000, 2, 0, 137),
    ("elephant.obj", 6034, 12064, 2, 0, 890),
    ("fandisk.off", 7229, 14454, 2, 0, 72),
    ("fertility.off", 4494, 9000, -6, 0, 1434),
    ("halftunnel.off", 831, 1568, -1, 3, 417),
    ("rounded_cube.stl", 804, 1604, 2, 0, 117),
];

#[test]
fn every_shared_mesh_reads_measures_and_builds() {
    let Some(dir) = shared_dir() else { return };
    for &(name, nv, nf, chi, loops, nld) in EXPECTED {
        let path = dir.join(name);
        let (mesh, _) = delmesh::read_mesh(&path, &RepairOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = delmesh::metrics::compute(&mesh);
        assert_eq!(
            (m.vertices, m.faces, m.euler_characteristic),
            (nv, nf, chi),
            "{name}"
        );
        assert_eq!(m.boundary_loops, loops, "{name}");
        assert!(m.manifold, "{name}");
        if name == "halftunnel.off" {
            assert!(m.nld_edges <= nld, "{name}: {} NLD", m.nld_edges);
        } else {
            assert_eq!(m.nld_edges, nld, "{name}");
        }

        // Independent, naive serial sums.
        let (mut area, mut volume) = (0.0, 0.0);
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| v3(mesh.positions[i as usize]));
            area += 0.5 * (b - a).cross(c - a).length();
            volume += a.cross(b).dot(c) / 6.0;
        }
        assert!(
            (m.area - area).abs() <= 1e-9 * area,
            "{name}: area {} vs {area}",
            m.area
        );
        match m.volume {
            Some(v) => assert!(
                (v - volume).abs() <= 1e-9 * volume.abs(),
                "{name}: volume {v} vs {volume}"
            ),
            None => assert!(loops > 0, "{name}: closed mesh without a volume"),
        }

        let halfedge = Mesh::from_indexed(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
        halfedge
            .validate()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(halfedge.euler_characteristic(), chi, "{name}");
        assert_eq!(halfedge.n_boundary_loops(), loops, "{name}");
        assert_eq!(halfedge.to_indexed().triangles.len(), nf, "{name}");
    }
}

#[test]
fn every_generated_kind_builds_a_valid_halfedge_mesh() {
    use delmesh::generate::{generate, GenerateOptions, Kind};
    for &kind in Kind::all() {
        let mesh = generate(
            kind,
            &GenerateOptions {
                faces: 2000,
                ..GenerateOptions::default()
            },
        );
        let m = delmesh::metrics::compute(&mesh);
        let halfedge = Mesh::from_indexed(&mesh).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        halfedge
            .validate()
            .unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        assert_eq!(
            halfedge.euler_characteristic(),
            m.euler_characteristic,
            "{kind:?}"
        );
        assert!(m.closed && m.volume.is_some_and(|v| v > 0.0), "{kind:?}");
    }
}
