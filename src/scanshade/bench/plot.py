"""Time against error, one curve per mode: for this error, which mode is cheapest?

Each curve runs through a mode's tessellations, coarse to fine, each point
labelled with its N (a mode of 4, 8 or 16 samples a pixel dashed, dash-dotted
or dotted, and beside it a panel of the outline's error against time); the dashed line is 1/255, the error an 8-bit image
cannot show. Both axes are logarithmic, since both quantities span
decades. matplotlib is an optional extra (``pip install 'scanshade[plot]'``)
and is imported only here.
"""

from __future__ import annotations

import math
import re

from scanshade.bench.run import TARGET_RMSE

_STYLE = {"flat-provoking": ("tab:red", "v"), "flat-centroid": ("tab:orange", "^"),
          "gouraud": ("tab:blue", "o"), "phong": ("tab:green", "s")}


class PlotUnavailable(Exception):
    """matplotlib is not installed."""


def require_matplotlib():
    """Import the non-interactive backend, or say what to install."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable("--plot needs matplotlib: pip install 'scanshade[plot]'") from None
    return plt


_LABELS = {"interior": "RMSE against the exact reference (interior pixels)",
           "edge": "RMSE on the outline's pixels (exact area coverage)"}


def plot_tradeoff(bench: dict, path, region: str = "interior") -> None:
    """Write the time-versus-error picture of a run_bench result to path (PNG, small); a run of
    several sample counts gets a second panel, the outline's error against time."""
    plt = require_matplotlib()
    regions = [region]
    if len(bench.get("samples", [1])) > 1 and any("edge" in r["error"] for r in bench["results"]):
        regions.append("edge")
    fig, axes = plt.subplots(1, len(regions), figsize=(6.4 * len(regions), 4.4), dpi=100, squeeze=False)
    for ax, name in zip(axes[0], regions):
        _panel(ax, bench, name)
    fig.tight_layout()
    save_small(fig, path)
    plt.close(fig)


def _panel(ax, bench: dict, region: str) -> None:
    for mode in dict.fromkeys(r["mode"] for r in bench["results"]):
        rows = sorted((r for r in bench["results"] if r["mode"] == mode), key=lambda r: r["tessellation"])
        points = [(r["seconds"]["total"]["median"] * 1e3, r["error"][region]["rmse"], r["tessellation"])
                  for r in rows if region in r["error"] and r["error"][region]["rmse"] > 0
                  and not math.isnan(r["error"][region]["rmse"])]
        if not points:
            continue
        base, samples = re.fullmatch(r"(.*?)(?:-(\d+x))?", mode).groups("")   # gouraud-4x: gouraud, 4x
        color, marker = _STYLE.get(base, (None, "o"))
        style = {"": "-", "4x": "--", "8x": "-.", "16x": ":"}.get(samples, "-")
        ax.plot([p[0] for p in points], [p[1] for p in points], marker=marker, color=color, label=mode,
                markersize=4, linewidth=1.2, linestyle=style)
        for x, y, n in points:
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7, color=color)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axhline(TARGET_RMSE, color="grey", linestyle="--", linewidth=0.8)
    # x in axes fractions, y in data: the label stays at the left end of the line.
    ax.text(0.01, TARGET_RMSE, "1/255", transform=ax.get_yaxis_transform(), fontsize=7, color="grey",
            va="bottom")
    _plain_ticks(ax.xaxis)
    ax.set_xlabel("median time per frame (ms)")
    ax.set_ylabel(_LABELS.get(region, f"RMSE against the exact reference ({region} pixels)"))
    w, h = bench["size"]
    ax.set_title(f"{bench['primitive']} {w}x{h}: error against time (labels: tessellation N)", fontsize=9)
    ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
    ax.legend(fontsize=7)


def _plain_ticks(axis) -> None:
    """Milliseconds as 50, 100, 200, not 5 x 10^1: minor ticks labelled at 2 and 5 of each decade."""
    from matplotlib.ticker import FuncFormatter

    def label(value, _):
        lead = value / 10 ** math.floor(math.log10(value)) if value > 0 else 0
        return f"{value:g}" if round(lead) in (1, 2, 5) else ""

    axis.set_major_formatter(FuncFormatter(label))
    axis.set_minor_formatter(FuncFormatter(label))


def save_small(fig, path) -> None:
    """A PNG of a few dozen colors: a line plot needs no more, and the file is a quarter the size."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    try:
        from PIL import Image   # matplotlib's own dependency
    except ImportError:
        with open(path, "wb") as out:
            out.write(buffer.getvalue())
        return
    image = Image.open(buffer).convert("RGB")
    image.quantize(colors=64, method=Image.Quantize.MEDIANCUT).save(path, format="PNG", optimize=True)
