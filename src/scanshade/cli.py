"""The `scanshade` command: a thin layer over the Python API.

Bad input is one line on stderr naming the file, table and key, and exit
status 2; never a traceback.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import click

from scanshade import __version__, compileahead, compiletime
from scanshade.cliutil import fail, parse_size, sampling_options, stepping_option, studio_keys, studio_options
from scanshade.errors import SceneError, warnings_as_lines

SHADING_MODES = ("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong")


def builtin_scene_path() -> Path:
    """The teapot program's scene, shipped inside the package."""
    return Path(str(resources.files("scanshade") / "data" / "teapot.toml"))






def _print_stats(stats, load_s: float, write_s: float, load_kernels, kernels) -> None:
    """The stages' drawing times, and the command's kernel time (kernels: compiletime.between over
    the whole command, so that a kernel loaded between two stages is counted too)."""
    rows = [("load", load_s - load_kernels.compiled - load_kernels.loaded)]
    rows += [(k, stats.seconds.get(k, 0.0)) for k in ("geometry", "raster", "shade")]
    rows.append(("write", write_s))
    compiled, loaded, compilations = kernels.compiled, kernels.loaded, kernels.compilations
    for name, seconds in rows:
        click.echo(f"  {name:<9}{seconds * 1e3:9.1f} ms")
    click.echo(f"  {'total':<9}{(sum(s for _, s in rows) + compiled + loaded) * 1e3:9.1f} ms")
    click.echo(f"  kernels  {_kernel_summary(compiled, loaded, compilations, compileahead.delivered())}")
    click.echo(f"  triangles {stats.triangles} submitted, {stats.clipped_triangles} rasterized; "
               f"fragments {stats.fragments}")


def _kernel_summary(compiled: float, loaded: float, compilations: int, ahead: int = 0) -> str:
    """'compiled: 12.3 s (first run, 9 kernels); loaded from the cache: 0.41 s', or the load alone;
    `ahead` of the kernels were compiled by a second process meanwhile (compileahead.py)."""
    load = f"loaded from the cache: {loaded:.2f} s"
    if compilations == 0:
        return load
    beside = f", {ahead} of them in a second process" if ahead else ""
    kernels = "1 kernel" if compilations == 1 else f"{compilations} kernels"
    return f"compiled: {compiled:.1f} s (first run, {kernels}{beside}); {load}"


def _explain(load, overrides) -> None:
    from scanshade.pipeline import with_overrides
    from scanshade.shading.plan import explain

    try:
        # The plan reads mesh files (an OBJ may bring its own texture): their errors are the scene's too.
        text = explain(with_overrides(load(), **overrides))
    except SceneError as error:
        fail(str(error))
    click.echo(text)


def _scene_loader(scene, keys, print_scene):
    """A function that loads what to draw: the scene file, the built-in teapot, or a mesh file's
    studio scene; None when --print-scene printed the studio scene instead."""
    from scanshade.scene.load import load_scene

    if scene is None or scene.suffix.lower() == ".toml":
        if keys or print_scene:
            raise click.UsageError("--view, --up, --material, --background and --print-scene are for a mesh file")
        path = scene if scene is not None else builtin_scene_path()
        return lambda: load_scene(path)
    from scanshade.scene.studio import studio, studio_dict, to_toml

    if print_scene:
        click.echo(to_toml(studio_dict(str(scene), **keys)), nl=False)
        return None
    return lambda: studio(scene, **keys)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="scanshade")
def main():
    """scanshade: OpenGL 1.x fixed-function pictures from a TOML scene, on the CPU.

    \b
    Example:
      scanshade render scenes/teapot.toml -o teapot.png --stats
    """
    warnings_as_lines()
    compiletime.announce()   # a command says once when it has kernels to compile
    compileahead.allow()     # and compiles its rasterizer in a second process meanwhile
    click.get_current_context().call_on_close(_command_ends)


def _command_ends() -> None:
    compiletime.announce(False)
    compileahead.allow(False)


@main.command()
@click.argument("scene", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Output file: .png (8-bit RGB) or .npy (float32 array).")
@click.option("--shading", type=click.Choice(SHADING_MODES), help="Override [render] shading.")
@click.option("--specular", type=click.Choice(("blinn", "phong")), help="Override [render] specular.")
@stepping_option()
@sampling_options
@click.option("--size", callback=parse_size, metavar="WxH", help="Override width and height, e.g. 1920x1080.")
@click.option("--stats", is_flag=True, help="Print where the time went and what was drawn.")
@click.option("--explain", is_flag=True,
              help="Print the effect plan: what is computed per light and object, and which kernel variant runs.")
@click.option("--turntable", type=click.IntRange(min=1), metavar="N",
              help="N frames orbiting the camera about its target: OUTPUT is .gif (or .mp4).")
@studio_options
@click.option("--print-scene", is_flag=True, help="Print the scene generated for a mesh file, as TOML, and stop.")
def render(scene, output, shading, specular, stepping, samples, alpha, size, stats, explain, turntable, view, up,
           material, background, print_scene):
    """Render SCENE (a TOML file, or a mesh file in a generated studio scene) to OUTPUT.

    Without SCENE, renders the built-in teapot program scene. A mesh file
    (.obj .ply .stl .off .glb .gltf) is drawn with a fitted camera, three
    lights fixed to the camera and its own colors; --print-scene shows the
    scene as TOML.

    \b
    Examples:
      scanshade render -o teapot.png
      scanshade render scenes/desk_lamp.toml -o lamp.png --shading phong --size 1280x960
      scanshade render scenes/desk_lamp.toml --explain
      scanshade render bunny.obj -o bunny.png --view 20,10
    """
    from scanshade.output import FORMATS, encode, write_atomic

    load = _scene_loader(scene, studio_keys(view=view, up=up, material=material, background=background),
                         print_scene)
    if load is None:
        return
    if output is None and not explain:
        raise click.UsageError("Missing option '-o' / '--output' (or give --explain alone to print the plan).")
    overrides = {"shading": shading, "specular": specular, "stepping": stepping, "size": size, "samples": samples,
                 "alpha": alpha}
    if explain:
        _explain(load, overrides)
        if output is None:
            return
    if turntable is not None:
        from scanshade.batch.turntable import turntable_command

        if alpha:
            raise click.UsageError("--alpha is for a PNG or .npy frame, not a turntable")
        turntable_command(load, output, turntable, stats=stats, **overrides)
        return
    suffix = output.suffix.lower()
    if suffix not in FORMATS:
        fail(f"{output}: unknown output format {suffix or '(none)'!r}: expected one of {', '.join(FORMATS)}")
    if not output.parent.exists():
        fail(f"{output}: the folder {str(output.parent)!r} does not exist")
    try:
        t0 = time.perf_counter()
        from scanshade import compiletime
        from scanshade.pipeline import RenderStats, render as render_scene

        loaded = load()
        t1 = time.perf_counter()
        load_kernels = compiletime.between(t0, t1)
        frame_stats = RenderStats()
        image = render_scene(loaded, stats=frame_stats, **overrides)
        t2 = time.perf_counter()
        write_atomic(output, encode(image, suffix, loaded.render.background))
        t3 = time.perf_counter()
    except SceneError as error:
        fail(str(error))
    except OSError as error:
        fail(f"{output}: cannot write: {error.strerror or error}")
    if stats:
        click.echo(f"{output}: {image.shape[1]}x{image.shape[0]}, {loaded.render.shading if shading is None else shading}")
        _print_stats(frame_stats, t1 - t0, t3 - t2, load_kernels, compiletime.between(t0, t3))


# Commands that live in their own modules (their heavy imports stay inside them).
# Each module defines one click command; one line here registers it.
# -- registered commands --
from scanshade.bench.command import bench  # noqa: E402
main.add_command(bench)
from scanshade.batch.command import batch as _batch, materials as _materials, sweep as _sweep  # noqa: E402

main.add_command(_materials)
main.add_command(_sweep)
main.add_command(_batch)


if __name__ == "__main__":
    main()
