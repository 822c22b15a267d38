"""What every scanshade command shares: the WxH and --stepping options, the one-line error exit."""

from __future__ import annotations

import sys

import click

from scanshade.scene.model import STEPPING_WAYS


def stepping_option(help_text="Override [render] stepping: how values are carried down edges and across spans."):
    """The --stepping option of render, batch, sweep and materials."""
    return click.option("--stepping", type=click.Choice(STEPPING_WAYS), help=help_text)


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
