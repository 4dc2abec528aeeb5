"""The simplified plant's surrogates (M_1M 8.17, M_1A 8.18, Q_A* 8.19) from a coefficient file
(``vdvp fit surrogate --out``), evaluated by the same C++ code as the plant (engine/ and fits/)."""

import json
import os
import warnings
from collections.abc import Mapping

import numpy as np
import pandas as pd

from . import _core
from .errors import InputError

__all__ = ["Surrogate", "ExtrapolationWarning"]


class ExtrapolationWarning(UserWarning):
    """A point lies outside a model's training box: the polynomial extrapolates."""


class Surrogate:
    """The polynomials of one coefficient file (format ``vdvp-surrogates``)."""

    def __init__(self, core):
        self._s = core
        self.models = list(core.names())
        self._info = {m: core.model_info(m) for m in self.models}

    @classmethod
    def load(cls, path):
        """Reads a coefficient file; InputError names the file and key when it is malformed."""
        return cls(_core.Surrogate(os.fspath(path)))

    @classmethod
    def from_dict(cls, file, where="<dict>"):
        """The same from the file's content, e.g. ``Database.fits()``'s ``result``."""
        return cls(_core.Surrogate(json.dumps(file), where))

    @property
    def source(self):
        return self._s.source

    @property
    def file(self):
        """The coefficient file as loaded (provenance, metrics, case ids)."""
        return json.loads(self._s.file_json())

    @property
    def variables(self):
        """The variables the models take (union, first-seen order), units in the names."""
        seen = []
        for m in self.models:
            seen += [v for v in self._info[m]["variables"] if v not in seen]
        return seen

    def responses(self):
        """{model: response column}, e.g. {"m1_mean": "m1_mean_nm", ...}."""
        return {m: self._info[m]["response"] for m in self.models}

    def box(self, model):
        """{variable: (min, max)} of one model's training box ({} when the file has none)."""
        i = self._info[model]
        return {v: (lo, hi) for v, lo, hi in zip(i["variables"], i["box_min"], i["box_max"])}

    def predict(self, data=None, /, *, models=None, **values):
        """Evaluates the models at points given by variable name: keyword arguments
        (``predict(speed_rpm=1500, p_out_bar=10, beta_deg=4)``, scalars or arrays that
        broadcast) and/or a DataFrame or dict whose columns are used by name (other columns
        are ignored, so a study's export can be passed as it is).

        Returns a DataFrame with one column per model's response (``m1_mean_nm``, ...) and
        ``inside_box`` (the point lies in every evaluated model's training box); for scalar
        keyword arguments alone, a dict of the same. Points outside the box are evaluated and
        an ExtrapolationWarning says which. InputError for a missing or unknown variable, a
        non-finite value or a value in the wrong unit (beta in rad, pressure in Pa)."""
        models = self.models if models is None else [models] if isinstance(models, str) \
            else list(models)
        for m in models:
            if m not in self._info:
                raise InputError(f"no model {m!r}; the file has {', '.join(self.models)}",
                                 file=self.source, key="models")
        known = set(self.variables)
        for k in values:
            if k not in known:
                raise InputError(f"unknown variable {k!r}; the models take "
                                 f"{', '.join(self.variables)}", file=self.source, key=k)
        scalar = data is None and all(np.ndim(v) == 0 for v in values.values())
        cols = {}
        if data is not None:
            if not isinstance(data, (pd.DataFrame, Mapping)):
                raise TypeError("data must be a DataFrame or a dict of columns")
            cols.update({k: data[k] for k in data.keys() if k in known})
        cols.update(values)
        needed = []
        for m in models:
            needed += [v for v in self._info[m]["variables"] if v not in needed]
        missing = [v for v in needed if v not in cols]
        if missing:
            raise InputError(f"missing variable(s) {', '.join(missing)}", file=self.source,
                             key=missing[0])
        arrays = np.broadcast_arrays(*(np.asarray(cols[v], dtype=float) for v in needed))
        shape = arrays[0].shape
        flat = {v: a.ravel() for v, a in zip(needed, arrays)}
        out, inside, notes = {}, np.ones(arrays[0].size, dtype=bool), []
        for m in models:
            x = np.column_stack([flat[v] for v in self._info[m]["variables"]])
            y, ins, w = self._s.predict(m, np.ascontiguousarray(x))
            out[self._info[m]["response"]] = np.asarray(y)
            inside &= np.asarray(ins, dtype=bool)
            notes += w
        if notes:
            more = f" (and {len(notes) - 1} more)" if len(notes) > 1 else ""
            warnings.warn(ExtrapolationWarning(notes[0] + more), stacklevel=2)
        if scalar:
            r = {k: float(v[0]) for k, v in out.items()}
            r["inside_box"] = bool(inside[0])
            return r
        df = pd.DataFrame(out)
        df["inside_box"] = inside
        if isinstance(data, pd.DataFrame) and len(data.index) == len(df) and len(shape) == 1:
            df.index = data.index
        return df

    def __repr__(self):
        return f"<vdvp.Surrogate {self.source!r}: {', '.join(self.models)}>"
