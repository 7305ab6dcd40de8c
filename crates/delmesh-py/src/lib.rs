//! Python bindings for delmesh: borrow numpy arrays, validate them (errors name the bad row),
//! call the core, hand numpy arrays back. The Python package `delmesh` (python/delmesh) wraps
//! these private functions with dtype coercion, docstrings and type stubs.

use std::path::PathBuf;

use delmesh::generate::{self, GenerateOptions, Kind};
use delmesh::io::{self, WriteOptions};
use delmesh::metrics::{self, CompareOptions, Report};
use delmesh::soup::RepairOptions;
use delmesh::IndexedMesh;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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

type Arrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

/// Maps a core error to the Python exception class a user would catch.
fn to_py(err: delmesh::Error) -> PyErr {
    use delmesh::Error as E;
    match &err {
        E::Index(_) => MeshArrayError::new_err(err.to_string()),
        E::Read(_) | E::Write(_) => MeshFileError::new_err(err.to_string()),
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
    IndexedMesh::new(positions, triangles).map_err(|e| to_py(e.into()))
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
    let mesh = mesh_from_arrays(&v, &f)?;
    let options = WriteOptions {
        overwrite,
        binary,
        ..WriteOptions::default()
    };
    io::write_mesh(&path, &mesh, &options).map_err(|e| to_py(e.into()))
}

#[pyfunction]
#[pyo3(signature = (v, f, ref_v=None, ref_f=None, samples=None, seed=None))]
fn metrics_json(
    py: Python<'_>,
    v: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray2<'_, i64>,
    ref_v: Option<PyReadonlyArray2<'_, f64>>,
    ref_f: Option<PyReadonlyArray2<'_, i64>>,
    samples: Option<usize>,
    seed: Option<u64>,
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
    let report = py.detach(|| Report {
        metrics: metrics::compute(&mesh),
        comparison: reference
            .as_ref()
            .map(|r| metrics::compare(&mesh, r, &options)),
    });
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
    arrays_from_mesh(py, &mesh)
}

#[pymodule]
fn _delmesh(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DelmeshError", py.get_type::<DelmeshError>())?;
    m.add("MeshArrayError", py.get_type::<MeshArrayError>())?;
    m.add("MeshFileError", py.get_type::<MeshFileError>())?;
    m.add("NonManifoldError", py.get_type::<NonManifoldError>())?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_json, m)?)?;
    m.add_function(wrap_pyfunction!(generate_mesh, m)?)?;
    Ok(())
}
