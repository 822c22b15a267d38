"""The bounds-checked pass must really check: an out-of-range index raises IndexError."""

import os
import subprocess
import sys

import numpy as np
from numba import njit

PROBE = """
import numpy as np
from numba import njit

@njit
def poke(a, i):
    return a[i]

try:
    poke(np.zeros(3), 5)
except IndexError:
    print("checked")
else:
    print("unchecked")
"""


def test_numba_boundscheck_setting_is_honoured():
    if os.environ.get("NUMBA_BOUNDSCHECK") == "1":
        @njit
        def poke(a, i):
            return a[i]
        try:
            poke(np.zeros(3), 5)
        except IndexError:
            return
        raise AssertionError("NUMBA_BOUNDSCHECK=1 but an out-of-range index did not raise")
    env = dict(os.environ, NUMBA_BOUNDSCHECK="1")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "checked"
