//! The command as a user runs it: exit codes, one-line errors, atomic and protected outputs.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;

fn delmesh() -> Command {
    Command::cargo_bin("delmesh").expect("the delmesh binary is built for its tests")
}

#[path = "../../delmesh/tests/shared_support/mod.rs"]
mod shared_support;

/// Generates `kind` with about `faces` faces into `dir/name` with the command itself.
fn generated(dir: &Path, kind: &str, faces: u32, name: &str) -> PathBuf {
    let path = dir.join(name);
    delmesh()
        .args(["generate", kind, "--faces", &faces.to_string(), "-o"])
        .arg(&path)
        .assert()
        .success();
    path
}

#[test]
fn demo_runs_and_reports_the_cad_mesh() {
    delmesh()
        .arg("demo")
        .assert()
        .success()
        .stdout(predicate::str::contains("construct:").and(predicate::str::contains("NLD -> 0")));
}

#[test]
fn demo_json_has_the_documented_keys() {
    let out = delmesh().args(["demo", "--json"]).output().expect("runs");
    assert!(out.status.success());
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(all["construct"]["nld_after"], 0);
    assert_eq!(all["output"]["nld_edges"], 0);
    assert_eq!(all["simplify"]["reached"], true);
    let json = &all["input"];
    for key in [
        "vertices",
        "faces",
        "euler_characteristic",
        "boundary_loops",
        "closed",
        "nld_edges",
        "min_angle_deg",
        "volume",
        "area",
        "r",
    ] {
        assert!(json.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(
        json["euler_characteristic"], 0,
        "a box with a hole has genus 1"
    );
}

/// `delmesh inspect MESH --ref REFERENCE --json EXTRA..`, which must succeed, as JSON.
fn inspect_json(mesh: &Path, reference: &Path, extra: &[&str]) -> serde_json::Value {
    let out = delmesh()
        .arg("inspect")
        .arg(mesh)
        .arg("--ref")
        .arg(reference)
        .arg("--json")
        .args(extra)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

#[test]
fn generate_inspect_convert_round_trip() {
    let dir = tempfile::tempdir().expect("tempdir");
    let off = generated(dir.path(), "perturbed-torus", 2000, "torus.off");
    let ply = dir.path().join("torus.ply");
    delmesh()
        .arg("convert")
        .arg(&off)
        .arg("-o")
        .arg(&ply)
        .assert()
        .success();
    let json = inspect_json(&ply, &off, &[]);
    assert_eq!(json["euler_characteristic"], 0);
    assert!(json["hausdorff_rel"].as_f64().expect("number") < 1e-12);
    assert!(json["delta_r"].as_f64().expect("number") < 1e-12);
}

#[test]
fn inspect_certifies_the_hausdorff_distance_on_request() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sphere = generated(dir.path(), "icosphere", 1280, "sphere.off");
    let bumpy = generated(dir.path(), "perturbed-icosphere", 1280, "bumpy.off");
    let json = inspect_json(&bumpy, &sphere, &["--certified"]);
    let num = |k: &str| json[k].as_f64().unwrap_or_else(|| panic!("{k} in {json}"));
    assert_eq!(json["hausdorff_certified_converged"], true);
    let (lower, upper) = (
        num("hausdorff_certified_lower"),
        num("hausdorff_certified_upper"),
    );
    assert!(
        lower > 0.0 && lower <= upper && upper <= lower * 1.001 + 1e-15,
        "{json}"
    );
    // The sampled estimate is a distance that was measured: never above the certified bound.
    assert!(num("hausdorff") <= upper * (1.0 + 1e-12), "{json}");
    let text = delmesh()
        .arg("inspect")
        .arg(&bumpy)
        .arg("--ref")
        .arg(&sphere)
        .arg("--certified")
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("certified Hausdorff: between"), "{text}");
    // Without a reference there is nothing to certify: a usage error.
    delmesh()
        .arg("inspect")
        .arg(&bumpy)
        .arg("--certified")
        .assert()
        .code(2);
}

#[test]
fn outputs_are_never_clobbered() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s.obj");
    let generate = |extra: &[&str]| {
        let mut cmd = delmesh();
        cmd.args(["generate", "icosphere", "--faces", "80", "-o"])
            .arg(&out)
            .args(extra);
        cmd.assert()
    };
    generate(&[]).success();
    let before = fs::read(&out).expect("written");
    generate(&[])
        .failure()
        .stderr(predicate::str::contains("s.obj"));
    assert_eq!(fs::read(&out).expect("still there"), before);
    generate(&["--force"]).success();
    // Converting a file onto itself is refused even with --force.
    delmesh()
        .arg("convert")
        .arg(&out)
        .arg("-o")
        .arg(&out)
        .arg("--force")
        .assert()
        .failure();
    assert_eq!(fs::read(&out).expect("still there"), before);
}

#[test]
fn bad_inputs_give_one_line_and_a_non_zero_exit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases: [(&str, &[u8]); 4] = [
        ("empty.off", b""),
        ("garbage.ply", b"\x00\x01\x02 this is not a ply file"),
        ("badindex.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n"),
        ("nan.off", b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        fs::write(&path, bytes).expect("write");
        let out = delmesh().arg("inspect").arg(&path).output().expect("runs");
        assert_eq!(out.status.code(), Some(1), "{name}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(name), "{name}: {stderr}");
    }
    delmesh().args(["inspect", "missing.off"]).assert().code(1);
    delmesh()
        .args(["inspect", "mesh.xyz"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("xyz"));
    delmesh()
        .args(["generate", "teapot", "-o", "t.obj"])
        .assert()
        .code(1);
    delmesh().arg("frobnicate").assert().code(2);
    // Sizes beyond what a command makes: refused at once, not clamped or run for minutes.
    delmesh()
        .args([
            "generate",
            "icosphere",
            "--faces",
            "1000000000",
            "-o",
            "big.off",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("at most 20000000"));
    delmesh()
        .args(["demo", "--faces", "1000000000"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("at most 2000000"));
}

/// Writes `text` as `name` and runs each of `commands` on it (the subcommand, then its
/// arguments after the file): each exits 1 with one error line naming the file and holding
/// every one of `words` (any other line is a note about the same file), and writes nothing.
fn assert_refused_in_one_line(name: &str, text: &str, commands: &[&[&str]], words: &[&str]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join(name);
    fs::write(&path, text).expect("write");
    for args in commands {
        let out = delmesh()
            .args(&args[..1])
            .arg(&path)
            .args(&args[1..])
            .current_dir(dir.path())
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let (errors, notes): (Vec<_>, Vec<_>) =
            stderr.lines().partition(|l| l.starts_with("delmesh:"));
        assert_eq!(errors.len(), 1, "{stderr}");
        assert!(errors[0].contains(name), "{stderr}");
        assert!(words.iter().all(|w| errors[0].contains(w)), "{stderr}");
        assert!(notes.iter().all(|l| l.contains(name)), "{stderr}");
    }
    assert!(!dir.path().join("x.off").exists());
}

#[test]
fn a_huge_mesh_file_is_refused_in_one_line() {
    let text = "OFF\n4 4 0\n0 0 0\n1e200 0 0\n0 1e200 0\n0 0 1e200\n\
                3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let commands: [&[&str]; 2] = [&["inspect"], &["simplify", "--ratio", "0.5", "-o", "x.off"]];
    assert_refused_in_one_line("huge.off", text, &commands, &["rescale"]);
}

#[test]
fn a_mesh_without_area_is_refused_in_one_line_naming_the_file() {
    let text = "OFF\n4 2 0\n0 0 0\n1 0 0\n2 0 0\n3 0 0\n3 0 1 2\n3 1 3 2\n";
    let commands: [&[&str]; 2] = [
        &["construct", "-o", "x.off"],
        &["simplify", "--ratio", "0.5", "-o", "x.off"],
    ];
    assert_refused_in_one_line("line.off", text, &commands, &["no area"]);
}

#[test]
fn every_output_is_checked_before_the_run_and_none_is_left_on_failure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "icosphere", 320, "in.off");
    let existing = dir.path().join("existing.json");
    fs::write(&existing, "{}").expect("write");
    let simplify = |args: &[&str]| {
        let mut cmd = delmesh();
        cmd.current_dir(dir.path())
            .args(["simplify", "in.off", "--ratio", "0.5"])
            .args(args);
        cmd.output().expect("runs")
    };
    // (arguments, what the one-line error names)
    let cases: [(&[&str], &str); 7] = [
        (
            &["-o", "a.obj", "--json", "a.obj", "--force"],
            "two outputs",
        ),
        (&["-o", "b.off", "--trace", "./b.off"], "two outputs"),
        (&["-o", "c.off", "--trace", "nodir/t.csv"], "does not exist"),
        (&["-o", "d.off", "--json", "nodir/r.json"], "does not exist"),
        (&["-o", "e.off", "--json", "existing.json"], "--force"),
        (
            &["-o", "f.off", "--json", "in.off", "--force"],
            "input file",
        ),
        (&["-o", "nodir/g.off"], "does not exist"),
    ];
    let before = fs::read(&input).expect("input");
    for (args, named) in cases {
        let out = simplify(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
        assert!(!dir.path().join(args[1]).exists(), "{args:?}: output left");
    }
    assert_eq!(fs::read(&input).expect("input"), before, "input untouched");
    assert_eq!(fs::read(&existing).expect("kept"), b"{}");
    // The mesh, the trace and the report all land when all can.
    let out = simplify(&["-o", "ok.off", "--trace", "ok.csv", "--json", "ok.json"]);
    assert!(out.status.success());
    for name in ["ok.off", "ok.csv", "ok.json"] {
        assert!(dir.path().join(name).exists(), "{name}");
    }
    let names: Vec<String> = fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with(".tmp")),
        "no temporary file left: {names:?}"
    );
}

/// Ctrl-C while the outputs are being put in place: the mesh goes to a named pipe that nobody
/// reads, so the run waits there with the report already staged as a temporary sibling. The
/// interrupt must remove that file, say so in one line and exit with 130 (before the handler
/// the `.tmp` file stayed).
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_temporary_file() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "icosphere", 320, "in.off");
    let pipe = dir.path().join("mesh.ply");
    let made = std::process::Command::new("mkfifo").arg(&pipe).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("SKIP: mkfifo is not available");
        return;
    }
    let temporaries = || -> Vec<String> {
        fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".tmp"))
            .collect()
    };
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("delmesh"))
        .arg("construct")
        .arg(&input)
        .arg("-o")
        .arg(&pipe)
        .arg("--json")
        .arg(dir.path().join("report.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let start = Instant::now();
    while temporaries().is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the report was never staged"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = child.wait_with_output().expect("waits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_eq!(temporaries(), Vec::<String>::new(), "temporary file left");
    assert!(!dir.path().join("report.json").exists());
}

#[test]
fn argument_errors_are_one_line_in_the_commands_terms() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "icosphere", 80, "in.off");
    // (arguments after `simplify in.off -o out.off`, exit code, what the line says); values
    // out of range are bad arguments too (2), as the README says.
    let cases: [(&[&str], i32, &str); 5] = [
        (&[], 2, "--ratio"),
        (
            &["--ratio", "0.5", "--vertices", "3"],
            2,
            "cannot be used with",
        ),
        (&["--ratio", "-1"], 2, "--ratio: -1 is not in [0, 1]"),
        (
            &["--ratio", "0.5", "--feature-angle", "-10"],
            2,
            "--feature-angle: -10",
        ),
        (
            &["--ratio", "0.5", "--max-hausdorff", "-1"],
            2,
            "--max-hausdorff",
        ),
    ];
    for (args, code, says) in cases {
        let out = delmesh()
            .arg("simplify")
            .arg(&input)
            .args(["-o"])
            .arg(dir.path().join("out.off"))
            .args(args)
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    assert!(!dir.path().join("out.off").exists());
}

/// Writes to `path` (OFF) `copies` of the library's icosahedron, the k-th moved by 5k along x,
/// after `unused` vertices that no face uses; returns the arrays written.
fn icosahedra_file(path: &Path, copies: usize, unused: usize) -> delmesh::IndexedMesh {
    let one = delmesh::generate::icosphere(0);
    let mut mesh = delmesh::IndexedMesh {
        positions: vec![[5.0, 5.0, 5.0]; unused],
        triangles: Vec::new(),
    };
    for k in 0..copies {
        let o = mesh.positions.len() as u32;
        let dx = 5.0 * k as f64;
        mesh.positions
            .extend(one.positions.iter().map(|p| [p[0] + dx, p[1], p[2]]));
        mesh.triangles
            .extend(one.triangles.iter().map(|t| t.map(|v| v + o)));
    }
    delmesh::io::write_mesh(path, &mesh, &Default::default()).expect("written");
    mesh
}

#[test]
fn heat_sources_and_the_csv_use_the_files_vertex_numbers() {
    // An icosahedron after an unused vertex 0: reading drops it, which renumbers the rest.
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("unused.off");
    let mesh = icosahedra_file(&path, 1, 1);
    let csv = dir.path().join("d.csv");
    delmesh()
        .arg("heat")
        .arg(&path)
        .args(["--source", "2", "-o"])
        .arg(&csv)
        .assert()
        .success();
    let rows: Vec<Vec<f64>> = fs::read_to_string(&csv)
        .expect("csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 12);
    // Each row's vertex is the file's: its position is that file vertex's. The row of file
    // vertex 2 is the source, and the farthest row its antipode.
    for r in &rows {
        assert_eq!(&r[1..4], &mesh.positions[r[0] as usize][..], "{r:?}");
    }
    let source = rows.iter().find(|r| r[0] == 2.0).expect("source row");
    assert!(source[4].abs() < 1e-9, "{source:?}");
    let far = rows
        .iter()
        .max_by(|a, b| a[4].total_cmp(&b[4]))
        .expect("rows");
    let p = mesh.positions[2];
    assert_eq!(&far[1..4], &[-p[0], -p[1], -p[2]], "{rows:?}");
    // The dropped vertex and a missing one: one line naming the file.
    for (v, says) in [("0", "used by no face"), ("13", "has 13 vertices")] {
        let out = delmesh()
            .arg("heat")
            .arg(&path)
            .args(["--source", v, "-o"])
            .arg(dir.path().join("e.csv"))
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.trim_end().lines().last().unwrap_or_default();
        assert!(
            last.contains("unused.off") && last.contains(says),
            "{stderr}"
        );
    }
}

#[test]
fn heat_options_and_unreachable_vertices_are_told_in_one_line() {
    // Two icosahedra apart: the second has no source.
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("two.off");
    icosahedra_file(&path, 2, 0);
    let heat = |args: &[&str], out: &str| {
        delmesh()
            .arg("heat")
            .arg(&path)
            .args(args)
            .arg("-o")
            .arg(dir.path().join(out))
            .output()
            .expect("runs")
    };
    let one_line = |out: &std::process::Output, says: &str| {
        let stderr = String::from_utf8_lossy(&out.stderr);
        // 2 for an argument out of range (the line starts with it), 1 for the file's problems.
        let code = if stderr.starts_with("delmesh: --") {
            2
        } else {
            1
        };
        assert_eq!(out.status.code(), Some(code), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(says), "{stderr}");
    };
    one_line(
        &heat(&["--source", "0"], "d.ply"),
        "12 vertices are in components without a source",
    );
    assert!(!dir.path().join("d.ply").exists());
    let out = heat(&["--source", "0"], "d.csv");
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("12 in components without a source"));
    let csv = fs::read_to_string(dir.path().join("d.csv")).expect("csv");
    assert_eq!(csv.lines().filter(|l| l.ends_with(",inf")).count(), 12);
    one_line(
        &heat(&["--source", "0", "--t-coef", "1e300"], "e.csv"),
        "--t-coef 1e300: must be in",
    );
    one_line(
        &heat(&["--source-point", "1e308,0,0"], "e.csv"),
        "two.off: the point",
    );
    one_line(
        &delmesh()
            .arg("render")
            .arg(&path)
            .arg("-o")
            .arg(dir.path().join("pic.jpg"))
            .output()
            .expect("runs"),
        "name it .png",
    );
    // Negative coordinates are values, not flags.
    assert!(heat(&["--source-point", "-1,0,0"], "f.csv")
        .status
        .success());
    delmesh()
        .arg("render")
        .arg(&path)
        .args(["--view", "-30,20", "--size", "64,64", "-o"])
        .arg(dir.path().join("v.png"))
        .assert()
        .success();
}

#[test]
fn every_shared_mesh_inspects() {
    let Some(dir) = shared_support::meshes_dir() else {
        return;
    };
    for name in shared_support::mesh_names(&dir) {
        delmesh()
            .arg("inspect")
            .arg(dir.join(name))
            .assert()
            .success();
    }
}

#[test]
fn construct_heat_and_render_chain() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "perturbed-icosphere", 1500, "sphere.off");
    let output = dir.path().join("delaunay.obj");
    let report = dir.path().join("report.json");
    delmesh()
        .arg("construct")
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .arg("--json")
        .arg(&report)
        .assert()
        .success()
        .stdout(predicate::str::contains("NLD -> 0"));
    let json: serde_json::Value =
        serde_json::from_slice(&fs::read(&report).expect("report written")).expect("JSON");
    assert_eq!(json["nld_after"], 0);
    let out = delmesh()
        .arg("inspect")
        .arg(&output)
        .arg("--json")
        .output()
        .expect("runs");
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(m["nld_edges"], 0, "construction output has no NLD edge");

    let csv = dir.path().join("d.csv");
    delmesh()
        .arg("heat")
        .arg(&output)
        .args(["--source", "0", "-o"])
        .arg(&csv)
        .assert()
        .success();
    let text = fs::read_to_string(&csv).expect("csv");
    assert_eq!(
        text.lines().count(),
        1 + m["vertices"].as_u64().expect("count") as usize
    );
    let ply = dir.path().join("d.ply");
    delmesh()
        .arg("heat")
        .arg(&output)
        .args(["--source-point", "0,0,1", "-o"])
        .arg(&ply)
        .assert()
        .success();
    let png = dir.path().join("pic.png");
    delmesh()
        .arg("render")
        .arg(&input)
        .arg("--compare")
        .arg(&output)
        .args([
            "--heat-source",
            "0",
            "--isolines",
            "8",
            "--highlight-nld",
            "--size",
            "200,200",
            "-o",
        ])
        .arg(&png)
        .assert()
        .success();
    assert_eq!(&fs::read(&png).expect("png")[..4], b"\x89PNG");
    let png2 = dir.path().join("scalar.png");
    delmesh()
        .arg("render")
        .arg(&output)
        .arg("--scalar")
        .arg(&csv)
        .args(["--isolines", "5", "-o"])
        .arg(&png2)
        .assert()
        .success();
    // Bad requests: no source, a source out of range, a scalar of the wrong length.
    delmesh()
        .arg("heat")
        .arg(&output)
        .arg("-o")
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(1);
    delmesh()
        .arg("heat")
        .arg(&output)
        .args(["--source", "999999", "-o"])
        .arg(dir.path().join("y.csv"))
        .assert()
        .code(1);
    delmesh()
        .arg("render")
        .arg(&input)
        .arg("--scalar")
        .arg(&csv)
        .arg("-o")
        .arg(dir.path().join("z.png"))
        .assert()
        .code(1);
}

/// With --compare, --scalar is given once per mesh (a single one colours the first only).
#[test]
fn render_compare_takes_a_scalar_per_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sphere = generated(dir.path(), "uv-sphere", 600, "sphere.off");
    let torus = generated(dir.path(), "torus", 600, "torus.off");
    for (mesh, csv) in [(&sphere, "sphere.csv"), (&torus, "torus.csv")] {
        delmesh()
            .arg("heat")
            .arg(mesh)
            .args(["--source", "0", "-o", csv])
            .current_dir(dir.path())
            .assert()
            .success();
    }
    let render = |scalars: &[&str], png: &str| {
        let mut cmd = delmesh();
        cmd.current_dir(dir.path())
            .args(["render", "sphere.off", "--compare", "torus.off"]);
        for s in scalars {
            cmd.args(["--scalar", s]);
        }
        cmd.args(["--size", "120,120", "-o", png])
            .output()
            .expect("runs")
    };
    assert!(render(&["sphere.csv"], "one.png").status.success());
    assert!(render(&["sphere.csv", "torus.csv"], "two.png")
        .status
        .success());
    let (one, two) = (
        fs::read(dir.path().join("one.png")).expect("png"),
        fs::read(dir.path().join("two.png")).expect("png"),
    );
    assert_ne!(one, two, "the torus's scalar changed nothing");
    // Each file is checked against its own mesh, and the count against the meshes.
    let swapped = render(&["torus.csv", "sphere.csv"], "x.png");
    assert_eq!(swapped.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&swapped.stderr).contains("torus.csv"));
    let mut cmd = delmesh();
    let three = cmd
        .current_dir(dir.path())
        .args([
            "render",
            "sphere.off",
            "--compare",
            "torus.off",
            "torus.off",
        ])
        .args([
            "--scalar",
            "sphere.csv",
            "--scalar",
            "torus.csv",
            "-o",
            "y.png",
        ])
        .output()
        .expect("runs");
    assert_eq!(three.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&three.stderr).contains("2 files for 3 meshes"));
    assert!(!dir.path().join("x.png").exists() && !dir.path().join("y.png").exists());
}

#[test]
fn simplify_meets_the_target_and_writes_trace_and_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "perturbed-torus", 2000, "torus.off");
    let output = dir.path().join("small.ply");
    let trace = dir.path().join("trace.csv");
    let report = dir.path().join("report.json");
    delmesh()
        .arg("simplify")
        .arg(&input)
        .args(["--ratio", "0.5", "-o"])
        .arg(&output)
        .arg("--trace")
        .arg(&trace)
        .arg("--json")
        .arg(&report)
        .assert()
        .success();
    let json: serde_json::Value =
        serde_json::from_slice(&fs::read(&report).expect("report")).expect("JSON");
    assert_eq!(json["reached"], true);
    let out = delmesh()
        .arg("inspect")
        .arg(&output)
        .arg("--json")
        .output()
        .expect("runs");
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(m["vertices"], json["target"]);
    assert_eq!(m["nld_edges"], 0);
    assert_eq!(m["euler_characteristic"], 0);
    let rows = fs::read_to_string(&trace).expect("trace");
    assert!(rows.starts_with("step,vertices,nld_edges\n") && rows.lines().count() >= 3);
    assert!(json["fit_moved"].as_u64().is_some_and(|n| n > 0), "{json}");
    // The input at 50% with one more flag: the report.
    let simplify_half_with = |flag: &str, name: &str| -> serde_json::Value {
        let report = dir.path().join(format!("{name}.json"));
        delmesh()
            .arg("simplify")
            .arg(&input)
            .args(["--ratio", "0.5", flag, "-o"])
            .arg(dir.path().join(format!("{name}.off")))
            .arg("--json")
            .arg(&report)
            .assert()
            .success();
        serde_json::from_slice(&fs::read(&report).expect("report")).expect("JSON")
    };
    // --no-fit: no vertex leaves its input position.
    let plain = simplify_half_with("--no-fit", "plain");
    assert_eq!(plain["fit_moved"], 0);
    assert_eq!(plain["reached"], true);
    // --no-relax: the relaxation moves nothing and reports so.
    let unrelaxed = simplify_half_with("--no-relax", "unrelaxed");
    assert_eq!(unrelaxed["relax_moved"], 0);
    assert_eq!(
        unrelaxed["relax_min_angle_before_deg"],
        unrelaxed["relax_min_angle_after_deg"]
    );
    assert!(json["relax_ms"].as_f64().is_some(), "{json}");
    // --no-exchange: no exchange is made and the report says so.
    let unexchanged = simplify_half_with("--no-exchange", "unexchanged");
    assert_eq!(unexchanged["exchanges"], 0);
    assert_eq!(unexchanged["reached"], true);
    assert!(json["exchanges"].as_u64().is_some(), "{json}");
    // --no-polish: the peak polish moves nothing and reports so.
    let unpolished = simplify_half_with("--no-polish", "unpolished");
    assert_eq!(unpolished["polish_moved"], 0);
    assert_eq!(unpolished["reached"], true);
    assert!(json["polish_moved"].as_u64().is_some(), "{json}");
    assert!(json["polish_ms"].as_f64().is_some(), "{json}");
    // Neither or both of --vertices and --ratio is a usage error.
    delmesh()
        .arg("simplify")
        .arg(&input)
        .arg("-o")
        .arg(dir.path().join("x.obj"))
        .assert()
        .code(2);
    // An out-of-range angle floor: one line naming the option, no output written.
    let refused = dir.path().join("floor.off");
    delmesh()
        .arg("simplify")
        .arg(&input)
        .args(["--ratio", "0.5", "--min-angle", "45", "-o"])
        .arg(&refused)
        .assert()
        .failure()
        .stderr(predicates::str::contains("--min-angle"));
    assert!(!refused.exists());
}

#[test]
fn simplify_unlock_boundary_goes_below_the_boundary_count() {
    // A flat 6 x 6 grid of squares: 49 vertices, 24 of them on the boundary.
    let dir = tempfile::tempdir().expect("tempdir");
    let n = 6;
    let mut off = format!("OFF\n{} {} 0\n", (n + 1) * (n + 1), 2 * n * n);
    for j in 0..=n {
        for i in 0..=n {
            off += &format!("{i} {j} 0\n");
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            off += &format!("3 {a} {b} {c}\n3 {a} {c} {d}\n");
        }
    }
    let input = dir.path().join("grid.off");
    fs::write(&input, off).expect("write");
    let run = |extra: &[&str], name: &str| -> serde_json::Value {
        let report = dir.path().join(format!("{name}.json"));
        delmesh()
            .arg("simplify")
            .arg(&input)
            .args(["--vertices", "10", "-o"])
            .arg(dir.path().join(format!("{name}.off")))
            .args(extra)
            .arg("--json")
            .arg(&report)
            .assert()
            .success();
        serde_json::from_slice(&fs::read(&report).expect("report")).expect("JSON")
    };
    let locked = run(&[], "locked");
    assert_eq!(locked["reached"], false, "{locked}");
    let free = run(&["--unlock-boundary"], "free");
    assert_eq!(free["reached"], true, "{free}");
    assert_eq!(free["vertices_out"], 10);
    assert_eq!(free["nld_after"], 0);
}

/// Binary STL stores single precision: the rounding made one edge of the bunny's construction
/// NLD and two of the knight's (their `f64` outputs are Delaunay); the written files are
/// mended (`delaunay::round_to_f32`) and read back Delaunay.
#[test]
fn binary_stl_outputs_stay_delaunay() {
    let Some(meshes) = shared_support::meshes_dir() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    for name in ["bunny.off", "decimated-knight.off"] {
        let output = dir.path().join(format!("{name}.stl"));
        delmesh()
            .arg("construct")
            .arg(meshes.join(name))
            .arg("-o")
            .arg(&output)
            .assert()
            .success()
            .stderr(predicate::str::contains("warning").not());
        delmesh()
            .arg("inspect")
            .arg(&output)
            .assert()
            .success()
            .stdout(predicate::str::contains("NLD edges: 0 "));
    }
}

/// Found by a sweep of the command line: a directory as `--json` was noticed only after the
/// mesh had been put in place; a heat error under `render --compare` named no file; a size of
/// 0 exited 1 like a bad file.
#[test]
fn a_directory_output_is_refused_first_and_render_names_the_bad_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "icosphere", 200, "in.off");
    fs::create_dir(dir.path().join("r.json")).expect("mkdir");
    let out = dir.path().join("out.off");
    delmesh()
        .arg("simplify")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(["--ratio", "0.5", "--force", "--json"])
        .arg(dir.path().join("r.json"))
        .assert()
        .code(1)
        .stderr(predicate::str::contains("r.json: is a directory"));
    assert!(!out.exists(), "no output of a failed run");
    // A tetrahedron with a zero-area triangle, drawn beside a good mesh with heat.
    let bad = dir.path().join("flat.off");
    fs::write(
        &bad,
        "OFF\n5 6 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0.5 0.5 0\n3 0 2 4\n3 0 4 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 1 4 2\n",
    )
    .expect("write");
    delmesh()
        .arg("render")
        .arg(&input)
        .arg("--compare")
        .arg(&bad)
        .args(["--heat-source", "0", "-o"])
        .arg(dir.path().join("p.png"))
        .assert()
        .code(1)
        .stderr(predicate::str::contains("flat.off: triangle"));
    delmesh()
        .arg("render")
        .arg(&input)
        .args(["--size", "0,10", "-o"])
        .arg(dir.path().join("p.png"))
        .assert()
        .code(2)
        .stderr(predicate::str::starts_with("delmesh: --size 0,10"));
    assert!(!dir.path().join("p.png").exists());
}

/// `construct IN -o OUT.stl --json R`: the exit code, the report, and the NLD edges that
/// `inspect` counts in the written file.
fn construct_to_binary_stl(dir: &Path, input: &Path) -> (Option<i32>, serde_json::Value, u64) {
    let (out, json) = (dir.join("out.stl"), dir.join("r.json"));
    let run = delmesh()
        .arg("construct")
        .arg(input)
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .arg(&json)
        .output()
        .expect("runs");
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&json).expect("report")).expect("json");
    let inspected = delmesh()
        .arg("inspect")
        .arg(&out)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(inspected.status.success());
    let metrics: serde_json::Value =
        serde_json::from_slice(&inspected.stdout).expect("json on stdout");
    let in_file = metrics["nld_edges"].as_u64().expect("nld_edges");
    (run.status.code(), report, in_file)
}

/// A UV sphere's quads are all cocircular, and after the rounding the edges between them
/// are tilted by 1e-6 rad, too much for the flat-face flip: 131 edges were left NLD. Flipped
/// within the rounding's own distance, none is.
#[test]
fn binary_stl_keeps_a_uv_sphere_delaunay() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = generated(dir.path(), "uv-sphere", 20000, "uv.off");
    let (code, report, in_file) = construct_to_binary_stl(dir.path(), &input);
    assert_eq!((code, in_file), (Some(0), 0), "{report}");
    assert_eq!(report["nld_after"].as_u64(), Some(0));
}

/// A CAD fan on a flat disk whose rim points near the fan's apex are 1e-6 rad apart: single
/// precision puts them on a line, and no flip or nudge mends the edge that then has a
/// straight angle. The report counts it, since the file is what the user gets, and
/// `construct` exits 3 as for any partial result (it said 0 NLD and exited 0).
#[test]
fn binary_stl_edges_left_nld_are_counted_and_partial() {
    let dir = tempfile::tempdir().expect("tempdir");
    let angles: Vec<f64> = (0..6)
        .map(|k| f64::from(k) * 1e-6)
        .chain((1..21).map(|k| f64::from(k) * 0.3))
        .collect();
    let mut text = format!("OFF\n{} {} 0\n", angles.len(), angles.len() - 2);
    for t in &angles {
        text.push_str(&format!("{:?} {:?} 0\n", t.cos(), t.sin()));
    }
    for i in 1..angles.len() - 1 {
        text.push_str(&format!("3 0 {i} {}\n", i + 1));
    }
    let input = dir.path().join("fan.off");
    fs::write(&input, text).expect("write");
    let (code, report, in_file) = construct_to_binary_stl(dir.path(), &input);
    assert!(in_file > 0, "the fan was mended: pick a finer one");
    assert_eq!(report["nld_after"].as_u64(), Some(in_file));
    assert_eq!(code, Some(3));
    let why = report["stopped_short"].as_str().expect("a reason");
    assert!(why.contains("single precision"), "{why}");
}
