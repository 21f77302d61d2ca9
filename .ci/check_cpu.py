"""Check that this process computes as a plain AVX2 machine would, before CI trusts it.

`.ci/run` exports the switches below for its emulated-CPU check; each one only asks a
library to pretend, so each is checked to have taken effect:

* numpy: ``NPY_DISABLE_CPU_FEATURES`` switches off every AVX-512 dispatch target;
* OpenBLAS (numpy's and scipy's own copies): ``OPENBLAS_CORETYPE=Haswell`` makes both
  report the Haswell kernels, whatever the CPU;
* numba: ``NUMBA_CPU_NAME=haswell`` with ``NUMBA_CPU_FEATURES=""`` makes LLVM compile
  for Haswell and its features only (no AVX-512);
* glibc's libm: ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX512F,...,-FMA`` makes it pick its
  plain variants of sin, exp, ... instead of the FMA ones: a grid of their values hashes
  differently from the same grid computed in a child process without the switch.

Exit status 1, naming the switch, if one did not take effect.
"""

from __future__ import annotations

import ctypes
import glob
import hashlib
import os
import subprocess
import sys

import numpy as np

WANT_OPENBLAS = "haswell"
WANT_NUMBA = "haswell"

FINGERPRINT = """
import hashlib, math
import numpy as np
x = np.linspace(-20.0, 20.0, 20001)
values = [f(v) for f in (math.sin, math.cos, math.exp, math.atan, math.tanh) for v in x]
print(hashlib.sha256(np.array(values).tobytes()).hexdigest())
"""


def numpy_avx512_off() -> str:
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    avx512 = [t for t in __cpu_dispatch__ if t == "X86_V4" or "AVX512" in t]
    on = [t for t in avx512 if __cpu_features__.get(t)]
    if on:
        raise SystemExit(f"numpy {np.__version__} still dispatches to the AVX-512 kernels {on}: "
                         "fix the names in NPY_DISABLE_CPU_FEATURES (numpy.show_runtime() lists them)")
    return f"numpy {np.__version__}: AVX-512 dispatch targets {', '.join(avx512)} off"


def openblas_cores() -> str:
    import scipy

    found = []
    for package, symbol in ((np, "scipy_openblas_get_corename64_"), (scipy, "scipy_openblas_get_corename")):
        libs = os.path.join(os.path.dirname(package.__file__), os.pardir, f"{package.__name__}.libs")
        paths = glob.glob(os.path.join(libs, "*openblas*"))
        if not paths:
            raise SystemExit(f"no OpenBLAS library found in {libs}: cannot check OPENBLAS_CORETYPE")
        corename = getattr(ctypes.CDLL(paths[0]), symbol)
        corename.restype = ctypes.c_char_p
        core = corename().decode()
        if core.lower() != WANT_OPENBLAS:
            raise SystemExit(f"{package.__name__}'s OpenBLAS runs its {core} kernels, not "
                             f"{WANT_OPENBLAS}: OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE')!r}")
        found.append(f"{package.__name__} {core}")
    return "OpenBLAS kernels: " + ", ".join(found)


def numba_target() -> str:
    import numba
    from numba.core.registry import cpu_target

    # numba takes the host's feature list unless NUMBA_CPU_FEATURES is set ("" = the
    # features of NUMBA_CPU_NAME), so the name alone would still allow AVX-512
    codegen = cpu_target.target_context.codegen()
    name, features = codegen._get_host_cpu_name(), codegen._tm_features
    if name.lower() != WANT_NUMBA or "+avx512" in features:
        raise SystemExit(f"numba compiles for {name} with features {features[:80]!r}..., not "
                         f"{WANT_NUMBA}: set NUMBA_CPU_NAME={WANT_NUMBA} and NUMBA_CPU_FEATURES=''")
    return f"numba {numba.__version__}: compiles for {name} with {features or 'its own'} features"


def libm_variants() -> str:
    if "-FMA" not in os.environ.get("GLIBC_TUNABLES", ""):
        raise SystemExit("GLIBC_TUNABLES does not mask FMA: glibc's libm would use its FMA variants")
    here = subprocess.run([sys.executable, "-c", FINGERPRINT], capture_output=True, text=True,
                          check=True).stdout
    env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
    native = subprocess.run([sys.executable, "-c", FINGERPRINT], capture_output=True, text=True,
                            check=True, env=env).stdout
    if here == native:
        raise SystemExit("glibc's libm computes the same bits with and without GLIBC_TUNABLES="
                         f"{os.environ['GLIBC_TUNABLES']}: the switch did not take effect")
    return f"glibc libm: plain variants (grid hash {here[:12]}, {native[:12]} without the switch)"


def main() -> int:
    for check in (numpy_avx512_off, openblas_cores, numba_target, libm_variants):
        print(check(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
