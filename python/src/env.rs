//! The compiled cores of `modevo.Env` and `modevo.ModevoPolicy` (python/modevo/env.py).

use crate::common::f64_array;
use crate::config::{config_or_default, PyConfig};
use crate::errors::{message, ModevoError};
use crate::failures::{failure_mode, joint_list};
use crate::genome::PyGenome;
use modevo_evolve::eval::episode::{
    reading_from, GLOBAL_OBSERVATION, MODULE_OBSERVATION, RAW_READINGS,
};
use modevo_evolve::eval::{Actuation, ControllerPolicy, Episode, EpisodeError, Failure, Robot};
use modevo_model::control::ModuleReading;
use modevo_model::genome::SENSOR_SLOTS;
use modevo_sim::scene::Scene;
use modevo_sim::{EngineBackend, World};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// The compiled core of `modevo.Env` (python/modevo/env.py): one run of a robot, intact or
/// under one failure, stepped one control period at a time (crates/evolve/src/eval/episode.rs). Bound
/// to the thread that made it (its renderer's OpenGL context is).
#[pyclass(name = "_EnvCore", module = "modevo._modevo", unsendable)]
pub(crate) struct PyEnvCore {
    ep: Episode<EngineBackend>,
    actuation: Actuation,
    /// The run's body in MuJoCo, posed from the episode's world to be drawn (made at the
    /// first render).
    scene: Option<Scene>,
    renderer: Option<(u32, u32, modevo_mujoco22::Renderer)>,
    camera_distance: f64,
    obs: Vec<f64>,
}

fn episode_error(e: EpisodeError) -> PyErr {
    PyValueError::new_err(e.0)
}

#[pymethods]
impl PyEnvCore {
    /// Develops, drops and settles the robot, runs modevo's controller's intact run once
    /// (the reference of `progress` and the default heading); see modevo.Env.
    #[new]
    #[pyo3(signature = (genome, config = None, failure = None, mode = None, action = "command", heading = None))]
    fn new(
        py: Python<'_>,
        genome: &PyGenome,
        config: Option<&PyConfig>,
        failure: Option<&Bound<'_, PyAny>>,
        mode: Option<&str>,
        action: &str,
        heading: Option<[f64; 2]>,
    ) -> PyResult<Self> {
        let config = config_or_default(config);
        let actuation = match action {
            "command" => Actuation::Command,
            "torque" => Actuation::Torque,
            other => {
                return Err(PyValueError::new_err(format!(
                    "action={other:?}: choose \"command\" (motor commands before the speed–torque law) or \"torque\" (torques after it)"
                )))
            }
        };
        let failure = match (failure.filter(|f| !f.is_none()), mode) {
            (None, None) => None,
            (None, Some(m)) => {
                return Err(PyValueError::new_err(format!(
                    "mode={m:?} needs a failure: the joint (or joints) it damages"
                )))
            }
            (Some(f), m) => Some(Failure {
                mode: match m {
                    Some(m) => failure_mode(m)?,
                    None => config
                        .evaluation
                        .failure_modes
                        .first()
                        .copied()
                        .unwrap_or_default(),
                },
                joints: joint_list(f)?,
            }),
        };
        let robot = Robot::develop(&genome.inner, &config.develop());
        let protocol = config.protocol();
        let ep = py
            .allow_threads(|| {
                Episode::new(
                    protocol.engine.backend(),
                    robot,
                    &protocol,
                    failure,
                    heading,
                )
            })
            .map_err(episode_error)?;
        let body = ep.body();
        let n = body.modules.len().max(1) as f64;
        let centre = body
            .modules
            .iter()
            .fold(body.modules[0].position * 0.0, |a, m| a + m.position)
            / n;
        let radius = body
            .modules
            .iter()
            .map(|m| (m.position - centre).norm() + m.half_size.norm())
            .fold(0.0, f64::max);
        Ok(PyEnvCore {
            ep,
            actuation,
            scene: None,
            renderer: None,
            camera_distance: (4.0 * radius).clamp(0.3, 100.0),
            obs: Vec::new(),
        })
    }

    /// Starts the run anew; the first observation (float64 bytes) and the info dict.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        self.ep.reset().map_err(episode_error)?;
        Ok((self.observation(py)?, self.info(py)?))
    }

    /// One control period under `action` (float64 bytes: substeps × joints, or joints):
    /// (observation, reward, terminated, truncated, info).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &[u8],
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>)> {
        let values: Vec<f64> = action
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("8 bytes")))
            .collect();
        let o = self
            .ep
            .step(&values, self.actuation)
            .map_err(episode_error)?;
        Ok((
            self.observation(py)?,
            o.reward,
            o.terminated,
            o.truncated,
            self.info(py)?,
        ))
    }

    /// The observation of the last tick (float64 numpy array).
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.ep.observation(&mut self.obs);
        f64_array(py, &self.obs, &[self.obs.len()])
    }

    /// The info dict: time, position, stable, the torques of the last period; once the run
    /// is over also where it ended as `evaluate` measures it.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let o = self.ep.outcome();
        d.set_item("time", self.ep.time())?;
        d.set_item("position", o.com)?;
        d.set_item("stable", o.stable)?;
        let applied = self.ep.applied_torques();
        let j = self.ep.body().joints.len();
        d.set_item(
            "torques",
            f64_array(py, applied, &[applied.len() / j.max(1), j])?,
        )?;
        if self.ep.done() {
            d.set_item("final_xy", [o.com[0], o.com[1]])?;
            d.set_item("start", o.start)?;
            d.set_item("dis", o.dis)?;
            d.set_item("progress", o.progress)?;
            d.set_item("rem", o.rem)?;
            d.set_item("direction", o.direction)?;
            d.set_item("note", o.note)?;
        }
        Ok(d)
    }

    /// An RGB image (bytes, height × width × 3, rows top first) of the current state.
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let Some(world) = self.ep.world() else {
            return Err(PyValueError::new_err("render() before reset()"));
        };
        if self.scene.is_none() {
            let p = self.ep.protocol();
            let scene = Scene::new(self.ep.body(), &p.physics, &p.ground)
                .map_err(|e| ModevoError::new_err(message(e)))?;
            self.scene = Some(scene);
        }
        let scene = self.scene.as_mut().expect("made above");
        scene
            .pose(world)
            .map_err(|e| ModevoError::new_err(message(e)))?;
        let data = scene.data();
        if !matches!(&self.renderer, Some((w, h, _)) if *w == width && *h == height) {
            let r = modevo_mujoco22::Renderer::new(data.model(), width, height)
                .map_err(|e| ModevoError::new_err(message(e)))?;
            self.renderer = Some((width, height, r));
        }
        let (_, _, renderer) = self.renderer.as_mut().expect("made above");
        let camera = modevo_mujoco22::CameraSpec {
            lookat: world.com(),
            distance: self.camera_distance,
            azimuth: 120.0,
            elevation: -25.0,
        };
        let image = renderer
            .render(data, &camera)
            .map_err(|e| ModevoError::new_err(message(e)))?;
        Ok(PyBytes::new(py, &image.rgb))
    }

    /// modevo's own controller for this run's body, as a policy.
    fn policy(&self) -> PyControllerPolicy {
        PyControllerPolicy {
            policy: self.ep.controller_policy(),
            modules: self.ep.body().modules.len(),
            readings: vec![ModuleReading::default(); self.ep.body().modules.len()],
            out: Vec::new(),
        }
    }

    #[getter]
    fn modules(&self) -> usize {
        self.ep.body().modules.len()
    }
    #[getter]
    fn joints(&self) -> usize {
        self.ep.body().joints.len()
    }
    #[getter]
    fn substeps(&self) -> usize {
        self.ep.substeps()
    }
    #[getter]
    fn periods(&self) -> usize {
        self.ep.periods()
    }
    #[getter]
    fn timestep(&self) -> f64 {
        self.ep.timestep()
    }
    #[getter]
    fn torque_limit(&self) -> f64 {
        self.ep.limits().torque_limit
    }
    #[getter]
    fn observation_size(&self) -> usize {
        self.ep.body().modules.len() * MODULE_OBSERVATION + GLOBAL_OBSERVATION
    }
    #[getter]
    fn heading(&self) -> [f64; 2] {
        self.ep.heading()
    }
    #[getter]
    fn reference(&self) -> Option<[f64; 2]> {
        self.ep.reference()
    }
    #[getter]
    fn start(&self) -> [f64; 2] {
        self.ep.outcome().start
    }
    #[getter]
    fn failure(&self) -> Option<(&'static str, Vec<usize>)> {
        self.ep.failure().map(|f| (f.mode.name(), f.joints.clone()))
    }
    #[getter]
    fn action(&self) -> &'static str {
        match self.actuation {
            Actuation::Command => "command",
            Actuation::Torque => "torque",
        }
    }
    #[getter]
    fn done(&self) -> bool {
        self.ep.done()
    }
}

/// The compiled core of `modevo.ModevoPolicy`: modevo's controller, fed observations.
#[pyclass(name = "_ControllerPolicy", module = "modevo._modevo")]
pub(crate) struct PyControllerPolicy {
    policy: ControllerPolicy,
    modules: usize,
    readings: Vec<ModuleReading>,
    out: Vec<f64>,
}

#[pymethods]
impl PyControllerPolicy {
    /// The commands (float64 numpy array, substeps × joints) for the period that starts
    /// with `observation` (float64 bytes of an Env observation).
    fn act<'py>(&mut self, py: Python<'py>, observation: &[u8]) -> PyResult<Bound<'py, PyAny>> {
        let obs: Vec<f64> = observation
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("8 bytes")))
            .collect();
        let want = self.modules * MODULE_OBSERVATION + GLOBAL_OBSERVATION;
        if obs.len() != want {
            return Err(PyValueError::new_err(format!(
                "the observation has {} values; this robot's have {want}",
                obs.len()
            )));
        }
        for (m, r) in self.readings.iter_mut().enumerate() {
            let at = m * MODULE_OBSERVATION + SENSOR_SLOTS;
            *r = reading_from(&obs[at..at + RAW_READINGS]);
        }
        self.policy.act(&self.readings, &mut self.out);
        let j = self.out.len() / self.policy_rows();
        f64_array(py, &self.out, &[self.policy_rows(), j])
    }

    /// Back to the controller's initial state, for a new episode.
    fn reset(&mut self) {
        self.policy.reset();
    }
}

impl PyControllerPolicy {
    fn policy_rows(&self) -> usize {
        self.policy.substeps()
    }
}
