"""vdvp plot KIND: one figure from a CSV vdvp wrote or from a case in the database."""

import json
import os

from . import BadInput, data, figures, report, style
from .figures import Missing

KINDS = ("pressure", "moment", "flow", "bode", "duty", "parity", "schedules")

TIME_LABEL = "time [s]"


def _profile(args, cli):
    """A profile from --csv (vdvp simulate --profile) or from --db/--study/--case."""
    if args.csv:
        return data.read_csv(args.csv), None, os.path.basename(args.csv)
    if not (args.db and args.study is not None and args.case is not None):
        raise BadInput("vdvp plot", f"{args.kind} needs --csv FILE or --db FILE --study NAME "
                                    "--case INDEX")
    con = data.open_db(args.db)
    data.study(con, args.study, args.db)
    cs = [c for c in data.cases(con, args.study) if c["idx"] == args.case]
    if not cs:
        raise BadInput("--case", f"study '{args.study}' has no case with index {args.case}")
    c = cs[0]
    if c["status"] != "done":
        raise BadInput("--case", f"case {args.case} of '{args.study}' is {c['status']}"
                                 + (f": {c['error']}" if c.get("error") else ""))
    prof = data.stored_profile(con, c["case_id"])
    if prof is None:
        _, prof = cli.simulate_profile(c["params"], f"plot-{args.case}")
    con.close()
    return prof, c, f"case {args.case} of {args.study}"


def _time_or_angle(d, what):
    if "phi_deg" in d and "t_s" not in d:
        return "phi_deg", style.PHI_LABEL
    if "t_s" in d:
        return "t_s", TIME_LABEL
    raise BadInput(what, "the CSV has neither a phi_deg nor a t_s column")


def build(args, cli):
    out = args.out
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".png", ".svg"):
        raise BadInput("--out", f"'{out}': the figure file must end in .png or .svg")
    k = args.kind
    try:
        if k == "pressure":
            prof, case, name = _profile(args, cli)
            windows = None
            if case is not None:
                try:
                    windows = report.pump_windows(cli, json.loads(case["params"]),
                                                  case["scalars"].get("beta_deg"), {})
                except Missing:
                    windows = None
            fig = figures.chamber_pressure(prof, windows, f"DC 1 pressure, {name}")
        elif k in ("moment", "flow"):
            if args.csv:
                d = data.read_csv(args.csv)
                name = os.path.basename(args.csv)
            else:
                d, _, name = _profile(args, cli)
            x, xl = _time_or_angle(d, args.csv or "--db")
            if k == "moment":
                ys = [c for c in ("m_1_nm", "m_dc_nm", "m_vo_nm", "m_p_nm") if c in d]
                yl = "moment [N m]"
            else:
                ys = [c for c in ("q_a_lpm", "q_d_lpm") if c in d]
                yl = "flow [L/min]"
            if not ys:
                raise BadInput(args.csv or "--db", f"the data has no {k} column")
            fig = figures.series(d, x, ys, xl, yl, f"{k}: {name}")
        elif k == "bode":
            if args.csv:
                b = data.read_csv(args.csv)
                an = {}
            else:
                an, b = cli.analyze_baseline()
            fig = figures.bode(b, an, report.REF_BASELINE)
        elif k == "duty":
            if not args.csv:
                raise BadInput("vdvp plot duty", "needs --csv FILE (vdvp duty --timeseries)")
            fig = figures.duty_cycle(data.read_csv(args.csv), os.path.basename(args.csv))
        elif k == "parity":
            if not args.db:
                raise BadInput("vdvp plot parity", "needs --db FILE with a surrogate fit")
            con = data.open_db(args.db)
            fit = data.latest_fit(con, "surrogate")
            if fit is None:
                raise Missing("the database holds no surrogate fit (vdvp fit surrogate)")
            models = report.parity_models(con, fit)
            con.close()
            fig = figures.parity(models)
        elif k == "schedules":
            path = args.csv or cli.data("control", "baseline-schedules.csv")
            fig = figures.schedules(data.read_csv(path))
        else:
            raise BadInput("KIND", f"unknown kind '{k}' (one of {', '.join(KINDS)})")
    except Missing as e:
        raise BadInput(args.csv or args.db or k, f"cannot draw {k}: {e}")
    entry = style.save(fig, out, f"vdvp plot {k}")
    return entry
