"""vdvp report: one HTML page with its figures beside it and a manifest (figures.json)."""

import concurrent.futures
import datetime
import hashlib
import html
import json
import os
import platform
import time

import matplotlib
import numpy as np

from . import BadInput, data, figures, style
from .figures import Missing

# The dissertation's own numbers, drawn as reference marks (Sec. 7.4, Figs. 73, 91-93).
REF_BASELINE = {"bandwidth_hz": 1.84, "gain_margin": 10.5, "gain_margin_hz": 4.1}
REF_STEP = {"rise_ms": 190, "delay_ms": 40}
REF_SPOOL = [("text: PI ≥ 50 % of the time within ±20 %", 50.0, "tab:green"),
             ("text: FBLZ ≈ 80 % within ±50 %", 80.0, "tab:orange")]
REF_RESPONSE_MS = {"pi-20hz": "≈100 (Sec. 8.2.4)", "fblz-20hz": "80 (Fig. 91)",
                   "fblz-60hz": "≈50 (Fig. 92)", "baseline": "190 (Fig. 73)"}

DUTY_SYSTEMS = ("baseline", "pi-20hz", "fblz-20hz")
ZOOM_LABELS = ("clutch fill 1", "Fig. 73", "18 bar event")
TABLE3_OUTPUTS = (("q_a_mean_lpm", "Q_A [L/min]", 2), ("eta_v", "η_V [-]", 3),
                  ("m1_mean_nm", "mean M_1 [N m]", 3), ("m_dc_mean_nm", "mean M_DC [N m]", 3),
                  ("m_vo_mean_nm", "mean M_vo [N m]", 3), ("torque_mean_nm", "torque [N m]", 3),
                  ("eta_t", "η_T [-]", 3))
FACTOR_COLUMNS = (("speed_rpm", "speed [rpm]"), ("p_out_bar", "p_out [bar]"),
                  ("displacement_fraction", "displacement [-]"),
                  ("temperature_C", "T [°C]"), ("air_fraction", "air [-]"))
# Figs. 75-76: the baseline's beta from its model over the whole cycle (the text's Fig. 75 beta is
# its model's), vdvp analyze flow-gain --desired model; the NLP bound is left to the sizing.
FLOW_GAIN_RUN = ("baseline", "model")
REF_FLOW_GAIN = 5.0  # (L/min)/bar, Sec. 8.1 (L1700)
SMALL_STUDY = 10  # up to this many cases, every case is profiled and tabulated


def esc(s):
    return html.escape(str(s))


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "–"
    if isinstance(v, (int, np.integer)):
        return str(v)
    return f"{v:.{digits}g}" if abs(v) >= 1e4 or (v != 0 and abs(v) < 1e-3) else f"{v:.{digits}f}"


def fmt_input(v):
    return "–" if v is None else f"{v:.6g}"


class Report:
    def __init__(self, out_dir, cli):
        self.out = out_dir
        self.cli = cli
        self.sections = []  # (id, title, [html parts])
        self.manifest = []
        self.notes = []  # figures left out and why
        self.commands = []

    def section(self, sid, title):
        parts = []
        self.sections.append((sid, title, parts))
        return parts

    def figure(self, parts, name, title, build, caption=""):
        """Draws one figure, or leaves it out with a note when its data is missing."""
        try:
            fig = build()
        except Missing as e:
            note = f"“{title}” left out: {e}."
            self.notes.append(note)
            parts.append(f'<p class="note">{esc(note)}</p>')
            return False
        path = os.path.join(self.out, name + ".png")
        entry = style.save(fig, path, title)
        entry["id"] = name
        entry["section"] = self.sections[-1][0]
        self.manifest.append(entry)
        parts.append(f'<figure id="fig-{esc(name)}"><img src="{esc(entry["file"])}" width='
                     f'"{entry["width_px"]}" height="{entry["height_px"]}" alt="{esc(title)}">'
                     f'<figcaption><b>{esc(title)}.</b> {caption}</figcaption></figure>')
        return True

    def note(self, parts, text):
        self.notes.append(text)
        parts.append(f'<p class="note">{esc(text)}</p>')


def case_label(study_row, case):
    """OAT studies name their cases (the study's labels); others by index and factors."""
    try:
        d = json.loads(study_row["definition"])
    except (ValueError, TypeError):
        d = {}
    design = d.get("design", {})
    if design.get("type") == "one_at_a_time":
        labels = [design.get("base_label", "base")]
        for f in d.get("factors", []):
            lv = f.get("levels", [])
            labels += (f.get("labels") or [f"{f.get('path')} = {v}" for v in lv])[:len(lv)]
        if case["idx"] < len(labels):
            return labels[case["idx"]]
    fs = case["factors"]
    short = ", ".join(f"{k} {fmt(v)}" for k, v in fs.items())
    return f"case {case['idx']}" + (f" ({short})" if short else "")


def representative(done):
    """The done case nearest the Table 2 point (1500 rpm, 5.2 bar, full displacement)."""
    def dist(c):
        f = {**c["scalars"], **c["factors"]}
        return (abs(f.get("speed_rpm", 1500) - 1500) / 1500 + abs(f.get("p_out_bar", 5.2) - 5.2)
                / 5.2 + abs(f.get("displacement_fraction", 1.0) - 1.0))
    return min(done, key=dist)


def pump_windows(cli, params, beta_deg, cache):
    """DC 1's port windows at beta from the pump's area table (vdvp geometry)."""
    pump = params.get("pump")
    if not isinstance(pump, dict):
        raise Missing("the case does not carry its pump inline")
    text = json.dumps(pump, sort_keys=True)
    h = hashlib.sha256(text.encode()).hexdigest()[:12]
    if h not in cache:
        pf = os.path.join(cli.workdir, f"pump-{h}.json")
        with open(pf, "w") as f:
            f.write(text)
        tdir = os.path.join(cli.workdir, f"tables-{h}")
        rc, _, err = cli.run(["geometry", pf, "--export-tables", tdir])
        if rc != 0:
            raise Missing(f"vdvp geometry failed ({err.strip()[:200]})")
        cache[h] = data.read_csv(os.path.join(tdir, "areas.csv"))
    grooves = pump.get("ports", {}).get("relief_grooves", []) if isinstance(
        pump.get("ports"), dict) else []
    g = max([gr.get("area_mm2", 0.0) for gr in grooves] or [0.0])
    return figures.port_windows(cache[h], beta_deg, g)


def model_section(rep, con, srow, area_cache):
    name = srow["name"]
    parts = rep.section(f"study-{name}", f"Study “{name}”: the full model")
    cs = data.cases(con, name)
    counts = {}
    for c in cs:
        counts[c["status"]] = counts.get(c["status"], 0) + 1
    parts.append("<p>" + esc(f"{len(cs)} cases: " + ", ".join(
        f"{v} {k}" for k, v in sorted(counts.items()))) + f". Source: <code>"
                 f"{esc(srow.get('source_path') or '–')}</code>.</p>")
    done = [c for c in cs if c["status"] == "done"]
    if not done:
        rep.note(parts, f"Study “{name}” has no done case: no model figure.")
        return cs
    chosen = done if len(cs) <= SMALL_STUDY else [representative(done)]
    profiles, sources = [], set()
    for c in chosen:
        prof = data.stored_profile(con, c["case_id"])
        if prof is not None:
            sources.add("stored in the database")
        else:
            try:
                _, prof = rep.cli.simulate_profile(c["params"], f"{name}-{c['idx']}")
                rep.commands.append(f"vdvp simulate <case {c['idx']} of {name}> --json --profile")
                sources.add("re-simulated by vdvp simulate from the stored case")
            except (RuntimeError, BadInput) as e:
                rep.note(parts, f"Case {c['idx']} of “{name}”: no profile ({e}).")
                continue
        profiles.append((case_label(srow, c), prof, c))
    src = "; ".join(sorted(sources)) or "none"
    if profiles:
        label, prof, c = profiles[0]
        beta = c["scalars"].get("beta_deg")
        windows = None
        try:
            windows = pump_windows(rep.cli, json.loads(c["params"]), beta, area_cache)
        except Missing as e:
            rep.note(parts, f"Port windows not shaded: {e}.")
        rep.figure(parts, f"pressure-{name}", f"Chamber pressure over a revolution, {label}",
                   lambda: figures.chamber_pressure(prof, windows, f"DC 1 pressure, {label} "
                                                    f"(β = {fmt(beta)}°)"),
                   "As Figs. 37 and 40: DC 1's pressure, the port pressures, and the port and "
                   "relief-groove windows from the pump's area table at this β (darker: "
                   "groove only; grey: connected to neither port). Profile " + esc(src) + ".")
    if len(profiles) > 1 or (profiles and len(cs) <= SMALL_STUDY):
        pl = [(lab, p) for lab, p, _ in profiles]
        rep.figure(parts, f"qa-{name}", f"Q_A over a revolution, study {name}",
                   lambda: figures.over_revolution(pl, "q_a_lpm", "outlet flow $Q_A$ [L/min]",
                                                   f"outlet flow $Q_A$ per case ({name})"),
                   "As Figs. 39 and 45.")
        rep.figure(parts, f"m1-{name}", f"M_1 over a revolution, study {name}",
                   lambda: figures.over_revolution(
                       pl, "m_1_nm", "internal moment $M_1$ [N m]",
                       f"internal moment $M_1$ per case ({name})",
                       "M_1 > 0 increases β (Eq. 6.1); the text's Table 3 and Figs. 44-45 use "
                       "the opposite sign"),
                   "As Figs. 44 and 45; sign as Eq. 6.1 (positive increases β).")
    if len(cs) <= SMALL_STUDY:
        parts.append(table3(srow, cs))
    return cs


def table3(srow, cs):
    base = next((c for c in cs if c["idx"] == 0 and c["status"] == "done"), None)
    head = "".join(f"<th>{esc(h)}</th>" for _, h in FACTOR_COLUMNS)
    head += "".join(f"<th>{esc(h)}</th>" for _, h, _ in TABLE3_OUTPUTS)
    head += "<th>ΔQ_A vs case 0</th><th>ΔM_1 vs case 0</th>"
    rows = []
    for c in cs:
        # Outputs of done cases only: a failed case's partial scalars are not results.
        done = c["status"] == "done"
        v = {**(c["scalars"] if done else {}), **c["factors"]}
        inputs = json.loads(c["params"]).get("operating_point", {}) if c.get("params") else {}
        r = f"<td>{esc(case_label(srow, c))}</td><td>{esc(c['status'])}</td>"
        r += "".join(f"<td>{esc(fmt_input(v.get(k, inputs.get(k))))}</td>"
                     for k, _ in FACTOR_COLUMNS)
        r += "".join(f"<td>{fmt(v.get(k), d)}</td>" for k, _, d in TABLE3_OUTPUTS)
        for k in ("q_a_mean_lpm", "m1_mean_nm"):
            b = base["scalars"].get(k) if base else None
            x = c["scalars"].get(k) if done else None
            r += (f"<td>{100 * (x - b) / abs(b):+.1f} %</td>" if b and x is not None
                  else "<td>–</td>")
        rows.append(f"<tr>{r}</tr>")
    return ('<table class="t3"><caption>Table 3 style: means over the last averaging block '
            '(M_1 > 0 increases β, Eq. 6.1; the text prints the opposite sign)</caption>'
            f'<tr><th>case</th><th>status</th>{head}</tr>{"".join(rows)}</table>')


MODEL_TITLES = {"m1_mean": ("mean internal moment", r"$\bar M_1$"),
                "m1_amplitude": ("internal moment amplitude", r"$\hat M_1$"),
                "q_a": ("mean outlet flow", r"$\bar Q_A$")}


def parity_models(con, fit):
    """Observed (the stored full-model scalars) and predicted (the stored coefficients)
    values of every surrogate in a fit, for its train and validation cases."""
    res = fit["result"]
    tr, va = res.get("train_case_ids", []), res.get("validate_case_ids", [])
    sc = data.scalars_by_case_id(con, list(tr) + list(va))
    models = []
    for key, m in res.get("models", {}).items():
        resp = m["response"]["name"]
        t = MODEL_TITLES.get(key, (key, key))
        ent = {"title": t[0], "symbol": t[1], "unit": m["response"]["unit"],
               "equation": m.get("equation", "?"), "metrics": m.get("metrics", {})}
        for setname, ids in (("train", tr), ("validate", va)):
            rows = [sc[i] for i in ids if i in sc and resp in sc[i]
                    and all(v["name"] in sc[i] for v in m["variables"])]
            if rows:
                ent[setname] = (
                    np.array([r[resp] for r in rows], float),
                    data.surrogate_predict(m, {v["name"]: [r[v["name"]] for r in rows]
                                               for v in m["variables"]}))
        if "train" in ent or "validate" in ent:
            models.append(ent)
    return models


def surrogate_section(rep, con):
    parts = rep.section("surrogates", "Surrogates (Sec. 8.2.2, Eqs. 8.17-8.19)")
    fit = data.latest_fit(con, "surrogate")
    if fit is None:
        rep.note(parts, "No surrogate fit in the database (vdvp fit surrogate writes one): "
                        "no parity plot.")
        return
    models = parity_models(con, fit)
    rep.figure(parts, "parity", "Surrogate parity: full model vs surrogate",
               lambda: figures.parity(models),
               f"Fit {fit['fit_id']} (train “{esc(fit['train_study'])}”, validation "
               f"“{esc(fit['validate_study'])}”, {esc(fit['created_at'])}); predictions "
               "recomputed from the stored coefficients, validation points as filled triangles.")
    warn = [w for m in fit["result"].get("models", {}).values() for w in m.get("warnings", [])]
    if warn:
        parts.append("<p>Fit warnings:</p><ul>" + "".join(f"<li>{esc(w)}</li>" for w in warn)
                     + "</ul>")


def baseline_section(rep):
    parts = rep.section("baseline", "Baseline valve block, linear analysis (Sec. 7.4)")
    try:
        an, bode = rep.cli.analyze_baseline()
        rep.commands.append("vdvp analyze baseline --json --bode bode.csv")
    except (RuntimeError, BadInput) as e:
        rep.note(parts, f"vdvp analyze baseline failed ({e}): no Bode plot, no pole-zero map.")
        return
    gc = an.get("g_cmd", {})
    rep.figure(parts, "bode", "Bode diagram of G_A and G_CMD",
               lambda: figures.bode(bode, an, REF_BASELINE),
               "As Fig. 70, schedules " + esc(an.get("schedules", "")) + " (reconstructed). "
               f"Computed: bandwidth {fmt(gc.get('bandwidth_hz'))} Hz, gain margin "
               f"{fmt(gc.get('gain_margin'))} at {fmt(gc.get('gain_margin_hz'))} Hz, rise time "
               f"(7.14) {fmt(1e3 * gc.get('rise_time_s', float('nan')))} ms; the text: 1.84 Hz, "
               "10.5 at 4.1 Hz (dotted).")
    rep.figure(parts, "pole-zero", "Pole-zero map of G_A at both gain products",
               lambda: figures.pole_zero(an), "As Fig. 71.")


def duty_section(rep, control_dir, cycle, t_from, t_to):
    parts = rep.section("duty", "Control systems over the duty cycle (Ch. 7-9)")
    if not os.path.isfile(cycle):
        rep.note(parts, f"No duty cycle at {cycle}: no duty-cycle figure.")
        return
    systems = [(s, os.path.join(control_dir, s + ".json")) for s in DUTY_SYSTEMS]
    results, failed = {}, []

    def run(item):
        name, path = item
        return name, rep.cli.duty(path, cycle, t_to=t_to, t_from=t_from)

    fg_system = os.path.join(control_dir, FLOW_GAIN_RUN[0] + ".json")
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        fg_fut = ex.submit(rep.cli.flow_gain, fg_system, cycle, FLOW_GAIN_RUN[1])
        futs = [ex.submit(run, s) for s in systems if os.path.isfile(s[1])]
        for s in systems:
            if not os.path.isfile(s[1]):
                failed.append(f"{s[0]}: no system file {s[1]}")
        for f in futs:
            try:
                name, (j, ts) = f.result()
                results[name] = (j, ts)
            except (RuntimeError, BadInput) as e:
                failed.append(str(e))
        try:
            fg, fg_ts = fg_fut.result()
            rep.commands.append(f"vdvp analyze flow-gain studies/control/{FLOW_GAIN_RUN[0]}.json "
                                f"--cycle {os.path.basename(cycle)} --desired {FLOW_GAIN_RUN[1]} "
                                "--nlp-nodes 0 --json --csv flow-gain.csv")
        except (RuntimeError, BadInput) as e:
            fg, fg_ts = None, None
            rep.note(parts, f"vdvp analyze flow-gain left out: {e}.")
    for f in failed:
        rep.note(parts, f"Duty run left out: {f}.")
    win = "" if t_from is None and t_to is None else \
        f" (window {fmt(t_from) if t_from is not None else 'start'} – " \
        f"{fmt(t_to) if t_to is not None else 'end'} s)"
    rep.commands.append(f"vdvp duty studies/control/{{{','.join(results)}}}.json --cycle "
                        f"{os.path.basename(cycle)} --json --timeseries{win}")
    parts.append(f"<p>Cycle <code>{esc(cycle)}</code>{esc(win)}, simplified plant "
                 "(8.13-8.16).</p>")
    runs = [(n, results[n][1]) for n in DUTY_SYSTEMS if n in results]
    if not runs:
        return
    parts.append(duty_table(results))
    if "baseline" in results:
        j, ts = results["baseline"]
        rep.figure(parts, "duty-cycle", "Duty cycle and predicted displacement",
                   lambda: figures.duty_cycle(ts, "baseline"),
                   "As Figs. 75-76 with the baseline's β over the run window; K_v(t) over the "
                   "whole cycle is the next figure.")
        ev = [e for e in j.get("events", []) if e.get("kind") == "p_ref_step"]
        step = next((e for e in ev if "Fig. 73" in e.get("label", "")), None) or \
            next((e for e in ev if e.get("rise_time_s") is not None), None)
        if step is None:
            rep.note(parts, "No set-point step in the run window: no Fig. 73-style step.")
        else:
            rep.figure(parts, "step", "Baseline set-point step with delay and rise",
                       lambda: figures.step_response(ts, step, REF_STEP),
                       "As Fig. 73; delay and 10-90 % rise from vdvp duty's event metrics; the "
                       "text's 190 ms and ≈40 ms dotted.")
    if fg is not None:
        rep.figure(parts, "flow-gain", "Predicted β and K_v(t) against the flow-gain line",
                   lambda: figures.flow_gain(fg_ts, fg, REF_FLOW_GAIN),
                   "As Figs. 75-76: over each event of the whole cycle, β of the "
                   f"{esc(FLOW_GAIN_RUN[0])} system simulated over the cycle (--desired "
                   f"{esc(FLOW_GAIN_RUN[1])}: the text's Fig. 75 β is its model's, and the "
                   "baseline is the system it sized the valve for) and the flow gain K_v(t) = "
                   "|Q|/Δp (8.1-8.4) that β needs; dashed: the governing requirement "
                   f"{fmt(fg.get('flow_gain_lpm_per_bar'))} (L/min)/bar (rated flow "
                   f"{fmt(fg.get('rated_flow_lpm_at_5bar'))} L/min at 5 bar per edge); dotted: "
                   "the text's 5 (L/min)/bar (Sec. 8.1). Gaps: between events, and where Δp "
                   "(8.1) vanishes.")
    first = runs[0][1]
    t0, t1 = float(first["t_s"][0]), float(first["t_s"][-1])
    allev = next(iter(results.values()))[0].get("events", [])
    zooms = []
    for key in ZOOM_LABELS:
        e = next((e for e in allev if key in e.get("label", "") and t0 <= e["t_s"] <= t1), None)
        if e is not None:
            zooms.append((max(t0, e["t_s"] - 0.2), min(t1, e["t_s"] + 1.0), e["label"]))
    rep.figure(parts, "responses", "Pressure responses of baseline, PI and FBLZ",
               lambda: figures.responses(runs, zooms), "As Figs. 78 and 90-92.")
    rep.figure(parts, "tracking", "Flow and displacement tracking",
               lambda: figures.tracking(runs), "As Figs. 88-89.")
    rep.figure(parts, "spool", "Spool position of the electrohydraulic valves",
               lambda: figures.spool_traces(runs), "As Fig. 93; the baseline has no such valve.")
    shares = []
    for n, ts in runs:
        x = ts.get("x_v")
        if x is None or not np.any(np.isfinite(x)):
            continue
        ax = np.abs(x[np.isfinite(x)])
        shares.append((n, float(np.mean(ax <= 0.2)), float(np.mean(ax <= 0.5)),
                       float(np.mean(ax >= 0.99))))
    rep.figure(parts, "spool-shares", "Spool time shares",
               lambda: figures.spool_shares(shares, REF_SPOOL),
               "Shares over the time-series samples; vdvp duty's spool_within_20/50 are in the "
               "table above.")


def duty_table(results):
    rows = []
    for n in DUTY_SYSTEMS:
        if n not in results:
            continue
        j = results[n][0]
        med = j.get("response_time_median_s")
        sw20, sw50 = j.get("spool_within_20"), j.get("spool_within_50")
        rows.append(
            f"<tr><td>{esc(n)}</td><td>{fmt(1e3 * med if med is not None else None, 0)}</td>"
            f"<td>{esc(REF_RESPONSE_MS.get(n, '–'))}</td><td>{fmt(j.get('rms_error_bar'))}</td>"
            f"<td>{fmt(j.get('max_error_bar'))}</td>"
            f"<td>{fmt(100 * sw20 if sw20 is not None else None, 0)} / "
            f"{fmt(100 * sw50 if sw50 is not None else None, 0)}</td>"
            f"<td>{fmt(j.get('real_time_factor'), 2)}</td></tr>")
    return ('<table><caption>vdvp duty --json per system</caption><tr><th>system</th>'
            '<th>median response [ms]</th><th>text [ms]</th><th>RMS error [bar]</th>'
            '<th>max error [bar]</th><th>spool within ±20 / ±50 % [%]</th>'
            '<th>real-time factor</th></tr>' + "".join(rows) + "</table>")


def sizing_file(sizing_dir, result, key, suffix):
    """A curve CSV of the result: its path as the JSON gives it, else by name in the dir."""
    p = (result.get("curves") or {}).get(key)
    for cand in ([p, os.path.join(sizing_dir, os.path.basename(p))] if p else []):
        if os.path.isfile(cand):
            return cand
    found = sorted(f for f in os.listdir(sizing_dir) if f.endswith(suffix))
    return os.path.join(sizing_dir, found[0]) if found else None


def sizing_table(res):
    def row(name, r, note=""):
        kv, qn = r.get("flow_gain_lpm_per_bar"), r.get("rated_flow_lpm_at_5bar")
        if kv is None and qn is not None:
            kv = qn / 5.0
        rt = r.get("response_time_s")
        return (f"<tr><td>{esc(name)}</td><td>{fmt(kv)}</td><td>{fmt(qn)}</td>"
                f"<td>{fmt(r.get('bandwidth_hz_100'), 1)}</td>"
                f"<td>{fmt(r.get('bandwidth_hz_50'), 1)}</td>"
                f"<td>{fmt(1e3 * rt if rt is not None else None, 0)}</td><td>{esc(note)}</td></tr>")

    def status(r):
        if "feasible" not in r:
            return ""
        b = r.get("binding_constraint") or {}
        return ("feasible" if r["feasible"] else "INFEASIBLE") + (
            f"; binding {b.get('name')}, scenario {b.get('scenario')}" if b else "")

    req, nlp = res.get("requirement") or {}, res.get("nlp_bound") or {}
    rob = res.get("robust") or {}
    mc = ((rob.get("monte_carlo") or {}).get("robust") or {})
    rows = [row("nominal", res, status(res)),
            row("robust", rob, status(rob) + (
                f"; Monte Carlo {mc.get('meets_all')} of "
                f"{mc.get('samples')} samples meet all" if mc else "")),
            row("8.1-8.4 requirement", req, f"event {req.get('governing_label', '–')}"
                if req else "not in the result"),
            row("NLP bound (Ipopt)", nlp, "no margin" if nlp else "not in the result"),
            row("dissertation", res.get("dissertation") or {}, "Sec. 8.1 (L1700-1702)")]
    return ('<table><caption>vdvp size-valve result (sizing.json)</caption><tr><th>answer</th>'
            '<th>flow gain [(L/min)/bar]</th><th>rated flow at 5 bar [L/min]</th>'
            '<th>f_100 [Hz]</th><th>f_50 [Hz]</th><th>response time [ms]</th><th>note</th></tr>'
            + "".join(rows) + "</table>")


def sizing_section(rep, sizing_dir):
    parts = rep.section("sizing", "Valve sizing trade-off (Ch. 8, Eqs. 8.1-8.4)")
    res_path = os.path.join(sizing_dir, "sizing.json") if sizing_dir else None
    if not res_path or not os.path.isfile(res_path):
        rep.note(parts, "No valve-sizing result (vdvp size-valve ... --curves-dir DIR writes its "
                        "curves and sizing.json there"
                        + (f"; none in {sizing_dir}" if sizing_dir else "; give --sizing DIR")
                        + "): the trade-off curves are left out.")
        return
    try:
        with open(res_path) as f:
            res = json.load(f)
        if not isinstance(res, dict):
            raise ValueError("not a JSON object")
    except ValueError as e:
        rep.note(parts, f"Valve-sizing result {res_path} unreadable ({e}): left out.")
        return
    curves = {}
    for key, suffix in (("least_bandwidth_vs_flow_gain", "-least-bandwidth.csv"),
                        ("response_time_vs_bandwidth", "-response-vs-bandwidth.csv")):
        p = sizing_file(sizing_dir, res, key, suffix)
        try:
            curves[key] = data.read_csv(p) if p else None
        except BadInput as e:
            rep.note(parts, f"Trade-off curve left out: {e}.")
            curves[key] = None
    ref = res.get("dissertation") or {"flow_gain_lpm_per_bar": 5.0, "bandwidth_hz_100": 20.0}
    parts.append(f"<p>Study <code>{esc(res.get('study', '?'))}</code>, objective "
                 f"{esc(res.get('objective', '?'))}, {esc(res.get('evaluations', '?'))} duty "
                 f"cases; full-model verification: "
                 f"{'meets every constraint' if res.get('verified_full_model') else 'fails'}.</p>")
    rep.figure(parts, "sizing", "Valve-sizing trade-off curves",
               lambda: figures.tradeoff(curves["least_bandwidth_vs_flow_gain"],
                                        curves["response_time_vs_bandwidth"], res, ref),
               "vdvp size-valve's two nominal trade-off curves: the least bandwidth meeting "
               "every constraint against the flow gain, and the median response time against "
               "the bandwidth at the nominal flow gain; stars: the nominal and robust answers; "
               f"dotted: the text's {fmt(ref.get('flow_gain_lpm_per_bar'))} (L/min)/bar and "
               f"{fmt(ref.get('bandwidth_hz_100'), 0)} Hz (Sec. 8.1). From {esc(sizing_dir)}.")
    parts.append(sizing_table(res))


def schedules_section(rep, control_dir):
    parts = rep.section("schedules", "Reconstructed gain schedules (Figs. 58, 60, 64, 66)")
    path = os.path.join(control_dir, "baseline-schedules.csv")
    try:
        s = data.read_csv(path)
    except BadInput as e:
        rep.note(parts, f"No schedules: {e}.")
        return
    rep.figure(parts, "schedules", "Baseline gain schedules (RECONSTRUCTED)",
               lambda: figures.schedules(s),
               "<b>Reconstructed</b>: the text prints these figures without numbers; this is "
               "the project's reconstruction (<code>studies/control/baseline-schedules.csv</code>"
               ", studies/control/README.md), not the author's data.")


def duty_studies_section(rep, rows, cases_by_name):
    parts = rep.section("duty-studies", "Duty-cycle and valve-sizing studies in the database")
    parts.append("<p>Their cases are duty-cycle runs (the duty evaluator of the batch engine), not "
                 "full-model revolutions, so they have no chamber figures; vdvp size-valve keeps "
                 "one small study per stage and candidate batch. Failed and invalid cases are "
                 "listed below with the others.</p>")
    body = []
    for s in rows:
        cs = cases_by_name.get(s["name"], [])
        done = sum(1 for c in cs if c["status"] == "done")
        failed = sum(1 for c in cs if c["status"] == "failed")
        invalid = sum(1 for c in cs if c["status"] == "invalid")
        body.append(f"<tr><td>{esc(s['name'])}</td><td>{len(cs)}</td><td>{done}</td>"
                    f"<td>{failed}</td><td>{invalid}</td>"
                    f"<td>{esc(s.get('model_version') or '')}</td></tr>")
    parts.append('<table><tr><th>study</th><th>cases</th><th>done</th><th>failed</th>'
                 '<th>invalid</th><th>model version</th></tr>' + "".join(body) + "</table>")


def failures_section(rep, con, all_cases):
    parts = rep.section("failures", "Failed, invalid and warned cases")
    rows = []
    for sname, cs in all_cases:
        for c in cs:
            # 'invalid': the case's input was refused (exit class bad_input), never retried.
            if c["status"] in ("failed", "invalid"):
                rows.append((sname, c["idx"], c["status"], c.get("exit_class") or "–",
                             c.get("error") or "(no message)"))
            elif c["status"] == "done":
                for w in data.case_warnings(c):
                    rows.append((sname, c["idx"], "warned", "–", w))
            elif c["status"] in ("pending", "running"):
                rows.append((sname, c["idx"], c["status"], "–",
                             "not evaluated yet (interrupted or running sweep)"))
    if not rows:
        parts.append("<p>No failed, invalid or warned case.</p>")
        return
    parts.append('<table class="fails"><tr><th>study</th><th>case</th><th>status</th>'
                 '<th>exit class</th><th>reason</th></tr>' + "".join(
                     f"<tr><td>{esc(a)}</td><td>{b}</td><td>{esc(c)}</td><td>{esc(d)}</td>"
                     f"<td>{esc(e)}</td></tr>" for a, b, c, d, e in rows) + "</table>")


def provenance_section(rep, con, db_path, srows):
    parts = rep.section("provenance", "Provenance")
    v = rep.cli.version()
    meta = {r["key"]: r["value"] for r in con.execute("SELECT key, value FROM meta")}
    items = [("report written", datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds")), ("database", os.path.abspath(db_path)),
        ("database schema", meta.get("schema_version", "?")),
        ("database created", meta.get("created_at", "?")),
        ("vdvp (report)", f"{v.get('version', '?')}, git {v.get('git_sha', '?')}"
                          f"{' (dirty)' if v.get('git_dirty') else ''}, model "
                          f"{v.get('model_version', '?')}"),
        ("plotting", f"matplotlib {matplotlib.__version__} (Agg), numpy {np.__version__}, "
                     f"Python {platform.python_version()}")]
    parts.append("<table>" + "".join(f"<tr><th>{esc(k)}</th><td>{esc(x)}</td></tr>"
                                     for k, x in items) + "</table>")
    rows = []
    for s in srows:
        st = data.solver_statistics(con, s["name"])
        rows.append(
            f"<tr><td>{esc(s['name'])}</td><td>{s['n_cases']}</td><td>{st['done'] or 0}/"
            f"{st['failed'] or 0}/{st['invalid'] or 0}/{st['open'] or 0}</td>"
            f"<td>{esc(s['model_version'])}</td>"
            f"<td>{esc(s['vdvp_version'])} {esc(s['git_sha'][:12])}"
            f"{' dirty' if s['git_dirty'] else ''}</td><td>{esc(s['created_at'])}</td>"
            f"<td>{esc(s['finished_at'] or 'unfinished')}</td>"
            f"<td>{fmt(st['wall_s'])} / {fmt(st['mean_wall_s'])}</td>"
            f"<td>{st['steps'] or 0:,} / {st['rhs_evals'] or 0:,} / {st['jac_evals'] or 0:,} / "
            f"{st['solver_failures'] or 0}</td><td>{len(data.runs(con, s['name']))}</td></tr>")
    parts.append('<table><caption>Studies and solver statistics (sums over cases)</caption><tr>'
                 '<th>study</th><th>cases</th><th>done/failed/invalid/open</th><th>model</th>'
                 '<th>vdvp, git</th><th>created</th><th>finished</th>'
                 '<th>wall time total / mean [s]</th><th>steps / RHS / Jacobians / failures</th>'
                 '<th>sweep runs</th></tr>' + "".join(rows) + "</table>")
    for s in srows:
        try:
            d = json.dumps(json.loads(s["definition"]), indent=1)
        except (ValueError, TypeError):
            d = str(s["definition"])
        parts.append(f"<details><summary>study definition “{esc(s['name'])}”</summary><pre>"
                     f"{esc(d)}</pre></details>")
    parts.append("<details><summary>vdvp commands run for this report</summary><pre>"
                 + esc("\n".join(rep.commands)) + "</pre></details>")


CSS = """
body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;margin-top:1.6em}
figure{margin:1em 0}img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444;max-width:1000px}
table{border-collapse:collapse;margin:.6em 0;font-size:.85em}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}caption{text-align:left;font-style:italic}
.note{color:#8a5a00;background:#fff7e0;padding:3px 6px;border-left:3px solid #e0a000}
nav a{margin-right:1em}pre{font-size:.8em;background:#f7f7f7;padding:.5em;overflow:auto}
"""

# Records script errors, console.error calls and failed image loads into the page, so a
# headless browser's --dump-dom shows them (the report's test asserts there are none).
ERROR_PROBE_HEAD = """<script>
window.vdvpErrors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  window.vdvpErrors.push(t && t !== window && t.src ? 'failed to load ' + t.src
                         : String(e.message));
}, true);
(function () { var orig = console.error; console.error = function () {
  window.vdvpErrors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
  return orig.apply(console, arguments); }; })();
</script>"""
ERROR_PROBE_TAIL = """<script>
window.addEventListener('load', function () {
  var imgs = document.images, bad = 0;
  for (var i = 0; i < imgs.length; i++) if (!imgs[i].complete || imgs[i].naturalWidth === 0) {
    bad++; window.vdvpErrors.push('image not decoded: ' + imgs[i].src); }
  var s = document.getElementById('vdvp-status');
  s.setAttribute('data-loaded', '1');
  s.setAttribute('data-images', String(imgs.length));
  s.setAttribute('data-errors', String(window.vdvpErrors.length));
  s.textContent = window.vdvpErrors.join('\\n');
});
</script>"""


def write_html(rep, title, subtitle):
    nav = " ".join(f'<a href="#{esc(sid)}">{esc(t)}</a>' for sid, t, _ in rep.sections)
    body = []
    for sid, t, parts in rep.sections:
        body.append(f'<section id="{esc(sid)}"><h2>{esc(t)}</h2>{"".join(parts)}</section>')
    doc = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{esc(title)}'
           f'</title><style>{CSS}</style>{ERROR_PROBE_HEAD}</head><body><h1>{esc(title)}</h1>'
           f'<p>{subtitle}</p><nav>{nav}</nav>{"".join(body)}'
           '<pre id="vdvp-status" data-loaded="0" hidden></pre>'
           f'{ERROR_PROBE_TAIL}</body></html>')
    path = os.path.join(rep.out, "index.html")
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(doc)
    os.replace(tmp, path)
    return path


def build(args, cli):
    t_start = time.monotonic()
    con = data.open_db(args.db)
    srows = data.studies(con)
    if args.study:
        srows = [data.study(con, args.study, args.db)]
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        raise BadInput(args.out, f"cannot create the output directory ({e.strerror})")
    rep = Report(args.out, cli)
    area_cache = {}
    all_cases = []
    # Duty-cycle studies (vdvp sweep of a base_duty study, and the many small studies vdvp
    # size-valve registers) hold no full-model case: they are listed, not drawn per study.
    duty_rows = [s for s in srows if "+duty" in (s.get("model_version") or "")]
    for s in srows:
        if s in duty_rows:
            all_cases.append((s["name"], data.cases(con, s["name"])))
        else:
            all_cases.append((s["name"], model_section(rep, con, s, area_cache)))
    if duty_rows:
        duty_studies_section(rep, duty_rows, dict(all_cases))
    surrogate_section(rep, con)
    if not args.no_control:
        baseline_section(rep)
        duty_section(rep, cli.data("control"), args.cycle or cli.data("cycles", "transmission.csv"),
                     args.duty_from, args.duty_to)
        schedules_section(rep, cli.data("control"))
    sizing_section(rep, args.sizing)  # reads files only, so also under --no-control
    failures_section(rep, con, all_cases)
    provenance_section(rep, con, args.db, srows)
    subtitle = (f"Database <code>{esc(os.path.abspath(args.db))}</code>, studies: "
                + esc(", ".join(s["name"] for s in srows))
                + f". {len(rep.manifest)} figures; {len(rep.notes)} left out or noted. Angles φ "
                "are DC 1's, clockwise from its ODC at maximum eccentricity, as the text draws "
                "them; pressures gauge unless marked abs.")
    path = write_html(rep, "vdvp report", subtitle)
    man = {"report": os.path.basename(path), "figures": rep.manifest, "notes": rep.notes,
           "seconds": round(time.monotonic() - t_start, 2)}
    with open(os.path.join(args.out, "figures.json"), "w") as f:
        json.dump(man, f, indent=1)
    con.close()
    return path
