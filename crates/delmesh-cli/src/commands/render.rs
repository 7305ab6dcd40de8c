//! `delmesh render`: pictures of meshes, scalar fields, isolines and NLD edges, in software.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use delmesh::geom::DVec3;
use delmesh::heat::{HeatOptions, HeatSolver, Source};
use delmesh::render::{self, RenderOptions};
use delmesh::{Error, IndexedMesh};

use super::outputs::Outputs;
use super::{load, load_numbered, parse_pair, InputArgs};

/// Draw a mesh to PNG: shading, a scalar with a colour legend and isolines, wireframe, NLD
/// edges in red; several meshes side by side with --compare.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RenderArgs {
    /// The mesh file.
    input_path: PathBuf,
    /// The PNG file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Overwrite the output if it exists.
    #[arg(long)]
    force: bool,
    /// A per-vertex scalar to colour by: a CSV with one value per vertex in its last column
    /// (as written by `delmesh heat -o distance.csv`), a header line allowed. With --compare,
    /// give one per mesh in order (the first mesh, then each compared one); a single one
    /// colours the first mesh only.
    #[arg(long, value_name = "CSV", conflicts_with = "heat_source")]
    scalar: Vec<PathBuf>,
    /// Colour by the heat-method distance from this vertex (on --compare meshes: from the
    /// surface point nearest to this vertex's position).
    #[arg(long, value_name = "VERTEX")]
    heat_source: Option<u32>,
    /// Number of isolines of the scalar.
    #[arg(long, default_value_t = 0)]
    isolines: usize,
    /// Draw every edge.
    #[arg(long)]
    wireframe: bool,
    /// Draw non-locally-Delaunay edges in red.
    #[arg(long)]
    highlight_nld: bool,
    /// Smooth shading instead of flat.
    #[arg(long)]
    smooth: bool,
    /// Camera azimuth,elevation in degrees.
    #[arg(
        long,
        value_name = "AZ,EL",
        value_parser = parse_pair::<f64>,
        default_value = "30,20",
        allow_hyphen_values = true
    )]
    view: (f64, f64),
    /// Image (or, with --compare, panel) size W,H in pixels.
    #[arg(long, value_name = "W,H", value_parser = parse_pair::<u32>, default_value = "800,800")]
    size: (u32, u32),
    /// More meshes drawn beside the first with the same options, each captioned.
    #[arg(long, num_args = 1.., value_name = "MESH")]
    compare: Vec<PathBuf>,
    #[command(flatten)]
    input: InputArgs,
}

pub fn run(args: RenderArgs) -> Result<ExitCode, Error> {
    let png = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(Error::Usage(format!(
            "{}: the picture is PNG: name it .png",
            args.output.display()
        )));
    }
    let (w, h) = args.size;
    if !(1..=render::MAX_SIDE).contains(&w)
        || !(1..=render::MAX_SIDE).contains(&h)
        || u64::from(w) * u64::from(h) > render::MAX_PIXELS
    {
        return Err(Error::Usage(format!(
            "--size {w},{h}: each side must be 1..={} and the picture at most {} pixels",
            render::MAX_SIDE,
            render::MAX_PIXELS
        )));
    }
    let mut inputs: Vec<&Path> = vec![&args.input_path];
    inputs.extend(args.compare.iter().map(PathBuf::as_path));
    inputs.extend(args.scalar.iter().map(PathBuf::as_path));
    Outputs::new(args.force, &inputs).plan(&args.output)?;
    let (first, numbering) = load_numbered(&args.input_path, &args.input)?;
    let mut meshes = vec![(args.input_path.clone(), first)];
    for path in &args.compare {
        meshes.push((path.clone(), load(path, &args.input)?));
    }
    if args.scalar.len() > 1 && args.scalar.len() != meshes.len() {
        return Err(Error::Usage(format!(
            "--scalar: {} files for {} meshes; give one per mesh, or one for the first",
            args.scalar.len(),
            meshes.len()
        )));
    }
    let file_scalars = args
        .scalar
        .iter()
        .zip(&meshes)
        .map(|(path, (_, mesh))| read_scalar_csv(path, mesh.positions.len()))
        .collect::<Result<Vec<_>, _>>()?;
    // The source is a vertex of the file: the repair may have renumbered them.
    let source_point = match args.heat_source {
        Some(v) => {
            let m = numbering.mesh_vertex("--heat-source", v)?;
            let p = meshes[0].1.positions[m as usize];
            Some((m, DVec3::from_array(p)))
        }
        None => None,
    };
    let mut panels = Vec::with_capacity(meshes.len());
    for (i, (path, mesh)) in meshes.iter().enumerate() {
        // Heat errors name the mesh they are about: with --compare there are several.
        let in_file = |e: Error| Error::Usage(format!("{}: {e}", path.display()));
        let scalar = match source_point {
            Some((v, p)) => Some(
                heat_scalar(
                    mesh,
                    if i == 0 {
                        Source::Vertex(v)
                    } else {
                        Source::nearest_point(mesh, p).map_err(|e| in_file(e.into()))?
                    },
                )
                .map_err(in_file)?,
            ),
            None => file_scalars.get(i).cloned(),
        };
        let options = RenderOptions {
            size: args.size,
            view: args.view,
            scalar,
            scalar_range: None,
            isolines: args.isolines,
            wireframe: args.wireframe,
            highlight_nld: args.highlight_nld,
            smooth: args.smooth,
            title: None,
        };
        let metrics = delmesh::metrics::compute(mesh);
        let caption = format!(
            "{}: {} verts, {} NLD",
            file_name(path),
            metrics.vertices,
            metrics.nld_edges
        );
        panels.push((mesh, options, caption));
    }
    // One legend for all panels, so that a colour and an isoline mean one value in each.
    let shared = panels
        .iter()
        .filter_map(|(_, o, _)| o.scalar.as_deref().and_then(render::finite_range))
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)));
    for (_, options, _) in &mut panels {
        options.scalar_range = shared;
    }
    let image = if panels.len() == 1 {
        let (mesh, mut options, caption) = panels.remove(0);
        options.title = Some(caption);
        render::render(mesh, &options)?
    } else {
        let refs: Vec<_> = panels
            .iter()
            .map(|(m, o, c)| (*m, o, Some(c.as_str())))
            .collect();
        render::render_compare(&refs)?
    };
    image.write_png(&args.output, args.force)?;
    println!(
        "{}: {}x{} pixels",
        args.output.display(),
        image.width,
        image.height
    );
    Ok(ExitCode::SUCCESS)
}

fn heat_scalar(mesh: &IndexedMesh, source: Source) -> Result<Vec<f64>, Error> {
    Ok(HeatSolver::new(mesh, &HeatOptions::default())?.distance(&[source])?)
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Reads one value per vertex from the last column of a CSV file.
fn read_scalar_csv(path: &Path, n_vertices: usize) -> Result<Vec<f64>, Error> {
    let bad = |line: usize, what: String| {
        Error::Usage(format!("{}: line {line}: {what}", path.display()))
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Usage(format!("{}: cannot read scalar file: {e}", path.display())))?;
    let mut values = Vec::with_capacity(n_vertices.min(text.len() / 2 + 1));
    for (i, line) in text.lines().enumerate() {
        let field = line.rsplit(',').next().unwrap_or("").trim();
        if field.is_empty() {
            continue;
        }
        match field.parse::<f64>() {
            Ok(v) => values.push(v),
            Err(_) if i == 0 => {} // a header line
            Err(_) => return Err(bad(i + 1, format!("'{field}' is not a number"))),
        }
    }
    if values.len() != n_vertices {
        return Err(Error::Usage(format!(
            "{}: {} values for a mesh of {n_vertices} vertices",
            path.display(),
            values.len()
        )));
    }
    Ok(values)
}
