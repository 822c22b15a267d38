"""The effect plan: which terms of the lighting equation a scene needs.

Anything that is zero or off is not computed at all (not multiplied by
zero): the lighting kernels take the plan's feature bits as a
compile-time constant (Numba literal dispatch), so a term whose bit is
clear is absent from the machine code; shading/folding.py drops it
before Numba types the kernel, so it costs no compile time either.
Specialization is on one scene-level set of bits, with the number of
lights a run-time loop bound: a handful of variants in practice, cached
on disk like every kernel, never one per light setup. Within a variant,
per-light facts (this light is a spot, this one is not) are run-time
flags in the packed light row, tested once per light and point, outside
the arithmetic they guard. So is the specular formula, the halfway or
the reflection vector (REFLECTION, in the plan for --explain but not
compiled in: kernel_bits): the two are the same amount of work, and as a
switch the Phong pixel loop measured within 1 % of the specialized code
(the teapot at 1920x1080, 9.3 against 9.2 ms on one thread), while a
scene drawn both ways compiles one variant, not two.

The effects (shadows, textures, transparency, the separate specular color)
have bits of their own. They are not terms to skip but passes to run, so
like the scene's options they follow the scene even on the general path;
with none of them set a frame takes the pipeline's plain path, the same
kernels and the same pictures as a release without effects.
"""

from __future__ import annotations

from dataclasses import dataclass

# Feature bits: one scene-level flag each.
LOCAL_LIGHTS = 1        # some light has w = 1: per-point light vectors and distances
ATTENUATION = 2         # some local light has attenuation other than (1, 0, 0)
SPOT = 4                # some light has spot_cutoff != 180
SPECULAR = 8            # some light and some material both have non-zero specular
LOCAL_VIEWER = 16       # v toward the eye instead of (0, 0, 1)
REFLECTION = 32         # specular = "phong": the reflection vector instead of the halfway vector
EMISSION = 64           # some material emits
GLOBAL_AMBIENT = 128    # the light model's ambient is non-zero
LIGHT_AMBIENT = 256     # some light has a non-zero ambient
# Effects: each a pass of its own (src/scanshade/effects/).
SHADOWS = 512           # [render] shadows and a light with cast_shadows that has diffuse or specular
TEXTURE = 1024          # some object has a texture (its `texture` key or its OBJ's map_Kd)
TRANSPARENCY = 2048     # some object is not opaque: diffuse alpha < 1, or texels with alpha < 1
SEPARATE_SPECULAR = 4096  # light_model.separate_specular, with specular on

ALL_FEATURES = 511      # the general path: every term computed
# Bits the kernels are not specialized on (above): the specular formula is read from the light
# rows (lighting.pack_lights, L_REFLECT).
RUN_TIME = REFLECTION
EFFECTS = SHADOWS | TEXTURE | TRANSPARENCY | SEPARATE_SPECULAR
CHOICES = LOCAL_VIEWER | REFLECTION | EFFECTS   # not terms but what the scene chose: even the general
                                                # path follows the scene
FEATURE_NAMES = {
    LOCAL_LIGHTS: "local lights", ATTENUATION: "attenuation", SPOT: "spotlights", SPECULAR: "specular",
    LOCAL_VIEWER: "local viewer", REFLECTION: "reflection-vector specular", EMISSION: "emission",
    GLOBAL_AMBIENT: "global ambient", LIGHT_AMBIENT: "light ambient",
    SHADOWS: "shadows", TEXTURE: "textures", TRANSPARENCY: "transparency",
    SEPARATE_SPECULAR: "separate specular",
}
# A spotlight this wide or wider gets a cube map: one perspective map cannot cover its cone well.
WIDEST_SPOT_MAP = 60.0


def _nonzero(color) -> bool:
    return any(c != 0.0 for c in color[:3])


def light_facts(light) -> dict[str, bool]:
    local = light.position[3] != 0.0
    return {
        "local": local,
        "attenuated": local and tuple(light.attenuation) != (1.0, 0.0, 0.0),
        "spot": light.spot_cutoff != 180.0,
        "specular": _nonzero(light.specular),
        "diffuse": _nonzero(light.diffuse),
        "ambient": _nonzero(light.ambient),
    }


def shadow_map_kind(light) -> str:
    """The map a shadow-casting light gets: fit to its cone, to the scene, or all around it."""
    if light.position[3] == 0.0:
        return "orthographic"
    if light.spot_cutoff <= WIDEST_SPOT_MAP:
        return "perspective"
    return "cube"


def shadow_lights(scene) -> tuple[int, ...]:
    """The lights whose shadows are drawn: asked for, and with something a shadow can take away."""
    if not scene.render.shadows:
        return ()
    return tuple(i for i, light in enumerate(scene.lights)
                 if light.cast_shadows and (_nonzero(light.diffuse) or _nonzero(light.specular)))


def object_facts(obj, index, scene) -> dict:
    """What the effects need to know of one object: its texture and whether it is blended."""
    texture = None
    if obj.texture or obj.mesh.path is not None:   # a primitive has no image of its own
        from scanshade.assets import object_texture   # opens a mesh file only when one is named

        texture = object_texture(obj, index, scene)
    alphas = [obj.material.alpha]
    if _two_side(obj, scene) and obj.back_material is not None:
        alphas.append(obj.back_material.alpha)
    texel_alpha = texture.min_alpha if texture is not None else 1.0
    least = min(min(alphas), texel_alpha)
    # An alpha test that every fragment passes changes nothing: such an object stays opaque.
    tested = obj.alpha_cutoff is not None and least < obj.alpha_cutoff
    return {
        "texture": texture,
        "alpha": min(alphas),
        "transparent": tested or (obj.alpha_cutoff is None and least < 1.0),
        "alpha_test": obj.alpha_cutoff if tested else None,
    }


def _two_side(obj, scene) -> bool:
    return obj.two_side if obj.two_side is not None else scene.light_model.two_side


def scene_effects(scene, objects=None) -> int:
    """The effect bits the scene asks for (see the effects' bits above); objects: its object_facts."""
    facts = objects if objects is not None else [object_facts(obj, i, scene) for i, obj in enumerate(scene.objects)]
    bits = SHADOWS if shadow_lights(scene) else 0
    bits |= TEXTURE if any(f["texture"] is not None for f in facts) else 0
    bits |= TRANSPARENCY if any(f["transparent"] for f in facts) else 0
    specular = (any(_nonzero(m.specular) for m in _materials(scene))
                and any(_nonzero(light.specular) for light in scene.lights))
    bits |= SEPARATE_SPECULAR if scene.light_model.separate_specular and specular else 0
    return bits


def _materials(scene):
    for obj in scene.objects:
        yield obj.material
        if _two_side(obj, scene) and obj.back_material is not None:
            yield obj.back_material


@dataclass(frozen=True)
class EffectPlan:
    """What one scene's frames compute; `features` is the kernels' specialization key."""

    features: int
    lights: tuple[dict, ...]
    two_sided: bool
    mode: str
    shadow_lights: tuple[int, ...] = ()
    objects: tuple[dict, ...] = ()

    def has(self, bit: int) -> bool:
        return bool(self.features & bit)

    @property
    def variant(self) -> str:
        on = [name for bit, name in FEATURE_NAMES.items() if self.features & bit]
        compiled = kernel_bits(self.features)
        read = [name for bit, name in FEATURE_NAMES.items() if self.features & bit & RUN_TIME]
        note = f"; compiled as {compiled:#05x}, {', '.join(read)} read from the light rows" if read else ""
        return f"features={self.features:#05x} ({', '.join(on) or 'diffuse only'}{note})"


LIT = ("flat", "gouraud", "phong")   # the modes that light


def wants_effects(mode: str, features: int) -> bool:
    """Whether a frame in this mode needs the effect passes (effects/passes.py).

    Shadows and the separate specular color change only lit pictures; the
    separate specular color alone changes only Gouraud's (in flat and
    Phong, clamp(clamp(p) + clamp(s)) = clamp(p + s) for p, s >= 0).
    """
    if mode not in LIT:
        return mode == "unlit" and bool(features & (TEXTURE | TRANSPARENCY))
    if features & (SHADOWS | TEXTURE | TRANSPARENCY):
        return True
    return bool(features & SEPARATE_SPECULAR) and mode == "gouraud"


def kernel_bits(features: int) -> int:
    """The literal a plan's kernels are compiled for: its bits less the run-time ones."""
    return features & ~RUN_TIME


def scene_choices(scene) -> int:
    """The option and effect bits the scene chose, whatever else is on."""
    return ((LOCAL_VIEWER if scene.light_model.local_viewer else 0)
            | (REFLECTION if scene.render.specular == "phong" else 0)
            | scene_effects(scene))


def general_features(scene) -> int:
    """The general path's bits: every effect computed, the scene's options kept."""
    return (ALL_FEATURES & ~CHOICES) | scene_choices(scene)


def make_plan(scene) -> EffectPlan:
    facts = tuple(light_facts(light) for light in scene.lights)
    materials = list(_materials(scene))
    specular_material = any(_nonzero(m.specular) for m in materials)
    bits = 0
    bits |= LOCAL_LIGHTS if any(f["local"] for f in facts) else 0
    bits |= ATTENUATION if any(f["attenuated"] for f in facts) else 0
    bits |= SPOT if any(f["spot"] for f in facts) else 0
    bits |= SPECULAR if specular_material and any(f["specular"] for f in facts) else 0
    if bits & SPECULAR:
        bits |= LOCAL_VIEWER if scene.light_model.local_viewer else 0
        bits |= REFLECTION if scene.render.specular == "phong" else 0
    bits |= EMISSION if any(_nonzero(m.emission) for m in materials) else 0
    ambient_material = any(_nonzero(m.ambient) for m in materials) or any(o.vertex_colors for o in scene.objects)
    bits |= GLOBAL_AMBIENT if ambient_material and _nonzero(scene.light_model.ambient) else 0
    bits |= LIGHT_AMBIENT if ambient_material and any(f["ambient"] for f in facts) else 0
    objects = tuple(object_facts(obj, i, scene) for i, obj in enumerate(scene.objects))
    bits |= scene_effects(scene, objects)
    return EffectPlan(features=bits, lights=facts, two_sided=scene.light_model.two_side, mode=scene.render.shading,
                      shadow_lights=shadow_lights(scene), objects=objects)


_MAP_FIT = {"perspective": "a perspective map fit to the cone", "orthographic": "an orthographic map fit to the scene",
            "cube": "a cube map (six faces)"}


def _effects_line(plan, lit: bool) -> str:
    on = []
    if plan.has(SHADOWS):
        lights = ", ".join(str(i) for i in plan.shadow_lights)
        on.append(f"shadows of light {lights}" + ("" if lit else " (not in this mode: nothing is lit)"))
    textured = [str(i) for i, f in enumerate(plan.objects) if f["texture"] is not None]
    if textured:
        on.append(f"textures on object {', '.join(textured)} (GL_MODULATE"
                  + (", specular added after the texture)" if plan.has(SEPARATE_SPECULAR) else ")"))
    blended = [str(i) for i, f in enumerate(plan.objects) if f["transparent"]]
    if blended:
        on.append(f"transparency of object {', '.join(blended)} (fragments in front of the opaque depth "
                  "sorted per pixel, composited back to front)")
    if plan.has(SEPARATE_SPECULAR) and not textured:
        on.append("separate specular color")
    return "effects: " + ("; ".join(on) if on else "none")


def _light_shadow(light, index, plan, scene) -> str:
    if index in plan.shadow_lights:
        softness = (f"PCF radius {light.shadow_softness:g} texel" if light.shadow_softness > 0 else "hard (no PCF)")
        return (f"; casts shadows: {_MAP_FIT[shadow_map_kind(light)]}, {light.shadow_map_size}^2 texels, "
                f"{softness}, bias {light.shadow_bias:g} + slope-scaled")
    if light.cast_shadows and not scene.render.shadows:
        return "; cast_shadows ignored ([render] shadows = false)"
    if light.cast_shadows:
        return "; cast_shadows: nothing to shadow (no diffuse, no specular)"
    return ""


def _object_effects(facts, obj) -> str:
    parts = []
    texture = facts["texture"]
    if texture is not None:
        parts.append(f"texture {texture.label} {texture.width}x{texture.height} ({obj.texture_filter})")
    if facts["alpha_test"] is not None:
        parts.append(f"alpha test (drawn where alpha >= {facts['alpha_test']:g}, glAlphaFunc GL_GEQUAL)")
    elif facts["transparent"]:
        parts.append(f"blended (opacity {facts['alpha']:g}" + (", texel alpha" if texture is not None
                                                               and texture.min_alpha < 1.0 else "") + ")")
    return "".join(f", {p}" for p in parts)


_STEPPING = {
    "incremental": "depth, 1/w and attributes stepped down the edges and across the spans in blocks of 8, "
                   "in float64, anchored at a triangle's first row in each band",
    "anchored": "every row's first value from the exact edge functions, the span in closed form",
    "incremental-float32": "attributes stepped in float32 one pixel at a time, depth and 1/w in float64",
}


def explain(scene) -> str:
    """The plan as text: what is computed, per light and per object, and which variant runs."""
    from scanshade.assets import file_part_scene   # opens a mesh file only when one is named

    scene = file_part_scene(scene)
    plan = make_plan(scene)
    r = scene.render
    lines = [f"mode: {r.shading}" + (f" ({r.interpolation} interpolation)" if r.shading in ("gouraud", "phong") else "")]
    lines.append(f"stepping: {r.stepping} ({_STEPPING[r.stepping]})")
    if r.samples > 1:
        pattern = "OpenGL's standard pattern" if r.samples == 4 else "Direct3D 11's standard pattern"
        lines.append(f"samples: {r.samples} a pixel ({pattern}; coverage and depth per sample, one color per "
                     "pixel per primitive at the pixel's center, the mean resolved per band)")
    lit = r.shading in ("flat", "gouraud", "phong")
    if lit:
        per = {"flat": "once per face (" + r.flat_at.replace("_", " ") + ")", "gouraud": "per vertex",
               "phong": "per pixel"}[r.shading]
        lines.append(f"lighting: {per}; kernel variant {plan.variant}")
    else:
        lines.append("lighting: none (this mode draws no lit color)")
    for bit, name in FEATURE_NAMES.items():
        if lit and not plan.has(bit) and not bit & EFFECTS:
            lines.append(f"  skipped: {name}")
    lines.append(_effects_line(plan, lit))
    for i, (light, facts) in enumerate(zip(scene.lights, plan.lights)):
        kind = "local" if facts["local"] else "directional"
        terms = [t for t in ("ambient", "diffuse", "specular") if facts[t]]
        extra = [t for t in ("attenuated", "spot") if facts[t]]
        lines.append(f"light {i}: {kind} ({light.space} space), terms: {', '.join(terms) or 'none'}"
                     + (f"; {', '.join(extra)}" if extra else "") + _light_shadow(light, i, plan, scene))
    if not scene.lights:
        lines.append("lights: none (color = emission + global ambient)")
    for i, obj in enumerate(scene.objects):
        mesh = obj.mesh.primitive or obj.mesh.path.name + (f" part {obj.mesh.part}" if obj.mesh.part is not None else "")
        sides = "two-sided" if _two_side(obj, scene) else "one-sided"
        if obj.cull not in (None, scene.render.cull):
            sides += f", {obj.cull} faces culled" if obj.cull != "none" else ", none culled"
        lines.append(f"object {i}: {mesh}, material {obj.material.name}, {sides}, "
                     f"{'smooth' if obj.smooth else 'faceted'} normals"
                     + (", vertex colors" if obj.vertex_colors else "") + _object_effects(plan.objects[i], obj))
    return "\n".join(lines)
