"""The batch commands: `scanshade materials`, `scanshade sweep`, `scanshade batch`.

They share one way of working: build the job list (a mistake that makes
the whole run meaningless, such as a bad sweep key, stops here with exit
status 2 before anything renders), render what is not up to date with a
progress bar, report each failed image with its reason, then a summary.
Exit status 0 when every image is there, 1 when any failed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from scanshade.cliutil import fail, parse_size, sampling_options, stepping_option, studio_keys, studio_options

from scanshade.errors import SceneError

from .jobs import Batch, BatchError, Job, Summary, cpu_count, overrides

# The render command's choices (kept here so that this module never imports the CLI's).
SHADING_MODES = ("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong")


def _common(command):
    """The options every batch command has, in the order --help lists them."""
    options = [
        click.option("-o", "--output", "out_dir", required=True,
                     type=click.Path(file_okay=False, path_type=Path),
                     help="Output folder (made if missing)."),
        click.option("--size", callback=parse_size, metavar="WxH", help="Image size, e.g. 256x256."),
        click.option("--shading", type=click.Choice(SHADING_MODES), help="Override [render] shading."),
        click.option("--specular", type=click.Choice(("blinn", "phong")), help="Override [render] specular."),
        stepping_option(),
        sampling_options,
        click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
                     help=f"Worker processes (default: one per core, here {cpu_count()})."),
        click.option("--force", is_flag=True, help="Render every image, even those up to date."),
        click.option("--scheduler", metavar="tcp://HOST:PORT",
                     help="Render on this Dask distributed cluster (needs scanshade[cluster])."),
    ]
    for option in reversed(options):
        command = option(command)
    return command


def _output_folder(out_dir: Path) -> Path:
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        fail(f"{out_dir}: cannot make the output folder: {error.strerror or error}")
    return out_dir


def _progress_bar(total: int):
    return click.progressbar(length=total, label="rendering", file=sys.stderr, show_pos=True,
                             show_eta=True, item_show_func=lambda name: name)


def _run(batch: Batch, jobs: int | None, scheduler: str | None) -> Summary:
    try:
        if not batch.todo or not sys.stderr.isatty():   # a bar in a log file is noise
            return batch.run(workers=jobs, scheduler=scheduler)
        with _progress_bar(len(batch.todo)) as bar:
            def advance(job: Job, ok: bool) -> None:
                bar.update(1, job.output.name)
            return batch.run(workers=jobs, scheduler=scheduler, progress=advance)
    except BatchError as error:
        fail(str(error))
    except KeyboardInterrupt:
        click.echo("scanshade: interrupted; finished images are kept, a rerun goes on from there", err=True)
        sys.exit(130)


def _report(summary: Summary) -> None:
    for job, reason in summary.failed:
        where = "" if reason.startswith(job.name) else f"{job.name}: "
        click.echo(f"scanshade: failed: {where}{reason}", err=True)
    engine = f" ({summary.engine})" if summary.engine else ""
    click.echo(f"{len(summary.done)} done, {len(summary.skipped)} skipped, {len(summary.failed)} failed "
               f"in {summary.seconds:.1f} s{engine}")


def _sheet(batch: Batch, out_dir: Path, force: bool, layout: dict) -> bool:
    """Write the contact sheet; a failure is reported like a failed image."""
    from .sheet import SHEET_NAME, save_sheet

    path = out_dir / SHEET_NAME
    try:
        if save_sheet(path, batch, force=force, **layout):
            click.echo(f"wrote {path}")
        return True
    except OSError as error:
        click.echo(f"scanshade: failed: {path}: cannot write the contact sheet: {error.strerror or error}",
                   err=True)
        return False


def _render_all(job_list: list[Job], out_dir: Path, force: bool, jobs: int | None, scheduler: str | None,
                sheet: dict | None = None) -> None:
    """Render, then the contact sheet (``sheet``: its layout), report, and exit 0 or 1."""
    _output_folder(out_dir)
    batch = Batch(job_list, force=force)
    summary = _run(batch, jobs, scheduler)
    sheet_ok = _sheet(batch, out_dir, force, sheet) if sheet is not None else True
    _report(summary)
    sys.exit(0 if sheet_ok and not summary.failed else 1)


@click.command()
@_common
@click.option("--materials", "extra", type=click.Path(dir_okay=False, path_type=Path),
              help="A TOML file of [material.NAME] tables to show after the presets.")
def materials(out_dir, size, shading, specular, stepping, samples, alpha, jobs, force, scheduler, extra):
    """Render every material of the table on a sphere, and a labeled contact sheet.

    One PNG per material (NAME.png), in the table's order, then any user
    materials; contact_sheet.png shows them all with their names. Defaults:
    --size 256x256 --shading phong.

    \b
    Example:
      scanshade materials -o materials/ --materials my_materials.toml
    """
    from .materials import material_jobs
    from .sheet import columns_for

    try:
        job_list = material_jobs(out_dir, extra=extra, size=size or (256, 256),
                                 shading=shading or "phong", specular=specular, stepping=stepping,
                                 samples=samples, alpha=alpha)
    except SceneError as error:
        fail(str(error))
    _render_all(job_list, out_dir, force, jobs, scheduler,
                sheet={"columns": columns_for(len(job_list)), "labels": [job.name for job in job_list]})


@click.command()
@click.argument("sweep_file", metavar="SWEEP.toml", type=click.Path(dir_okay=False, path_type=Path))
@_common
def sweep(sweep_file, out_dir, size, shading, specular, stepping, samples, alpha, jobs, force, scheduler):
    """Render a base scene at every point of a parameter grid, and a contact sheet.

    SWEEP.toml names a base scene ([base] scene = "file.toml", or an inline
    [scene]) and a [sweep] table of dotted scene keys, each with a list of
    values: "object.0.material.shininess" = [1, 8, 32, 128]. The first key
    runs along the sheet's columns, the second down its rows.

    \b
    Example:
      scanshade sweep scenes/sweeps/sweep_specular.toml -o specular/
    """
    from .sweep import load_sweep, sheet_labels, sweep_jobs

    try:
        plan = load_sweep(sweep_file)
    except SceneError as error:
        fail(str(error))
    job_list = sweep_jobs(plan, out_dir, overrides(shading=shading, specular=specular, stepping=stepping, size=size,
                                                   samples=samples, alpha=alpha))
    _render_all(job_list, out_dir, force, jobs, scheduler, sheet=sheet_labels(plan))


@click.command()
@click.argument("inputs", nargs=-1, required=True, metavar="INPUT...", type=click.Path(path_type=Path))
@_common
@studio_options
def batch(inputs, out_dir, size, shading, specular, stepping, samples, alpha, jobs, force, scheduler, view, up,
          material, background):
    """Render many scene files, mesh files and folders of mesh files, one image each.

    A scene file's image is OUTPUT/STEM.png. A mesh file is drawn in the
    studio scene of `scanshade render MODEL` (--view, --up, --material and
    --background as there); a folder is searched for mesh files
    recursively, and each keeps its path under OUTPUT (models/a/chair.obj
    -> OUTPUT/a/chair.png; chair.obj.png and chair.glb.png where two
    would be one). An input that does not load or render is reported with
    its reason and the others go on; the exit status is then 1.

    \b
    Examples:
      scanshade batch scenes/*.toml -o renders/ --size 320x240
      scanshade batch models/ -o thumbs/ --size 256x256
    """
    from .inputs import InputError, batch_jobs

    keys = overrides(shading=shading, specular=specular, stepping=stepping, size=size, samples=samples, alpha=alpha)
    try:
        job_list = batch_jobs(inputs, out_dir, keys, studio_keys(view=view, up=up, material=material,
                                                                 background=background))
    except InputError as error:
        fail(str(error))
    if not job_list:
        fail(f"{', '.join(map(str, inputs))}: no scene or mesh files to render")
    _render_all(job_list, out_dir, force, jobs, scheduler)
