//! `delmesh construct`: the paper's Algorithm 1.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use delmesh::delaunay::{self, ConstructError, ConstructOptions, Delta};
use delmesh::mesh::Mesh;
use delmesh::Error;

use super::outputs::{persist_all, Outputs};
use super::{load, progress_bar, stage_delaunay, stage_json, InputArgs, OutputArgs};

/// Make every interior edge locally Delaunay, keeping the topology and the shape.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ConstructArgs {
    /// The input mesh file.
    input_path: PathBuf,
    #[command(flatten)]
    output: OutputArgs,
    /// The narrow-triangle threshold delta, in mesh units (0: never collapse, the output
    /// surface is then exactly the input surface). Default: 2 * mean edge length * sin 15 deg.
    #[arg(long, conflicts_with = "delta_factor")]
    delta: Option<f64>,
    /// delta as K * l_min * sin(theta_min) of the input (the paper's k; 1 is its lower bound).
    #[arg(long, value_name = "K")]
    delta_factor: Option<f64>,
    /// Do not flip NLD edges between coplanar triangles (then only insertions and collapses).
    #[arg(long)]
    no_flip: bool,
    /// At most this many insertions (default: a multiple of the input size).
    #[arg(long)]
    max_insertions: Option<usize>,
    /// Write the full report as JSON to this file.
    #[arg(long, value_name = "REPORT")]
    json: Option<PathBuf>,
    /// Show a progress bar (only drawn when standard error is a terminal).
    #[arg(long)]
    progress: bool,
    /// Exit 0 even when a bound stopped the construction before every edge was Delaunay.
    #[arg(long)]
    allow_partial: bool,
    #[command(flatten)]
    input: InputArgs,
}

/// Exit status of a run stopped short by a bound (the output is still written).
const PARTIAL: u8 = 3;

pub fn run(args: ConstructArgs) -> Result<ExitCode, Error> {
    for (flag, value) in [
        ("--delta", args.delta),
        ("--delta-factor", args.delta_factor),
    ] {
        if let Some(v) = value.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::Usage(format!(
                "{flag} {v}: must be a finite number >= 0"
            )));
        }
    }
    let mut outputs = Outputs::new(args.output.force, &[&args.input_path]);
    outputs.plan_mesh(&args.output.output)?;
    if let Some(path) = &args.json {
        outputs.plan(path)?;
    }
    let indexed = load(&args.input_path, &args.input)?;
    let mut mesh = Mesh::from_indexed(&indexed)?;
    let delta = match (args.delta, args.delta_factor) {
        (Some(d), _) => Delta::Absolute(d),
        (None, Some(k)) => Delta::Factor(k),
        (None, None) => Delta::Default,
    };
    let options = ConstructOptions {
        delta,
        max_insertions: args.max_insertions,
        flip_coplanar: !args.no_flip,
        ..ConstructOptions::default()
    };
    let bar = progress_bar(args.progress, "construct");
    let report = delaunay::construct_with_progress(&mut mesh, &options, &mut |p| {
        bar.set_message(format!(
            "{} pops, {} queued, {} vertices",
            p.pops, p.queue_len, p.vertices
        ));
        bar.tick();
        ControlFlow::Continue(())
    })
    .map_err(|e| match e {
        ConstructError::InvalidOption { .. } => Error::from(e),
        // The rest are about this file's mesh.
        _ => Error::Usage(format!("{}: {e}", args.input_path.display())),
    })?;
    bar.finish_and_clear();
    let (mesh_file, nld_left) = stage_delaunay(&mut mesh, &args.output, &outputs)?;
    let mut report = report;
    report.nld_after += nld_left;
    super::note_single_precision(&mut report.stopped_short, nld_left);
    let mut staged = vec![mesh_file];
    if let Some(path) = &args.json {
        staged.push(stage_json(path, &report, &outputs.options(false))?);
    }
    persist_all(staged)?;
    println!("{}", report.summary());
    if report.is_complete() || args.allow_partial {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "delmesh: {}: {} NLD edges left; output written to {}; pass --allow-partial to accept it",
            args.input_path.display(),
            report.nld_after,
            args.output.output.display()
        );
        Ok(ExitCode::from(PARTIAL))
    }
}
