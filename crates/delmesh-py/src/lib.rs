//! Python bindings for delmesh: borrow numpy arrays, validate them (errors name the bad row),
//! call the core, hand numpy arrays back. The Python package `delmesh` (python/delmesh) wraps
//! these private functions with dtype coercion, docstrings and type stubs.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use delmesh::delaunay::{self, ConstructError, ConstructOptions, Delta};
use delmesh::error::IndexError;
use delmesh::generate::{self, GenerateOptions, Kind};
use delmesh::heat::{Boundary, HeatError, HeatOptions, HeatSolver, Source, T_COEF_RANGE};
use delmesh::io::{self, WriteOptions};
use delmesh::mesh::{BuildError, Mesh};
use delmesh::metrics::{CompareOptions, Report};
use delmesh::render::{self, RenderError, RenderOptions};
use delmesh::simplify::{simplify_with_progress, SimplifyError, SimplifyOptions, Target};
use delmesh::soup::RepairOptions;
use delmesh::IndexedMesh;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

create_exception!(
    _delmesh,
    DelmeshError,
    PyValueError,
    "Base class of delmesh's errors."
);
create_exception!(
    _delmesh,
    MeshArrayError,
    DelmeshError,
    "Bad (V, F) arrays: shape, NaN or index."
);
create_exception!(
    _delmesh,
    MeshFileError,
    DelmeshError,
    "A mesh file could not be read or written."
);
create_exception!(
    _delmesh,
    NonManifoldError,
    DelmeshError,
    "Faces that cannot form a manifold mesh."
);

/// The most samples a comparison takes: beyond it the comparison runs for minutes (a Ctrl-C
/// returns at once, but the work goes on unseen until it ends). Checked by the Python layer
/// with the other counts.
const MAX_SAMPLES: usize = 100_000_000;

type Arrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

/// How often a long call made outside the GIL takes it back, to run Python's signal handlers
/// (Ctrl-C raises `KeyboardInterrupt` there) and the caller's `progress` callable.
const POLL: Duration = Duration::from_millis(100);

/// The core's progress callback for a call run by [`interruptible`]: it ends the run at the
/// core's next report once the calling thread has seen a Ctrl-C (`stop`), and calls the
/// caller's `progress` every [`POLL`] (and at each new phase), whose exception ends the run too
/// and is what the call raises.
struct Watch {
    progress: Option<Py<PyAny>>,
    stop: Arc<AtomicBool>,
    last: Option<Instant>,
    raised: Option<PyErr>,
}

impl Watch {
    fn new(progress: Option<Py<PyAny>>, stop: Arc<AtomicBool>) -> Self {
        Self {
            progress,
            stop,
            last: None,
            raised: None,
        }
    }

    /// One report of the core: `info` is what `progress` is called with; `urgent` (a new
    /// phase) reports within [`POLL`] of the last one too.
    fn poll(
        &mut self,
        urgent: bool,
        info: impl FnOnce(Python<'_>) -> PyResult<Bound<'_, PyDict>>,
    ) -> ControlFlow<()> {
        if self.raised.is_some() || self.stop.load(Ordering::Relaxed) {
            return ControlFlow::Break(());
        }
        let Some(progress) = &self.progress else {
            return ControlFlow::Continue(());
        };
        let now = Instant::now();
        if !urgent && self.last.is_some_and(|t| now - t < POLL) {
            return ControlFlow::Continue(());
        }
        self.last = Some(now);
        match Python::attach(|py| progress.call1(py, (info(py)?,)).map(drop)) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.raised = Some(e);
                ControlFlow::Break(())
            }
        }
    }

    /// The call's result, unless `progress` raised.
    fn finish<T>(
        self,
        result: Result<T, delmesh::Error>,
        to_py: impl FnOnce(delmesh::Error) -> PyErr,
    ) -> PyResult<T> {
        match self.raised {
            Some(e) => Err(e),
            None => result.map_err(to_py),
        }
    }
}

/// Runs `work` on a thread of its own while this one takes the GIL back every [`POLL`] to run
/// Python's signal handlers. A Ctrl-C raises `KeyboardInterrupt` at once; the work gets the
/// flag it raises (`stop`), which a [`Watch`] turns into the end of the run at its next report,
/// and work that cannot stop part way is left to finish on its own and dropped.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(Arc<AtomicBool>) -> T + Send + 'static,
) -> PyResult<T> {
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let flag = Arc::clone(&stop);
    std::thread::Builder::new()
        .name("delmesh".into())
        // As much stack as the main thread the work used to run on (8 MiB on Linux), and more.
        .stack_size(16 << 20)
        .spawn(move || {
            if tx.send(work(flag)).is_err() {
                // The receiver is gone only after a Ctrl-C: nobody wants the result then.
            }
        })
        .map_err(|e| DelmeshError::new_err(format!("could not start a thread: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver goes along and back: it may be used from one thread at a time only.
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(out) => return Ok(out),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            // The work panicked (its message is on standard error): a bug, as a panic is.
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(pyo3::panic::PanicException::new_err(
                    "delmesh panicked (a bug; its message is on standard error)",
                ))
            }
        }
    }
}

/// Below this many vertices a heat query runs on the calling thread: a thread of its own
/// would cost more than the query, which ends before a Ctrl-C matters.
const INTERRUPTIBLE_QUERY_VERTICES: usize = 100_000;

/// Maps a core error to the Python exception class a user would catch.
fn to_py(err: delmesh::Error) -> PyErr {
    use delmesh::Error as E;
    match &err {
        E::Index(_)
        | E::Build(BuildError::OutOfScale(_))
        | E::Construct(ConstructError::NoArea { .. })
        | E::Simplify(SimplifyError::NoArea { .. }) => MeshArrayError::new_err(err.to_string()),
        E::Read(_) | E::Write(_) | E::ArraysInFile { .. } => {
            MeshFileError::new_err(err.to_string())
        }
        E::Render(RenderError::Exists { .. } | RenderError::Io { .. }) => {
            MeshFileError::new_err(err.to_string())
        }
        E::Soup(_) | E::SoupInFile { .. } | E::Build(_) => {
            NonManifoldError::new_err(err.to_string())
        }
        _ => DelmeshError::new_err(err.to_string()),
    }
}

/// Copies validated `(V, F)` numpy arrays into an [`IndexedMesh`].
fn mesh_from_arrays(
    v: &PyReadonlyArray2<'_, f64>,
    f: &PyReadonlyArray2<'_, i64>,
) -> PyResult<IndexedMesh> {
    let (v, f) = (v.as_array(), f.as_array());
    if v.ncols() != 3 {
        return Err(MeshArrayError::new_err(format!(
            "V must have shape (#V, 3), not {:?}",
            v.shape()
        )));
    }
    if f.ncols() != 3 {
        return Err(MeshArrayError::new_err(format!(
            "F must have shape (#F, 3), not {:?}",
            f.shape()
        )));
    }
    let positions: Vec<[f64; 3]> = v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let n = positions.len() as i64;
    let mut triangles = Vec::with_capacity(f.nrows());
    for (row, r) in f.rows().into_iter().enumerate() {
        let t = [r[0], r[1], r[2]];
        if t.iter().any(|&i| i < 0 || i >= n) {
            return Err(MeshArrayError::new_err(format!(
                "F row {row} {t:?} refers to a vertex outside 0..{n}"
            )));
        }
        triangles.push([t[0] as u32, t[1] as u32, t[2] as u32]);
    }
    let mesh = IndexedMesh::new(positions, triangles).map_err(|e| to_py(e.into()))?;
    mesh.check_scale().map_err(|e| to_py(e.into()))?;
    Ok(mesh)
}

/// Hands an [`IndexedMesh`] back as `(V float64 #V x 3, F int64 #F x 3)`.
fn arrays_from_mesh<'py>(py: Python<'py>, mesh: &IndexedMesh) -> PyResult<Arrays<'py>> {
    let v: Vec<f64> = mesh.positions.iter().flatten().copied().collect();
    let f: Vec<i64> = mesh
        .triangles
        .iter()
        .flatten()
        .map(|&i| i64::from(i))
        .collect();
    let shape_err = |e: numpy::ndarray::ShapeError| DelmeshError::new_err(e.to_string());
    let v = Array2::from_shape_vec((mesh.positions.len(), 3), v).map_err(shape_err)?;
    let f = Array2::from_shape_vec((mesh.triangles.len(), 3), f).map_err(shape_err)?;
    Ok((v.into_pyarray(py), f.into_pyarray(py)))
}

fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| DelmeshError::new_err(e.to_string()))
}

#[pyfunction]
#[pyo3(signature = (path, repair=false))]
fn read_mesh<'py>(py: Python<'py>, path: PathBuf, repair: bool) -> PyResult<(Arrays<'py>, String)> {
    let options = RepairOptions {
        make_manifold: repair,
        ..RepairOptions::default()
    };
    let (mesh, report) = py
        .detach(|| delmesh::read_mesh(&path, &options))
        .map_err(to_py)?;
    Ok((arrays_from_mesh(py, &mesh)?, to_json(&report)?))
}

#[pyfunction]
#[pyo3(signature = (path, v, f, overwrite=false, binary=true))]
fn write_mesh(
    path: PathBuf,
    v: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray2<'_, i64>,
    overwrite: bool,
    binary: bool,
) -> PyResult<()> {
    let mut mesh = mesh_from_arrays(&v, &f)?;
    if binary && io::Format::from_path(&path) == Some(io::Format::Stl) {
        // Single precision: the edges the rounding tips NLD are mended (a mesh that does not
        // build, e.g. a non-manifold one, is written as it is).
        // Before the rounding, which would make a clash look like the mesh's own.
        io::check_single_precision(&path, &mesh).map_err(|e| to_py(e.into()))?;
        if let Ok(mut built) = Mesh::from_indexed(&mesh) {
            delaunay::round_to_f32(&mut built);
            mesh = built.to_indexed();
        }
    }
    let options = WriteOptions {
        overwrite,
        binary,
        ..WriteOptions::default()
    };
    io::write_mesh(&path, &mesh, &options).map_err(|e| to_py(e.into()))
}

#[pyfunction]
#[pyo3(signature = (v, f, ref_v=None, ref_f=None, samples=None, seed=None, certified=false))]
#[allow(clippy::too_many_arguments)] // the Python keywords, one by one
fn metrics_json(
    py: Python<'_>,
    v: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray2<'_, i64>,
    ref_v: Option<PyReadonlyArray2<'_, f64>>,
    ref_f: Option<PyReadonlyArray2<'_, i64>>,
    samples: Option<usize>,
    seed: Option<u64>,
    certified: bool,
) -> PyResult<String> {
    let mesh = mesh_from_arrays(&v, &f)?;
    let reference = match (ref_v, ref_f) {
        (Some(rv), Some(rf)) => Some(mesh_from_arrays(&rv, &rf)?),
        (None, None) => None,
        _ => return Err(MeshArrayError::new_err("ref must be a (V, F) pair")),
    };
    let defaults = CompareOptions::default();
    let options = CompareOptions {
        samples: samples.unwrap_or(defaults.samples),
        seed: seed.unwrap_or(defaults.seed),
    };
    let report = interruptible(py, move |_| {
        let report = Report::new(&mesh, reference.as_ref(), &options);
        match (&reference, certified) {
            (Some(r), true) => report.with_certified(&mesh, r),
            _ => report,
        }
    })?;
    to_json(&report)
}

#[pyfunction]
#[pyo3(signature = (kind, faces=None, seed=None, perturb=None))]
fn generate_mesh<'py>(
    py: Python<'py>,
    kind: &str,
    faces: Option<usize>,
    seed: Option<u64>,
    perturb: Option<f64>,
) -> PyResult<Arrays<'py>> {
    let Some(kind) = Kind::from_name(kind) else {
        let names: Vec<&str> = Kind::all().iter().map(|k| k.name()).collect();
        return Err(DelmeshError::new_err(format!(
            "unknown mesh kind '{kind}'; choose one of: {}",
            names.join(", ")
        )));
    };
    let defaults = GenerateOptions::default();
    let perturb = perturb.unwrap_or(defaults.perturb);
    if !(perturb.is_finite() && perturb >= 0.0) {
        return Err(DelmeshError::new_err(format!(
            "perturb must be finite and >= 0, not {perturb}"
        )));
    }
    let options = GenerateOptions {
        faces: faces.unwrap_or(defaults.faces),
        seed: seed.unwrap_or(defaults.seed),
        perturb,
    };
    let mesh = py.detach(|| generate::generate(kind, &options));
    // The noise is a fraction of the edge length with no upper bound (as for `generate
    // --perturb`): a mesh that every other function would refuse is refused here.
    if let Err(IndexError::OutOfScale { largest, .. }) = mesh.check_scale() {
        return Err(DelmeshError::new_err(format!(
            "perturb {perturb:?} moves vertices beyond the |coordinate| <= 1e30 delmesh accepts \
             (largest {largest:.3e}); use a smaller perturb"
        )));
    }
    arrays_from_mesh(py, &mesh)
}

#[pyfunction]
#[pyo3(signature = (v, f, delta=None, delta_factor=None, max_insertions=None, flip_coplanar=true, max_hausdorff=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn construct<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    delta: Option<f64>,
    delta_factor: Option<f64>,
    max_insertions: Option<usize>,
    flip_coplanar: bool,
    max_hausdorff: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Arrays<'py>, String)> {
    let indexed = mesh_from_arrays(&v, &f)?;
    // Checked here, in this function's terms: the library names its own fields and reports
    // the delta a factor resolves to.
    for (keyword, value) in [
        ("delta", delta),
        ("delta_factor", delta_factor),
        ("max_hausdorff", max_hausdorff),
    ] {
        if let Some(x) = value.filter(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(DelmeshError::new_err(format!(
                "{keyword}: {x:?} is not a finite number >= 0"
            )));
        }
    }
    let delta = match (delta, delta_factor) {
        (Some(_), Some(_)) => {
            return Err(DelmeshError::new_err(
                "give delta or delta_factor, not both",
            ))
        }
        (Some(d), None) => Delta::Absolute(d),
        (None, Some(k)) => Delta::Factor(k),
        (None, None) => Delta::Default,
    };
    let defaults = ConstructOptions::default();
    let options = ConstructOptions {
        delta,
        max_insertions,
        flip_coplanar,
        max_hausdorff_rel: max_hausdorff.unwrap_or(defaults.max_hausdorff_rel),
        check_invariants: false,
        ..defaults
    };
    let delta = options.delta;
    let (result, watch) = interruptible(py, move |stop| {
        let mut watch = Watch::new(progress, stop);
        let result = (|| -> Result<_, delmesh::Error> {
            let mut mesh = Mesh::from_indexed(&indexed)?;
            let report = delaunay::construct_with_progress(&mut mesh, &options, &mut |p| {
                watch.poll(false, |py| {
                    let info = PyDict::new(py);
                    info.set_item("pops", p.pops)?;
                    info.set_item("queue_len", p.queue_len)?;
                    info.set_item("vertices", p.vertices)?;
                    Ok(info)
                })
            })?;
            Ok((mesh.to_indexed(), report))
        })();
        (result, watch)
    })?;
    let (out, report) = watch.finish(result, |err| match (&err, delta) {
        // A finite factor can still overflow once multiplied by the mesh's length.
        (
            delmesh::Error::Construct(ConstructError::InvalidOption {
                name: "delta",
                value,
                ..
            }),
            Delta::Factor(k),
        ) => DelmeshError::new_err(format!(
            "delta_factor: {k:?} gives delta = {value:?}, not a finite length >= 0"
        )),
        _ => to_py(err),
    })?;
    Ok((arrays_from_mesh(py, &out)?, to_json(&report)?))
}

#[pyfunction]
#[pyo3(signature = (v, f, target_vertices=None, ratio=None, max_hausdorff=None, feature_angle=None, fit=true, min_angle=10.0, relax=true, lock_boundary=true, exchange=true, quality_retry=true, polish=true, progress=None))]
#[allow(clippy::too_many_arguments)]
fn simplify<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    target_vertices: Option<i64>,
    ratio: Option<f64>,
    max_hausdorff: Option<f64>,
    feature_angle: Option<f64>,
    fit: bool,
    min_angle: f64,
    relax: bool,
    lock_boundary: bool,
    exchange: bool,
    quality_retry: bool,
    polish: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Arrays<'py>, String)> {
    let indexed = mesh_from_arrays(&v, &f)?;
    let target = match (target_vertices, ratio) {
        (Some(n), None) => Target::Vertices(usize::try_from(n).map_err(|_| {
            DelmeshError::new_err(format!("target_vertices must be >= 0, not {n}"))
        })?),
        (None, Some(r)) => Target::Ratio(r),
        _ => {
            return Err(DelmeshError::new_err(
                "give exactly one of target_vertices and ratio",
            ))
        }
    };
    let options = SimplifyOptions {
        target,
        max_hausdorff_rel: max_hausdorff,
        feature_angle_deg: feature_angle,
        fit_vertices: fit,
        min_angle_deg: min_angle,
        relax_angles: relax,
        lock_boundary,
        exchange_vertices: exchange,
        quality_retry,
        polish_peaks: polish,
        ..SimplifyOptions::default()
    };
    delmesh::simplify::check_options(&options).map_err(|err| match err {
        // The message in this function's terms: its keyword, not the library's field.
        SimplifyError::BadOption { name, reason } => {
            let keyword = match name {
                "target" => "ratio",
                "max_hausdorff_rel" => "max_hausdorff",
                "min_angle_deg" => "min_angle",
                "feature_angle_deg" => "feature_angle",
                other => other,
            };
            DelmeshError::new_err(format!("{keyword}: {reason}"))
        }
        other => to_py(other.into()),
    })?;
    let (result, watch) = interruptible(py, move |stop| {
        let mut watch = Watch::new(progress, stop);
        let mut phase = None;
        let result = (|| -> Result<_, delmesh::Error> {
            let mut mesh = Mesh::from_indexed(&indexed)?;
            let report = simplify_with_progress(&mut mesh, &options, &mut |p| {
                let urgent = phase.replace(p.phase) != Some(p.phase);
                watch.poll(urgent, |py| {
                    let info = PyDict::new(py);
                    // The report's spelling of the phase ("removing", "fitting", ...).
                    let name = serde_json::to_value(p.phase)
                        .map_err(|e| DelmeshError::new_err(e.to_string()))?;
                    info.set_item("phase", name.as_str())?;
                    info.set_item("step", p.step)?;
                    info.set_item("vertices", p.vertices)?;
                    info.set_item("target", p.target)?;
                    info.set_item("nld_edges", p.nld_edges)?;
                    Ok(info)
                })
            })?;
            Ok((mesh.to_indexed(), report))
        })();
        (result, watch)
    })?;
    let (out, report) = watch.finish(result, to_py)?;
    Ok((arrays_from_mesh(py, &out)?, to_json(&report)?))
}

/// Python's view of heat sources: vertex indices.
fn vertex_sources(sources: Vec<i64>, n: usize) -> PyResult<Vec<Source>> {
    sources
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            u32::try_from(s)
                .ok()
                .filter(|&v| (v as usize) < n)
                .map(Source::Vertex)
                .ok_or_else(|| {
                    MeshArrayError::new_err(format!("source {i}: vertex {s} is outside 0..{n}"))
                })
        })
        .collect()
}

fn boundary_from_name(name: &str) -> PyResult<Boundary> {
    match name {
        "neumann" => Ok(Boundary::Neumann),
        "dirichlet" => Ok(Boundary::Dirichlet),
        "average" => Ok(Boundary::Average),
        _ => Err(DelmeshError::new_err(format!(
            "boundary must be 'neumann', 'dirichlet' or 'average', not '{name}'"
        ))),
    }
}

/// A heat-method geodesic distance solver: factors once, answers many sources.
#[pyclass(module = "delmesh._delmesh", name = "HeatSolver")]
struct PyHeatSolver {
    solver: Arc<HeatSolver>,
}

#[pymethods]
impl PyHeatSolver {
    #[new]
    #[pyo3(signature = (v, f, t_coef=1.0, boundary="average"))]
    fn new(
        py: Python<'_>,
        v: PyReadonlyArray2<'_, f64>,
        f: PyReadonlyArray2<'_, i64>,
        t_coef: f64,
        boundary: &str,
    ) -> PyResult<Self> {
        let mesh = mesh_from_arrays(&v, &f)?;
        let options = HeatOptions {
            t_coef,
            boundary: boundary_from_name(boundary)?,
        };
        let solver =
            interruptible(py, move |_| HeatSolver::new(&mesh, &options))?.map_err(|e| match e {
                // The library's Display spells 1e-300 out in 300 digits.
                HeatError::InvalidTimeCoefficient { t_coef } => {
                    let (lo, hi) = T_COEF_RANGE;
                    DelmeshError::new_err(format!(
                        "t_coef must be in [{lo:e}, {hi:e}], not {t_coef:?}"
                    ))
                }
                other => to_py(other.into()),
            })?;
        Ok(Self {
            solver: Arc::new(solver),
        })
    }

    /// Distance from the nearest of the source vertices, one value per vertex.
    fn distance<'py>(
        &self,
        py: Python<'py>,
        sources: Vec<i64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sources = vertex_sources(sources, self.solver.n_vertices())?;
        let d = if self.solver.n_vertices() < INTERRUPTIBLE_QUERY_VERTICES {
            py.detach(|| self.solver.distance(&sources))
        } else {
            let solver = Arc::clone(&self.solver);
            interruptible(py, move |_| solver.distance(&sources))?
        }
        .map_err(|e| to_py(e.into()))?;
        Ok(d.into_pyarray(py))
    }
}

#[pyfunction]
#[pyo3(signature = (v, f, width=800, height=800, azimuth=30.0, elevation=20.0, scalar=None, scalar_range=None, isolines=0, wireframe=false, highlight_nld=false, smooth=false, title=None, path=None, overwrite=false))]
#[allow(clippy::too_many_arguments)]
fn render_rgb<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    width: u32,
    height: u32,
    azimuth: f64,
    elevation: f64,
    scalar: Option<PyReadonlyArray1<'py, f64>>,
    scalar_range: Option<(f64, f64)>,
    isolines: usize,
    wireframe: bool,
    highlight_nld: bool,
    smooth: bool,
    title: Option<String>,
    path: Option<PathBuf>,
    overwrite: bool,
) -> PyResult<(Bound<'py, PyArray1<u8>>, u32, u32)> {
    let mesh = mesh_from_arrays(&v, &f)?;
    let scalar = match scalar {
        Some(s) => Some(
            s.as_slice()
                .map_err(|e| MeshArrayError::new_err(e.to_string()))?
                .to_vec(),
        ),
        None => None,
    };
    let options = RenderOptions {
        size: (width, height),
        view: (azimuth, elevation),
        scalar,
        scalar_range,
        isolines,
        wireframe,
        highlight_nld,
        smooth,
        title,
    };
    let image = py
        .detach(|| -> Result<_, render::RenderError> {
            let image = render::render(&mesh, &options)?;
            if let Some(path) = &path {
                image.write_png(path, overwrite)?;
            }
            Ok(image)
        })
        .map_err(|e| to_py(e.into()))?;
    let (w, h) = (image.width, image.height);
    Ok((image.rgb.into_pyarray(py), w, h))
}

#[pymodule]
fn _delmesh(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DelmeshError", py.get_type::<DelmeshError>())?;
    m.add("MeshArrayError", py.get_type::<MeshArrayError>())?;
    m.add("MeshFileError", py.get_type::<MeshFileError>())?;
    m.add("NonManifoldError", py.get_type::<NonManifoldError>())?;
    // The limits the Python layer checks counts against, from their one source.
    m.add("MAX_FACES", generate::MAX_FACES)?;
    m.add("MAX_SAMPLES", MAX_SAMPLES)?;
    m.add("MAX_SIDE", render::MAX_SIDE)?;
    m.add("MAX_PIXELS", render::MAX_PIXELS)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_json, m)?)?;
    m.add_function(wrap_pyfunction!(generate_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(construct, m)?)?;
    m.add_function(wrap_pyfunction!(simplify, m)?)?;
    m.add_function(wrap_pyfunction!(render_rgb, m)?)?;
    m.add_class::<PyHeatSolver>()?;
    Ok(())
}
