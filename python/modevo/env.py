"""modevo.Env: one run of a robot — intact, or under one failure — as a Gymnasium environment.

The run is the evaluation protocol's (drop, passive settle, snapshot, the damage), stepped
one control period at a time by the compiled core (crates/evolve/src/eval/episode.rs); docs/python.md,
"The Gymnasium environment", documents the observation, the action, the reward and the
bit-identity with ``modevo.evaluate``. Gymnasium is an optional dependency:
``pip install "modevo[gym]"``.
"""

from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without gymnasium
    raise ImportError(
        "modevo.Env needs gymnasium, an optional dependency of modevo: "
        'pip install "modevo[gym]" (or pip install gymnasium)'
    ) from e

from . import _modevo

#: Values per module in an observation: its 7 sensor slots as its MLP sees them, then its
#: 13 raw readings.
SENSOR_SLOTS = 7
RAW_READINGS = (
    "joint_angle",
    "joint_speed",
    "joint_torque",
    "gravity_x",
    "gravity_y",
    "gravity_z",
    "linvel_x",
    "linvel_y",
    "linvel_z",
    "angvel_x",
    "angvel_y",
    "angvel_z",
    "touch",
)
MODULE_OBSERVATION = SENSOR_SLOTS + len(RAW_READINGS)
#: The values after the modules: time since the run started, centre of mass − start.
GLOBAL_OBSERVATION = ("time", "com_dx", "com_dy", "com_dz")


class Env(gym.Env):
    """One run of `genome`'s robot under `config`'s protocol, intact (`failure=None`) or with
    the joint(s) `failure` damaged by `mode` (None: the config's first failure mode;
    "passive", "weak", "locked", "limb_loss", "sensor_loss"), one control period a step.

    Observation (float64): for each module of the simulated body (the reduced one under
    limb_loss), its 7 sensor slots normalised as its MLP sees them, then its 13 raw
    readings (`RAW_READINGS`, SI units, module frame; a blind module's are zeros); then
    time (s) and the centre of mass relative to the settled start (m).

    Action (float64, substeps × joints, N·m; a (joints,) array is held over the period):
    with `action="command"` motor commands *before* the speed–torque law — every physics
    step the env applies the law, the clamp and the one-step speed cap at the joint's speed
    —, with `action="torque"` torques *after* it, applied as they are. A damaged motor
    scales either (passive 0, weak × weak_factor).

    Reward: the centre of mass's progress in the floor plane along `heading` (default: the
    direction of modevo's own controller's intact run, the paper's forward). Terminated
    when the simulation blows up; truncated at `evaluation.duration`. When the run is over,
    `info` has `dis`, `progress`, `rem`, `final_xy` as `modevo.evaluate` computes them.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        genome: "_modevo.Genome",
        config: Optional["_modevo.Config"] = None,
        failure: Union[None, int, Sequence[int]] = None,
        mode: Optional[str] = None,
        action: str = "command",
        heading: Optional[Tuple[float, float]] = None,
        render_mode: Optional[str] = None,
        width: int = 320,
        height: int = 240,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode={render_mode!r}: modevo.Env renders "rgb_array" only (or None)')
        if isinstance(failure, (list, tuple)):
            failure = [int(j) for j in failure]
        self._core = _modevo._EnvCore(genome, config, failure, mode, action, heading)
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        core = self._core
        self.substeps, self.joints, self.modules = core.substeps, core.joints, core.modules
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(core.observation_size,), dtype=np.float64)
        limit = core.torque_limit
        self.action_space = spaces.Box(-limit, limit, shape=(self.substeps, self.joints), dtype=np.float64)
        self.metadata = dict(self.metadata, render_fps=1.0 / (self.substeps * core.timestep))

    # --------------------------------------------------------------- gymnasium API

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        """Starts the run anew from the settled robot (deterministic: `seed` seeds only
        `np_random`, which the run does not use). Returns (observation, info)."""
        super().reset(seed=seed)
        return self._core.reset()

    def step(self, action):
        """One control period; returns (observation, reward, terminated, truncated, info)."""
        a = np.ascontiguousarray(action, dtype=np.float64)
        if a.shape not in (self.action_space.shape, (self.joints,)):
            raise ValueError(
                f"action of shape {a.shape}: this Env takes {self.action_space.shape} "
                f"(physics steps of a control period × joints) or ({self.joints},) (held over the period)"
            )
        obs, reward, terminated, truncated, info = self._core.step(a.tobytes())
        return obs, reward, terminated, truncated, info

    def render(self):
        """With render_mode="rgb_array": the current state as a (height, width, 3) uint8
        array (headless OSMesa, the camera on the centre of mass); else None."""
        if self.render_mode is None:
            return None
        rgb = self._core.render(self.width, self.height)
        return np.frombuffer(rgb, dtype=np.uint8).reshape(self.height, self.width, 3).copy()

    def close(self):
        """Nothing to release (the run's memory goes with the Env)."""

    # --------------------------------------------------------------------- modevo

    def modevo_policy(self) -> "ModevoPolicy":
        """modevo's own controller (the genome's MLPs) for this Env's body, as a policy:
        driving the Env with it reproduces `modevo.evaluate`'s run bit for bit."""
        return ModevoPolicy(self._core.policy())

    @property
    def failure(self) -> Optional[Tuple[str, list]]:
        """(mode, joints) of the damaged run; None for the intact one."""
        return self._core.failure

    @property
    def heading(self) -> Tuple[float, float]:
        """The unit direction the reward measures progress along."""
        return tuple(self._core.heading)

    @property
    def reference(self) -> Optional[Tuple[float, float]]:
        """Where modevo's own controller's intact run ended (x, y); None if it blew up."""
        r = self._core.reference
        return None if r is None else tuple(r)

    @property
    def start(self) -> Tuple[float, float]:
        """The settled centre of mass (x, y) of the intact robot: every run's start."""
        return tuple(self._core.start)

    @property
    def periods(self) -> int:
        """Steps of a whole episode (control periods; the last may be shorter)."""
        return self._core.periods

    @property
    def timestep(self) -> float:
        """The physics timestep (s); a step lasts `substeps` of them."""
        return self._core.timestep

    def observation_layout(self) -> Dict[str, Any]:
        """Where things are in an observation: `slots[m]` and `raw[m]` (slices of module m's
        sensor slots and raw readings), `raw_names`, and `global` (the slice of
        time, com_dx, com_dy, com_dz)."""
        m = MODULE_OBSERVATION
        return {
            "slots": [slice(k * m, k * m + SENSOR_SLOTS) for k in range(self.modules)],
            "raw": [slice(k * m + SENSOR_SLOTS, (k + 1) * m) for k in range(self.modules)],
            "raw_names": RAW_READINGS,
            "global": slice(self.modules * m, self.modules * m + len(GLOBAL_OBSERVATION)),
        }


class ModevoPolicy:
    """modevo's own controller as a policy of a `modevo.Env` (made by
    `Env.modevo_policy()`): `act(observation)` runs the MLPs on the observation's raw
    readings and returns the motor commands (before the speed–torque law, substeps ×
    joints) of the period, as the controller computes them. It keeps the controller's
    state (communication, oscillator phase): call `reset()` when the Env is reset."""

    def __init__(self, core):
        self._core = core

    def act(self, observation) -> np.ndarray:
        """The action for the period that starts with `observation`."""
        return self._core.act(np.ascontiguousarray(observation, dtype=np.float64).tobytes())

    def reset(self) -> None:
        """Back to the controller's initial state."""
        self._core.reset()


def rollout(env: Env, policy=None) -> Tuple[float, Dict[str, Any]]:
    """Runs one whole episode of `env` under `policy` (anything with `act(observation)`;
    None: modevo's own controller) from a reset; returns (total reward, last info)."""
    policy = env.modevo_policy() if policy is None else policy
    if hasattr(policy, "reset"):
        policy.reset()
    obs, info = env.reset()
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        total += reward
        done = terminated or truncated
    return total, info
