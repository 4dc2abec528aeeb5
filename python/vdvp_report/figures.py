"""The figures. Each function takes data (arrays, dicts) and returns a matplotlib Figure; none
reads files or runs vdvp. A function whose data is missing raises Missing, so the caller
leaves the figure out with a note instead of drawing it empty."""

import numpy as np

from . import style
from .style import PHI_LABEL

CASE_COLORS = ["k", "tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
               "tab:pink", "tab:olive", "tab:cyan"]
SYSTEM_COLORS = {"baseline": "tab:gray", "pi": "tab:blue", "fblz": "tab:red"}


class Missing(Exception):
    """The data a figure needs is not there (the message says what)."""


def _need(d, *cols, what="data"):
    missing = [c for c in cols if c not in d or len(d[c]) == 0]
    if missing:
        raise Missing(f"{what} has no column {', '.join(missing)}")


# Drawing order: the widest oscillation (PI's limit cycle) at the bottom, the baseline on top.
SYSTEM_Z = {"baseline": 7, "fblz": 6, "pi": 5}


def _sys_z(name):
    return next((z for k, z in SYSTEM_Z.items() if name.startswith(k)), 4)


def _sys_color(name):
    for k, c in SYSTEM_COLORS.items():
        if name.startswith(k):
            return c
    return "k"


# --- windows of the port plate ------------------------------------------------------------


def port_windows(areas, beta_deg, groove_area_mm2):
    """DC 1's connection over phi at this beta from the area table (areas.csv of vdvp
    geometry --export-tables), interpolated linearly between its beta rows. Returns phi and
    the A_HP, A_LP arrays [mm^2] and the classified spans [(start, end, kind)], kind one of
    'delivery port', 'delivery groove', 'suction port', 'suction groove', 'isolated'."""
    _need(areas, "dc", "phi_deg", "beta_deg", "A_HP_mm2", "A_LP_mm2", what="the area table")
    sel = areas["dc"] == 1
    phi_all, b_all = areas["phi_deg"][sel], areas["beta_deg"][sel]
    betas = np.unique(b_all)
    if len(betas) == 0:
        raise Missing("the area table has no rows for DC 1")
    hi = np.searchsorted(betas, beta_deg)
    lo_b = betas[max(0, min(hi - 1, len(betas) - 1))]
    hi_b = betas[min(hi, len(betas) - 1)]
    w = 0.0 if hi_b == lo_b else (beta_deg - lo_b) / (hi_b - lo_b)
    w = min(max(w, 0.0), 1.0)

    def at(b, col):
        m = b_all == b
        order = np.argsort(phi_all[m])
        return phi_all[m][order], areas[col][sel][m][order]

    phi, hp_lo = at(lo_b, "A_HP_mm2")
    _, hp_hi = at(hi_b, "A_HP_mm2")
    _, lp_lo = at(lo_b, "A_LP_mm2")
    _, lp_hi = at(hi_b, "A_LP_mm2")
    a_hp = (1 - w) * hp_lo + w * hp_hi
    a_lp = (1 - w) * lp_lo + w * lp_hi
    eps = 1e-9
    g = groove_area_mm2 * 1.001 if groove_area_mm2 else 0.0

    def kind(h, l):
        if h > eps:
            return "delivery groove" if h <= g else "delivery port"
        if l > eps:
            return "suction groove" if l <= g else "suction port"
        return "isolated"

    kinds = [kind(h, l) for h, l in zip(a_hp, a_lp)]
    spans = []
    dphi = np.median(np.diff(phi)) if len(phi) > 1 else 0.5
    start = 0
    for i in range(1, len(kinds) + 1):
        if i == len(kinds) or kinds[i] != kinds[start]:
            spans.append((phi[start] - dphi / 2, phi[i - 1] + dphi / 2, kinds[start]))
            start = i
    return phi, a_hp, a_lp, spans


WINDOW_COLORS = {"delivery port": ("tab:red", 0.13), "delivery groove": ("tab:red", 0.32),
                 "suction port": ("tab:blue", 0.13), "suction groove": ("tab:blue", 0.32),
                 "isolated": ("0.6", 0.25)}


def _shade(ax, spans, legend=True):
    seen = set()
    for a, b, k in spans:
        c, alpha = WINDOW_COLORS[k]
        ax.axvspan(max(a, 0), min(b, 360), color=c, alpha=alpha, lw=0,
                   label=(k if legend and k not in seen else None))
        seen.add(k)


def chamber_pressure(profile, windows, title):
    """Figs. 37 and 40: DC 1's pressure over a revolution with its port and groove windows
    shaded, and the open areas below."""
    _need(profile, "phi_deg", "p_dc1_bar", what="the profile")
    fig, ax = style.figure("tall", 2, 1, sharex=True, height_ratios=[2.2, 1])
    a, b = ax[0, 0], ax[1, 0]
    phi = profile["phi_deg"]
    if windows is not None:
        _shade(a, windows[3])
    a.plot(phi, profile["p_dc1_bar"], "k", lw=1.4, label="DC 1 pressure $p_{DC1}$")
    if "p_hp_bar" in profile:
        a.plot(phi, profile["p_hp_bar"], color="tab:red", lw=0.9, label="delivery port $p_{HP}$")
    if "p_lp_bar" in profile:
        a.plot(phi, profile["p_lp_bar"], color="tab:blue", lw=0.9, label="suction port $p_{LP}$")
    a.set_ylabel("pressure (gauge) [bar]")
    a.set_title(title)
    a.legend(loc="upper right", ncol=2)
    if windows is not None:
        wphi, a_hp, a_lp, spans = windows
        _shade(b, spans, legend=False)
        b.plot(wphi, a_hp, color="tab:red", label="$A_{HP}$ (delivery)")
        b.plot(wphi, a_lp, color="tab:blue", label="$A_{LP}$ (suction)")
        b.set_ylabel("DC 1 open area [mm$^2$]")
        b.legend(loc="upper right")
    else:
        b.set_visible(False)
    b.set_xlabel(PHI_LABEL)
    a.set_xlim(0, 360)
    b.set_xticks(np.arange(0, 361, 45))
    if not b.get_visible():
        a.set_xlabel(PHI_LABEL)
    return fig


def over_revolution(profiles, column, ylabel, title, note=None):
    """Figs. 39, 44, 45: one column of several cases' profiles over a revolution."""
    if not profiles:
        raise Missing("no profile")
    fig, ax = style.figure("wide")
    ax = ax[0, 0]
    drawn = 0
    for k, (label, prof) in enumerate(profiles):
        if column not in prof:
            continue
        ax.plot(prof["phi_deg"], prof[column], color=CASE_COLORS[k % len(CASE_COLORS)], lw=1.1,
                label=label)
        drawn += 1
    if drawn == 0:
        raise Missing(f"no profile has the column {column}")
    ax.set_xlim(0, 360)
    ax.set_xticks(np.arange(0, 361, 45))
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="best", ncol=2)
    if note:
        ax.text(0.01, 0.02, note, transform=ax.transAxes, fontsize=8, color="0.3")
    return fig


# --- surrogates -----------------------------------------------------------------------------


def parity(models):
    """Parity plots, one panel per surrogate: train points and validation points (marked)."""
    if not models:
        raise Missing("no surrogate model with observed and predicted values")
    fig, ax = style.figure("panel3", 1, len(models))
    for k, m in enumerate(models):
        a = ax[0, k]
        allv = []
        for key, marker, color, lab in (("train", "o", "tab:blue", "train"),
                                        ("validate", "^", "tab:red", "validation")):
            if key not in m:
                continue
            obs, pred = m[key]
            allv += [obs, pred]
            a.scatter(obs, pred, marker=marker, s=22 if key == "train" else 34, color=color,
                      facecolors="none" if key == "train" else color, lw=1.0,
                      label=f"{lab} (n = {len(obs)})", zorder=3)
        v = np.concatenate(allv)
        lo, hi = float(np.nanmin(v)), float(np.nanmax(v))
        pad = 0.05 * (hi - lo if hi > lo else 1.0)
        a.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k-", lw=0.8, label="1:1")
        a.set_xlim(lo - pad, hi + pad)
        a.set_ylim(lo - pad, hi + pad)
        a.set_aspect("equal", adjustable="box")
        a.set_xlabel(f"full model {m['symbol']} [{m['unit']}]")
        a.set_ylabel(f"surrogate {m['symbol']} [{m['unit']}]")
        a.set_title(f"{m['title']} (Eq. {m['equation']})")
        lines = []
        for key in ("train", "validate"):
            mt = m["metrics"].get(key)
            if mt:
                lines.append(f"{key}: R$^2$ = {mt['r2']:.4f}, RMSE = {mt['rmse']:.3g}\n"
                             f"  mean/max rel. err. {100 * mt['mean_rel_error']:.2f} / "
                             f"{100 * mt['max_rel_error']:.2f} %")
        a.text(0.03, 0.97, "\n".join(lines), transform=a.transAxes, va="top", fontsize=7.5,
               bbox=dict(fc="white", ec="0.7", alpha=0.9))
        a.legend(loc="lower right")
    return fig


# --- the baseline valve block (Sec. 7.4) ----------------------------------------------------


def bode(b, analysis, reference):
    """Fig. 70: G_A at both gain products (left) and G_CMD (right), margins marked."""
    _need(b, "frequency_hz", "g_cmd_magnitude_db", "g_cmd_phase_deg", what="the Bode CSV")
    fig, ax = style.figure("tall", 2, 2, sharex=True)
    f = b["frequency_hz"]
    ga = analysis.get("g_a", {})
    for name, color, ls in (("min_gain", "tab:blue", "-"), ("max_gain", "tab:red", "--")):
        col = f"g_a_{name}_magnitude_db"
        if col not in b:
            continue
        p = ga.get(name, {}).get("p_gain")
        lab = f"$G_A$, P = {p:.3g}" if p is not None else f"$G_A$ {name}"
        ax[0, 0].semilogx(f, b[col], color=color, ls=ls, label=lab)
        ax[1, 0].semilogx(f, np.unwrap(np.radians(b[f"g_a_{name}_phase_deg"])) * 180 / np.pi,
                          color=color, ls=ls, label=lab)
        for c in ga.get(name, {}).get("crossovers", []):
            ax[0, 0].plot(c["hz"], 0.0, "o", color=color, ms=5, mfc="none",
                          label=f"crossover {c['hz']:.3g} Hz, PM {c['phase_margin_deg']:.0f}°")
    ax[0, 0].axhline(0.0, color="k", lw=0.6)
    ax[0, 0].set_ylabel("|G_A| [dB re 1 (L/min)/bar]")
    ax[1, 0].set_ylabel("phase of G_A [deg]")
    ax[0, 0].set_title("$G_A$: $p_A$ to Q* (Eq. 7.11)")
    ax[0, 0].legend(loc="lower left")

    gc = analysis.get("g_cmd", {})
    ax[0, 1].semilogx(f, b["g_cmd_magnitude_db"], "k", label="$G_{CMD}$ (30 ms delay exact)")
    ax[1, 1].semilogx(f, np.unwrap(np.radians(b["g_cmd_phase_deg"])) * 180 / np.pi, "k")
    if gc.get("dc_gain_lpm_per_v"):
        db3 = 20 * np.log10(gc["dc_gain_lpm_per_v"]) - 3.01
        bw = gc.get("bandwidth_hz")
        if bw:
            ax[0, 1].plot(bw, db3, "s", color="tab:green", ms=6,
                          label=f"bandwidth (−3 dB) {bw:.3g} Hz")
    if gc.get("gain_margin_hz"):
        ax[1, 1].axhline(-180.0, color="k", lw=0.6)
        gm_hz = gc["gain_margin_hz"]
        mag = float(np.interp(np.log10(gm_hz), np.log10(f), b["g_cmd_magnitude_db"]))
        ax[0, 1].annotate("", xy=(gm_hz, 0.0), xytext=(gm_hz, mag),
                          arrowprops=dict(arrowstyle="<->", color="tab:purple"))
        ax[0, 1].plot([], [], color="tab:purple",
                      label=f"gain margin {gc['gain_margin']:.3g} @ {gm_hz:.3g} Hz")
        ax[1, 1].plot(gm_hz, -180.0, "o", color="tab:purple", ms=5)
    ax[0, 1].axhline(0.0, color="k", lw=0.6)
    if reference.get("bandwidth_hz"):
        style.mark_reference(ax[0, 1], x=reference["bandwidth_hz"],
                             text=f"text: bandwidth {reference['bandwidth_hz']} Hz")
    if reference.get("gain_margin_hz"):
        style.mark_reference(ax[0, 1], x=reference["gain_margin_hz"], color="tab:purple",
                             text=f"text: GM {reference['gain_margin']} @ "
                                  f"{reference['gain_margin_hz']} Hz")
        style.mark_reference(ax[1, 1], x=reference["gain_margin_hz"], color="tab:purple")
    pm = gc.get("phase_margin_deg")
    ax[0, 1].set_title("$G_{CMD}$: CMD to Q* (Eq. 7.12), phase margin "
                       + ("infinite" if pm is None else f"{pm:.0f}°"))
    ax[0, 1].set_ylabel("|G_CMD| [dB re 1 (L/min)/V]")
    ax[1, 1].set_ylabel("phase of G_CMD [deg]")
    ax[0, 1].legend(loc="lower left")
    for a in ax[1]:
        a.set_xlabel("frequency [Hz]")
    ax[1, 1].set_ylim(max(-720, np.nanmin(ax[1, 1].get_ylim())), None)
    return fig


def pole_zero(analysis):
    """Fig. 71: poles and zeros of G_A at the smallest and largest gain products."""
    ga = analysis.get("g_a", {})
    have = [n for n in ("min_gain", "max_gain") if "poles_rad_s" in ga.get(n, {})]
    if not have:
        raise Missing("vdvp analyze baseline --json has no poles_rad_s")
    fig, ax = style.figure("square")
    a = ax[0, 0]
    for name, color, mk in (("min_gain", "tab:blue", "x"), ("max_gain", "tab:red", "+")):
        if name not in have:
            continue
        g = ga[name]
        p = np.array(g["poles_rad_s"], float).reshape(-1, 2)
        z = np.array(g["zeros_rad_s"], float).reshape(-1, 2)
        a.scatter(p[:, 0], p[:, 1], marker=mk, s=70, color=color, lw=1.6,
                  label=f"poles, P = {g['p_gain']:.3g}")
        if len(z):
            a.scatter(z[:, 0], z[:, 1], marker="o", s=60, facecolors="none", edgecolors=color,
                      lw=1.4, label=f"zeros, P = {g['p_gain']:.3g}")
    a.axhline(0, color="k", lw=0.6)
    a.axvline(0, color="k", lw=0.6)
    a.set_xscale("symlog", linthresh=10.0)
    a.set_xlabel("real part [rad/s] (symmetric log)")
    a.set_ylabel("imaginary part [rad/s]")
    a.set_title("pole-zero map of $G_A$ (Fig. 71); zeros right of 0: non-minimum phase")
    a.legend(loc="upper left")
    return fig


def step_response(ts, event, reference, window=(-0.25, 0.9)):
    """Fig. 73: the baseline's response to a set-point step, delay and 10-90 % rise annotated."""
    _need(ts, "t_s", "p_ref_bar", "p_a_bar", what="the duty time series")
    t0 = event["t_s"]
    m = (ts["t_s"] >= t0 + window[0]) & (ts["t_s"] <= t0 + window[1])
    if m.sum() < 5:
        raise Missing(f"the time series does not cover the step at t = {t0} s")
    t = ts["t_s"][m] - t0
    fig, ax = style.figure("wide")
    a = ax[0, 0]
    a.plot(t * 1e3, ts["p_ref_bar"][m], color="0.4", ls="--", label="reference $p_{ref}$")
    a.plot(t * 1e3, ts["p_a_bar"][m], "k", lw=0.8, label="simulated $p_A$ (baseline, with ripple)")
    pre = ts["p_a_bar"][m][t < 0]
    p_start = float(np.mean(pre[-20:])) if len(pre) else float(ts["p_a_bar"][m][0])
    p_end = float(ts["p_ref_bar"][m][-1])
    d, r = event.get("delay_s"), event.get("rise_time_s")
    dp = p_end - p_start
    y10, y90 = p_start + 0.1 * dp, p_start + 0.9 * dp
    # vdvp duty's metrics (control/metrics.hpp): the delay is the time to 10 % of the step, the
    # rise the 10-90 % time after it, both on the 20 Hz zero-phase-filtered p_A (no ripple).
    a.axhline(y10, color="tab:green", lw=0.6, ls="-.")
    a.axhline(y90, color="tab:green", lw=0.6, ls="-.")
    if d is not None:
        a.annotate("", xy=(d * 1e3, y10), xytext=(0, y10),
                   arrowprops=dict(arrowstyle="<->", color="tab:purple", lw=1.4))
        a.text(d * 500, y10 + 0.03 * dp, f"delay {d * 1e3:.0f} ms", color="tab:purple",
               ha="center", va="bottom", fontsize=9)
        a.axvline(d * 1e3, color="tab:purple", lw=0.8)
        if r is not None:
            a.annotate("", xy=((d + r) * 1e3, y90), xytext=(d * 1e3, y90),
                       arrowprops=dict(arrowstyle="<->", color="tab:green", lw=1.4))
            a.text((d + r / 2) * 1e3, y90 + 0.03 * dp, f"10-90 % rise {r * 1e3:.0f} ms",
                   color="tab:green", ha="center", va="bottom", fontsize=9)
            a.axvline((d + r) * 1e3, color="tab:green", lw=0.8)
    if reference:
        a.plot([], [], **style.REFERENCE_STYLE,
               label=f"text (Fig. 73): rise {reference['rise_ms']} ms, "
                     f"delay ≈{reference['delay_ms']} ms")
        style.mark_reference(a, x=reference["delay_ms"])
    a.set_xlabel(f"time after the step at t = {t0:g} s [ms]")
    a.set_ylabel("pressure $p_A$ (gauge) [bar]")
    a.set_title(f"set-point step: {event.get('label', '')}")
    a.legend(loc="lower right")
    return fig


# --- duty cycle ------------------------------------------------------------------------------


def duty_cycle(ts, name):
    """Figs. 75-76: the cycle (speed, p_ref) and the predicted displacement beta."""
    _need(ts, "t_s", "speed_rpm", "p_ref_bar", "beta_deg", what="the duty time series")
    fig, ax = style.figure("tall", 3, 1, sharex=True)
    t = ts["t_s"]
    ax[0, 0].plot(t, ts["speed_rpm"], "k", lw=1)
    ax[0, 0].set_ylabel("pump speed [rpm]")
    ax[0, 0].set_title(f"duty cycle and predicted displacement ({name})")
    ax[1, 0].plot(t, ts["p_ref_bar"], color="0.4", ls="--", lw=1, label="$p_{ref}$")
    ax[1, 0].plot(t, ts["p_a_bar"], "k", lw=0.8, label="$p_A$")
    ax[1, 0].set_ylabel("pressure (gauge) [bar]")
    ax[1, 0].legend(loc="upper right")
    ax[2, 0].plot(t, ts["beta_deg"], color="tab:blue", lw=1, label=r"predicted $\beta$")
    ax[2, 0].set_ylabel(r"displacement angle $\beta$ [deg]")
    ax[2, 0].set_xlabel("cycle time [s]")
    ax[2, 0].legend(loc="upper right")
    return fig


def _segments(ts, col):
    """A per-event trace as one line with a gap between events (NaN rows)."""
    t, y, ev = ts["t_s"], ts[col], ts["event"]
    cut = np.flatnonzero(np.diff(ev) != 0) + 1
    return np.insert(t, cut, np.nan), np.insert(y, cut, np.nan)


def flow_gain(ts, fg, reference):
    """Figs. 75-76: predicted beta(t) over the events and the valve flow gain K_v(t) each
    needs (8.1-8.4, vdvp analyze flow-gain --csv), against the governing requirement."""
    _need(ts, "event", "t_s", "beta_deg", "k_v_lpm_per_bar", what="the flow-gain trace")
    if not np.any(np.isfinite(ts["k_v_lpm_per_bar"])):
        raise Missing("K_v(t) is undefined everywhere (every event rate-infeasible)")
    fig, ax = style.figure("tall", 2, 1, sharex=True)
    a0, a1 = ax[0, 0], ax[1, 0]
    a0.plot(*_segments(ts, "beta_deg"), color="tab:blue", lw=1,
            label=f"predicted $\\beta$ ({fg.get('desired', '?')})")
    a0.set_ylabel(r"displacement angle $\beta$ [deg]")
    a0.set_title(f"duty cycle: predicted displacement and flow gain ({fg.get('system', '?')})")
    a0.legend(loc="upper right")
    a1.plot(*_segments(ts, "k_v_lpm_per_bar"), color="k", lw=1, label="$K_v(t)$ (8.4)")
    req = fg.get("flow_gain_lpm_per_bar")
    if req is not None:
        a1.axhline(req, color="tab:red", lw=1.2, ls="--",
                   label=f"governing requirement {req:.3g} (L/min)/bar (event "
                         f"{fg.get('governing_linear_event', '?')})")
    style.mark_reference(a1, y=reference, text=f"text: {reference:g} (L/min)/bar (Sec. 8.1)")
    a1.set_ylabel("flow gain $K_v$ [(L/min)/bar]")
    a1.set_xlabel("cycle time [s]")
    a1.set_ylim(bottom=0)
    a1.legend(loc="upper right")
    return fig


def responses(runs, zooms):
    """Figs. 78, 90-92: p_A of every system against p_ref, the whole run and zooms."""
    if not runs:
        raise Missing("no duty run")
    nz = len(zooms)
    fig, ax = style.figure("tall", 2, max(nz, 1), height_ratios=[1.1, 1])
    gs = ax[0, 0].get_gridspec()
    for a in ax[0]:
        a.remove()
    top = fig.add_subplot(gs[0, :])
    first = runs[0][1]
    # The oscillating systems first, so the baseline and the reference stay visible on top.
    for k, (name, ts) in enumerate(runs):
        top.plot(ts["t_s"], ts["p_a_bar"], color=_sys_color(name), lw=0.8, label=name,
                 zorder=_sys_z(name))
    top.plot(first["t_s"], first["p_ref_bar"], color="k", ls="--", lw=1.0, label="$p_{ref}$",
             zorder=10)
    for (a0, a1, _) in zooms:
        top.axvspan(a0, a1, color="gold", alpha=0.25, lw=0)
    top.set_xlabel("cycle time [s]")
    top.set_ylabel("$p_A$ (gauge) [bar]")
    top.set_title("pressure response of each system (zoom windows shaded)")
    top.legend(loc="upper right", ncol=len(runs) + 1)
    if nz == 0:
        for a in ax[1]:
            a.set_visible(False)
    for k, (a0, a1, label) in enumerate(zooms):
        a = ax[1, k]
        m = (first["t_s"] >= a0) & (first["t_s"] <= a1)
        for j, (name, ts) in enumerate(runs):
            mm = (ts["t_s"] >= a0) & (ts["t_s"] <= a1)
            a.plot(ts["t_s"][mm], ts["p_a_bar"][mm], color=_sys_color(name), lw=1.0,
                   zorder=_sys_z(name))
        a.plot(first["t_s"][m], first["p_ref_bar"][m], color="k", ls="--", lw=1.0, zorder=10)
        a.set_xlabel("cycle time [s]")
        a.set_ylabel("$p_A$ (gauge) [bar]")
        a.set_title(label, fontsize=8.5)
    return fig


def tracking(runs):
    """Figs. 88-89: delivered flow and displacement of every system."""
    if not runs:
        raise Missing("no duty run")
    fig, ax = style.figure("tall", 2, 1, sharex=True)
    for k, (name, ts) in enumerate(runs):
        _need(ts, "t_s", "q_a_lpm", "beta_deg", what=f"the {name} time series")
        z = _sys_z(name)
        ax[0, 0].plot(ts["t_s"], ts["q_a_lpm"], color=_sys_color(name), lw=0.8, label=name,
                      zorder=z)
        ax[1, 0].plot(ts["t_s"], ts["beta_deg"], color=_sys_color(name), lw=0.8, label=name,
                      zorder=z)
    ax[0, 0].set_ylabel("delivered flow $Q_A$ [L/min]")
    ax[0, 0].set_title("flow and displacement tracking")
    ax[0, 0].legend(loc="upper right", ncol=len(runs))
    ax[1, 0].set_ylabel(r"displacement angle $\beta$ [deg]")
    ax[1, 0].set_xlabel("cycle time [s]")
    return fig


def spool_traces(runs):
    """Fig. 93 (left): the normalised spool position of each electrohydraulic valve."""
    runs = [(n, ts) for n, ts in runs if "x_v" in ts and np.any(np.isfinite(ts["x_v"]))]
    if not runs:
        raise Missing("no run with an electrohydraulic valve (x_v)")
    fig, ax = style.figure("tall", len(runs), 1, sharex=True)
    for k, (name, ts) in enumerate(runs):
        a = ax[k, 0]
        a.plot(ts["t_s"], ts["x_v"], color=_sys_color(name), lw=0.6)
        for lev, c in ((0.2, "tab:green"), (0.5, "tab:orange")):
            a.axhspan(-lev, lev, color=c, alpha=0.08, lw=0)
        a.set_ylim(-1.1, 1.1)
        a.set_ylabel(f"{name}: spool $x_v$ [-]")
    ax[0, 0].set_title("normalised spool position (bands ±20 %, ±50 %)")
    ax[-1, 0].set_xlabel("cycle time [s]")
    return fig


def spool_shares(shares, reference):
    """Fig. 93 (right): share of time with |x_v| within 20 %, 50 % and on the stops."""
    if not shares:
        raise Missing("no run with an electrohydraulic valve (x_v)")
    fig, ax = style.figure("wide")
    a = ax[0, 0]
    names = [s[0] for s in shares]
    x = np.arange(len(names))
    cats = (("within ±20 %", 1, "tab:green"), ("within ±50 %", 2, "tab:orange"),
            ("on the stops (|x_v| ≥ 99 %)", 3, "tab:red"))
    w = 0.26
    for k, (lab, idx, c) in enumerate(cats):
        vals = [100 * s[idx] for s in shares]
        bars = a.bar(x + (k - 1) * w, vals, w, color=c, label=lab)
        a.bar_label(bars, fmt="%.0f", fontsize=7.5)
    a.set_xticks(x, names)
    a._vdvp_x_categorical = True
    a.set_xlabel("system (categories)")
    a.set_ylabel("share of the run [%]")
    a.set_ylim(0, 110)
    for txt, y, c in reference:
        style.mark_reference(a, y=y, text=txt, color=c)
    a.set_title("spool use (Fig. 93)")
    a.legend(loc="upper right", fontsize=7.5)
    return fig


# --- schedules and sizing ----------------------------------------------------------------------


SCHEDULE_LABELS = {"k2": "$K_2$ (Fig. 58) [-]", "k3a": "$K_{3A}$ (Fig. 60) [-]",
                   "k3b_bar_per_v": "$K_{3B}$ [bar/V]", "k_o_bar": "$K_O$ (Figs. 64, 66) [bar]",
                   "k3a_pump_off": "$K_{3A}$, pump off [-]",
                   "k3b_pump_off_bar_per_v": "$K_{3B}$, pump off [bar/V]",
                   "p_d_hold_abs_bar": "$p_{D,hold}$ [bar abs]",
                   "q_se_d_lpm": "$Q_{SE,D}$ [L/min]"}
UNIT_SUFFIXES = (("_bar_per_v", "bar/V"), ("_abs_bar", "bar abs"), ("_lpm_per_bar", "(L/min)/bar"),
                 ("_bar", "bar"), ("_lpm", "L/min"), ("_hz", "Hz"), ("_ms", "ms"), ("_s", "s"),
                 ("_deg", "deg"), ("_rpm", "rpm"), ("_nm", "N m"), ("_pct", "%"))


def unit_label(column):
    """A column name with its unit suffix (vdvp's naming) as 'name [unit]'; '[-]' otherwise."""
    for suf, u in UNIT_SUFFIXES:
        if column.endswith(suf) and len(column) > len(suf):
            return f"{column[:-len(suf)]} [{u}]"
    return f"{column} [-]"


def schedules(s):
    _need(s, "p_abs_bar", what="the schedules CSV")
    cols = [c for c in s if c != "p_abs_bar"]
    if not cols:
        raise Missing("the schedules CSV has no gain column")
    n = len(cols)
    nc = 2 if n > 1 else 1
    nr = (n + nc - 1) // nc
    fig, ax = style.figure("tall", nr, nc, sharex=True)
    fig.suptitle("Baseline gain schedules: RECONSTRUCTED from Figs. 58, 60, 64, 66 (not the "
                 "author's data)", color="tab:red")
    for k, c in enumerate(cols):
        a = ax[k // nc, k % nc]
        a.plot(s["p_abs_bar"], s[c], "k.-", ms=3, lw=1)
        a.set_ylabel(SCHEDULE_LABELS.get(c, unit_label(c)))
        a.set_title(f"{c}: RECONSTRUCTED", fontsize=9, color="tab:red")
        if k // nc == nr - 1 or k + nc >= n:
            a.set_xlabel("node pressure [bar abs]")
    for k in range(n, nr * nc):
        ax[k // nc, k % nc].set_visible(False)
    return fig


def _mark(a, x, y, lab, **kw):
    if x is not None and y is not None and np.isfinite(x) and np.isfinite(y):
        a.plot(x, y, ls="none", ms=13, label=lab, **kw)


def tradeoff(flow, bw, result, reference):
    """Valve sizing (Sec. 8.1, vdvp size-valve): least bandwidth against flow gain, and the
    response time against bandwidth at the chosen flow gain, nominal and robust marked."""
    if flow is None and bw is None:
        raise Missing("no trade-off curve CSV")
    fig, ax = style.figure("wide", 1, 2)
    a0, a1 = ax[0, 0], ax[0, 1]
    nom, rob = result, result.get("robust", {})
    if flow is not None:
        _need(flow, "flow_gain_lpm_per_bar", "bandwidth_hz_100", what="the least-bandwidth CSV")
        x = flow["flow_gain_lpm_per_bar"]
        a0.plot(x, flow["bandwidth_hz_100"], "k.-", lw=1, label="least $f_{100}$ meeting all")
        if "bandwidth_hz_50" in flow:
            a0.plot(x, flow["bandwidth_hz_50"], ".--", color="0.5", lw=0.8,
                    label="its $f_{50}$")
        if "feasible" in flow and np.any(flow["feasible"] == 0):
            xi = x[flow["feasible"] == 0]
            a0.plot(xi, np.zeros_like(xi), "x", color="tab:red", label="no bandwidth suffices")
        for lab, r, kw in (("nominal", nom, dict(marker="*", color="tab:blue")),
                           ("robust", rob, dict(marker="P", color="tab:orange"))):
            _mark(a0, r.get("flow_gain_lpm_per_bar"), r.get("bandwidth_hz_100"), lab, **kw)
        style.mark_reference(a0, x=reference["flow_gain_lpm_per_bar"], y=None)
        style.mark_reference(a0, y=reference["bandwidth_hz_100"],
                             text=f"text: {reference['flow_gain_lpm_per_bar']:g} (L/min)/bar, "
                                  f"{reference['bandwidth_hz_100']:g} Hz")
        a0.plot(reference["flow_gain_lpm_per_bar"], reference["bandwidth_hz_100"], "o",
                mfc="none", color="0.35", ms=9)
        a0.set_xlabel("flow gain $K_v$ [(L/min)/bar]")
        a0.set_ylabel("valve bandwidth [Hz]")
        a0.set_title("least bandwidth against flow gain")
        a0.set_ylim(bottom=0)
        a0.legend(loc="best")
    else:
        a0.set_visible(False)
    if bw is not None:
        _need(bw, "bandwidth_hz_100", "response_time_median_s", what="the response CSV")
        x, y = bw["bandwidth_hz_100"], 1e3 * bw["response_time_median_s"]
        a1.plot(x, y, "k-", lw=1, label="median response time")
        if "feasible" in bw:
            ok = bw["feasible"] != 0
            a1.plot(x[ok], y[ok], "o", color="tab:green", ms=5, label="meets every constraint")
            a1.plot(x[~ok], y[~ok], "o", mfc="none", color="tab:red", ms=5, label="misses one")
        rt = nom.get("response_time_s")
        _mark(a1, nom.get("bandwidth_hz_100"), 1e3 * rt if rt is not None else None,
              "nominal", marker="*", color="tab:blue")
        style.mark_reference(a1, x=reference["bandwidth_hz_100"],
                             text=f"text: {reference['bandwidth_hz_100']:g} Hz")
        a1.set_xlabel("bandwidth at ±100 % $f_{100}$ [Hz]")
        a1.set_ylabel("median response time [ms]")
        kv = nom.get("flow_gain_lpm_per_bar")
        a1.set_title("response time at the nominal flow gain"
                     + (f"\n{kv:.3g} (L/min)/bar" if kv is not None else ""), fontsize=11)
        a1.legend(loc="best")
    else:
        a1.set_visible(False)
    return fig


# --- vdvp plot: generic time / angle series ---------------------------------------------------------


def series(d, x, ys, xlabel, ylabels, title):
    _need(d, x, *ys, what="the CSV")
    fig, ax = style.figure("wide")
    a = ax[0, 0]
    for k, y in enumerate(ys):
        a.plot(d[x], d[y], color=CASE_COLORS[k % len(CASE_COLORS)], lw=1.0, label=y)
    a.set_xlabel(xlabel)
    a.set_ylabel(ylabels)
    a.set_title(title)
    if len(ys) > 1:
        a.legend(loc="best", ncol=2)
    if x == "phi_deg":
        a.set_xlim(0, 360)
        a.set_xticks(np.arange(0, 361, 45))
    return fig
