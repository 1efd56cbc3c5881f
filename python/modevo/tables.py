"""Evaluations as pandas DataFrames.

``to_dataframe(evaluations)`` is one row per evaluation, one scalar column per number, so
that it filters, sorts, groups and plots as any table does; ``failures=True`` gives the
tidy table of the failure runs, one row per (evaluation, failure). ``evaluation_arrays``
stays the numpy form (its failure columns are 2-D, which a DataFrame cannot hold).
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from . import _modevo

#: Columns of ``to_dataframe(evaluations)``, in order.
EVALUATION_COLUMNS = [
    "dis",
    "rem",
    "worst_progress",
    "objective_1",
    "objective_2",
    "stable",
    "note",
    "modules",
    "joints",
    "failures",
    "engine",
]

#: Columns of ``to_dataframe(evaluations, failures=True)``, in order.
FAILURE_COLUMNS = ["evaluation", "failure", "mode", "joint", "joints", "progress", "rem", "final_x", "final_y"]


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - exercised only without pandas
        raise ImportError(
            "modevo.to_dataframe needs pandas (pip install pandas); "
            "modevo.evaluation_arrays gives the same numbers as numpy arrays"
        ) from e
    return pandas


def to_dataframe(evaluations: Iterable["_modevo.Evaluation"], failures: bool = False):
    """The evaluations as a pandas DataFrame, indexed by their position in the list.

    One row per evaluation (default): ``dis``, ``rem``, ``worst_progress`` (NaN for an
    invalid robot, as the attributes), ``objective_1``, ``objective_2`` (what NSGA-II
    ranks: ``Evaluation.objectives``, never NaN), ``stable``, ``note`` (None when
    valid), ``modules``, ``joints``, ``failures`` (the number of failure runs) and
    ``engine``.

    ``failures=True``: one row per failure run of each evaluation (an invalid robot has
    none): ``evaluation`` (its position in the list), ``failure`` (its position in
    ``Evaluation.failures``), ``mode``, ``joint``, ``joints`` (a tuple: one joint, or two
    for a pair), ``progress``, ``rem``, ``final_x``, ``final_y``.
    """
    pd = _pandas()
    evaluations = list(evaluations)
    if not all(isinstance(e, _modevo.Evaluation) for e in evaluations):
        bad = next(e for e in evaluations if not isinstance(e, _modevo.Evaluation))
        raise TypeError(f"to_dataframe takes Evaluations, not {type(bad).__name__}")
    if failures:
        rows = [
            (k, j, f.mode, f.joint, tuple(f.joints), f.progress, f.rem, f.final_xy[0], f.final_xy[1])
            for k, e in enumerate(evaluations)
            for j, f in enumerate(e.failures)
        ]
        frame = pd.DataFrame(rows, columns=FAILURE_COLUMNS)
        return frame.astype({"evaluation": "int64", "failure": "int64", "joint": "int64"})
    a = _modevo.evaluation_arrays(evaluations)
    objectives = a["objectives"].reshape(len(evaluations), 2)
    columns = {
        "dis": a["dis"],
        "rem": a["rem"],
        "worst_progress": a["worst_progress"],
        "objective_1": objectives[:, 0],
        "objective_2": objectives[:, 1],
        "stable": a["stable"],
        "note": np.array([e.note for e in evaluations], dtype=object),
        "modules": a["modules"],
        "joints": a["joints"],
        "failures": a["failures"],
        "engine": np.array([e.engine for e in evaluations], dtype=object),
    }
    return pd.DataFrame(columns, columns=EVALUATION_COLUMNS)
