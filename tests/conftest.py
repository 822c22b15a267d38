"""Suite-wide: report how much Numba compiled, so the kernel-variant budget stays visible.

A cold run (empty cache) compiles every kernel variant the tests ask for;
a warm run loads them from the disk cache and should report (nearly)
nothing. The budget is about 40 lighting variants and 3 minutes cold.
"""

import os
import sys
import time
from pathlib import Path

from numba.core import event

sys.path.insert(0, str(Path(__file__).parent / "raster"))   # rasterhelp, shared by raster and robust tests


class _CompileClock(event.Listener):
    """Top-level compilations only: nested callee compiles count in their caller's time."""

    def __init__(self):
        self.depth = 0
        self.started = 0.0
        self.count = 0
        self.seconds = 0.0
        self.per_kernel = {}   # name -> [compilations, seconds]

    def on_start(self, ev):
        if self.depth == 0:
            self.started = time.perf_counter()
        self.depth += 1

    def on_end(self, ev):
        self.depth -= 1
        if self.depth == 0:
            spent = time.perf_counter() - self.started
            self.count += 1
            self.seconds += spent
            name = getattr(ev.data.get("dispatcher"), "__qualname__", "?") if isinstance(ev.data, dict) else "?"
            entry = self.per_kernel.setdefault(name, [0, 0.0])
            entry[0] += 1
            entry[1] += spent


_clock = _CompileClock()
event.register("numba:compile", _clock)

# The commands run in this process say nothing of compiling: their tests read stderr whole, and
# which of them compiles first depends on the cache. tests/cli/test_compile_notice.py checks it.
from scanshade import compiletime  # noqa: E402

compiletime.quiet()

# Nor do they, or the commands the tests start, compile ahead in helper processes: which kernels a
# test compiles stays this process's own. tests/cli/test_compile_ahead.py checks the helper.
os.environ["SCANSHADE_COMPILE_AHEAD"] = "0"


def _lighting_variants():
    """The budget's count: variants of the plain path's two lighting kernels."""
    return sum(1 for kernel, _ in _variant_keys() if kernel in ("light_vertices", "shade_pixels"))


def pytest_terminal_summary(terminalreporter):
    terminalreporter.write_line(
        f"numba: {_clock.count} compilations in {_clock.seconds:.1f} s; "
        f"lighting kernel variants used: {_lighting_variants()}")
    costly = sorted(_clock.per_kernel.items(), key=lambda kv: -kv[1][1])[:8]
    if costly and _clock.seconds > 10.0:
        terminalreporter.write_line("numba: most compile time: " + ", ".join(
            f"{name} {n}x {seconds:.0f} s" for name, (n, seconds) in costly))


_variant_sources = {}


def _variant_keys():
    from scanshade.shading.variants import compiled_variants

    kernels = []
    for module, names in (("scanshade.shading.lighting", ("light_vertices",)),
                          ("scanshade.shading.pixels", ("shade_pixels",)),
                          ("scanshade.shading.terms", ("shade_fragments", "light_vertex_terms", "combine_terms"))):
        if module in sys.modules:
            kernels += [getattr(sys.modules[module], name) for name in names]
    return {(k.__name__, v) for k in kernels for v in compiled_variants(k)}


def pytest_runtest_teardown(item):
    """With SCANSHADE_VARIANT_REPORT=1, remember which test first needed each lighting variant."""
    import os

    if os.environ.get("SCANSHADE_VARIANT_REPORT") != "1":
        return
    for key in _variant_keys() - _variant_sources.keys():
        _variant_sources[key] = item.nodeid


def pytest_unconfigure(config):
    if _variant_sources:
        for (kernel, value), nodeid in sorted(_variant_sources.items(), key=lambda kv: kv[1]):
            print(f"variant {kernel} 0x{value:03x}: first needed by {nodeid}")
