//! Build speed on a 2M-face sphere. Ignored by default (slow in debug); run with
//! `cargo test --release -p delmesh --test mesh_speed -- --ignored --nocapture`.

mod common;

use common::*;
use delmesh::mesh::Mesh;
use std::time::Instant;

#[test]
#[ignore = "speed check: run in release with --ignored"]
fn build_two_million_faces() {
    let im = octa_sphere(9); // 8 * 4^9 = 2,097,152 faces
    assert_eq!(im.triangles.len(), 2_097_152);
    let t = Instant::now();
    let m = match Mesh::from_indexed(&im) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let build = t.elapsed();
    let t = Instant::now();
    check(&m);
    let validate = t.elapsed();
    let t = Instant::now();
    let back = m.to_indexed();
    let to_indexed = t.elapsed();
    let t = Instant::now();
    let valence_sum: usize = m.vertices().map(|v| m.valence(v)).sum();
    let rotate = t.elapsed();
    assert_eq!(back, im);
    assert_eq!(valence_sum, 2 * m.n_edges());
    assert_eq!(m.euler_characteristic(), 2);
    eprintln!(
        "{} faces: from_indexed {:.3} s, validate {:.3} s, to_indexed {:.3} s, \
         valence of all vertices {:.3} s",
        m.n_faces(),
        build.as_secs_f64(),
        validate.as_secs_f64(),
        to_indexed.as_secs_f64(),
        rotate.as_secs_f64()
    );
}
