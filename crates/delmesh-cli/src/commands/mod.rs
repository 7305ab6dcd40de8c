//! The subcommands, each a few lines over a library call.

mod construct;
mod demo;
mod heat;
mod outputs;
mod render;
mod simplify;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use delmesh::generate::{self, GenerateOptions, Kind};
use delmesh::io::{self, WriteOptions};
use delmesh::metrics::{CompareOptions, Report};
use delmesh::soup::RepairOptions;
use delmesh::{Error, IndexedMesh};
use outputs::Outputs;

/// Delaunay mesh construction and simplification by minimal volume destruction.
#[derive(Debug, Parser)]
#[command(name = "delmesh", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job on a built-in generated CAD-like mesh: construct, then simplify.
    Demo(demo::DemoArgs),
    /// Measure a mesh: counts, topology, NLD edges, angles, quality, volume, area, r; with
    /// `--ref`, its distance to a reference surface.
    Inspect {
        /// The mesh file (.obj, .off, .ply, .stl).
        mesh: PathBuf,
        /// A reference mesh to compare with (delta_r, Hausdorff, mean distance).
        #[arg(long = "ref", value_name = "REF")]
        reference: Option<PathBuf>,
        /// With --ref: also certify the Hausdorff distance (a lower and an upper bound within
        /// 0.1% of each other, found by subdividing the triangles; slower than the estimate).
        #[arg(long, requires = "reference")]
        certified: bool,
        /// Print the metrics as JSON (schema: docs/metrics.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Generate a test mesh (spheres, tori, perturbed versions, CAD-like solids).
    #[command(allow_negative_numbers = true)]
    Generate {
        /// One of: icosphere, uv-sphere, torus, perturbed-icosphere, perturbed-uv-sphere,
        /// perturbed-torus, cad-cylinder, cad-box-with-hole.
        kind: String,
        #[command(flatten)]
        output: OutputArgs,
        /// Approximate number of faces (at most 20000000).
        #[arg(long, default_value_t = GenerateOptions::default().faces)]
        faces: usize,
        /// Seed of the perturbation noise.
        #[arg(long, default_value_t = GenerateOptions::default().seed)]
        seed: u64,
        /// Tangential noise of the perturbed kinds, as a fraction of the local edge length.
        #[arg(long, default_value_t = GenerateOptions::default().perturb)]
        perturb: f64,
    },
    /// Make a mesh Delaunay (the paper's Algorithm 1): every interior edge's opposite angles
    /// sum to at most pi, by vertex insertion on NLD edges and narrow-triangle collapse.
    Construct(construct::ConstructArgs),
    /// Geodesic distance by the heat method, written per vertex to PLY or CSV.
    Heat(heat::HeatArgs),
    /// Simplify to a target vertex count keeping the mesh Delaunay (the paper's Algorithm 2):
    /// vertices removed cheapest volume first, holes re-triangulated Delaunay.
    Simplify(simplify::SimplifyArgs),
    /// Draw a mesh to PNG (scalar colours, isolines, wireframe, NLD edges in red).
    Render(render::RenderArgs),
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
pub(crate) struct InputArgs {
    /// Make a non-manifold input manifold (split non-manifold vertices, drop the fewest faces at
    /// non-manifold edges) instead of refusing it.
    #[arg(long)]
    repair: bool,
}

/// Where an output goes.
#[derive(Debug, Args)]
pub(crate) struct OutputArgs {
    /// The output file; its extension picks the format.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Overwrite the output if it exists (an input is never overwritten).
    #[arg(long)]
    pub(crate) force: bool,
    /// Write PLY and STL as text instead of binary.
    #[arg(long)]
    pub(crate) ascii: bool,
}

/// Runs one subcommand.
pub fn run(cli: Cli) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Demo(args) => return demo::run(args),
        Command::Inspect {
            mesh,
            reference,
            certified,
            json,
            input,
        } => {
            let target = load(&mesh, &input)?;
            let reference = match reference {
                Some(path) => Some(load(&path, &input)?),
                None => None,
            };
            let mut report = Report::new(&target, reference.as_ref(), &CompareOptions::default());
            if let (true, Some(r)) = (certified, &reference) {
                report = report.with_certified(&target, r);
            }
            print_report(&report, json);
        }
        Command::Generate {
            kind,
            output,
            faces,
            seed,
            perturb,
        } => {
            let kind = parse_kind(&kind)?;
            if faces > generate::MAX_FACES {
                return Err(Error::Usage(format!(
                    "--faces {faces}: at most {} faces are generated",
                    generate::MAX_FACES
                )));
            }
            Outputs::new(output.force, &[]).plan_mesh(&output.output)?;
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
        Command::Construct(args) => return construct::run(args),
        Command::Heat(args) => return heat::run(args),
        Command::Simplify(args) => return simplify::run(args),
        Command::Render(args) => return render::run(args),
        Command::Convert {
            input_path,
            output,
            input,
        } => {
            Outputs::new(output.force, &[&input_path]).plan_mesh(&output.output)?;
            let mesh = load(&input_path, &input)?;
            save(&mesh, &output, &[&input_path])?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Reads and repairs a mesh, telling on standard error what the repair changed.
pub(crate) fn load(path: &Path, input: &InputArgs) -> Result<IndexedMesh, Error> {
    Ok(load_numbered(path, input)?.0)
}

/// [`load`], with the file's vertex numbering: the mesh index of each file vertex
/// (`u32::MAX`: dropped) and the file index of each mesh vertex (the repair may weld, drop and
/// split vertices, which renumbers the rest).
pub(crate) fn load_numbered(
    path: &Path,
    input: &InputArgs,
) -> Result<(IndexedMesh, Numbering), Error> {
    let options = RepairOptions {
        make_manifold: input.repair,
        ..RepairOptions::default()
    };
    let (mesh, report) = delmesh::read_mesh(path, &options)?;
    for line in report.lines() {
        eprintln!("{}: {line}", path.display());
    }
    let numbering = Numbering {
        path: path.to_path_buf(),
        to_mesh: report.vertex_map,
        to_file: report.vertex_origin,
    };
    Ok((mesh, numbering))
}

/// A file's vertex numbering against its repaired mesh's (see [`load_numbered`]).
pub(crate) struct Numbering {
    path: PathBuf,
    to_mesh: Vec<u32>,
    to_file: Vec<u32>,
}

impl Numbering {
    /// The mesh index of file vertex `v` given for `option`, or a one-line error naming the
    /// file when it has no such vertex or the repair dropped it.
    pub(crate) fn mesh_vertex(&self, option: &str, v: u32) -> Result<u32, Error> {
        match self.to_mesh.get(v as usize) {
            None => Err(Error::Usage(format!(
                "{}: {option} {v}: the file has {} vertices",
                self.path.display(),
                self.to_mesh.len()
            ))),
            Some(&u32::MAX) => Err(Error::Usage(format!(
                "{}: {option} {v}: the vertex is used by no face (dropped when reading)",
                self.path.display()
            ))),
            Some(&m) => Ok(m),
        }
    }

    /// The file index of mesh vertex `m`.
    pub(crate) fn file_vertex(&self, m: usize) -> u32 {
        self.to_file.get(m).copied().unwrap_or(m as u32)
    }
}

/// Delaunay `mesh` as it is written to `path`: binary STL stores `f32` coordinates, and their
/// rounding can tip a cocircular edge NLD, so for it the positions are rounded here and the
/// edges mended ([`delmesh::delaunay::round_to_f32`]); a warning names the file when an edge
/// stays NLD. Also returns how many the rounding left NLD (0 for other formats).
pub(crate) fn delaunay_output(
    mesh: &mut delmesh::mesh::Mesh,
    path: &Path,
    binary: bool,
) -> Result<(IndexedMesh, usize), Error> {
    let mut nld_left = 0;
    if binary && io::Format::from_path(path) == Some(io::Format::Stl) {
        // Before the rounding, which would make the clash look like the mesh's own.
        io::check_single_precision(path, &mesh.to_indexed())?;
        nld_left = delmesh::delaunay::round_to_f32(mesh).nld_left;
        if nld_left > 0 {
            eprintln!(
                "warning: {}: {} edges are not locally Delaunay in single precision (binary \
                 STL); .ply, .off, .obj or --ascii keep every digit",
                path.display(),
                nld_left
            );
        }
    }
    Ok((mesh.to_indexed(), nld_left))
}

/// Adds to a report's `stopped_short` why it counts `nld_left` edges that the single
/// precision of binary STL left NLD (nothing when there are none).
pub(crate) fn note_single_precision(stopped_short: &mut Option<String>, nld_left: usize) {
    if nld_left == 0 {
        return;
    }
    let note = format!(
        "binary STL's single precision left {nld_left} edges NLD (.ply, .off, .obj or --ascii \
         keep them Delaunay)"
    );
    *stopped_short = Some(match stopped_short.take() {
        Some(why) => format!("{why}; {note}"),
        None => note,
    });
}

/// Stages the Delaunay mesh of a run as its `-o` output ([`delaunay_output`]), with the count
/// of edges its single precision left NLD: the run's report counts them, since the file is
/// what the user gets.
pub(crate) fn stage_delaunay(
    mesh: &mut delmesh::mesh::Mesh,
    output: &OutputArgs,
    outputs: &Outputs,
) -> Result<(io::Staged, usize), Error> {
    let (written, nld_left) = delaunay_output(mesh, &output.output, !output.ascii)?;
    Ok((
        io::stage_mesh(&output.output, &written, &outputs.options(!output.ascii))?,
        nld_left,
    ))
}

/// Writes a mesh atomically, never over one of the inputs.
pub(crate) fn save(mesh: &IndexedMesh, output: &OutputArgs, inputs: &[&Path]) -> Result<(), Error> {
    let options = WriteOptions {
        overwrite: output.force,
        protected: inputs.iter().map(|p| p.to_path_buf()).collect(),
        binary: !output.ascii,
    };
    io::write_mesh(&output.output, mesh, &options)?;
    Ok(())
}

/// A generator kind by name, or an error listing the names.
pub(crate) fn parse_kind(name: &str) -> Result<Kind, Error> {
    Kind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Kind::all().iter().map(|k| k.name()).collect();
        Error::Usage(format!(
            "unknown mesh kind '{name}'; choose one of: {}",
            names.join(", ")
        ))
    })
}

/// Parses `X,Y,Z`.
pub(crate) fn parse_triple(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("expected X,Y,Z, got '{text}'"));
    };
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match (num(x), num(y), num(z)) {
        (Some(x), Some(y), Some(z)) => Ok([x, y, z]),
        _ => Err(format!("expected three finite numbers X,Y,Z, got '{text}'")),
    }
}

/// Parses `A,B`.
pub(crate) fn parse_pair<T: std::str::FromStr>(text: &str) -> Result<(T, T), String> {
    match text.split_once(',') {
        Some((a, b)) => match (a.trim().parse(), b.trim().parse()) {
            (Ok(a), Ok(b)) => Ok((a, b)),
            _ => Err(format!("expected two numbers A,B, got '{text}'")),
        },
        None => Err(format!("expected A,B, got '{text}'")),
    }
}

/// Stages a report as pretty JSON (see [`outputs`]).
pub(crate) fn stage_json<T: serde::Serialize>(
    path: &Path,
    value: &T,
    options: &WriteOptions,
) -> Result<io::Staged, Error> {
    Ok(io::stage(path, options, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        writeln!(w)
    })?)
}

/// A spinner with a message, drawn on standard error only when asked for and only when that
/// is a terminal (indicatif hides itself otherwise).
pub(crate) fn progress_bar(enabled: bool, what: &str) -> indicatif::ProgressBar {
    if !enabled {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{spinner} {prefix}: {msg} [{elapsed}]")
    {
        bar.set_style(style);
    }
    bar.set_prefix(what.to_string());
    bar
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
            // As the JSON's null: a reference without area has no relative change.
            let area_change = if c.area_change_rel.is_finite() {
                format!("{:+.3e}", c.area_change_rel)
            } else {
                "n/a (the reference has no area)".to_string()
            };
            println!(
                "vs reference: delta_r {delta_r}, Hausdorff {:.4}% and mean distance {:.4}% of the \
                 reference's bbox diagonal, area change {area_change}",
                100.0 * c.hausdorff_rel,
                100.0 * c.mean_distance_rel,
            );
        }
        if let Some(h) = &report.certified {
            let loose = if h.converged {
                ""
            } else {
                " (not converged: a work cap was reached, the upper bound is loose)"
            };
            println!(
                "certified Hausdorff: between {:.4}% and {:.4}% of the reference's bbox diagonal{loose}",
                100.0 * h.lower_rel,
                100.0 * h.upper_rel,
            );
        }
    }
}
