"""The scene as immutable objects: the contract of docs/scene-format.md in code.

Every field has the contract's default, so ``Scene(objects=(Object(),))`` is
the smallest valid scene. Vectors are tuples of floats. The loader
(``scene/load.py``) is the only place that validates; these classes trust
their inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]
# [render] stepping: how the rasterizer carries values down the edges and across the spans
# (raster/scanline.py; docs/modes.md). The first is the default.
STEPPING_WAYS = ("incremental", "anchored", "incremental-float32")
# [render] samples: a pixel's samples (raster/multisample.py: SAMPLE_PATTERNS has their positions).
SAMPLE_COUNTS = (1, 4, 8, 16)


@dataclass(frozen=True)
class Render:
    width: int = 640
    height: int = 480
    background: Vec3 = (0.0, 0.0, 0.0)
    shading: str = "gouraud"          # wireframe | hidden-line | unlit | flat | gouraud | phong
    specular: str = "blinn"           # blinn | phong
    interpolation: str = "perspective"  # perspective | screen
    flat_at: str = "provoking_vertex"   # provoking_vertex | centroid
    cull: str = "none"                # none | back | front
    shadows: bool = False
    line_color: Vec3 = (1.0, 1.0, 1.0)
    stepping: str = STEPPING_WAYS[0]  # incremental | anchored | incremental-float32
    samples: int = 1                  # 1 | 4 | 8 | 16: multisampling (raster/multisample.py)
    alpha: bool = False               # the frame gets a fourth channel: the covered fraction of each pixel


@dataclass(frozen=True)
class Camera:
    eye: Vec3 = (0.0, 0.0, 5.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    projection: str = "perspective"   # perspective | ortho
    fov_y: float = 45.0
    ortho: Vec4 = (-2.0, 2.0, -2.0, 2.0)
    near: float = 0.1
    far: float = 100.0
    fit: bool = False                 # eye's distance, near, far (and ortho) set to frame every object
    azimuth: float | None = None      # with fit: the view's direction, degrees around up from the front
    elevation: float | None = None    # with fit: degrees above the horizon


@dataclass(frozen=True)
class LightModel:
    ambient: Vec3 = (0.2, 0.2, 0.2)
    local_viewer: bool = False
    two_side: bool = False
    separate_specular: bool = False   # GL_SEPARATE_SPECULAR_COLOR: specular added after the texture


@dataclass(frozen=True)
class Light:
    position: Vec4 = (0.0, 0.0, 1.0, 0.0)
    space: str = "world"              # world | eye
    ambient: Vec3 = (0.0, 0.0, 0.0)
    diffuse: Vec3 = (1.0, 1.0, 1.0)   # light 0's default; later lights default to black
    specular: Vec3 = (1.0, 1.0, 1.0)
    spot_direction: Vec3 = (0.0, 0.0, -1.0)
    spot_cutoff: float = 180.0
    spot_exponent: float = 0.0
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    cast_shadows: bool = False
    shadow_map_size: int = 1024       # texels per side of the map (of each cube face)
    shadow_softness: float = 1.0      # PCF radius in map texels; 0 = hard
    shadow_bias: float = 0.002        # in the map's depth range (0..1); slope-scaled bias comes on top


@dataclass(frozen=True)
class Material:
    ambient: Vec3 = (0.2, 0.2, 0.2)
    diffuse: Vec3 = (0.8, 0.8, 0.8)
    specular: Vec3 = (0.0, 0.0, 0.0)
    emission: Vec3 = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    alpha: float = 1.0                # the 4th component of an RGBA diffuse
    name: str = "default"


@dataclass(frozen=True)
class MeshSource:
    """Where an object's triangles come from: a primitive or a file."""

    primitive: str | None = "sphere"  # a built-in primitive's name, or None for a file
    params: tuple[tuple[str, float | int], ...] = ()  # the primitive's parameters, all filled in
    path: Path | None = None          # a mesh file, resolved against the scene's folder
    part: int | None = None           # one part of the file (assets.file_part_scene), or None: all joined
    # A model given in memory (a trimesh object: assets.held_source): its parts, and a number that
    # tells it from every other such model (the parts themselves are not compared).
    held: tuple | None = field(default=None, compare=False, repr=False)
    token: int | None = None

    def param(self, name: str):
        return dict(self.params)[name]


@dataclass(frozen=True)
class Object:
    mesh: MeshSource = field(default_factory=MeshSource)
    material: Material = field(default_factory=Material)
    back_material: Material | None = None   # None: "same"
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)
    scale: Vec3 = (1.0, 1.0, 1.0)
    smooth: bool = True
    crease_angle: float = 60.0
    front_face: str = "ccw"           # ccw | cw
    vertex_colors: bool = False
    texture: str = ""                 # the image file, absolute, or "" for none
    texture_filter: str = "trilinear"
    file_materials: bool = False      # each part of a mesh file drawn with its file's material
    # Set only for one part of a file drawn with its file's material (assets.file_part_scene);
    # None keeps the scene's [render] cull and [light_model] two_side, and draws without an alpha test.
    cull: str | None = None
    two_side: bool | None = None
    alpha_cutoff: float | None = None  # glAlphaFunc(GL_GEQUAL, cutoff): a glTF MASK material


@dataclass(frozen=True)
class Scene:
    objects: tuple[Object, ...] = (Object(),)
    lights: tuple[Light, ...] = ()   # no [[light]] table: no lights, c = e + a_global * rho_a
    render: Render = field(default_factory=Render)
    camera: Camera = field(default_factory=Camera)
    light_model: LightModel = field(default_factory=LightModel)
    path: Path | None = None          # the scene file, for messages and relative paths

    @property
    def source(self) -> str:
        return str(self.path) if self.path is not None else "<scene>"
