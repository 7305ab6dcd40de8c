//! `delmesh heat`: heat-method geodesic distance from one or more sources.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use delmesh::geom::DVec3;
use delmesh::heat::{Boundary, HeatOptions, HeatSolver, Source, T_COEF_RANGE};
use delmesh::io::{self, WriteOptions};
use delmesh::{Error, IndexedMesh};

use super::outputs::Outputs;
use super::{load_numbered, parse_triple, InputArgs, Numbering};

/// Geodesic distance by the heat method (Crane et al. 2013) with the cotan Laplacian.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct HeatArgs {
    /// The input mesh file.
    input_path: PathBuf,
    /// A source vertex (0-based index); repeat for several sources.
    #[arg(long = "source", value_name = "VERTEX")]
    sources: Vec<u32>,
    /// A source point X,Y,Z, snapped to the nearest surface point; repeatable.
    #[arg(
        long = "source-point",
        value_name = "X,Y,Z",
        value_parser = parse_triple,
        allow_hyphen_values = true
    )]
    source_points: Vec<[f64; 3]>,
    /// The output: `.ply` (the mesh with a per-vertex `distance` property) or `.csv`
    /// (`vertex,x,y,z,distance`).
    #[arg(short, long)]
    output: PathBuf,
    /// Overwrite the output if it exists.
    #[arg(long)]
    force: bool,
    /// m in the time step t = m h^2 (h the mean edge length), in [1e-4, 1e4].
    #[arg(long, default_value_t = 1.0)]
    t_coef: f64,
    /// Boundary condition of the heat step.
    #[arg(long, value_enum, default_value_t = BoundaryArg::Average)]
    boundary: BoundaryArg,
    #[command(flatten)]
    input: InputArgs,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum BoundaryArg {
    Neumann,
    Dirichlet,
    Average,
}

pub fn run(args: HeatArgs) -> Result<ExitCode, Error> {
    let format = DistanceFormat::of(&args.output)?;
    let mut outputs = Outputs::new(args.force, &[&args.input_path]);
    outputs.plan(&args.output)?;
    let (lo, hi) = T_COEF_RANGE;
    if !(lo..=hi).contains(&args.t_coef) {
        return Err(Error::Usage(format!(
            "--t-coef {:e}: must be in [{lo:e}, {hi:e}]",
            args.t_coef
        )));
    }
    let (mesh, numbering) = load_numbered(&args.input_path, &args.input)?;
    // The method's errors are about this file's mesh (a degenerate triangle, a far point).
    let in_file =
        |e: delmesh::heat::HeatError| Error::Usage(format!("{}: {e}", args.input_path.display()));
    // Vertex indices are the file's: the repair may have renumbered them.
    let mut sources: Vec<Source> = args
        .sources
        .iter()
        .map(|&v| Ok(Source::Vertex(numbering.mesh_vertex("--source", v)?)))
        .collect::<Result<_, Error>>()?;
    for p in &args.source_points {
        sources.push(Source::nearest_point(&mesh, DVec3::from_array(*p)).map_err(in_file)?);
    }
    if sources.is_empty() {
        return Err(Error::Usage(
            "give at least one --source VERTEX or --source-point X,Y,Z".into(),
        ));
    }
    let boundary = match args.boundary {
        BoundaryArg::Neumann => Boundary::Neumann,
        BoundaryArg::Dirichlet => Boundary::Dirichlet,
        BoundaryArg::Average => Boundary::Average,
    };
    let solver = HeatSolver::new(
        &mesh,
        &HeatOptions {
            t_coef: args.t_coef,
            boundary,
        },
    )
    .map_err(in_file)?;
    let distance = solver.distance(&sources).map_err(in_file)?;
    // Components without a source are infinitely far: CSV says `inf`, PLY cannot.
    let unreachable = distance.iter().filter(|d| d.is_infinite()).count();
    if unreachable > 0 && matches!(format, DistanceFormat::Ply) {
        return Err(Error::Usage(format!(
            "{}: {unreachable} vertices are in components without a source (distance \
             infinite); give a source in every component, or write .csv",
            args.input_path.display()
        )));
    }
    write_distance(
        &args.output,
        &format,
        &mesh,
        &distance,
        &numbering,
        &outputs.options(true),
    )?;
    let finite = distance.iter().copied().filter(|d| d.is_finite());
    let max = finite.fold(0.0f64, f64::max);
    let note = if unreachable > 0 {
        format!(" ({unreachable} in components without a source: inf)")
    } else {
        String::new()
    };
    println!(
        // Six significant digits at any scale (a mesh may be 1e-29 or 1e29 across).
        "{}: distance from {} source(s) over {} vertices, max {}{note}",
        args.output.display(),
        sources.len(),
        distance.len(),
        significant(max)
    );
    Ok(ExitCode::SUCCESS)
}

/// The file kinds a distance field is written to.
enum DistanceFormat {
    Ply,
    Csv,
}

impl DistanceFormat {
    /// By extension; checked before any work, so a bad name fails fast.
    fn of(path: &Path) -> Result<Self, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("ply") => Ok(Self::Ply),
            Some("csv") => Ok(Self::Csv),
            _ => Err(Error::Usage(format!(
                "{}: the distance output must end in .ply or .csv",
                path.display()
            ))),
        }
    }
}

/// Writes per-vertex distances as PLY (with the mesh) or CSV, by the output's extension; the
/// CSV's `vertex` column is the input file's numbering.
fn write_distance(
    path: &Path,
    format: &DistanceFormat,
    mesh: &IndexedMesh,
    distance: &[f64],
    numbering: &Numbering,
    options: &WriteOptions,
) -> Result<(), Error> {
    match format {
        DistanceFormat::Ply => {
            io::write_ply_with_scalar(path, mesh, "distance", distance, options)?
        }
        DistanceFormat::Csv => io::write_atomic(path, options, |w| {
            writeln!(w, "vertex,x,y,z,distance")?;
            for (i, (p, d)) in mesh.positions.iter().zip(distance).enumerate() {
                let v = numbering.file_vertex(i);
                writeln!(w, "{v},{},{},{},{d}", p[0], p[1], p[2])?;
            }
            Ok(())
        })?,
    }
    Ok(())
}

/// `x` with six significant digits: fixed-point between 1e-4 and 1e6, exponent outside.
fn significant(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-4..1e6).contains(&x.abs()) {
        let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.5e}")
    }
}
