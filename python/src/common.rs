//! What the classes share: the worker pool, JSON and numpy conversions, and the module's
//! own functions (the constructors `__reduce__` hands to pickle).

use crate::errors::ModevoError;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A rayon pool of `threads` workers (0 or None = one per core).
pub(crate) fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| ModevoError::new_err(format!("cannot start worker threads: {e}")))
}

/// A JSON text as Python objects (dicts, lists, floats: floats round-trip exactly).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// Python objects (dicts, lists, numbers, strings; numpy scalars and arrays too) as JSON
/// text; NaN and infinities are refused (ValueError), as JSON has none.
pub(crate) fn py_to_json(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let kwargs = PyDict::new(py);
    kwargs.set_item("default", wrap_pyfunction!(_json_default, py)?)?;
    kwargs.set_item("allow_nan", false)?;
    py.import("json")?
        .call_method("dumps", (value,), Some(&kwargs))?
        .extract::<String>()
}

/// `json.dumps`'s fallback: a numpy scalar as its Python value (`np.int64(3)` → 3,
/// `np.float32(0.5)` → 0.5, `np.bool_(True)` → True), a numpy array as a list.
#[pyfunction]
pub(crate) fn _json_default<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    if let Ok(np) = py.import("numpy") {
        if obj.is_instance(&np.getattr("generic")?)? {
            return obj.call_method0("item");
        }
        if obj.is_instance(&np.getattr("ndarray")?)? {
            return obj.call_method0("tolist");
        }
    }
    Err(PyTypeError::new_err(format!(
        "{} is not a number, string, bool, list or dict",
        obj.get_type().name()?
    )))
}

/// A function of this module (the constructors `__reduce__` hands to pickle).
pub(crate) fn module_function<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("modevo._modevo")?.getattr(name)
}

/// A numpy array of `values` (float64, or the dtype named) in `shape`.
pub(crate) fn np_array<'py>(
    py: Python<'py>,
    values: impl IntoPyObject<'py>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", dtype)?;
    py.import("numpy")?
        .call_method("array", (values,), Some(&kwargs))
}

/// A float64 numpy array (writable, owning its data) of `values` in `shape`.
pub(crate) fn f64_array<'py>(
    py: Python<'py>,
    values: &[f64],
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_ne_bytes()).collect();
    py.import("numpy")?
        .call_method1(
            "frombuffer",
            (pyo3::types::PyByteArray::new(py, &bytes), "float64"),
        )?
        .call_method1("reshape", (shape.to_vec(),))
}

/// A float as Python's `repr` writes it (`0.1`, `nan`, `1e-05`): for the classes' reprs.
pub(crate) fn float_repr(py: Python<'_>, x: f64) -> PyResult<String> {
    Ok(pyo3::types::PyFloat::new(py, x).repr()?.to_string())
}
