//! `Config`: an experiment configuration, its keyword overrides and its pickled form.

use crate::common::{json_to_py, module_function, py_to_json};
use crate::errors::{config_error, ConfigError};
use modevo_evolve::config::Config;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use std::path::PathBuf;

/// `config` with `overrides` applied: each key a dotted path into the config's sections
/// (`"evaluation.duration"`; `evaluation__duration` as a keyword), each value what that
/// key takes in the file (numbers, numpy scalars, strings, lists). The result is checked
/// as a file is: unknown keys and bad values raise ConfigError naming `label`, the
/// overrides and the key.
fn with_overrides(
    py: Python<'_>,
    config: Config,
    overrides: Option<&Bound<'_, PyDict>>,
    label: &str,
) -> PyResult<Config> {
    let Some(overrides) = overrides.filter(|o| !o.is_empty()) else {
        return Ok(config);
    };
    let mut tree = serde_json::to_value(&config).expect("a Config always serialises");
    // The sections a written config leaves out when they hold their defaults (the paper's
    // task, flat ground) are there to be changed all the same.
    let sections = tree.as_object_mut().expect("a Config is a table");
    sections
        .entry("task")
        .or_insert_with(|| serde_json::to_value(&config.task).expect("a task serialises"));
    sections.entry("environment").or_insert_with(|| {
        serde_json::to_value(&config.environment).expect("a terrain serialises")
    });
    let mut names = Vec::new();
    for (key, value) in overrides.iter() {
        let key: String = key.extract()?;
        let path: Vec<&str> = if key.contains('.') {
            key.split('.').collect()
        } else {
            key.split("__").collect()
        };
        if path.len() < 2 || path.iter().any(|p| p.is_empty()) {
            return Err(ConfigError::new_err(format!(
                "{label}: override {key:?}: name a key by its section, as \"evaluation.duration\" (or evaluation__duration)"
            )));
        }
        if let Some(at) = non_finite(&value, "")? {
            return Err(ConfigError::new_err(format!(
                "{label}: override {key:?}: {at}is not a finite number (NaN and infinities are \
                 not config values)"
            )));
        }
        let value: Value = serde_json::from_str(&py_to_json(py, &value)?)
            .map_err(|e| ConfigError::new_err(format!("{label}: override {key:?}: {e}")))?;
        let (last, sections) = path.split_last().expect("two parts at least");
        let mut node = &mut tree;
        for (depth, part) in sections.iter().enumerate() {
            node = match node.get_mut(*part) {
                Some(n) if n.is_object() => n,
                _ => {
                    return Err(ConfigError::new_err(format!(
                        "{label}: override {key:?}: there is no section [{}]",
                        path[..=depth].join(".")
                    )))
                }
            };
        }
        node.as_object_mut()
            .expect("checked above")
            .insert((*last).to_string(), value);
        names.push(key);
    }
    let label = format!("{label} with overrides {}", names.join(", "));
    let config: Config =
        serde_json::from_value(tree).map_err(|e| ConfigError::new_err(format!("{label}: {e}")))?;
    config.validate(&label).map_err(config_error)?;
    Ok(config)
}

/// Where in `value` (dicts, lists, numbers) a float is NaN or infinite: `"key.sub = nan "`
/// with `at` the path so far (empty at the top), None when every number is finite.
fn non_finite(value: &Bound<'_, PyAny>, at: &str) -> PyResult<Option<String>> {
    let here = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    if let Ok(d) = value.downcast::<PyDict>() {
        for (k, v) in d.iter() {
            if let Some(p) = non_finite(&v, &here(&k.str()?.to_string()))? {
                return Ok(Some(p));
            }
        }
        return Ok(None);
    }
    if value.is_instance_of::<pyo3::types::PyString>() || value.hasattr("keys")? {
        return Ok(None);
    }
    if let Ok(items) = value.try_iter() {
        for (k, v) in items.enumerate() {
            if let Some(p) = non_finite(&v?, &format!("{at}[{k}]"))? {
                return Ok(Some(p));
            }
        }
        return Ok(None);
    }
    if value.is_instance_of::<pyo3::types::PyInt>() {
        return Ok(None);
    }
    match value.extract::<f64>() {
        Ok(x) if !x.is_finite() => {
            let shown = value.repr()?.to_string();
            Ok(Some(if at.is_empty() {
                format!("{shown} ")
            } else {
                format!("{at} = {shown} ")
            }))
        }
        _ => Ok(None),
    }
}

/// An experiment configuration: the TOML file of `configs/`, validated as the CLI does.
#[pyclass(name = "Config", module = "modevo", frozen)]
#[derive(Clone)]
pub(crate) struct PyConfig {
    pub(crate) inner: Config,
}

#[pymethods]
impl PyConfig {
    /// The paper's settings (every key's default; docs/config.md), with keyword overrides
    /// (`Config(**{"evaluation.duration": 2.0})`, `Config(evaluation__duration=2.0)`).
    #[new]
    #[pyo3(signature = (**overrides))]
    fn new(py: Python<'_>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = with_overrides(py, Config::default(), overrides, "the default config")?;
        Ok(PyConfig { inner })
    }

    /// The paper's settings (every key's default; docs/config.md).
    #[staticmethod]
    fn default() -> Self {
        PyConfig {
            inner: Config::default(),
        }
    }

    /// Reads and validates a config file, then applies keyword overrides
    /// (`Config.load(path, **{"evaluation.duration": 2.0})`, see `replace`); raises
    /// ConfigError naming the file, key and reason.
    #[staticmethod]
    #[pyo3(signature = (path, **overrides))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let inner = Config::load(&path).map_err(config_error)?;
        let inner = with_overrides(py, inner, overrides, &path.display().to_string())?;
        Ok(PyConfig { inner })
    }

    /// A copy with some keys changed, each named by its section: `c.replace(**{
    /// "evaluation.duration": 2.0, "experiment.seed": np.int64(3)})` or
    /// `c.replace(evaluation__duration=2.0)`. Values are what the key takes in the file
    /// (numpy scalars accepted); the result is validated as a file is (ConfigError).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, py: Python<'_>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = with_overrides(py, self.inner.clone(), overrides, "the config")?;
        Ok(PyConfig { inner })
    }

    /// Pickle and copy: the exact JSON form (every key, floats bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = serde_json::to_string(&self.inner).expect("a Config always serialises");
        Ok((module_function(py, "_config_from_json")?, (text,)))
    }

    /// Parses and validates TOML text; `label` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, label = "<string>"))]
    fn from_toml(text: &str, label: &str) -> PyResult<Self> {
        Config::from_toml(text, label)
            .map(|inner| PyConfig { inner })
            .map_err(config_error)
    }

    /// The resolved configuration as TOML (every key, defaults included).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The configuration as nested dicts, one per section.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner).expect("a Config always serialises");
        json_to_py(py, &text)
    }

    /// A configuration from nested dicts (sections → keys; missing keys take defaults),
    /// validated like a file; `label` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (sections, label = "<dict>"))]
    fn from_dict(py: Python<'_>, sections: &Bound<'_, PyAny>, label: &str) -> PyResult<Self> {
        // Config's serde rules (unknown keys refused, defaults filled) and its validation.
        if let Some(at) = non_finite(sections, "")? {
            return Err(ConfigError::new_err(format!(
                "{label}: {at}is not a finite number (NaN and infinities are not config values)"
            )));
        }
        let text = py_to_json(py, sections)?;
        let config: Config = serde_json::from_str(&text)
            .map_err(|e| ConfigError::new_err(format!("{label}: {e}")))?;
        config.validate(label).map_err(config_error)?;
        Ok(PyConfig { inner: config })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let e = &self.inner.experiment;
        format!(
            "Config(name={:?}, population={}, generations={}, runs={}, seed={})",
            e.name, e.population, e.generations, e.runs, e.seed
        )
    }
}

/// The given config, or the paper's.
pub(crate) fn config_or_default(config: Option<&PyConfig>) -> Config {
    config.map(|c| c.inner.clone()).unwrap_or_default()
}

/// A Config from its pickled form (`Config.__reduce__`: its JSON).
#[pyfunction]
pub(crate) fn _config_from_json(text: &str) -> PyResult<PyConfig> {
    let config: Config = serde_json::from_str(text)
        .map_err(|e| ConfigError::new_err(format!("a pickled Config: {e}")))?;
    config.validate("a pickled Config").map_err(config_error)?;
    Ok(PyConfig { inner: config })
}
