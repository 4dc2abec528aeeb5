"""One look for every figure: Agg backend, fixed sizes and DPI, a manifest entry per file."""

import os

import matplotlib

matplotlib.use("Agg")  # headless; set before pyplot is imported anywhere
import matplotlib.pyplot as plt  # noqa: E402

DPI = 100
# (width, height) in inches; pixels = inches x DPI, so every PNG has a known size.
SIZES = {
    "wide": (10.0, 5.0),
    "tall": (10.0, 7.0),
    "panel3": (13.0, 4.4),
    "square": (7.0, 6.0),
}

# Angles as the dissertation draws them (Sec. 3, Fig. 40): DC 1's phi, clockwise from its
# outer dead centre at maximum eccentricity (engine/simulate.hpp: profile_phi_deg).
PHI_LABEL = r"shaft angle $\varphi$ from ODC at $\beta_{max}$ [deg]"

REFERENCE_STYLE = dict(color="0.35", linestyle=":", linewidth=1.3)

plt.rcParams.update({
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8.5,
    "svg.fonttype": "none",  # text stays text in SVG, so labels are checkable
    "svg.hashsalt": "vdvp",  # deterministic SVG ids
    "path.simplify": True,
})


def figure(size="wide", nrows=1, ncols=1, **kw):
    w, h = SIZES[size]
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, h), dpi=DPI, layout="constrained",
                             squeeze=False, **kw)
    return fig, axes


def axes_labels(fig):
    out = []
    for ax in fig.axes:
        if not ax.get_visible() or (not ax.get_xlabel() and not ax.get_ylabel()
                                    and not ax.has_data()):
            continue
        out.append({"xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                    "title": ax.get_title(),
                    "x_categorical": bool(getattr(ax, "_vdvp_x_categorical", False))})
    return out


def save(fig, path, title):
    """Saves at the fixed size (no tight bbox, which would change the pixel size)."""
    fmt = os.path.splitext(path)[1].lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise ValueError(f"{path}: figure format must be .png or .svg")
    fig.savefig(path, dpi=DPI, format=fmt, metadata={"Title": title} if fmt == "svg" else None)
    w, h = fig.get_size_inches()
    entry = {"file": os.path.basename(path), "title": title, "format": fmt,
             "width_px": int(round(w * DPI)), "height_px": int(round(h * DPI)),
             "axes": axes_labels(fig)}
    plt.close(fig)
    return entry


def mark_reference(ax, x=None, y=None, text="", **kw):
    """The dissertation's own number as a grey dotted line, labelled 'text: ...'."""
    st = dict(REFERENCE_STYLE)
    st.update(kw)
    if x is not None:
        ax.axvline(x, label=text, **st)
    if y is not None:
        ax.axhline(y, label=text, **st)
