//! The subcommands, each a few lines over a library call.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use delmesh::generate::{self, GenerateOptions, Kind};
use delmesh::io::{self, WriteOptions};
use delmesh::metrics::{self, CompareOptions, Report};
use delmesh::soup::RepairOptions;
use delmesh::{Error, IndexedMesh};

/// Delaunay mesh construction and simplification by minimal volume destruction.
#[derive(Debug, Parser)]
#[command(name = "delmesh", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The built-in demo: generate a CAD-like box with a hole (long slivers) and inspect it.
    Demo {
        /// Print the full metrics as JSON instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Measure a mesh: counts, topology, NLD edges, angles, quality, volume, area, r; with
    /// `--ref`, its distance to a reference surface.
    Inspect {
        /// The mesh file (.obj, .off, .ply, .stl).
        mesh: PathBuf,
        /// A reference mesh to compare with (delta_r, Hausdorff, mean distance).
        #[arg(long = "ref", value_name = "REF")]
        reference: Option<PathBuf>,
        /// Print the metrics as JSON (schema: docs/metrics.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Generate a test mesh (spheres, tori, perturbed versions, CAD-like solids).
    Generate {
        /// One of: icosphere, uv-sphere, torus, perturbed-icosphere, perturbed-uv-sphere,
        /// perturbed-torus, cad-cylinder, cad-box-with-hole.
        kind: String,
        #[command(flatten)]
        output: OutputArgs,
        /// Approximate number of faces.
        #[arg(long, default_value_t = GenerateOptions::default().faces)]
        faces: usize,
        /// Seed of the perturbation noise.
        #[arg(long, default_value_t = GenerateOptions::default().seed)]
        seed: u64,
        /// Tangential noise of the perturbed kinds, as a fraction of the local edge length.
        #[arg(long, default_value_t = GenerateOptions::default().perturb)]
        perturb: f64,
    },
    /// Read a mesh, repair its soup, and write it in another format.
    Convert {
        /// The input mesh file.
        input_path: PathBuf,
        #[command(flatten)]
        output: OutputArgs,
        #[command(flatten)]
        input: InputArgs,
    },
}

/// How an input file is read.
#[derive(Debug, Args)]
struct InputArgs {
    /// Make a non-manifold input manifold (split non-manifold vertices, drop the fewest faces at
    /// non-manifold edges) instead of refusing it.
    #[arg(long)]
    repair: bool,
}

/// Where an output goes.
#[derive(Debug, Args)]
struct OutputArgs {
    /// The output file; its extension picks the format.
    #[arg(short, long)]
    output: PathBuf,
    /// Overwrite the output if it exists (an input is never overwritten).
    #[arg(long)]
    force: bool,
    /// Write PLY and STL as text instead of binary.
    #[arg(long)]
    ascii: bool,
}

/// Runs one subcommand.
pub fn run(cli: Cli) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Demo { json } => {
            let mesh = generate::generate(Kind::CadBoxWithHole, &GenerateOptions::default());
            eprintln!("demo: a generated CAD-like box with a cylindrical hole");
            print_report(
                &Report {
                    metrics: metrics::compute(&mesh),
                    comparison: None,
                },
                json,
            );
        }
        Command::Inspect {
            mesh,
            reference,
            json,
            input,
        } => {
            let target = load(&mesh, &input)?;
            let comparison = match reference {
                Some(path) => {
                    let reference = load(&path, &input)?;
                    Some(metrics::compare(
                        &target,
                        &reference,
                        &CompareOptions::default(),
                    ))
                }
                None => None,
            };
            print_report(
                &Report {
                    metrics: metrics::compute(&target),
                    comparison,
                },
                json,
            );
        }
        Command::Generate {
            kind,
            output,
            faces,
            seed,
            perturb,
        } => {
            let Some(kind) = Kind::from_name(&kind) else {
                let names: Vec<&str> = Kind::all().iter().map(|k| k.name()).collect();
                return Err(Error::Usage(format!(
                    "unknown mesh kind '{kind}'; choose one of: {}",
                    names.join(", ")
                )));
            };
            if !(perturb.is_finite() && perturb >= 0.0) {
                return Err(Error::Usage(format!(
                    "--perturb must be finite and >= 0, not {perturb}"
                )));
            }
            let mesh = generate::generate(
                kind,
                &GenerateOptions {
                    faces,
                    seed,
                    perturb,
                },
            );
            save(&mesh, &output, &[])?;
            eprintln!(
                "{}: {} vertices, {} faces",
                output.output.display(),
                mesh.positions.len(),
                mesh.triangles.len()
            );
        }
        Command::Convert {
            input_path,
            output,
            input,
        } => {
            let mesh = load(&input_path, &input)?;
            save(&mesh, &output, &[&input_path])?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Reads and repairs a mesh, telling on standard error what the repair changed.
fn load(path: &Path, input: &InputArgs) -> Result<IndexedMesh, Error> {
    let options = RepairOptions {
        make_manifold: input.repair,
        ..RepairOptions::default()
    };
    let (mesh, report) = delmesh::read_mesh(path, &options)?;
    for line in report.lines() {
        eprintln!("{}: {line}", path.display());
    }
    Ok(mesh)
}

/// Writes a mesh atomically, never over one of the inputs.
fn save(mesh: &IndexedMesh, output: &OutputArgs, inputs: &[&Path]) -> Result<(), Error> {
    let options = WriteOptions {
        overwrite: output.force,
        protected: inputs.iter().map(|p| p.to_path_buf()).collect(),
        binary: !output.ascii,
    };
    io::write_mesh(&output.output, mesh, &options)?;
    Ok(())
}

fn print_report(report: &Report, json: bool) {
    if json {
        match serde_json::to_string_pretty(report) {
            Ok(text) => println!("{text}"),
            // Serialising plain numbers and strings cannot fail; say so if it ever does.
            Err(err) => eprintln!("delmesh: cannot serialise the report: {err}"),
        }
    } else {
        println!("{}", report.metrics.summary());
        if let Some(c) = &report.comparison {
            let delta_r = c
                .delta_r
                .map_or("n/a (open mesh)".to_string(), |d| format!("{d:.3e}"));
            println!(
                "vs reference: delta_r {delta_r}, Hausdorff {:.4}% and mean distance {:.4}% of the \
                 reference's bbox diagonal, area change {:+.3e}",
                100.0 * c.hausdorff_rel,
                100.0 * c.mean_distance_rel,
                c.area_change_rel
            );
        }
    }
}
