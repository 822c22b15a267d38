"""What every scanshade command shares: the WxH option and the one-line error exit."""

from __future__ import annotations

import sys

import click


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
