"""Data for the figures: the results database (sqlite3, read-only) and the vdvp command line.

Nothing here draws. The database layout is results/README.md's; the CLI outputs are the
README's --json and CSV contracts.
"""

import csv
import json
import os
import re
import sqlite3
import subprocess
import tempfile

import numpy as np

from . import BadInput

APPLICATION_ID = 0x76647670  # "vdvp", results/schema.cpp
SQLITE_MAGIC = b"SQLite format 3\x00"


# --- the database -------------------------------------------------------------------------


def open_db(path):
    """Opens a vdvp results database read-only. Empty, missing or foreign files are BadInput."""
    if not os.path.exists(path):
        raise BadInput(path, "no such file (expected a vdvp results database)")
    if not os.path.isfile(path):
        raise BadInput(path, "not a file (expected a vdvp results database)")
    if os.path.getsize(path) == 0:
        raise BadInput(path, "empty file: not a vdvp results database (run vdvp sweep first)")
    with open(path, "rb") as f:
        if f.read(16) != SQLITE_MAGIC:
            raise BadInput(path, "not an SQLite database, so not a vdvp results database")
    con = sqlite3.connect(f"file:{os.path.abspath(path)}?mode=ro", uri=True)
    app = con.execute("PRAGMA application_id").fetchone()[0]
    if app != APPLICATION_ID:
        con.close()
        raise BadInput(path, f"SQLite database that is not a vdvp results database "
                             f"(application_id {app}, expected {APPLICATION_ID})")
    n = con.execute("SELECT count(*) FROM studies").fetchone()[0]
    if n == 0:
        con.close()
        raise BadInput(path, "vdvp results database without any study: nothing to report "
                             "(run vdvp sweep first)")
    con.row_factory = sqlite3.Row
    return con


def studies(con):
    return [dict(r) for r in con.execute("SELECT * FROM studies ORDER BY study_id")]


def study(con, name, db_path=""):
    r = con.execute("SELECT * FROM studies WHERE name = ?", (name,)).fetchone()
    if r is None:
        names = ", ".join(s["name"] for s in studies(con))
        raise BadInput(db_path or "--study", f"no study named '{name}' (the database holds: {names})")
    return dict(r)


def cases(con, study_name):
    """Every case of a study: id, index, status, error, solver columns, factors and scalars."""
    rows = [dict(r) for r in con.execute(
        "SELECT c.case_id, c.idx, c.key, c.params, c.status, c.exit_class, c.error, c.wall_time_s,"
        " c.steps, c.rhs_evals, c.jac_evals, c.solver_failures, c.attempts"
        " FROM cases c JOIN studies s USING(study_id) WHERE s.name = ? ORDER BY c.idx",
        (study_name,))]
    by_id = {r["case_id"]: r for r in rows}
    for r in rows:
        r["factors"], r["scalars"] = {}, {}
    for cid, name, value in con.execute(
            "SELECT f.case_id, f.name, f.value FROM case_factors f JOIN cases c USING(case_id)"
            " JOIN studies s USING(study_id) WHERE s.name = ?", (study_name,)):
        by_id[cid]["factors"][name] = value
    for cid, name, value in con.execute(
            "SELECT x.case_id, x.name, x.value FROM scalars x JOIN cases c USING(case_id)"
            " JOIN studies s USING(study_id) WHERE s.name = ?", (study_name,)):
        by_id[cid]["scalars"][name] = value
    return rows


def scalars_by_case_id(con, case_ids):
    out = {}
    ids = list(case_ids)
    for i in range(0, len(ids), 500):
        chunk = ids[i:i + 500]
        q = ("SELECT case_id, name, value FROM scalars WHERE case_id IN (%s)"
             % ",".join("?" * len(chunk)))
        for cid, name, value in con.execute(q, chunk):
            out.setdefault(cid, {})[name] = value
    return out


def decode_profile(blob, columns):
    """The profile BLOB (results/README.md, format 1) as {column: array}, phi_deg first."""
    if len(blob) < 16 or blob[:4] != b"VDPF":
        raise ValueError("not a vdvp profile BLOB (magic)")
    version, n_rows, n_cols = np.frombuffer(blob, "<u4", count=3, offset=4)
    if version != 1 or n_cols != len(columns) or len(blob) != 16 + 8 * n_rows * (1 + n_cols):
        raise ValueError("malformed vdvp profile BLOB")
    a = np.frombuffer(blob, "<f8", offset=16).reshape(int(n_rows), 1 + int(n_cols))
    d = {"phi_deg": a[:, 0]}
    for k, c in enumerate(columns):
        d[c] = a[:, k + 1]
    return d


def stored_profile(con, case_id):
    r = con.execute("SELECT name, columns, data FROM profiles WHERE case_id = ? ORDER BY name"
                    " LIMIT 1", (case_id,)).fetchone()
    if r is None:
        return None
    return decode_profile(bytes(r["data"]), json.loads(r["columns"]))


def latest_fit(con, kind="surrogate"):
    r = con.execute("SELECT * FROM fits WHERE kind = ? ORDER BY fit_id DESC LIMIT 1",
                    (kind,)).fetchone()
    if r is None:
        return None
    d = dict(r)
    d["result"] = json.loads(d["result"])
    return d


def solver_statistics(con, study_name):
    r = con.execute(
        "SELECT count(*) AS n, sum(status = 'done') AS done, sum(status = 'failed') AS failed,"
        " sum(status = 'invalid') AS invalid,"
        " sum(status IN ('pending', 'running')) AS open, sum(wall_time_s) AS wall_s,"
        " avg(wall_time_s) AS mean_wall_s, max(wall_time_s) AS max_wall_s, sum(steps) AS steps,"
        " sum(rhs_evals) AS rhs_evals, sum(jac_evals) AS jac_evals,"
        " sum(solver_failures) AS solver_failures"
        " FROM cases c JOIN studies s USING(study_id) WHERE s.name = ?", (study_name,)).fetchone()
    return dict(r)


def runs(con, study_name):
    return [dict(r) for r in con.execute(
        "SELECT r.* FROM runs r JOIN studies s USING(study_id) WHERE s.name = ? ORDER BY run_id",
        (study_name,))]


def case_warnings(case):
    """The report's checks on a done case: periodic steady state reached, no floor make-up."""
    s = case["scalars"]
    w = []
    if s.get("steady") is not None and s["steady"] < 0.5:
        w.append("did not reach periodic steady state within run.max_revolutions"
                 f" (last change {s.get('steady_change', float('nan')):.3g})")
    qf, qa = s.get("q_floor_lpm"), s.get("q_a_mean_lpm")
    if qf is not None and qa is not None and abs(qf) > max(0.01 * abs(qa), 0.01):
        w.append(f"the 0.3 bar floor made up {qf:.3g} L/min (> 1 % of Q_A): the chambers"
                 " do not fill")
    return w


# --- surrogate predictions (the fit's own evaluation rule, stated in its description) ----


def surrogate_predict(model, inputs):
    """y = sum_t c_t prod_v z_v^e_tv, z_v = (x_v - centre_v) / scale_v (vdvp fit surrogate)."""
    z = [(np.asarray(inputs[v["name"]], float) - v["centre"]) / v["scale"]
         for v in model["variables"]]
    y = np.zeros_like(z[0])
    for t in model["terms"]:
        term = np.full_like(z[0], t["coefficient"])
        for zv, e in zip(z, t["exponents"]):
            if e:
                term = term * zv ** e
        y = y + term
    return y


# --- CSV ------------------------------------------------------------------------------------


def read_csv(path):
    """A vdvp CSV (header row, '#' comment lines allowed) as {column: float array}."""
    if not os.path.isfile(path):
        raise BadInput(path, "no such CSV file")
    with open(path, newline="") as f:
        lines = [ln for ln in f if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise BadInput(path, "empty CSV file (expected a header row and data rows)")
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    rows = list(reader)
    if not rows:
        raise BadInput(path, "CSV file with a header but no data rows")
    out = {}
    for k, h in enumerate(header):
        vals = []
        for i, r in enumerate(rows):
            try:
                vals.append(float(r[k]) if r[k].strip() not in ("", "nan", "null") else np.nan)
            except (ValueError, IndexError):
                vals = None
                break
        if vals is not None:
            out[h] = np.asarray(vals)
    return out


# --- the vdvp command line ---------------------------------------------------------------------


class Cli:
    """Runs the vdvp binary that called us (or the one given) and parses its outputs."""

    def __init__(self, binary, data_dir, workdir=None):
        self.binary = binary
        self.data_dir = data_dir
        self.workdir = workdir or tempfile.mkdtemp(prefix="vdvp-report-")

    def data(self, *parts):
        return os.path.join(self.data_dir, *parts)

    def run(self, args, timeout=600):
        p = subprocess.run([self.binary, "-q"] + list(args), capture_output=True, text=True,
                           timeout=timeout)
        return p.returncode, p.stdout, p.stderr

    def run_json(self, args, timeout=600):
        rc, out, err = self.run(list(args) + ["--json"], timeout)
        if rc != 0:
            msg = err.strip()
            try:
                msg = json.loads(msg.splitlines()[-1])["error"]["message"]
            except (ValueError, KeyError, IndexError):
                pass
            raise RuntimeError(f"vdvp {' '.join(args)} exited {rc}: {msg}")
        return json.loads(out)

    def version(self):
        try:
            return self.run_json(["--version"])
        except (RuntimeError, ValueError, OSError) as e:
            return {"error": str(e)}

    def simulate_profile(self, case_params, tag):
        """Re-simulates a stored case (its canonical params, pump inlined) for its profile."""
        tag = re.sub(r"[^A-Za-z0-9_.-]", "_", str(tag))  # study names may hold '/' or ':'
        case_file = os.path.join(self.workdir, f"case-{tag}.json")
        prof = os.path.join(self.workdir, f"profile-{tag}.csv")
        with open(case_file, "w") as f:
            f.write(case_params if isinstance(case_params, str) else json.dumps(case_params))
        summary = self.run_json(["simulate", case_file, "--profile", prof])
        return summary, read_csv(prof)

    def analyze_baseline(self):
        bode = os.path.join(self.workdir, "bode.csv")
        j = self.run_json(["analyze", "baseline", "--bode", bode])
        return j, read_csv(bode)

    def duty(self, system, cycle, t_to=None, t_from=None, plant="simplified"):
        name = os.path.splitext(os.path.basename(system))[0]
        ts = os.path.join(self.workdir, f"duty-{name}-{plant}.csv")
        args = ["duty", system, "--cycle", cycle, "--plant", plant, "--timeseries", ts,
                "--allow-oscillation"]
        if t_from is not None:
            args += ["--from", repr(float(t_from))]
        if t_to is not None:
            args += ["--to", repr(float(t_to))]
        j = self.run_json(args)
        return j, read_csv(ts)

    def flow_gain(self, system, cycle, desired="model", nlp_nodes=0):
        """vdvp analyze flow-gain: the 8.1-8.4 requirement (JSON) and K_v(t), beta(t) (CSV)."""
        name = os.path.splitext(os.path.basename(system))[0]
        trace = os.path.join(self.workdir, f"flow-gain-{name}-{desired}.csv")
        j = self.run_json(["analyze", "flow-gain", system, "--cycle", cycle, "--desired", desired,
                           "--nlp-nodes", str(nlp_nodes), "--csv", trace])
        return j, read_csv(trace)
