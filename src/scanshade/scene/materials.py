"""Named materials a scene can refer to (``material = "gold"``).

``default`` is OpenGL's initial material state, so an object without a
material looks as it would in a bare OpenGL program. The others are the
classic ambient / diffuse / specular / exponent table taught with the
Phong model; their exponent is used directly as GL_SHININESS. Emission is
black for all of them.
"""

from __future__ import annotations

from .model import Material


def _material(name: str, ambient, diffuse, specular, shininess: float) -> Material:
    return Material(
        ambient=tuple(map(float, ambient)),
        diffuse=tuple(map(float, diffuse)),
        specular=tuple(map(float, specular)),
        shininess=float(shininess),
        name=name,
    )


def _grey(value: float) -> tuple[float, float, float]:
    return (value, value, value)


# Ordered as the table is taught, `default` first, so listings read the same.
PRESETS: dict[str, Material] = {
    m.name: m
    for m in (
        _material("default", _grey(0.2), _grey(0.8), _grey(0.0), 0.0),
        _material("black_plastic", _grey(0.0), _grey(0.01), _grey(0.50), 32.0),
        _material("brass", (0.329412, 0.223529, 0.027451), (0.780392, 0.568627, 0.113725),
                  (0.992157, 0.941176, 0.807843), 27.8974),
        _material("bronze", (0.2125, 0.1275, 0.054), (0.714, 0.4284, 0.18144),
                  (0.393548, 0.271906, 0.166721), 25.6),
        _material("chrome", _grey(0.25), _grey(0.4), _grey(0.774597), 76.8),
        _material("copper", (0.19125, 0.0735, 0.0225), (0.7038, 0.27048, 0.0828),
                  (0.256777, 0.137622, 0.086014), 12.8),
        _material("gold", (0.24725, 0.1995, 0.0745), (0.75164, 0.60648, 0.22648),
                  (0.628281, 0.555802, 0.366065), 51.2),
        _material("pewter", (0.10588, 0.058824, 0.113725), (0.427451, 0.470588, 0.541176),
                  (0.3333, 0.3333, 0.521569), 9.84615),
        _material("silver", _grey(0.19225), _grey(0.50754), _grey(0.508273), 51.2),
        _material("polished_silver", _grey(0.23125), _grey(0.2775), _grey(0.773911), 89.6),
    )
}


def preset(name: str) -> Material:
    """The preset called ``name``; KeyError (listing the presets) if there is none."""
    try:
        return PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown material preset {name!r}; presets: {', '.join(PRESETS)}") from None
