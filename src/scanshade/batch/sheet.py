"""Contact sheets: many rendered images on one labeled grid.

A sheet is read back by people (the material table, a parameter sweep)
and by tests (a cell must hold exactly the pixels of its single image), so
every cell is copied unscaled into a box of its own, and the layout that
put it there is returned with the picture. Labels use the built-in bitmap
font, so a sheet is the same bytes on every machine.

Parts, top to bottom: title lines; column headers; the rows of cells,
each row with an optional header at its left and each cell with an
optional label under it.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from scanshade.output import write_atomic

from . import font

SHEET_NAME = "contact_sheet.png"
BACKGROUND = (38, 38, 42)
INK = (235, 235, 235)
FAILED = (120, 30, 30)


@dataclass(frozen=True)
class Layout:
    """Where each cell of a sheet is: cell i is at row i // columns, column i % columns."""

    rows: int
    columns: int
    cell_w: int
    cell_h: int
    left: int       # x of the first column of cells
    top: int        # y of the first row of cells
    pitch_x: int    # from one cell's left edge to the next one's
    pitch_y: int
    width: int
    height: int
    scale: int      # font pixels per glyph pixel

    def origin(self, index: int) -> tuple[int, int]:
        """(y, x) of the top-left pixel of cell ``index``."""
        row, col = divmod(index, self.columns)
        return self.top + row * self.pitch_y, self.left + col * self.pitch_x

    def center(self, index: int) -> tuple[int, int]:
        """(y, x) of the pixel of the sheet at the center pixel (h // 2, w // 2) of a cell."""
        y, x = self.origin(index)
        return y + self.cell_h // 2, x + self.cell_w // 2


def columns_for(count: int) -> int:
    """The squarest grid's columns: ceil(sqrt(count))."""
    return math.isqrt(max(count, 1) - 1) + 1


def text_scale(cell_w: int, cell_h: int) -> int:
    """Glyphs grow with the cells so a label stays readable next to a large image."""
    return max(1, min(cell_w, cell_h) // 128)


def layout(count: int, columns: int, cell_w: int, cell_h: int, *, cell_labels: bool = False,
           column_labels: Sequence[str] = (), row_labels: Sequence[str] = (),
           title: Sequence[str] = ()) -> Layout:
    """The geometry of a sheet of ``count`` cells; nothing is drawn."""
    columns = max(1, min(columns, count)) if count else 1
    rows = max(1, -(-count // columns))
    scale = text_scale(cell_w, cell_h)
    pad, line = 4 * scale, font.LINE * scale
    left = pad + (max((font.text_width(t, scale) for t in row_labels), default=0) + pad
                  if row_labels else 0)
    top = pad + (len(title) * line + pad if title else 0) + (line if column_labels else 0)
    pitch_x = cell_w + pad
    pitch_y = cell_h + pad + (line if cell_labels else 0)
    return Layout(rows=rows, columns=columns, cell_w=cell_w, cell_h=cell_h, left=left, top=top,
                  pitch_x=pitch_x, pitch_y=pitch_y, width=left + columns * pitch_x,
                  height=top + rows * pitch_y, scale=scale)


def _failed_cell(h: int, w: int, scale: int) -> np.ndarray:
    cell = np.empty((h, w, 3), np.uint8)
    cell[:] = FAILED
    text = font.fit("failed", w - 2 * scale, scale)
    font.draw_text(cell, text, (h - font.GLYPH_H * scale) // 2,
                   (w - font.text_width(text, scale)) // 2, INK, scale)
    return cell


def _paste(sheet: np.ndarray, image: np.ndarray, y: int, x: int) -> None:
    h, w = image.shape[:2]
    sheet[y:y + h, x:x + w] = image[:, :, :3]


def _centered(sheet, text, y, x, width, scale) -> None:
    text = font.fit(text, width, scale)
    font.draw_text(sheet, text, y, x + (width - font.text_width(text, scale)) // 2, INK, scale)


def contact_sheet(images: Sequence[np.ndarray | None], columns: int, *,
                  labels: Sequence[str] | None = None, column_labels: Sequence[str] = (),
                  row_labels: Sequence[str] = (), title: Sequence[str] = ()) -> tuple[np.ndarray, Layout]:
    """A uint8 (H, W, 3) grid of the images, row-major, and its layout.

    ``images`` are uint8 (h, w, 3) arrays; None marks a cell whose image
    failed and is drawn as a red box. Cells are as large as the largest
    image; a smaller image sits at its box's top-left corner.
    """
    present = [im for im in images if im is not None]
    cell_h = max((im.shape[0] for im in present), default=16)
    cell_w = max((im.shape[1] for im in present), default=16)
    geo = layout(len(images), columns, cell_w, cell_h, cell_labels=labels is not None,
                 column_labels=column_labels, row_labels=row_labels, title=title)
    s = geo.scale
    pad, line = 4 * s, font.LINE * s
    sheet = np.empty((geo.height, geo.width, 3), np.uint8)
    sheet[:] = BACKGROUND
    for i, text in enumerate(title):
        font.draw_text(sheet, font.fit(text, geo.width - 2 * pad, s), pad + i * line + s, pad, INK, s)
    header_y = geo.top - line + s
    for col, text in enumerate(column_labels[:geo.columns]):
        _centered(sheet, text, header_y, geo.left + col * geo.pitch_x, cell_w, s)
    for row, text in enumerate(row_labels[:geo.rows]):
        y = geo.top + row * geo.pitch_y + (cell_h - font.GLYPH_H * s) // 2
        font.draw_text(sheet, text, y, pad, INK, s)
    for i, image in enumerate(images):
        y, x = geo.origin(i)
        _paste(sheet, image if image is not None else _failed_cell(cell_h, cell_w, s), y, x)
        if labels is not None:
            _centered(sheet, labels[i], y + cell_h + s * 2, x, cell_w, s)
    return sheet, geo


def encode_png(sheet: np.ndarray) -> bytes:
    import imageio.v3 as iio

    return iio.imwrite("<bytes>", sheet, extension=".png")


def _read_cell(path: Path) -> np.ndarray | None:
    import imageio.v3 as iio

    try:
        return np.asarray(iio.imread(path))[:, :, :3]
    except (OSError, ValueError):
        return None


def save_sheet(path: Path, batch, *, columns: int, labels: Sequence[str] | None = None,
               column_labels: Sequence[str] = (), row_labels: Sequence[str] = (),
               title: Sequence[str] = (), force: bool = False) -> bool:
    """Write the sheet of a finished batch's images (in job order) unless it is up to date.

    Up to date, as an image is: the ledger has its digest (of every cell's
    job, failed or not, and of the labels) and no cell is newer. A cell
    that failed in this run is drawn as failed. Returns whether it wrote.
    """
    failed = batch.summary.failed_outputs
    cells = batch.jobs
    text = repr((columns, labels, tuple(column_labels), tuple(row_labels), tuple(title),
                 [(job.output.name, None if job.output in failed else job.digest) for job in cells]))
    digest = hashlib.sha256(text.encode()).hexdigest()[:32]
    ledger = batch.ledger(path.parent)
    inputs = [job.output for job in cells if job.output not in failed]
    if not force and ledger.fresh(path, digest, inputs):
        return False
    images = [None if job.output in failed else _read_cell(job.output) for job in cells]
    sheet, _ = contact_sheet(images, columns, labels=labels, column_labels=column_labels,
                             row_labels=row_labels, title=title)
    write_atomic(path, encode_png(sheet))
    ledger.record(path, digest)
    ledger.flush()
    return True
