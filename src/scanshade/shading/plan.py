"""The effect plan: which terms of the lighting equation a scene needs.

Anything that is zero or off is not computed at all (not multiplied by
zero): the lighting kernels take the plan's feature bits as a compile-time
constant (Numba literal dispatch), so a term whose bit is clear is absent
from the machine code. Specialization is on one scene-level set of bits,
with the number of lights a run-time loop bound: a handful of variants in
practice, cached on disk like every kernel, never one per light setup.
Within a variant, per-light facts (this light is a spot, this one is not)
are run-time flags in the packed light row, tested once per light and
point, outside the arithmetic they guard.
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

ALL_FEATURES = 511      # the general path: every term computed
CHOICES = LOCAL_VIEWER | REFLECTION   # not effects but options: even the general path follows the scene
FEATURE_NAMES = {
    LOCAL_LIGHTS: "local lights", ATTENUATION: "attenuation", SPOT: "spotlights", SPECULAR: "specular",
    LOCAL_VIEWER: "local viewer", REFLECTION: "reflection-vector specular", EMISSION: "emission",
    GLOBAL_AMBIENT: "global ambient", LIGHT_AMBIENT: "light ambient",
}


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


def _materials(scene):
    for obj in scene.objects:
        yield obj.material
        if scene.light_model.two_side and obj.back_material is not None:
            yield obj.back_material


@dataclass(frozen=True)
class EffectPlan:
    """What one scene's frames compute; `features` is the kernels' specialization key."""

    features: int
    lights: tuple[dict, ...]
    two_sided: bool
    mode: str

    def has(self, bit: int) -> bool:
        return bool(self.features & bit)

    @property
    def variant(self) -> str:
        on = [name for bit, name in FEATURE_NAMES.items() if self.features & bit]
        return f"features={self.features:#05x} ({', '.join(on) or 'diffuse only'})"


def scene_choices(scene) -> int:
    """The option bits the scene chose, whatever else is on."""
    return ((LOCAL_VIEWER if scene.light_model.local_viewer else 0)
            | (REFLECTION if scene.render.specular == "phong" else 0))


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
    return EffectPlan(features=bits, lights=facts, two_sided=scene.light_model.two_side, mode=scene.render.shading)


def explain(scene) -> str:
    """The plan as text: what is computed, per light and per object, and which variant runs."""
    plan = make_plan(scene)
    r = scene.render
    lines = [f"mode: {r.shading}" + (f" ({r.interpolation} interpolation)" if r.shading in ("gouraud", "phong") else "")]
    lit = r.shading in ("flat", "gouraud", "phong")
    if lit:
        per = {"flat": "once per face (" + r.flat_at.replace("_", " ") + ")", "gouraud": "per vertex",
               "phong": "per pixel"}[r.shading]
        lines.append(f"lighting: {per}; kernel variant {plan.variant}")
    else:
        lines.append("lighting: none (this mode draws no lit color)")
    for bit, name in FEATURE_NAMES.items():
        if lit and not plan.has(bit):
            lines.append(f"  skipped: {name}")
    for i, (light, facts) in enumerate(zip(scene.lights, plan.lights)):
        kind = "local" if facts["local"] else "directional"
        terms = [t for t in ("ambient", "diffuse", "specular") if facts[t]]
        extra = [t for t in ("attenuated", "spot") if facts[t]]
        lines.append(f"light {i}: {kind} ({light.space} space), terms: {', '.join(terms) or 'none'}"
                     + (f"; {', '.join(extra)}" if extra else ""))
    if not scene.lights:
        lines.append("lights: none (color = emission + global ambient)")
    for i, obj in enumerate(scene.objects):
        mesh = obj.mesh.primitive or obj.mesh.path.name
        sides = "two-sided" if plan.two_sided else "one-sided"
        lines.append(f"object {i}: {mesh}, material {obj.material.name}, {sides}, "
                     f"{'smooth' if obj.smooth else 'faceted'} normals"
                     + (", vertex colors" if obj.vertex_colors else ""))
    lines.append("effects not in this release: shadows, textures, transparency")
    return "\n".join(lines)
