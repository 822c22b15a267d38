"""The effects a scene may ask for: shadows, textures, transparency.

Each module is a thin Python layer over module-level Numba kernels, and
each runs only when the effect plan (shading/plan.py) has its bit: a scene
that asks for none of them never reaches this package.
"""
