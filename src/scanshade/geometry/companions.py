"""The files a mesh file reads beside itself, so that a batch knows when its picture is out of date.

An OBJ names its material libraries (``mtllib``) and they name their
images (``map_Kd`` and the other maps); a glTF names its buffers
(``.bin``) and images by URI; a PLY names a texture in a ``comment
TextureFile`` header line. Only files that exist are listed: a missing
one is the loader's to report. Nothing here parses geometry.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from urllib.parse import unquote

_MTL_MAPS = (b"map_ka", b"map_kd", b"map_ks", b"map_ke", b"map_ns", b"map_d", b"map_bump", b"bump", b"disp",
             b"decal", b"norm", b"refl")


def companion_files(path) -> tuple[Path, ...]:
    """The existing files that mesh file `path` reads besides itself, each once, in the order named."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        if suffix == ".obj":
            found = _obj_companions(path)
        elif suffix in (".gltf", ".glb"):
            found = _gltf_companions(path)
        elif suffix == ".ply":
            found = _ply_companions(path)
        else:
            found = []
    except (OSError, ValueError):
        return ()
    return tuple(dict.fromkeys(p for p in found if p.is_file()))


def _named(text: bytes, keywords, folder: Path) -> list[Path]:
    """The files named at the end of each line that starts with one of keywords: the rest of the
    line if such a file exists (a name with spaces), else its last word (options come before it),
    else each word (an mtllib line may list several)."""
    found = []
    for line in text.splitlines():
        words = line.strip().split(maxsplit=1)
        if len(words) != 2 or words[0].lower() not in keywords:
            continue
        rest = words[1].decode("utf-8", "replace").strip()
        candidates = [folder / rest, folder / rest.split()[-1]]
        whole = next((c for c in candidates if c.is_file()), None)
        found += [whole] if whole is not None else [folder / word for word in rest.split()]
    return found


def _obj_companions(path: Path) -> list[Path]:
    data = path.read_bytes()
    if b"mtllib" not in data:
        return []
    lines = b"\n".join(line for line in data.splitlines() if line.lstrip().startswith(b"mtllib"))
    found = []
    for library in _named(lines, (b"mtllib",), path.parent):
        found.append(library)
        if library.is_file():
            found += _named(library.read_bytes(), _MTL_MAPS, library.parent)
    return found


def _gltf_companions(path: Path) -> list[Path]:
    if path.suffix.lower() == ".glb":
        with path.open("rb") as file:
            head = file.read(20)
            if len(head) < 20 or head[:4] != b"glTF":
                return []
            length, kind = struct.unpack("<II", head[12:20])
            if kind != 0x4E4F534A:   # "JSON": the first chunk of every GLB
                return []
            document = json.loads(file.read(length))
    else:
        document = json.loads(path.read_text("utf-8"))
    uris = [item.get("uri") for key in ("buffers", "images") for item in document.get(key, [])
            if isinstance(item, dict)]
    return [path.parent / unquote(uri) for uri in uris if isinstance(uri, str) and not uri.startswith("data:")]


def _ply_companions(path: Path) -> list[Path]:
    with path.open("rb") as file:
        head = file.read(4096).split(b"end_header")[0]
    return [path.parent / line.split(maxsplit=2)[2].decode("utf-8", "replace").strip()
            for line in head.splitlines() if line.lower().startswith(b"comment texturefile")
            and len(line.split(maxsplit=2)) == 3]
