"""vdvp_report: the figures and the HTML report of vdvp (matplotlib, Agg backend).

Pure Python on purpose: it reads the SQLite results database with sqlite3 and gets everything
else from the vdvp command line (simulate, analyze, duty), so it runs without the compiled
Python module. Entry points: ``python3 -m vdvp_report report ...`` and ``... plot ...``, which
``vdvp report`` and ``vdvp plot`` call.
"""

__all__ = ["BadInput"]


class BadInput(Exception):
    """Bad input (exit 2). ``where`` names the file, table or key."""

    def __init__(self, where, what):
        super().__init__(f"{where}: {what}" if where else what)
        self.where = where
        self.what = what
