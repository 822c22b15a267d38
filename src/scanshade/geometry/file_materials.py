"""What a mesh file's materials say, in the fixed-function terms of the scene format.

A part of a mesh file drawn with ``file_materials = true`` takes its
material from the file. Two kinds of file material reach here through
trimesh, and docs/scene-notes.md ("Materials from the file") writes the
mapping down:

- an OBJ's ``.mtl`` (Phong's own terms): Ka, Kd, Ks, Ke as they are, Ns
  from 0..1000 onto OpenGL's 0..128 (as the GLM library reads an .mtl),
  ``d`` (or 1 - ``Tr``) the alpha. A key the file leaves out keeps the
  scene format's default.
- a glTF material (metallic-roughness PBR). There is no environment light
  in fixed-function lighting, so a glTF viewer's picture is approached,
  not reproduced: the base color (``baseColorFactor`` x ``COLOR_0``,
  converted from glTF's linear values to the display values the
  equation works in; the texture is stored as display values already)
  is the ambient and diffuse, halved for a metal, whose color a viewer
  shows mostly through reflections; the specular is the reflectance at
  normal incidence, 0.04 for a dielectric and the base color for a metal;
  the shininess is the Blinn-Phong exponent of the same highlight width,
  2 / roughness^4 - 2 (roughness^2 is the microfacet width alpha), at
  most 128; ``emissiveFactor`` is the emission. ``alphaMode`` chooses the
  alpha: OPAQUE ignores it, BLEND blends, MASK tests it against
  ``alphaCutoff``; ``doubleSided`` gives two-sided lighting, else back
  faces are culled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scanshade.scene.model import Material

_DEFAULT = Material()
MAX_SHININESS = 128.0
DIELECTRIC_SPECULAR = 0.04   # glTF's reflectance of a non-metal at normal incidence


@dataclass(frozen=True)
class Look:
    """One part's material as the file gives it."""

    material: Material
    alpha_mode: str = "BLEND"          # OPAQUE | BLEND | MASK (an OBJ's alpha always blends)
    alpha_cutoff: float = 0.5          # MASK: drawn where alpha >= alpha_cutoff
    double_sided: bool | None = None   # None: the format does not say (an OBJ)
    linear_colors: bool = False        # glTF's COLOR_0 is linear; PLY and OBJ colors are display values
    color_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)   # what the vertex colors are multiplied by


def part_look(visual, name: str) -> Look | None:
    """The Look of a part's trimesh visual, or None when the file gives the part no material."""
    material = getattr(visual, "material", None) if getattr(visual, "kind", None) == "texture" else None
    if material is None:
        return None
    if type(material).__name__ == "PBRMaterial":
        return _gltf_look(material, name)
    return _mtl_look(material, name)


def to_display(linear) -> np.ndarray:
    """sRGB's encoding of linear values in 0..1: what a glTF viewer writes to the screen."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)


def roughness_shininess(roughness: float) -> float:
    """The Blinn-Phong exponent whose highlight is as wide as a GGX lobe of this roughness."""
    alpha = max(float(roughness), 1e-3) ** 2
    return float(min(MAX_SHININESS, max(0.0, 2.0 / alpha ** 2 - 2.0)))


def _gltf_look(pbr, name: str) -> Look:
    factor = _rgba(getattr(pbr, "baseColorFactor", None), (1.0, 1.0, 1.0, 1.0))
    metallic = _scalar(getattr(pbr, "metallicFactor", None), 1.0)
    roughness = _scalar(getattr(pbr, "roughnessFactor", None), 1.0)
    base = to_display(factor[:3])
    diffuse = base * (1.0 - 0.5 * metallic)
    specular = DIELECTRIC_SPECULAR * (1.0 - metallic) + base * metallic
    emission = to_display(_rgba(getattr(pbr, "emissiveFactor", None), (0.0, 0.0, 0.0))[:3])
    mode = str(getattr(pbr, "alphaMode", None) or "OPAQUE").upper()
    mode = mode if mode in ("OPAQUE", "BLEND", "MASK") else "OPAQUE"
    material = Material(ambient=_vec(diffuse), diffuse=_vec(diffuse), specular=_vec(specular),
                        emission=_vec(emission), shininess=roughness_shininess(roughness),
                        alpha=1.0 if mode == "OPAQUE" else float(factor[3]), name=name)
    return Look(material, alpha_mode=mode, alpha_cutoff=_scalar(getattr(pbr, "alphaCutoff", None), 0.5),
                double_sided=bool(getattr(pbr, "doubleSided", False)), linear_colors=True,
                color_scale=_vec((1.0 - 0.5 * metallic) * np.ones(3)))


def _mtl_look(simple, name: str) -> Look:
    said = {key.lower(): value for key, value in (getattr(simple, "kwargs", None) or {}).items()}

    def color(key, default):
        value = said.get(key)
        return default if value is None else _vec(np.clip(_rgba(value, default)[:3], 0.0, None))

    alpha = _scalar(said.get("d"), None)
    if alpha is None and said.get("tr") is not None:
        alpha = 1.0 - _scalar(said.get("tr"), 0.0)
    shininess = _scalar(said.get("ns"), None)
    material = Material(ambient=color("ka", _DEFAULT.ambient), diffuse=color("kd", _DEFAULT.diffuse),
                        specular=color("ks", _DEFAULT.specular), emission=color("ke", _DEFAULT.emission),
                        shininess=_DEFAULT.shininess if shininess is None
                        else float(np.clip(shininess * MAX_SHININESS / 1000.0, 0.0, MAX_SHININESS)),
                        alpha=1.0 if alpha is None else float(np.clip(alpha, 0.0, 1.0)), name=name)
    return Look(material)


def _rgba(value, default) -> np.ndarray:
    """A color as floats in 0..1, whether trimesh holds it as bytes or as floats."""
    if value is None:
        return np.asarray(default, dtype=np.float64)
    array = np.atleast_1d(np.asarray(value))
    values = array.astype(np.float64) / 255.0 if array.dtype.kind in "ui" else array.astype(np.float64)
    if values.size == 1:
        values = np.repeat(values, 3)
    if values.size == 3 and len(default) == 4:
        values = np.append(values, default[3])
    values = values[:len(default)]
    return np.where(np.isfinite(values), values, np.asarray(default, dtype=np.float64))


def _scalar(value, default):
    try:
        number = float(np.asarray(value, dtype=np.float64).reshape(-1)[0])
    except (TypeError, ValueError, IndexError):
        return default
    return number if np.isfinite(number) else default


def _vec(values) -> tuple[float, float, float]:
    return tuple(float(v) for v in values)
