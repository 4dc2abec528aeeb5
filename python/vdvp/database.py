"""A results database (``vdvp sweep --db FILE``) as pandas DataFrames.

The file is opened read-only through the same C++ store ``vdvp cases`` and ``vdvp export`` use,
so a sweep may keep writing while a script reads (WAL: readers see the last committed batch).
"""

import io
import json
import os

import numpy as np
import pandas as pd

from . import _core

__all__ = ["Database", "open"]


def _profile_dict(columns, array):
    return {c: np.ascontiguousarray(array[:, i]) for i, c in enumerate(columns)}


class Database:
    """A vdvp results database, read-only. Use ``vdvp.open(path)``; a context manager."""

    def __init__(self, path):
        self._db = _core.Database(os.fspath(path))

    @property
    def path(self):
        return self._db.path

    def close(self):
        self._db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        state = "closed" if self._db.closed else repr(self._db.path)
        return f"<vdvp.Database {state}>"

    def studies(self):
        """The study names in the file."""
        return list(self._db.studies())

    def study(self, name):
        """A study's row: definition (parsed), factor columns, counts by status, provenance."""
        s = json.loads(self._db.study_json(name))
        try:
            s["definition"] = json.loads(s["definition"])
        except ValueError:
            pass
        return s

    def _profiles(self, study, status):
        return {index: {name: _profile_dict(cols, a) for name, cols, a in ps}
                for index, _case_id, ps in self._db.profiles(study, status or "")}

    def profiles(self, study, index):
        """The decoded profiles of case ``index``: {name: {column: numpy array}}, phi_deg first."""
        return self._profiles(study, "").get(index, {})

    def export(self, study, *, status=None, timing=True, profiles=True):
        """The CSV of ``vdvp export`` as a DataFrame: one row per case, ``index, key, status,
        exit_class``, the factors in design order, the scalar outputs by name,
        ``wall_time_s, attempts`` (unless ``timing=False``) and ``error``. When the study
        recorded profiles, a ``profiles`` column holds each case's decoded profiles
        ({name: {column: numpy array}}; empty for a case without)."""
        text = self._db.export_csv(study, status or "", bool(timing))
        df = read_export_csv(io.StringIO(text))
        if profiles and json.loads(self._db.study_json(study))["record_profiles"]:
            p = self._profiles(study, status)
            df["profiles"] = [p.get(i, {}) for i in df["index"]]
        return df

    def cases(self, study, *, status=None, profiles=True):
        """The cases of ``vdvp cases --format json`` as a DataFrame: ``index, key, status,
        exit_class, error``, one column per factor and per scalar output (a factor wins over an
        output of the same name, as in the export), ``solver_<stat>`` columns (steps,
        rhs_evals, ...), ``wall_time_s, attempts``, ``case_id``, ``params`` (the resolved case,
        a dict ``vdvp.simulate`` takes as it is) and, when the study recorded profiles,
        ``profiles``."""
        rows = json.loads(self._db.cases_json(study, status or ""))
        params = {i: (cid, p) for i, cid, p in self._db.case_params(study, status or "")}
        out = []
        for r in rows:
            row = {k: r[k] for k in ("index", "key", "status", "exit_class", "error")}
            row.update(r["factors"])
            row.update({k: v for k, v in r["scalars"].items() if k not in r["factors"]})
            for k, v in (r["solver"] or {}).items():
                row["solver_" + k] = v
            row["wall_time_s"] = r.get("wall_time_s")
            row["attempts"] = r.get("attempts")
            cid, p = params[r["index"]]
            row["case_id"] = cid
            row["params"] = json.loads(p) if p else None
            out.append(row)
        df = pd.DataFrame(out)
        if df.empty:
            df = pd.DataFrame(columns=["index", "key", "status", "exit_class", "error"])
        if profiles and json.loads(self._db.study_json(study))["record_profiles"]:
            p = self._profiles(study, status)
            df["profiles"] = [p.get(i, {}) for i in df["index"]]
        return df

    def fits(self):
        """The fits in the file (``vdvp fit surrogate`` records one per run): ``fit_id, kind,
        train_study, validate_study, created_at``, ``result`` (the coefficient file as a dict:
        ``vdvp.Surrogate.from_dict(result)`` predicts with it), ``case_ids`` and provenance."""
        cols = ["fit_id", "kind", "train_study", "validate_study", "created_at", "result",
                "case_ids", "vdvp_version", "git_sha", "git_dirty", "build_type", "host"]
        return pd.DataFrame(json.loads(self._db.fits_json()), columns=cols)


def read_export_csv(source):
    """Reads a ``vdvp export`` CSV (a path or a file object) as ``Database.export`` does: empty
    fields are NaN, text columns stay text."""
    return pd.read_csv(source, keep_default_na=False, na_values=[""],
                       dtype={"key": str, "status": str, "exit_class": str, "error": str})


def open(path):  # noqa: A001 (vdvp.open, as sqlite3.connect: the module's entry point)
    """Opens a results database read-only. Raises InputError (exit class 2) when the file is
    missing, empty, not vdvp's or from a newer schema."""
    return Database(path)
