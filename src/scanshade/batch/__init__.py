"""Many images at once: the material table, parameter sweeps, lists of scenes.

The pieces: ``jobs`` (what to render, what is already up to date, and the
engines that render it: this process, a pool of spawned processes, or a
Dask cluster), ``sheet`` and ``font`` (labeled contact sheets), ``sweep``
and ``materials`` (the job lists of those commands), ``turntable``
(animated camera orbits) and ``command`` (the click commands). Nothing
here imports Numba at module level: worker processes must be able to set
their thread count before Numba is loaded.
"""
