"""Calling a kernel variant: one argument made a compile-time constant.

The lighting kernels take the effect plan's feature bits as a Numba
literal (`literally(features)`), so each plan compiles its own machine
code with the switched-off terms absent. Called the ordinary way, Numba
first types such an argument as a plain int64 on every call and only then
retries with the literal, which costs a full type inference (about a
second) per call. Here the literal signature is built once, compiled or
loaded from the disk cache once, and its entry point called directly:
a few microseconds per call.
"""

from __future__ import annotations

import numba
from numba.core import types


def call_variant(kernel, literal_index: int, *args):
    """kernel(*args), with args[literal_index] (an int) compiled in as a constant."""
    signature = tuple(types.literal(int(a)) if i == literal_index else numba.typeof(a) for i, a in enumerate(args))
    compiled = kernel.overloads.get(signature)
    if compiled is None:
        kernel.compile(signature)           # from the disk cache when it is there
        compiled = kernel.overloads[signature]
    return compiled.entry_point(*args)


def compiled_variants(kernel) -> list[int]:
    """The literal values a kernel has been specialized on in this process."""
    found = []
    for signature in kernel.signatures:
        for t in signature:
            if isinstance(t, types.IntegerLiteral):
                found.append(t.literal_value)
    return sorted(set(found))
