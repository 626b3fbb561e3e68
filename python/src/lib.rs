//! `tessera._tessera`: the Rust half of the Python package. Thin: it builds tessera scenes
//! from plain values (file paths, byte buffers of known shape, numbers and strings) and
//! returns plain values (bytes with their shape, JSON text); the Python half (`tessera/`)
//! makes numpy arrays of them, keeps each scene's recipe for pickling, and checks arguments.
//!
//! Rendering and checking release the interpreter (`Python::detach`), so threads and Dask
//! workers run in parallel. Errors become `ValueError` (bad input), `OSError` (files) or
//! `MemoryError` (past a limit), with the library's message; nothing here panics on input.

mod build;
mod check;
mod frame;

use pyo3::exceptions::{PyMemoryError, PyOSError, PyValueError};
use pyo3::prelude::*;

/// The library's error as the Python exception a user expects.
pub(crate) fn py_err(e: tessera::Error) -> PyErr {
    let message = e.to_string();
    match e {
        tessera::Error::Io { .. } => PyOSError::new_err(message),
        tessera::Error::Limit { .. } => PyMemoryError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A message as `ValueError`.
pub(crate) fn value_err(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The library is built for x86-64-v3 (the workspace's target CPU): refuse to load on a CPU
/// without AVX2 and FMA rather than die of an illegal instruction later.
fn cpu_supports_build() -> PyResult<()> {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            return Err(pyo3::exceptions::PyImportError::new_err(
                "this tessera was built for CPUs with AVX2 and FMA (x86-64-v3); rebuild it with \
                 RUSTFLAGS=\"-C target-cpu=x86-64-v2\" pip install ./python",
            ));
        }
    }
    Ok(())
}

#[pymodule]
fn _tessera(m: &Bound<'_, PyModule>) -> PyResult<()> {
    cpu_supports_build()?;
    m.add_class::<build::NativeScene>()?;
    m.add_function(wrap_pyfunction!(frame::render, m)?)?;
    m.add_function(wrap_pyfunction!(check::check, m)?)?;
    m.add_function(wrap_pyfunction!(check::repair, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
