"""python3 -m vdvp_report {report,plot} ...: called by `vdvp report` and `vdvp plot`.

Exit codes as vdvp's: 0 ok, 2 bad input (the message names the file and what was expected),
3 a vdvp run the figure needs failed, 1 anything else.
"""

import argparse
import importlib.util
import os
import shutil
import sys

from . import BadInput


def parser():
    p = argparse.ArgumentParser(prog="vdvp", description="vdvp report and plot (matplotlib)")
    p.add_argument("--vdvp", default=shutil.which("vdvp") or "vdvp",
                   help="the vdvp binary to run for simulations and analyses")
    p.add_argument("--data-dir", default=None,
                   help="the shipped inputs (studies/: control/, cycles/, pumps/)")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="write the HTML report of a results database")
    r.add_argument("--db", required=True)
    r.add_argument("--out", required=True)
    r.add_argument("--study", default=None)
    r.add_argument("--cycle", default=None)
    r.add_argument("--duty-from", type=float, default=None)
    r.add_argument("--duty-to", type=float, default=None)
    r.add_argument("--sizing", default=None)
    r.add_argument("--no-control", action="store_true")
    q = sub.add_parser("plot", help="one figure as PNG or SVG")
    q.add_argument("kind")
    q.add_argument("--out", required=True)
    q.add_argument("--csv", default=None)
    q.add_argument("--db", default=None)
    q.add_argument("--study", default=None)
    q.add_argument("--case", type=int, default=None)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    for mod in ("matplotlib", "numpy"):
        if importlib.util.find_spec(mod) is None:
            print(f"vdvp: {sys.executable} cannot import {mod}: install the Debian packages "
                  "python3-matplotlib python3-numpy (bash scripts/install-deps.sh) or set "
                  "VDVP_PYTHON to an interpreter that has them", file=sys.stderr)
            return 1
    from . import data  # after argparse: --help stays fast
    data_dir = args.data_dir or os.path.join(os.path.dirname(os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))), "studies")
    cli = data.Cli(args.vdvp, data_dir)
    try:
        if args.command == "report":
            # Bad input first: the database is checked before matplotlib is imported.
            con = data.open_db(args.db)
            if args.study:
                data.study(con, args.study, args.db)
            con.close()
            from . import report
            path = report.build(args, cli)
            print(os.path.abspath(path))
        else:
            from . import plot
            plot.build(args, cli)
            print(os.path.abspath(args.out))
        return 0
    except BadInput as e:
        print(f"vdvp: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"vdvp: run failure: {e}", file=sys.stderr)
        return 3
    finally:
        shutil.rmtree(cli.workdir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
