//! skyroute._core: thin PyO3 bindings of skyroute-core (placeholder, filled by the Python work).
use pyo3::prelude::*;

#[pymodule]
fn _core(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
