"""Settings for every pytest run in this repository (tests/, kit/, lessons/).

NumPy picks, when it is imported, the fastest kernels this CPU has for its
float64 functions (exp, sin, cos, tanh, arctan2, ...).  Its AVX-512 kernels
round some results one unit in the last place differently from its AVX2 and
baseline ones, and a run is a long chain of such results, so the maps and
digests that tests/ record bit for bit would depend on the CPU.  The tests
therefore run NumPy without its AVX-512 (X86_V4) kernels, the same results
on every x86-64 machine; set NPY_DISABLE_CPU_FEATURES yourself (even to "")
to run them otherwise.  This must happen before NumPy is first imported.
"""

import os
import sys

#: NumPy's dispatch targets at and above AVX-512 (x86-64-v4).
AVX512 = "X86_V4 AVX512_ICL AVX512_SPR"

if "numpy" not in sys.modules:
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", AVX512)
