"""The errors of vdvp, with the exit class of the command line.

Every error names where it happened as the CLI's ``--json`` errors do (``where``), split into
``file`` and ``key`` (``"case.json: operating_point.speed_rpm"`` -> file ``case.json``, key
``operating_point.speed_rpm``; ``"cycle.csv:12"`` -> file ``cycle.csv``, line 12). A case given
as a dict is named ``<dict>``, so its errors have ``file`` None and the key set.
"""

import re

__all__ = ["Error", "InputError", "SolverError", "split_where"]

_LINE = re.compile(r"^(.*?):(\d+)(?::\d+)?$")


def split_where(where):
    """(file, key, line) of a C++ ``where`` ("file: key.path", "file:12", "file")."""
    if not where:
        return None, None, None
    file, sep, key = where.partition(": ")
    key = key if sep else None
    line = None
    m = _LINE.match(file)
    if m:
        file, line = m.group(1), int(m.group(2))
    if file == "<dict>":
        file = None
    return file, key, line


class Error(Exception):
    """Any vdvp failure. ``exit_code`` and ``kind`` are those ``vdvp`` exits and reports with."""

    exit_code = 1
    kind = "other"

    def __init__(self, message, where="", *, file=None, key=None):
        self.message = message
        self.where = where or None
        self.file, self.key, self.line = split_where(where)
        if file is not None:
            self.file = file
        if key is not None:
            self.key = key
        if not where and (self.file or self.key):
            where = ": ".join(x for x in (self.file, self.key) if x)
        super().__init__(f"{where}: {message}" if where else message)


class InputError(Error, ValueError):
    """Bad input (``vdvp`` exit code 2): the message says what was expected."""

    exit_code = 2
    kind = "bad_input"


class SolverError(Error, RuntimeError):
    """A solver or run failure (``vdvp`` exit code 3)."""

    exit_code = 3
    kind = "solver_failure"
