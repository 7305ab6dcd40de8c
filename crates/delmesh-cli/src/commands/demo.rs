//! `delmesh demo`: the main job on a built-in mesh, no file needed.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use delmesh::delaunay::{self, ConstructOptions};
use delmesh::generate::{self, GenerateOptions};
use delmesh::io::{self, WriteOptions};
use delmesh::mesh::Mesh;
use delmesh::metrics;
use delmesh::simplify::{self, SimplifyOptions, Target};
use delmesh::Error;

use super::outputs::Outputs;

/// Generate a CAD-like mesh full of slivers, make it Delaunay (Algorithm 1), then simplify it
/// back to half its vertices keeping it Delaunay (Algorithm 2), reporting each step.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The built-in mesh (see `delmesh generate --help` for the kinds).
    #[arg(long, default_value = "cad-box-with-hole")]
    kind: String,
    /// Its approximate face count (at most 2000000: the demo is a quick look; `generate`,
    /// `construct` and `simplify` take larger meshes).
    #[arg(long, default_value_t = 5000)]
    faces: usize,
    /// Also write the Delaunay mesh (the construction's output, before simplifying) here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Overwrite the output if it exists.
    #[arg(long)]
    force: bool,
    /// Print every report as one JSON object instead of the summaries.
    #[arg(long)]
    json: bool,
}

/// The demo's largest mesh: at 2M faces it took 35 s here, at 1e9 it had taken 5.8 GB when
/// stopped after a minute (session 12).
const DEMO_MAX_FACES: usize = 2_000_000;

pub fn run(args: DemoArgs) -> Result<ExitCode, Error> {
    let kind = super::parse_kind(&args.kind)?;
    if args.faces > DEMO_MAX_FACES {
        return Err(Error::Usage(format!(
            "--faces {}: the demo takes at most {DEMO_MAX_FACES} (a quick look; generate, \
             construct and simplify take larger meshes)",
            args.faces
        )));
    }
    if let Some(path) = &args.output {
        Outputs::new(args.force, &[]).plan_mesh(path)?;
    }
    let input = generate::generate(
        kind,
        &GenerateOptions {
            faces: args.faces,
            ..GenerateOptions::default()
        },
    );
    let before = metrics::compute(&input);
    let mut mesh = Mesh::from_indexed(&input)?;
    let construction = delaunay::construct(&mut mesh, &ConstructOptions::default())?;
    if let Some(path) = &args.output {
        let options = WriteOptions {
            overwrite: args.force,
            ..WriteOptions::default()
        };
        // A copy: the demo goes on with the mesh in full precision.
        let (written, _) = super::delaunay_output(&mut mesh.clone(), path, options.binary)?;
        io::write_mesh(path, &written, &options)?;
    }
    let target = Target::Vertices(input.positions.len() / 2);
    let simplification = simplify::simplify(
        &mut mesh,
        &SimplifyOptions {
            target,
            ..SimplifyOptions::default()
        },
    )?;
    let after = metrics::compute(&mesh.to_indexed());
    if args.json {
        let all = serde_json::json!({
            "kind": kind.name(),
            "input": before,
            "construct": construction,
            "simplify": simplification,
            "output": after,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&all).map_err(|e| Error::Usage(e.to_string()))?
        );
        return Ok(ExitCode::SUCCESS);
    }
    let line = |m: &metrics::Metrics| {
        format!(
            "{} verts, {} NLD edges, min angle {:.2} deg, {:.1}% of triangles under 5 deg",
            m.vertices,
            m.nld_edges,
            m.min_angle_deg,
            100.0 * m.frac_min_angle_below_5
        )
    };
    println!("input ({}, generated): {}", kind.name(), line(&before));
    println!("construct: {}", construction.summary());
    println!("simplify:  {}", simplification.summary());
    println!("output: {}", line(&after));
    Ok(ExitCode::SUCCESS)
}
