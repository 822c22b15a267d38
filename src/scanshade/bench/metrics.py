"""How far a render is from the exact reference, region by region.

One number for the whole object would mix two errors of different
causes: tessellation moves the outline (a pixel is object in one image and
background in the other, an error of the order of the whole color), and no
shading mode can help there; inside the outline the error is the shading
mode's. So pixels are split:

- silhouette: where the reference's and the render's coverage differ, or
  where any 8-neighbour differs in coverage in either image, plus the
  reference's discontinuities inside the outline (occlusion edges and
  creases, which tessellation moves just as it moves the outline);
- interior: covered in both, and not silhouette;
- highlight: interior pixels whose reference specular term exceeds
  SPECULAR_THRESHOLD, where the modes differ most.

Each region gets RMSE (over pixels and channels), the largest channel
error and PSNR with a peak of 1 (colors are linear, 0..1).
"""

from __future__ import annotations

import math

import numpy as np

SPECULAR_THRESHOLD = 0.1
REGIONS = ("interior", "highlight", "silhouette", "object")
_NEIGHBOURS = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]


def rmse(image: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Root mean square difference over the masked pixels and all channels (NaN when none)."""
    diff = _diff(image, reference, mask)
    return float(np.sqrt(np.mean(diff * diff))) if diff.size else math.nan


def max_error(image: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None) -> float:
    """The largest absolute difference of any channel of any masked pixel (NaN when none)."""
    diff = _diff(image, reference, mask)
    return float(np.max(np.abs(diff))) if diff.size else math.nan


def psnr(error_rmse: float, peak: float = 1.0) -> float:
    """20 log10(peak / RMSE) in dB: inf for identical images, NaN for an empty region."""
    if math.isnan(error_rmse):
        return math.nan
    return math.inf if error_rmse == 0.0 else 20.0 * math.log10(peak / error_rmse)


def _diff(image, reference, mask):
    diff = np.asarray(image, dtype=np.float64) - np.asarray(reference, dtype=np.float64)
    return diff if mask is None else diff[mask]


def coverage_edges(covered: np.ndarray) -> np.ndarray:
    """Pixels with an 8-neighbour of the other coverage (the image border is no neighbour)."""
    h, w = covered.shape
    padded = np.pad(covered, 1, mode="edge")
    edges = np.zeros_like(covered)
    for dy, dx in _NEIGHBOURS:
        edges |= padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] != covered
    return edges


def silhouette_mask(reference_covered, render_covered, discontinuities=None) -> np.ndarray:
    """Where tessellation decides the pixel: coverage differs, borders it, or a discontinuity is there."""
    mask = (reference_covered != render_covered) | coverage_edges(reference_covered) | coverage_edges(render_covered)
    return mask if discontinuities is None else mask | discontinuities


def region_masks(reference, render_covered: np.ndarray) -> dict[str, np.ndarray]:
    """The masks of REGIONS for a render against a Reference (bench/reference.py)."""
    silhouette = silhouette_mask(reference.covered, render_covered, reference.edges)
    interior = reference.covered & render_covered & ~silhouette
    return {
        "interior": interior,
        "highlight": interior & (reference.specular > SPECULAR_THRESHOLD),
        "silhouette": silhouette,
        "object": reference.covered | render_covered,
    }


def region_errors(image, reference_color, mask) -> dict[str, float]:
    """RMSE, max error, PSNR and pixel count of one region."""
    error = rmse(image, reference_color, mask)
    return {"rmse": error, "max": max_error(image, reference_color, mask), "psnr": psnr(error),
            "pixels": int(np.count_nonzero(mask))}


def compare(image: np.ndarray, reference, render_covered: np.ndarray) -> dict[str, dict[str, float]]:
    """Errors of a render (float, image order) against a Reference, for each of REGIONS."""
    masks = region_masks(reference, render_covered)
    return {name: region_errors(image, reference.color, masks[name]) for name in REGIONS}
