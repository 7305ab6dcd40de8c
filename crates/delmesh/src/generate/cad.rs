//! CAD-style tessellations: planar faces triangulated with as few triangles as possible, as
//! exporters do, which leaves long thin slivers everywhere (the paper's "CAD models" case).

use std::f64::consts::{FRAC_PI_2, TAU};

use crate::geom::{doubled_area_vector, v3, DVec3};
use crate::IndexedMesh;

/// Pushes triangle `t`, reversed if needed so that its normal points along `outward`.
fn push_facing(tris: &mut Vec<[u32; 3]>, pos: &[[f64; 3]], t: [u32; 3], outward: DVec3) {
    let [a, b, c] = t.map(|i| v3(pos[i as usize]));
    if doubled_area_vector(a, b, c).dot(outward) < 0.0 {
        tris.push([t[0], t[2], t[1]]);
    } else {
        tris.push(t);
    }
}

/// A closed cylinder of radius 1 around the z axis, `z` in `[-1, 1]`, with `segments` (clamped
/// to 3..=2^22) rim vertices and `height_segments` (at least 1, at most 2^22 / segments) rows of side quads, each quad split
/// into two triangles; each cap is a fan from one rim vertex, so its triangles have an angle of
/// `pi / segments` there. `2 segments height_segments + 2 (segments - 2)` faces.
pub fn cad_cylinder(segments: u32, height_segments: u32) -> IndexedMesh {
    let s = segments.clamp(3, 1 << 22);
    let h = height_segments.clamp(1, ((1 << 22) / s).max(1));
    let mut positions = Vec::with_capacity((s * (h + 1)) as usize);
    for row in 0..=h {
        let z = -1.0 + 2.0 * row as f64 / h as f64;
        for j in 0..s {
            let phi = TAU * j as f64 / s as f64;
            positions.push([phi.cos(), phi.sin(), z]);
        }
    }
    let at = |row: u32, j: u32| row * s + j % s;
    let mut tris = Vec::with_capacity((2 * s * h + 2 * (s - 2)) as usize);
    for row in 0..h {
        for j in 0..s {
            let (a, b, c, d) = (
                at(row, j),
                at(row, j + 1),
                at(row + 1, j),
                at(row + 1, j + 1),
            );
            let mid = TAU * (j as f64 + 0.5) / s as f64;
            let out = DVec3::new(mid.cos(), mid.sin(), 0.0);
            push_facing(&mut tris, &positions, [a, b, d], out);
            push_facing(&mut tris, &positions, [a, d, c], out);
        }
    }
    for j in 1..s - 1 {
        push_facing(
            &mut tris,
            &positions,
            [at(h, 0), at(h, j), at(h, j + 1)],
            DVec3::Z,
        );
        push_facing(
            &mut tris,
            &positions,
            [at(0, 0), at(0, j), at(0, j + 1)],
            -DVec3::Z,
        );
    }
    IndexedMesh {
        positions,
        triangles: tris,
    }
}

/// A closed box `[-1, 1]^2 x [-0.5, 0.5]` with a cylindrical through-hole of radius 0.5 along
/// z (genus 1, Euler characteristic 0), `segments` (clamped to 8..=2^22) vertices on each hole rim,
/// triangulated CAD-style: on the top and bottom faces every rim edge is joined to the box
/// corner facing it (long thin triangles) and four triangles join the box edges to the rim; the
/// box sides are two triangles each, and the hole wall is long thin quads split in two.
/// `4 segments + 16` faces.
pub fn cad_box_with_hole(segments: u32) -> IndexedMesh {
    let n = segments.clamp(8, 1 << 22);
    let (half_height, radius) = (0.5, 0.5);
    let corners = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]];
    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(2 * (n as usize + 4));
    // Top: corners 0..4, rim 4..4+n; bottom: the same, offset by n + 4.
    for z in [half_height, -half_height] {
        positions.extend(corners.iter().map(|c| [c[0], c[1], z]));
        for i in 0..n {
            let t = TAU * i as f64 / n as f64;
            positions.push([radius * t.cos(), radius * t.sin(), z]);
        }
    }
    let layer = n + 4;
    let rim = |i: u32| 4 + i % n;
    // The box corner facing rim edge (i, i + 1): corner k sits at 45 + 90 k degrees and takes
    // the edges whose midpoints lie in [90 k, 90 (k + 1)).
    let sector = |i: u32| {
        let mid = TAU * ((i % n) as f64 + 0.5) / n as f64;
        ((mid / FRAC_PI_2) as u32).min(3)
    };
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity((4 * n + 16) as usize);
    for (off, up) in [(0, DVec3::Z), (layer, -DVec3::Z)] {
        for i in 0..n {
            let k = sector(i);
            push_facing(
                &mut tris,
                &positions,
                [off + rim(i), off + rim(i + 1), off + k],
                up,
            );
            let before = sector(i + n - 1);
            if before != k {
                push_facing(
                    &mut tris,
                    &positions,
                    [off + before, off + k, off + rim(i)],
                    up,
                );
            }
        }
    }
    for k in 0..4u32 {
        let l = (k + 1) % 4;
        let (a, b) = (corners[k as usize], corners[l as usize]);
        let out = DVec3::new(a[0] + b[0], a[1] + b[1], 0.0);
        let (ta, tb, ba, bb) = (k, l, layer + k, layer + l);
        push_facing(&mut tris, &positions, [ta, ba, bb], out);
        push_facing(&mut tris, &positions, [ta, bb, tb], out);
    }
    for i in 0..n {
        let mid = TAU * (i as f64 + 0.5) / n as f64;
        let inward = -DVec3::new(mid.cos(), mid.sin(), 0.0);
        let (ta, tb, ba, bb) = (rim(i), rim(i + 1), layer + rim(i), layer + rim(i + 1));
        push_facing(&mut tris, &positions, [ta, ba, bb], inward);
        push_facing(&mut tris, &positions, [ta, bb, tb], inward);
    }
    IndexedMesh {
        positions,
        triangles: tris,
    }
}
