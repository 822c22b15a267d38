"""`scanshade bench`: what accuracy costs in time, from the command line.

The CLI registers this command at import, so only click is imported at
module level; NumPy, Numba and matplotlib wait until the command runs. Bad
input is one line on stderr and exit status 2, as everywhere in the CLI.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import click

from scanshade.cliutil import fail, parse_size
from scanshade.scene.model import STEPPING_WAYS

MODES = ("flat", "gouraud", "phong")
DEFAULT_TESSELLATIONS = "8,16,32,64,128,256"
MIN_TESSELLATION = 4   # a sphere needs 3 slices and 2 stacks: N = 4 is the coarsest with N / 2 >= 2


def builtin_bench_scene() -> Path:
    """The benchmark's own sphere scene, shipped inside the package."""
    return Path(str(resources.files("scanshade") / "data" / "bench_sphere.toml"))


def _modes(ctx, param, value):
    names = [m.strip() for m in value.split(",") if m.strip()]
    unknown = [m for m in names if m not in MODES]
    if unknown or not names:
        raise click.BadParameter(f"expected a comma-separated list of {', '.join(MODES)}, got {value!r}")
    return tuple(dict.fromkeys(names))


def _tessellations(ctx, param, value):
    try:
        counts = [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"expected comma-separated integers such as 8,16,32, got {value!r}") from None
    if not counts or min(counts) < MIN_TESSELLATION:
        raise click.BadParameter(f"expected integers >= {MIN_TESSELLATION}, got {value!r}")
    return tuple(sorted(set(counts)))






def _sample_counts(ctx, param, value):
    from scanshade.scene.model import SAMPLE_COUNTS

    if value.strip() == "all":
        return SAMPLE_COUNTS
    try:
        counts = [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        counts = []
    if not counts or any(n not in SAMPLE_COUNTS for n in counts):
        raise click.BadParameter(f"expected 'all' or a comma-separated list of {', '.join(map(str, SAMPLE_COUNTS))}, "
                                 f"got {value!r}")
    return tuple(sorted(set(counts)))


def _with_progress(total, work):
    """work(on_step) under a progress bar of `total` steps."""
    with click.progressbar(length=total, label="bench", file=sys.stderr,
                           show_pos=True, item_show_func=lambda item: item or "") as bar:
        started = []

        def on_step(label):
            bar.update(1 if started else 0, label)
            started.append(label)

        result = work(on_step)
        bar.update(1, "done")
    return result


def _run_with_progress(scene, modes, tessellations, size, stepping, repeat, samples):
    from scanshade.bench.run import bench_steps, run_bench

    return _with_progress(bench_steps(modes, tessellations, repeat, samples),
                          lambda on_step: run_bench(scene, modes=modes, tessellations=tessellations, size=size,
                                                    stepping=stepping, repeat=repeat, samples=samples,
                                                    on_step=on_step))


def _write_outputs(result, json_path, plot_path, plot):
    """The result as JSON and as a plot, where asked for; a path that cannot be written fails in one line."""
    from scanshade.bench.run import to_json

    try:
        if json_path is not None:
            json_path.write_text(to_json(result), encoding="utf-8")
        if plot_path is not None:
            plot(result, plot_path)
    except OSError as error:
        fail(f"cannot write: {error.strerror or error}")


def _plot_tradeoff(result, path):
    from scanshade.bench.plot import plot_tradeoff   # matplotlib only when a plot is asked for

    plot_tradeoff(result, path)


def _stepping_study(repeat, json_path, plot_path):
    from scanshade.bench.stepping import WIDTHS, plot_stepping, run_stepping, text_table

    rounds = max(repeat, 5)
    total = len(WIDTHS) * len(STEPPING_WAYS) + rounds
    study = _with_progress(total, lambda on_step: run_stepping(repeat=rounds, on_step=on_step))
    click.echo(text_table(study))
    _write_outputs(study, json_path, plot_path, plot_stepping)


@click.command()
@click.argument("scene", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--modes", default=",".join(MODES), show_default=True, callback=_modes,
              help="Shading modes to measure; flat is measured at the provoking vertex and at the centroid.")
@click.option("--tessellations", default=DEFAULT_TESSELLATIONS, show_default=True, callback=_tessellations,
              help="Tessellations N: sphere slices N, stacks N/2; torus rings N, sides N/2; teapot grid N.")
@click.option("--size", default="640x480", show_default=True, callback=parse_size, metavar="WxH",
              help="Image size.")
@click.option("--stepping", type=click.Choice(STEPPING_WAYS + ("all",)),
              help="The rasterizer's stepping for the modes measured (default: the scene's); 'all': instead, "
                   "each way's time and error against exact interpolation as spans grow to 16384 px.")
@click.option("--samples", default="1", show_default=True, callback=_sample_counts, metavar="N[,N...]|all",
              help="Samples a pixel for each mode (1, 4, 8, 16, or 'all'): the outline's pixels are measured "
                   "against their exact, area-covered colors.")
@click.option("--repeat", default=5, show_default=True, type=click.IntRange(min=1),
              help="Timed renders per mode and tessellation (after one warm-up).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Write every measurement to this JSON file.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Draw time against error to this PNG (needs the 'plot' extra: matplotlib).")
def bench(scene, modes, tessellations, size, stepping, samples, repeat, json_path, plot_path):
    """Time flat, Gouraud and Phong shading and measure their error against an exact reference.

    SCENE's first object is measured and drawn alone (a sphere, torus,
    plane or teapot); without SCENE, a built-in sphere with a specular
    highlight. The
    reference casts a ray through every pixel center at the exact surface
    and lights it with the same equation.

    \b
    Examples:
      scanshade bench --plot tradeoff.png
      scanshade bench benchmarks/bench_teapot.toml --tessellations 4,8,16,32 --json teapot.json
      scanshade bench --stepping all --plot stepping.png
      scanshade bench --modes gouraud,phong --samples all --plot edges.png
    """
    from scanshade.errors import ScanshadeError

    for path in (json_path, plot_path):
        if path is not None and not path.parent.exists():
            fail(f"{path}: the folder {str(path.parent)!r} does not exist")
    if plot_path is not None:
        from scanshade.bench.plot import PlotUnavailable, require_matplotlib

        try:
            require_matplotlib()
        except PlotUnavailable as error:
            fail(str(error))
    if stepping == "all":
        _stepping_study(repeat, json_path, plot_path)
        return
    try:
        from scanshade.bench.reference import measured_kind
        from scanshade.bench.run import text_table
        from scanshade.scene.load import load_scene

        loaded = load_scene(scene if scene is not None else builtin_bench_scene())
        measured_kind(loaded)   # before any work: is the first object measurable?
        result = _run_with_progress(loaded, modes, tessellations, size, stepping, repeat, samples)
    except ScanshadeError as error:
        fail(str(error))
    click.echo(text_table(result))
    _write_outputs(result, json_path, plot_path, _plot_tradeoff)
