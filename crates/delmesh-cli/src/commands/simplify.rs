//! `delmesh simplify`: the paper's Algorithm 2.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use delmesh::io;
use delmesh::mesh::Mesh;
use delmesh::simplify::{self, SimplifyError, SimplifyOptions, Target};
use delmesh::Error;

use super::outputs::{persist_all, Outputs};
use super::{load, progress_bar, stage_delaunay, stage_json, InputArgs, OutputArgs};

/// Remove vertices down to a target count, cheapest volume first, keeping the mesh Delaunay.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
#[group(id = "target", required = true, multiple = false, args = ["vertices", "ratio"])]
pub struct SimplifyArgs {
    /// The input mesh file.
    input_path: PathBuf,
    #[command(flatten)]
    output: OutputArgs,
    /// Keep this many vertices (give this or --ratio).
    #[arg(long)]
    vertices: Option<usize>,
    /// Keep this fraction of the vertices, in [0, 1] (give this or --vertices).
    #[arg(long)]
    ratio: Option<f64>,
    /// Refuse removals that would move the surface further than this fraction of the
    /// bounding-box diagonal from the input (finite, >= 0; default: no bound). The distance is
    /// measured at the end (certified to 0.1% once above half the bound); above the bound, the
    /// run starts again from the input with a tighter estimate (up to 3 times; a warning if it
    /// is still above).
    #[arg(long, value_name = "H")]
    max_hausdorff: Option<f64>,
    /// Lock vertices on edges whose dihedral angle exceeds this many degrees, in (0, 180)
    /// (default: no feature lock).
    #[arg(long, value_name = "DEG")]
    feature_angle: Option<f64>,
    /// Skip the vertex fitting that moves vertices off the input surface to split the error on
    /// both sides; with --no-relax every output vertex keeps its input position (the paper's
    /// behaviour).
    #[arg(long)]
    no_fit: bool,
    /// Skip the tangential relaxation that slides the vertices of triangles sharper than 20
    /// degrees along the input surface to raise their smallest angle (not in the paper).
    #[arg(long)]
    no_relax: bool,
    /// Skip the vertex exchange that inserts vertices where the output is farthest from the
    /// input and removes as many elsewhere, while that lowers the measured distance, and the
    /// angle lift that does the same at the circumcentres of triangles sharper than
    /// --min-angle (not in the paper).
    #[arg(long)]
    no_exchange: bool,
    /// Skip the peak polish that, after the exchange, moves the vertices around the farthest
    /// spots along their normals to lower the largest distance from the input (with the
    /// fit only; not in the paper).
    #[arg(long)]
    no_polish: bool,
    /// Avoid removals that create a triangle sharper than this many degrees (unless the star
    /// already had a sharper one); 0 turns the check off. Without --max-hausdorff it is soft:
    /// such a removal is deferred and taken only when every other costs far more (the
    /// report's min_angle_floor_deg and floor_breaks say so); with it, such removals are refused.
    /// In [0, 30].
    #[arg(long, value_name = "DEG", default_value_t = 10.0)]
    min_angle: f64,
    /// Skip the quality retry: without --max-hausdorff, an output whose smallest angle fell
    /// below 0.8 of the input's (and that above --min-angle) is simplified again with the floor
    /// there, and the second output kept when it has larger angles, reaches the target and is
    /// no farther from the input (not in the paper).
    #[arg(long)]
    no_quality_retry: bool,
    /// Let boundary vertices be removed too, along the boundary (by default every boundary
    /// vertex is kept).
    #[arg(long)]
    unlock_boundary: bool,
    /// Write one CSV row (step, vertices, nld_edges) per block of iterations.
    #[arg(long, value_name = "TRACE.csv")]
    trace: Option<PathBuf>,
    /// Write the full report as JSON to this file.
    #[arg(long, value_name = "REPORT")]
    json: Option<PathBuf>,
    /// Show a progress bar (only drawn when standard error is a terminal).
    #[arg(long)]
    progress: bool,
    #[command(flatten)]
    input: InputArgs,
}

pub fn run(args: SimplifyArgs) -> Result<ExitCode, Error> {
    let target = match (args.vertices, args.ratio) {
        (Some(n), _) => Target::Vertices(n),
        (None, Some(r)) => Target::Ratio(r),
        (None, None) => return Err(Error::Usage("give --vertices N or --ratio R".into())),
    };
    let options = SimplifyOptions {
        target,
        max_hausdorff_rel: args.max_hausdorff,
        feature_angle_deg: args.feature_angle,
        fit_vertices: !args.no_fit,
        relax_angles: !args.no_relax,
        exchange_vertices: !args.no_exchange,
        polish_peaks: !args.no_polish,
        min_angle_deg: args.min_angle,
        quality_retry: !args.no_quality_retry,
        lock_boundary: !args.unlock_boundary,
        ..SimplifyOptions::default()
    };
    // Everything that can be refused without the mesh is, before reading it.
    simplify::check_options(&options).map_err(flag_error)?;
    let mut outputs = Outputs::new(args.output.force, &[&args.input_path]);
    outputs.plan_mesh(&args.output.output)?;
    for path in [&args.trace, &args.json].into_iter().flatten() {
        outputs.plan(path)?;
    }
    let indexed = load(&args.input_path, &args.input)?;
    let mut mesh = Mesh::from_indexed(&indexed)?;
    let bar = progress_bar(args.progress, "simplify");
    if args.progress {
        // The phases after the removals report once each and can take seconds on large CAD
        // meshes: the spinner keeps turning meanwhile.
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
    }
    let report = simplify::simplify_with_progress(&mut mesh, &options, &mut |p| {
        bar.set_message(format!(
            "{}: {} -> {} vertices, {} NLD",
            p.phase, p.vertices, p.target, p.nld_edges
        ));
        bar.tick();
        ControlFlow::Continue(())
    })
    .map_err(|e| match e {
        SimplifyError::BadOption { .. } => flag_error(e),
        // The rest are about this file's mesh.
        _ => Error::Usage(format!("{}: {e}", args.input_path.display())),
    })?;
    bar.finish_and_clear();
    let text = outputs.options(false);
    let (mesh_file, nld_left) = stage_delaunay(&mut mesh, &args.output, &outputs)?;
    let mut report = report;
    report.nld_after += nld_left;
    report.reached &= nld_left == 0;
    super::note_single_precision(&mut report.stopped_short, nld_left);
    let mut staged = vec![mesh_file];
    if let Some(path) = &args.trace {
        staged.push(io::stage(path, &text, |w| {
            writeln!(w, "step,vertices,nld_edges")?;
            for row in &report.trace {
                writeln!(w, "{},{},{}", row.step, row.vertices, row.nld_edges)?;
            }
            Ok(())
        })?);
    }
    if let Some(path) = &args.json {
        staged.push(stage_json(path, &report, &text)?);
    }
    persist_all(staged)?;
    println!("{}", report.summary());
    if !report.reached {
        // Stopping short is an answer, not a failure: the output is valid (and Delaunay but
        // for what the note says).
        let why = report.stopped_short.as_deref().unwrap_or("no reason given");
        let path = args.input_path.display();
        if report.vertices_out == report.target {
            eprintln!(
                "delmesh: warning: {path}: the target of {} vertices is reached, but {why}",
                report.target
            );
        } else {
            eprintln!(
                "delmesh: warning: {path}: stopped at {} vertices, short of the target {}: {why}",
                report.vertices_out, report.target
            );
        }
    }
    if report.above_bound {
        eprintln!(
            "delmesh: warning: {}: the output is {:.3e} of the diagonal from the input, above \
             --max-hausdorff, after {} runs",
            args.input_path.display(),
            report.hausdorff_rel,
            report.bound_retries + 1
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// An option error in the command's own terms (its flag, not the library's field).
fn flag_error(err: SimplifyError) -> Error {
    match err {
        SimplifyError::BadOption { name, reason } => {
            let flag = match name {
                "target" => "--ratio",
                "max_hausdorff_rel" => "--max-hausdorff",
                "min_angle_deg" => "--min-angle",
                "feature_angle_deg" => "--feature-angle",
                other => other,
            };
            Error::Usage(format!("{flag}: {reason}"))
        }
        other => other.into(),
    }
}
