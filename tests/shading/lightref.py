"""The contract's lighting equation in plain NumPy, and random lights and materials to feed it.

Independent of the kernels: the vertex kernel (test_lighting.py) and the
pixel kernel (test_pixels.py) are both measured against it.
"""

import math

import numpy as np

from scanshade.scene.model import Light, Material


def reference_color(n, p, mat, lights, view, global_ambient, local_viewer, phong_specular):
    """The contract's equation, written out once more in plain NumPy, per point."""
    amb, dif, spe = np.array(mat.ambient), np.array(mat.diffuse[:3]), np.array(mat.specular)
    c = np.array(mat.emission) + np.array(global_ambient) * amb
    v = -p / np.linalg.norm(p) if local_viewer else np.array([0.0, 0.0, 1.0])
    for light in lights:
        pos = np.array(light.position, float)
        d = np.array(light.spot_direction, float)
        if light.space == "world":
            pos, d = view @ pos, view[:3, :3] @ d
        if pos[3] == 0:
            s, atten = pos[:3] / np.linalg.norm(pos[:3]), 1.0
        else:
            to = pos[:3] - p
            dist = np.linalg.norm(to)
            s = to / dist
            kc, kl, kq = light.attenuation
            atten = 1.0 / (kc + kl * dist + kq * dist * dist)
        spot = 1.0
        if light.spot_cutoff != 180.0:
            cos_angle = -s @ (d / np.linalg.norm(d))
            spot = max(cos_angle, 0.0) ** light.spot_exponent if cos_angle >= math.cos(math.radians(light.spot_cutoff)) else 0.0
        ns = n @ s
        if phong_specular:
            cosine = (2 * ns * n - s) @ v
        else:
            h = (s + v) / np.linalg.norm(s + v)
            cosine = n @ h
        spec = max(cosine, 0.0) ** mat.shininess if ns > 0 else 0.0
        c = c + atten * spot * (np.array(light.ambient) * amb + np.array(light.diffuse) * dif * max(ns, 0.0)
                                + np.array(light.specular) * spe * spec)
    return np.clip(c, 0.0, 1.0)


def random_light(rng, spot=False):
    local = rng.random() < 0.5
    xyz = rng.normal(size=3) * 3
    space = str(rng.choice(["world", "eye"]))
    # a spot aims near the sample's center, (0, 0, -4) in eye space, so its cone sees some points
    target = np.array([0.0, 0.0, -4.0]) if space == "eye" else np.linalg.solve(VIEW, [0, 0, -4.0, 1])[:3]
    aim = target + rng.normal(size=3) * 0.5 - (xyz if local else 0.0)
    return Light(position=(*xyz, 1.0 if local else 0.0), space=space,
                 ambient=tuple(rng.random(3) * 0.3), diffuse=tuple(rng.random(3)), specular=tuple(rng.random(3)),
                 spot_direction=tuple(aim if spot else rng.normal(size=3)),
                 spot_cutoff=float(rng.uniform(10, 90)) if spot else 180.0,
                 spot_exponent=float(rng.uniform(0, 20)) if spot else 0.0,
                 attenuation=(float(rng.uniform(0.5, 1.5)), float(rng.uniform(0, 0.3)), float(rng.uniform(0, 0.1))))


def random_material(rng):
    return Material(ambient=tuple(rng.random(3) * 0.3), diffuse=tuple(rng.random(3) * 0.8),
                    specular=tuple(rng.random(3)), emission=tuple(rng.random(3) * 0.1),
                    shininess=float(rng.choice([0.0, 1.0, 12.8, 51.2, 128.0])))


VIEW = np.array([[0.8, 0.0, -0.6, 0.3], [0.0, 1.0, 0.0, -0.2], [0.6, 0.0, 0.8, -4.0], [0, 0, 0, 1.0]])
