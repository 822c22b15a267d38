"""Render every scene in scenes/ in every mode for the README's gallery.

    python docs/gallery/make_gallery.py        (or: make gallery)

Writes docs/gallery/<scene>_<mode>.png at a third of each scene's size (a scene
narrower than 300 px at its own) and
prints the Markdown table the README carries.
"""

from __future__ import annotations

import sys
from pathlib import Path

import scanshade
from scanshade.cli import SHADING_MODES
from scanshade.output import save

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent


def main() -> int:
    rows = ["| scene | " + " | ".join(SHADING_MODES) + " |", "|---" * (len(SHADING_MODES) + 1) + "|"]
    for path in sorted((ROOT / "scenes").glob("*.toml")):
        scene = scanshade.load_scene(path)
        shrink = 3 if scene.render.width >= 300 else 1     # a small scene is shown at its own size
        size = (max(1, scene.render.width // shrink), max(1, scene.render.height // shrink))
        cells = []
        for mode in SHADING_MODES:
            name = f"{path.stem}_{mode}.png"
            save(scanshade.render(scene, shading=mode, size=size), OUT / name)
            cells.append(f"![{path.stem} {mode}](docs/gallery/{name})")
        rows.append(f"| `{path.name}` | " + " | ".join(cells) + " |")
        print(f"rendered {path.name}", file=sys.stderr)
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
