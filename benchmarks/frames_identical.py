"""Bit for bit: the frames of one commit against another's, for a refactor that must not change a pixel.

    python benchmarks/frames_identical.py --base REV [--only NAME...]
    python benchmarks/frames_identical.py save DIR [--stepping WAY]   (this checkout's frames only)
    python benchmarks/frames_identical.py compare DIR_A DIR_B

With --base, REV is checked out into a temporary git worktree, and both
commits render the same cases in processes of their own (each with its
own, empty kernel cache), as float32 .npy frames; every frame must be
equal bit for bit. The cases: every example scene in every mode, with both
specular formulas, and mesh-file scenes written here as plain text (the
same bytes for both commits) that take the paths a refactor of the passes
moves: an OBJ with map_Kd, a PLY with vertex colors, a textured mesh with
shadows, a transparent mesh in front of a textured one.
--stepping renders this checkout's side in that way of [render] stepping
(the anchored way draws the frames of the release before stepping).
Exit status 0 when every frame is equal, 1 otherwise.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODES = ("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong")
FORMULAS = ("blinn", "phong")
SIZE = (160, 120)

_MTL = "newmtl wood\nKd 1 1 1\nmap_Kd checker.png\n"
_OBJ = ("mtllib quad.mtl\nusemtl wood\n"
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 0.6\n"
        "vt 0 0\nvt 2 0\nvt 2 2\nvt 0 2\nvt 1 1\n"
        "f 1/1 2/2 5/5\nf 2/2 3/3 5/5\nf 3/3 4/4 5/5\nf 4/4 1/1 5/5\n")
_PLY = """ply
format ascii 1.0
element vertex 5
property float x
property float y
property float z
property uchar red
property uchar green
property uchar blue
element face 4
property list uchar int vertex_indices
end_header
-1 -1 0 255 0 0
1 -1 0 0 255 0
1 1 0 0 0 255
-1 1 0 255 255 0
0 0 0.8 255 255 255
3 0 1 4
3 1 2 4
3 2 3 4
3 3 0 4
"""

_CAMERA = '[camera]\neye = [1.2, -2.2, 2.6]\ntarget = [0.0, 0.0, 0.2]\nup = [0.0, 0.0, 1.0]\n'
_LIGHTS = ('[[light]]\nposition = [1.0, -1.0, 3.0, 1.0]\nspecular = [0.8, 0.8, 0.8]\ncast_shadows = true\n'
           '[[light]]\nposition = [-1.0, 0.5, 1.0, 0.0]\ndiffuse = [0.3, 0.3, 0.5]\n')
_MESH_SCENES = {
    "obj_map_kd": '[[object]]\nmesh = "quad.obj"\nmaterial = "gold"\n',
    "ply_vertex_colors": '[[object]]\nmesh = "pyramid.ply"\nvertex_colors = true\nmaterial = "silver"\n',
    "texture_shadows": ('[render]\nshadows = true\n'
                        '[[object]]\nmesh = "plane"\nscale = [3.0, 3.0, 1.0]\ntexture = "checker.png"\n'
                        '[[object]]\nmesh = "pyramid.ply"\nscale = [0.5, 0.5, 0.5]\ntranslate = [0.2, 0.0, 0.3]\n'
                        'material = "copper"\n'),
    "transparent_over_texture": ('[light_model]\ntwo_side = true\n'
                                 '[[object]]\nmesh = "quad.obj"\nmaterial = "gold"\n'
                                 '[[object]]\nmesh = "sphere"\nscale = [0.6, 0.6, 0.6]\ntranslate = [0.0, 0.0, 0.5]\n'
                                 'material = { diffuse = [0.2, 0.5, 0.9, 0.4], specular = [1.0, 1.0, 1.0], '
                                 'shininess = 60.0 }\n'),
}


def _write_inputs(folder: Path) -> list[Path]:
    """The example scenes, and the mesh-file scenes written into folder."""
    import numpy as np
    import imageio.v3 as iio

    folder.mkdir(parents=True, exist_ok=True)
    cells = (np.indices((8, 8)).sum(axis=0) % 2).astype(np.uint8)
    rgb = np.stack([cells * 200 + 40, 120 + cells * 60, 230 - cells * 180], axis=-1).astype(np.uint8)
    iio.imwrite(folder / "checker.png", rgb)
    (folder / "quad.mtl").write_text(_MTL)
    (folder / "quad.obj").write_text(_OBJ)
    (folder / "pyramid.ply").write_text(_PLY)
    scenes = sorted((ROOT / "scenes").glob("*.toml"))
    for name, body in _MESH_SCENES.items():
        path = folder / f"{name}.toml"
        path.write_text(_CAMERA + body + _LIGHTS)
        scenes.append(path)
    return scenes


def save(out: Path, only: list[str], stepping: str | None = None) -> int:
    """Every case's frame as out/<scene>_<mode>_<formula>.npy; returns the count."""
    import numpy as np
    import scanshade

    count = 0
    for path in _write_inputs(out / "inputs"):
        if only and path.stem not in only:
            continue
        scene = scanshade.load_scene(path)
        if stepping is not None:
            scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, stepping=stepping))
        for mode in MODES:
            for formula in FORMULAS if mode in ("flat", "gouraud", "phong") else FORMULAS[:1]:
                frame = scanshade.render(scene, shading=mode, specular=formula, size=SIZE)
                np.save(out / f"{path.stem}_{mode}_{formula}.npy", frame)
                count += 1
    return count


def compare(a: Path, b: Path) -> int:
    import numpy as np

    names = sorted(p.name for p in a.glob("*.npy"))
    missing = sorted(set(names) ^ {p.name for p in b.glob("*.npy")})
    bad = list(missing)
    for name in names:
        if name in missing:
            continue
        fa, fb = np.load(a / name), np.load(b / name)
        if fa.shape != fb.shape or fa.tobytes() != fb.tobytes():
            differ = int((fa != fb).any(axis=-1).sum()) if fa.shape == fb.shape else -1
            print(f"differs: {name} ({differ} pixels)")
            bad.append(name)
    print(f"{len(names) - len(bad)} of {len(names)} frames bit-identical" + (f"; missing on one side: {missing}"
                                                                             if missing else ""))
    return 0 if names and not bad else 1


def _save_in_process(src: Path, out: Path, only: list[str], cache: Path, stepping: str | None = None) -> None:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    cmd = [sys.executable, str(Path(__file__).resolve()), "save", str(out)] + sum((["--only", n] for n in only), [])
    cmd += ["--stepping", stepping] if stepping else []
    subprocess.run(cmd, env=env, check=True)


def against(base: str, only: list[str], stepping: str | None = None) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        tree = tmp / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), base], check=True,
                       capture_output=True)
        try:
            for side, src, way in (("a", tree / "src", None), ("b", ROOT / "src", stepping)):
                (tmp / side).mkdir()
                _save_in_process(src, tmp / side, only, tmp / f"cache_{side}", way)
            print(f"{base} (a) against this checkout (b):")
            return compare(tmp / "a", tmp / "b")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("command", nargs="*", help="save DIR | compare DIR_A DIR_B")
    parser.add_argument("--base", help="the commit to compare this checkout with")
    parser.add_argument("--only", action="append", default=[], help="a scene's file stem (repeatable)")
    parser.add_argument("--stepping", help="this checkout's frames in this way of [render] stepping")
    args = parser.parse_args()
    if args.base:
        return against(args.base, args.only, args.stepping)
    if args.command[:1] == ["save"] and len(args.command) == 2:
        out = Path(args.command[1])
        out.mkdir(parents=True, exist_ok=True)
        print(f"{save(out, args.only, args.stepping)} frames saved in {out}")
        return 0
    if args.command[:1] == ["compare"] and len(args.command) == 3:
        return compare(Path(args.command[1]), Path(args.command[2]))
    parser.error("give --base REV, or save DIR, or compare DIR_A DIR_B")
    return 2


if __name__ == "__main__":
    sys.exit(main())
