"""One full-model run (``vdvp simulate``) and one duty-cycle run (``vdvp duty``)."""

import json
import math
import os
from collections.abc import Mapping

import numpy as np
import pandas as pd

from . import _core
from .errors import InputError

__all__ = ["simulate", "duty"]


def _columns(table):
    names, a = table
    return {n: np.ascontiguousarray(a[:, i]) for i, n in enumerate(names)}


def simulate(case, *, profile=False, base_dir=None):
    """Simulates one case with the full model until periodic steady state.

    ``case`` is a case file path or a dict of the same shape (``pump``: a path or an object,
    ``operating_point``: ``speed_rpm``, ``p_out_bar``, ``displacement_fraction`` or
    ``beta_deg``, ``temperature_C``, ``air_fraction``; ``model``). A relative pump path in a dict
    resolves from ``base_dir`` (default: the working directory).

    Returns the summary, a dict with the keys of ``vdvp simulate --json`` (the same C++ function
    builds both). With ``profile=True`` returns ``(summary, profile)``, the profile being the
    last revolution as a dict of numpy arrays with the columns of ``vdvp simulate --profile``
    (``phi_deg`` first; pressures bar gauge, flows L/min, moments N m).
    Raises InputError (exit class 2) or SolverError (3).
    """
    if isinstance(case, (str, os.PathLike)):
        path, text = os.fspath(case), ""
        if not path:
            raise InputError("expected a case file path, got an empty string", key="case")
    elif isinstance(case, Mapping):
        path = ""
        try:
            text = json.dumps(case, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise InputError(f"the case is not JSON: {e}", "<dict>") from None
    else:
        raise TypeError(f"case must be a path or a dict, not {type(case).__name__}")
    summary, table = _core.simulate(path, text, os.fspath(base_dir or os.getcwd()), bool(profile))
    summary = json.loads(summary)
    if not profile:
        return summary
    return summary, _columns(table)


def duty(system, cycle, plant="simplified", *, t_from=None, t_to=None):
    """Runs a control system over a duty cycle (``vdvp duty SYSTEM --cycle CYCLE``).

    ``system`` is a control-system file (studies/control/*.json), ``cycle`` a duty-cycle CSV
    with its JSON sidecar, ``plant`` ``"simplified"`` (8.13-8.16) or ``"full"``; ``t_from`` and
    ``t_to`` [s] run part of the cycle. Returns ``(metrics, timeseries)``: the dict of
    ``vdvp duty --json`` and a DataFrame with the columns of ``--timeseries`` (t_s first).
    """
    if plant not in ("simplified", "full"):
        raise InputError(f'expected "simplified" or "full", got {plant!r}', key="plant")
    nan = math.nan
    metrics, table = _core.duty(
        os.fspath(system), os.fspath(cycle), plant,
        nan if t_from is None else float(t_from), nan if t_to is None else float(t_to))
    return json.loads(metrics), pd.DataFrame(_columns(table))
