"""scanshade: OpenGL 1.x fixed-function pictures from a TOML scene, on the CPU.

    >>> import scanshade
    >>> scene = scanshade.load_scene("scenes/teapot.toml")
    >>> image = scanshade.render(scene)      # (height, width, 3) float32, row 0 at the top
"""

from scanshade import _numba_setup  # noqa: F401  (a writable kernel cache before any kernel)
from scanshade.version import __version__

__all__ = ["__version__", "load_scene", "render", "studio", "picture", "Picture", "Scene", "SceneError"]


def __getattr__(name):
    # Lazy, so that `scanshade --version` and `--help` do not import Numba.
    if name == "load_scene":
        from scanshade.scene.load import load_scene
        return load_scene
    if name == "render":
        from scanshade.pipeline import render
        return render
    if name in ("studio", "picture", "Picture"):
        from scanshade import direct
        return getattr(direct, name)
    if name == "Scene":
        from scanshade.scene.model import Scene
        return Scene
    if name == "SceneError":
        from scanshade.errors import SceneError
        return SceneError
    raise AttributeError(f"module 'scanshade' has no attribute {name!r}")
