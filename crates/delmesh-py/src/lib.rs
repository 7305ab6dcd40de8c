//! Python bindings for delmesh.
use pyo3::prelude::*;

#[pymodule]
fn _delmesh(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
