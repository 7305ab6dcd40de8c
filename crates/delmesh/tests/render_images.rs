//! Renderer checks by image statistics: coverage, red exactly for NLD edges, isolines,
//! determinism, layout of comparisons, PNG round trip and bad input.

mod heat_support;

use delmesh::error::IndexError;
use delmesh::heat::{heat_distance, HeatOptions, Source};
use delmesh::render::{render, render_compare, Image, RenderError, RenderOptions, NLD_RED};
use delmesh::IndexedMesh;
use heat_support::{flip_edges, icosphere};

fn small(opts: RenderOptions) -> RenderOptions {
    RenderOptions {
        size: (240, 200),
        ..opts
    }
}

fn count(img: &Image, f: impl Fn([u8; 3]) -> bool) -> usize {
    img.pixels().filter(|&p| f(p)).count()
}

fn is_white(p: [u8; 3]) -> bool {
    p == [255, 255, 255]
}

fn is_black(p: [u8; 3]) -> bool {
    p == [0, 0, 0]
}

/// Dark runs along the middle row: how many isolines that row crosses.
fn dark_runs_in_row(img: &Image, y: u32) -> usize {
    let mut runs = 0;
    let mut inside = false;
    for x in 0..img.width {
        let dark = img.pixel(x, y).is_some_and(is_black);
        if dark && !inside {
            runs += 1;
        }
        inside = dark;
    }
    runs
}

#[test]
fn a_sphere_covers_a_disc_of_the_expected_size() {
    let img = render(&icosphere(3, 1.0), &small(RenderOptions::default())).expect("render");
    assert_eq!((img.width, img.height), (240, 200));
    assert_eq!(img.rgb.len(), 240 * 200 * 3);
    let covered = count(&img, |p| !is_white(p)) as f64;
    // The sphere fills 88% of the 200-pixel height: a disc of diameter 176 px.
    let disc = std::f64::consts::PI * 88.0 * 88.0;
    println!("covered {covered} pixels, disc {disc:.0}");
    assert!(
        covered > 0.9 * disc && covered < 1.05 * disc,
        "{covered} vs {disc}"
    );
    // The disc is centred: the corners are background, the centre is not.
    assert!(is_white(img.pixel(0, 0).expect("in")));
    assert!(!is_white(img.pixel(120, 100).expect("in")));
}

#[test]
fn red_appears_exactly_when_there_are_nld_edges() {
    let opts = small(RenderOptions {
        highlight_nld: true,
        wireframe: true,
        ..RenderOptions::default()
    });
    let delaunay = icosphere(3, 1.0);
    let img = render(&delaunay, &opts).expect("render");
    assert_eq!(count(&img, |p| p == NLD_RED), 0);
    let (flipped, n) = flip_edges(&delaunay, 60);
    assert_eq!(n, 60);
    let img = render(&flipped, &opts).expect("render");
    let red = count(&img, |p| p == NLD_RED);
    println!("{red} red pixels for 60 flipped edges");
    assert!(red > 60, "{red}");
    // Without the option no red is drawn, even with a scalar and isolines.
    let z: Vec<f64> = flipped.positions.iter().map(|p| p[1]).collect();
    let plain = render(
        &flipped,
        &RenderOptions {
            highlight_nld: false,
            scalar: Some(z),
            isolines: 8,
            title: Some("no red".into()),
            ..opts
        },
    )
    .expect("render");
    assert_eq!(count(&plain, |p| p == NLD_RED), 0);
}

#[test]
fn isolines_grow_with_their_number() {
    let mesh = icosphere(4, 1.0);
    let d = heat_distance(&mesh, &[Source::Vertex(0)], &HeatOptions::default()).expect("heat");
    let mut last_black = 0;
    let mut last_runs = 0;
    for n in [0usize, 3, 8, 16] {
        let img = render(
            &mesh,
            &RenderOptions {
                size: (300, 300),
                view: (0.0, 0.0),
                scalar: Some(d.clone()),
                isolines: n,
                smooth: true,
                ..RenderOptions::default()
            },
        )
        .expect("render");
        let black = count(&img, is_black);
        let runs = dark_runs_in_row(&img, 150);
        println!("{n} isolines: {black} black pixels, {runs} dark runs on the middle row");
        if n > 0 {
            assert!(black > last_black, "{n}: {black} <= {last_black}");
            assert!(runs > last_runs, "{n}: {runs} <= {last_runs}");
        }
        last_black = black;
        last_runs = runs;
    }
}

/// A fixed scalar range puts the isolines at its levels: its own min and max give the same
/// picture as none; twice the max leaves the upper half of the levels off the surface; a
/// bad range is refused.
#[test]
fn a_scalar_range_fixes_the_legend_and_the_isolines() {
    let mesh = icosphere(4, 1.0);
    let d = heat_distance(&mesh, &[Source::Vertex(0)], &HeatOptions::default()).expect("heat");
    let (lo, hi) = delmesh::render::finite_range(&d).expect("finite values");
    let draw = |scalar_range| {
        render(
            &mesh,
            &RenderOptions {
                size: (300, 300),
                view: (0.0, 0.0),
                scalar: Some(d.clone()),
                scalar_range,
                isolines: 9,
                smooth: true,
                ..RenderOptions::default()
            },
        )
    };
    let own = draw(None).expect("render");
    assert_eq!(draw(Some((lo, hi))).expect("render").rgb, own.rgb);
    let wide = draw(Some((lo, 2.0 * hi))).expect("render");
    let (runs_own, runs_wide) = (dark_runs_in_row(&own, 150), dark_runs_in_row(&wide, 150));
    assert!(runs_wide < runs_own, "{runs_wide} >= {runs_own}");
    for bad in [(1.0, 0.0), (f64::NAN, 1.0), (0.0, f64::INFINITY)] {
        assert!(matches!(
            draw(Some(bad)),
            Err(RenderError::InvalidScalarRange { .. })
        ));
    }
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    let (mesh, _) = flip_edges(&icosphere(3, 1.0), 20);
    let z: Vec<f64> = mesh.positions.iter().map(|p| p[0] + p[2]).collect();
    let opts = small(RenderOptions {
        scalar: Some(z),
        isolines: 5,
        wireframe: true,
        highlight_nld: true,
        smooth: true,
        title: Some("same".into()),
        ..RenderOptions::default()
    });
    let a = render(&mesh, &opts)
        .expect("render")
        .encode_png()
        .expect("png");
    let b = render(&mesh, &opts)
        .expect("render")
        .encode_png()
        .expect("png");
    assert_eq!(a, b);
    let flat = render(
        &mesh,
        &RenderOptions {
            smooth: false,
            ..opts
        },
    )
    .expect("render")
    .encode_png()
    .expect("png");
    assert_ne!(a, flat);
}

#[test]
fn a_comparison_is_as_wide_as_its_panels() {
    let a = icosphere(2, 1.0);
    let (b, _) = flip_edges(&a, 10);
    let oa = small(RenderOptions::default());
    let ob = RenderOptions {
        size: (180, 260),
        highlight_nld: true,
        ..RenderOptions::default()
    };
    let img = render_compare(&[(&a, &oa, Some("Delaunay")), (&b, &ob, Some("flipped"))])
        .expect("compare");
    assert_eq!(img.width, 240 + 180);
    assert!(img.height > 260, "caption strip below the tallest panel");
    assert!(count(&img, |p| p == NLD_RED) > 0);
    let bare = render_compare(&[(&a, &oa, None)]).expect("compare");
    assert_eq!((bare.width, bare.height), (240, 200));
    assert!(matches!(render_compare(&[]), Err(RenderError::NoPanels)));
}

#[test]
fn a_title_and_a_legend_are_drawn() {
    let mesh = icosphere(2, 1.0);
    let plain = render(&mesh, &small(RenderOptions::default())).expect("render");
    let titled = render(
        &mesh,
        &small(RenderOptions {
            title: Some("Heat 0.5".into()),
            ..RenderOptions::default()
        }),
    )
    .expect("render");
    let top_ink = |img: &Image| {
        (0..12)
            .flat_map(|y| (0..240).map(move |x| (x, y)))
            .filter(|&(x, y)| img.pixel(x, y).is_some_and(is_black))
            .count()
    };
    assert_eq!(top_ink(&plain), 0);
    assert!(top_ink(&titled) > 20);
    let y: Vec<f64> = mesh.positions.iter().map(|p| p[1]).collect();
    let legend = render(
        &mesh,
        &small(RenderOptions {
            scalar: Some(y),
            ..RenderOptions::default()
        }),
    )
    .expect("render");
    // The legend bar's top is viridis' yellow end, at the right of the image.
    let yellow = count(&legend, |p| p[0] > 240 && p[1] > 220 && p[2] < 60);
    assert!(yellow > 10, "{yellow}");
}

#[test]
fn png_files_are_written_atomically_and_not_clobbered() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("sphere.png");
    let img = render(&icosphere(2, 1.0), &small(RenderOptions::default())).expect("render");
    img.write_png(&path, false).expect("write");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&path).expect("meta").permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{mode:o}");
    }
    let bytes = std::fs::read(&path).expect("read");
    assert_eq!(bytes, img.encode_png().expect("png"));
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().expect("decode");
    assert_eq!((reader.info().width, reader.info().height), (240, 200));
    assert!(matches!(
        img.write_png(&path, false),
        Err(RenderError::Exists { .. })
    ));
    img.write_png(&path, true).expect("overwrite");
    // Only the PNG is left in the directory: no temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
    let missing = dir.path().join("no/such/dir/x.png");
    assert!(matches!(
        img.write_png(&missing, false),
        Err(RenderError::Io { .. })
    ));
}

#[test]
fn bad_input_is_rejected() {
    let mesh = icosphere(1, 1.0);
    let opts = RenderOptions::default();
    assert!(matches!(
        render(&IndexedMesh::default(), &opts),
        Err(RenderError::EmptyMesh)
    ));
    assert!(matches!(
        render(
            &mesh,
            &RenderOptions {
                size: (0, 10),
                ..opts.clone()
            }
        ),
        Err(RenderError::InvalidSize { .. })
    ));
    assert!(matches!(
        render(
            &mesh,
            &RenderOptions {
                size: (100_000, 10),
                ..opts.clone()
            }
        ),
        Err(RenderError::InvalidSize { .. })
    ));
    assert!(matches!(
        render(
            &mesh,
            &RenderOptions {
                scalar: Some(vec![0.0; 3]),
                ..opts.clone()
            }
        ),
        Err(RenderError::ScalarLength {
            expected: 42,
            got: 3
        })
    ));
    assert!(matches!(
        render(
            &mesh,
            &RenderOptions {
                view: (f64::NAN, 0.0),
                ..opts.clone()
            }
        ),
        Err(RenderError::InvalidView { .. })
    ));
    let mut bad = mesh.clone();
    bad.triangles[5] = [0, 1, 99];
    assert!(matches!(
        render(&bad, &opts),
        Err(RenderError::Input(IndexError::OutOfRange { row: 5, .. }))
    ));
    let broken = Image {
        width: 3,
        height: 3,
        rgb: vec![0; 5],
    };
    assert!(matches!(
        broken.encode_png(),
        Err(RenderError::BadImage {
            expected: 27,
            got: 5
        })
    ));
    // Infinite values (a source-free component) are drawn grey, not rejected.
    let mut s: Vec<f64> = mesh.positions.iter().map(|p| p[0]).collect();
    s[0] = f64::INFINITY;
    assert!(render(
        &mesh,
        &RenderOptions {
            scalar: Some(s),
            isolines: 4,
            ..opts
        }
    )
    .is_ok());
}

/// Writes example pictures to `$DELMESH_RENDER_OUT` when set (for looking at them).
#[test]
fn example_pictures() {
    let Ok(dir) = std::env::var("DELMESH_RENDER_OUT") else {
        eprintln!("SKIP: set DELMESH_RENDER_OUT to write example pictures");
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let mesh = icosphere(5, 1.0);
    let d = heat_distance(&mesh, &[Source::Vertex(0)], &HeatOptions::default()).expect("heat");
    let opts = RenderOptions {
        scalar: Some(d),
        isolines: 12,
        smooth: true,
        title: Some("heat distance, icosphere 5".into()),
        ..RenderOptions::default()
    };
    render(&mesh, &opts)
        .expect("render")
        .write_png(&dir.join("heat_sphere.png"), true)
        .expect("write");
    let a = icosphere(2, 1.0);
    let (b, _) = flip_edges(&a, 40);
    let o = RenderOptions {
        size: (400, 400),
        wireframe: true,
        highlight_nld: true,
        ..RenderOptions::default()
    };
    render_compare(&[(&a, &o, Some("Delaunay")), (&b, &o, Some("40 flips"))])
        .expect("compare")
        .write_png(&dir.join("compare_nld.png"), true)
        .expect("write");
}

/// 1.3M faces at 800 x 800: `cargo test --release -p delmesh --test render_images -- --ignored
/// --nocapture`.
#[test]
#[ignore = "scale check, release"]
fn scale_render_icosphere_8() {
    let (mesh, _) = flip_edges(&icosphere(8, 1.0), 2000);
    let y: Vec<f64> = mesh.positions.iter().map(|p| p[1]).collect();
    let opts = RenderOptions {
        scalar: Some(y),
        isolines: 10,
        highlight_nld: true,
        smooth: true,
        ..RenderOptions::default()
    };
    let t0 = std::time::Instant::now();
    let img = render(&mesh, &opts).expect("render");
    let t1 = t0.elapsed();
    let png = img.encode_png().expect("png");
    let t2 = t0.elapsed() - t1;
    println!(
        "render {} faces at 800 x 800: {t1:.2?}, PNG encode {t2:.2?} ({} bytes), {} red pixels",
        mesh.triangles.len(),
        png.len(),
        count(&img, |p| p == NLD_RED)
    );
    assert!(count(&img, |p| p == NLD_RED) > 0);
}
