"""What every scanshade command shares: the WxH, --stepping and studio options, the one-line error exit."""

from __future__ import annotations

import sys

import click

from scanshade.scene.model import SAMPLE_COUNTS, STEPPING_WAYS
from scanshade.scene.studio import UPS


def stepping_option(help_text="Override [render] stepping: how values are carried down edges and across spans."):
    """The --stepping option of render, batch, sweep and materials."""
    return click.option("--stepping", type=click.Choice(STEPPING_WAYS), help=help_text)


def _samples(ctx, param, value):
    return None if value is None else int(value)


def sampling_options(command):
    """--samples N and --alpha: multisampling and the coverage alpha ([render] samples, alpha)."""
    command = click.option("--alpha", is_flag=True, default=None,
                           help="Add the covered fraction of each pixel: an RGBA PNG (straight alpha, the background "
                                "taken out) or an (H, W, 4) .npy.")(command)
    return click.option("--samples", type=click.Choice([str(n) for n in SAMPLE_COUNTS]), callback=_samples,
                        help="Override [render] samples: multisampling, samples per pixel.")(command)


def parse_size(ctx, param, value):
    """click callback: "640x480" -> (640, 480), each side 1..16384."""
    if value is None:
        return None
    try:
        w, h = (int(v) for v in value.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"expected WIDTHxHEIGHT such as 640x480, got {value!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise click.BadParameter(f"width and height must be 1..16384, got {value!r}")
    return w, h


def fail(message: str) -> None:
    """One line on stderr and exit status 2: bad input, never a traceback."""
    click.echo(f"scanshade: error: {message}", err=True)
    sys.exit(2)


def _numbers(count: int):
    """A click callback: `count` comma-separated numbers, as a tuple of floats."""
    def parse(ctx, param, value):
        if value is None:
            return None
        try:
            numbers = tuple(float(v) for v in value.split(","))
        except ValueError:
            numbers = ()
        if len(numbers) != count:
            raise click.BadParameter(f"expected {count} numbers separated by commas, got {value!r}")
        return numbers
    return parse


STUDIO_KEYS = ("view", "up", "material", "background")


def studio_options(command):
    """--view, --up, --material and --background: how a mesh file's studio scene is made."""
    options = [
        click.option("--view", callback=_numbers(2), metavar="AZIMUTH,ELEVATION",
                     help="A mesh file's view in degrees from its front (default 35,25)."),
        click.option("--up", type=click.Choice(sorted(UPS)), help="A mesh file's up axis (default +y; +z for CAD files)."),
        click.option("--material", metavar="NAME", help="A material preset for every part of a mesh file."),
        click.option("--background", callback=_numbers(3), metavar="R,G,B", help="A mesh file's background color."),
    ]
    for option in reversed(options):
        command = option(command)
    return command


def studio_keys(**given) -> dict:
    """The studio options that were given, for scene/studio.py's studio_dict."""
    return {key: given[key] for key in STUDIO_KEYS if given.get(key) is not None}
