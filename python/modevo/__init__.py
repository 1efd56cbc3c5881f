"""modevo from Python: evolve modular robots whose gait survives any one motor failure.

The engine is modevo's Rust core (``modevo._modevo``, PyO3): the same code, the same
results bit for bit as the ``modevo`` CLI, for any thread count. This layer adds the
readers that turn run folders into pandas DataFrames. docs/python.md is the guide.

>>> import modevo
>>> g = modevo.Genome.random(seed=1)
>>> [e] = modevo.evaluate([g])
>>> e.dis, e.rem  # doctest: +SKIP
"""

from ._modevo import (
    MUJOCO_VERSION,
    UNSTABLE_REM,
    Body,
    Config,
    ConfigError,
    ConfigFileNotFoundError,
    Evaluation,
    Failure,
    Genome,
    GenomeError,
    GenomeFileNotFoundError,
    Individual,
    ModevoError,
    Run,
    RunError,
    RunFolderNotFoundError,
    __version__,
    evaluate,
    evaluation_arrays,
    export,
    render,
    resume_study,
    run_study,
    stats_a12,
    stats_a12_magnitude,
    stats_bootstrap_median_ci,
    stats_holm,
    stats_mannwhitneyu,
    stats_median,
)
from .runs import ExperimentData, RunData, load_experiment, load_run
from .tables import to_dataframe



def __getattr__(name):
    # The Gymnasium environment needs gymnasium, an optional dependency: imported when
    # first named, so that `import modevo` works without it.
    if name in ("Env", "ModevoPolicy", "rollout"):
        from . import env

        return getattr(env, name)
    raise AttributeError(f"module 'modevo' has no attribute {name!r}")


__all__ = [
    "MUJOCO_VERSION",
    "UNSTABLE_REM",
    "Body",
    "Config",
    "ConfigError",
    "ConfigFileNotFoundError",
    "Evaluation",
    "ExperimentData",
    "Failure",
    "Genome",
    "GenomeError",
    "GenomeFileNotFoundError",
    "Individual",
    "ModevoError",
    "Run",
    "RunData",
    "RunError",
    "RunFolderNotFoundError",
    "__version__",
    "evaluate",
    "evaluation_arrays",
    "export",
    "load_experiment",
    "load_run",
    "render",
    "resume_study",
    "run_study",
    "stats_a12",
    "stats_a12_magnitude",
    "stats_bootstrap_median_ci",
    "stats_holm",
    "stats_mannwhitneyu",
    "stats_median",
    "to_dataframe",
]
