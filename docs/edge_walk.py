"""The lecture's exercise, printed: C(y) down a Gouraud triangle's left edge, row by row.

    python docs/edge_walk.py [scenes/gouraud_triangle.toml] [--stepping WAY]

Each row's first pixel, its color as the renderer left it in a float64
buffer (scanshade.bench.stepping.edge_walk), the exact interpolant there
and the difference, as the Markdown table of docs/modes.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import scanshade
from scanshade.bench.stepping import edge_walk
from scanshade.pipeline import with_overrides

ROOT = Path(__file__).resolve().parents[1]


def table(rows) -> str:
    lines = ["| y | x | C(y) drawn (r, g, b) | exact | drawn - exact |", "|---|---|---|---|---|"]
    for r in rows:
        drawn = ", ".join(f"{v:.15f}" for v in r["drawn"])
        exact = ", ".join(f"{v:.15f}" for v in r["exact"])
        diff = ", ".join(f"{v:+.1e}" for v in r["difference"])
        lines.append(f"| {r['y']} | {r['x']} | {drawn} | {exact} | {diff} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "gouraud_triangle.toml"))
    parser.add_argument("--stepping", help="override [render] stepping")
    args = parser.parse_args()
    scene = with_overrides(scanshade.load_scene(args.scene), stepping=args.stepping)
    print(table(edge_walk(scene)))


if __name__ == "__main__":
    main()
