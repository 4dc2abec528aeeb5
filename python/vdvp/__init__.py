"""vdvp from Python: the pump model, results databases, surrogates and duty cycles.

    import vdvp
    summary = vdvp.simulate("studies/cases/table2.json")          # as `vdvp simulate --json`
    db = vdvp.open("vdvp.db"); df = db.export("surrogate")        # as `vdvp export`, a DataFrame
    s = vdvp.Surrogate.load("studies/control/reference-surrogates.json")
    s.predict(speed_rpm=1500, p_out_bar=10, beta_deg=4)
    metrics, trace = vdvp.duty("studies/control/baseline.json", "studies/cycles/speed-sweep.csv")

Every function runs the C++ code the ``vdvp`` command runs (the extension ``vdvp._core``), so
the numbers are the CLI's. Errors are vdvp.InputError (exit class 2) and vdvp.SolverError (3),
both vdvp.Error, with ``file``, ``key`` and ``exit_code``. See python/README.md.
"""

from . import _core
from .database import Database, open, read_export_csv
from .errors import Error, InputError, SolverError
from .simulate import duty, simulate
from .surrogate import ExtrapolationWarning, Surrogate

__version__ = _core.version
#: What built the extension: project version, git SHA (+ dirty flag) and model version.
version_info = {"version": _core.version, "git_sha": _core.git_sha,
                "git_dirty": bool(_core.git_dirty), "model_version": _core.model_version}

__all__ = ["simulate", "duty", "open", "Database", "read_export_csv", "Surrogate",
           "ExtrapolationWarning", "Error", "InputError", "SolverError", "version_info",
           "__version__"]
