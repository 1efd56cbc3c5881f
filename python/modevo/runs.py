"""Run and experiment folders (docs/runs.md) as tables.

``load_run(dir)`` reads one run folder through the Rust reader the report uses (same
checks, same messages), and returns its per-generation table (``generations.csv``) and
every generation's first front (``fronts.jsonl``) as pandas DataFrames — or, when pandas
is not installed, as dicts of numpy arrays (one per column).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Union

import numpy as np

from . import _modevo

PathLike = Union[str, "os.PathLike[str]"]

#: Columns of ``generations.csv``, in file order.
GENERATION_COLUMNS = [
    "generation",
    "evaluations",
    "hypervolume",
    "front_size",
    "best_dis",
    "best_dis_worst_progress",
    "best_dis_rem",
    "best_rem",
    "best_rem_dis",
    "best_rem_worst_progress",
    "median_dis",
    "median_rem",
    "wall_time_s",
    "runs_simulated",
    "runs_skipped",
]

#: Columns of the fronts table: one row per front member per generation.
FRONT_COLUMNS = ["generation", "index", "dis", "rem", "worst_progress", "stable", "genome"]

try:  # pandas is optional
    import pandas as _pd
except ImportError:  # pragma: no cover - exercised only without pandas
    _pd = None


def _column(values: List[Any]) -> np.ndarray:
    """One column as a numpy array: ints stay ints unless a value is missing (NaN)."""
    if any(v is None for v in values):
        return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    if values and all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.array(values, dtype=bool)
    if values and all(isinstance(v, int) for v in values):
        return np.array(values, dtype=np.int64)
    if values and all(isinstance(v, (int, float)) for v in values):
        return np.array(values, dtype=float)
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


def _table(rows: List[Dict[str, Any]], columns: List[str]):
    cols = {c: _column([r[c] for r in rows]) for c in columns}
    if _pd is None:
        return cols
    return _pd.DataFrame(cols, columns=columns)


@dataclass
class RunData:
    """One run folder, read."""

    #: The run folder.
    dir: str
    #: ``run.json``: experiment, run_index, seed, versions, start time; ``label`` is the
    #: run's short name in the report's tables.
    info: Dict[str, Any]
    #: The run's resolved configuration (``config.toml``).
    config: _modevo.Config
    #: ``generations.csv``: one row per generation (DataFrame, or dict of arrays).
    generations: Any
    #: ``fronts.jsonl``: one row per first-front member per generation, with its genome.
    fronts: Any = field(repr=False)


def load_run(dir: PathLike) -> RunData:
    """Reads a run folder (``modevo run --out DIR``'s ``DIR/run_000``, or one in progress).

    Raises RunError with the CLI's message when the folder is not a readable run.
    """
    raw = _modevo.read_run(os.fspath(dir))
    return RunData(
        dir=os.fspath(dir),
        info=raw["info"],
        config=_modevo.Config.from_toml(raw["config"], os.path.join(os.fspath(dir), "config.toml")),
        generations=_table(raw["generations"], GENERATION_COLUMNS),
        fronts=_table(raw["fronts"], FRONT_COLUMNS),
    )


@dataclass
class ExperimentData:
    """Every run of an experiment folder, and their tables stacked with a ``run`` column."""

    runs: List[RunData]
    #: All runs' ``generations.csv`` rows, ``run`` = the run's label.
    generations: Any
    #: All runs' front rows, ``run`` = the run's label.
    fronts: Any = field(repr=False)


def _stack(runs: List[RunData], attr: str, columns: List[str]):
    rows: List[Dict[str, Any]] = []
    if _pd is not None:
        frames = [getattr(r, attr).assign(run=r.info["label"]) for r in runs]
        return _pd.concat(frames, ignore_index=True)[["run"] + columns]
    for r in runs:
        t = getattr(r, attr)
        n = len(t[columns[0]])
        rows.extend({"run": r.info["label"], **{c: t[c][k] for c in columns}} for k in range(n))
    return {c: _column([row[c] for row in rows]) for c in ["run"] + columns}


def load_experiment(dir: PathLike) -> ExperimentData:
    """Reads every run folder of an experiment folder (or one run folder)."""
    runs = [load_run(d) for d in _modevo.run_folders(os.fspath(dir))]
    return ExperimentData(
        runs=runs,
        generations=_stack(runs, "generations", GENERATION_COLUMNS),
        fronts=_stack(runs, "fronts", FRONT_COLUMNS),
    )
