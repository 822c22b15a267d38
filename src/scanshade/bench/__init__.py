"""What accuracy costs in time: flat, Gouraud and Phong against an exact reference.

A shading mode's error only means something against the picture the
lighting equation gives on the true surface, so the benchmark never
compares one of our modes with another. ``reference`` casts one ray per
pixel center at the exact primitive (sphere, plane, torus analytically; the
teapot's bicubic patches by Newton iteration) and lights the exact point
with the renderer's own equation; ``metrics`` measures a render against it,
interior and silhouette apart; ``run`` times the renders and gathers the
results; ``plot`` draws time against error; ``command`` is
``scanshade bench``.

Nothing is imported here eagerly: ``scanshade --help`` loads
``bench.command``, and must not pay for NumPy and Numba.
"""

__all__ = ["BenchError", "Reference", "compare", "reference_image", "run_bench"]


def __getattr__(name):
    if name in ("BenchError", "Reference", "reference_image"):
        from scanshade.bench import reference

        return getattr(reference, name)
    if name == "compare":
        from scanshade.bench.metrics import compare

        return compare
    if name == "run_bench":
        from scanshade.bench.run import run_bench

        return run_bench
    raise AttributeError(f"module 'scanshade.bench' has no attribute {name!r}")
