"""The numba SPH engine: kernels, sorted cell list, shared gather loops, KDK step.

Threads.  sphflow's parallelism is numba's (prange gather loops, `run.threads`); two thread
pools of other libraries are tamed here, before they start:

- numba's OpenMP threading layer lets idle worker threads spin (GOMP's default) between
  parallel regions.  On a shared machine that burns a core while the other thread waits for
  its time slice: measured on 2 busy cores, the 2D square test (28,672 particles, 2 threads)
  took 45 ms of CPU per step spinning against 24 ms with passive waiting (1 thread: 23.5 ms).
  So the engine asks for passive waiting unless the user chose otherwise; it must be set
  before the OpenMP library loads, i.e. before the first parallel numba call.
- BLAS (OpenBLAS under numpy/scipy) threads its level-1 calls above ~1e4 elements.  The
  Krylov solves outside numba (zsph's Newton correction, surface=harmonic, pyamg) are chains
  of short dots and axpys, and on shared cores each threaded dot waited milliseconds: zsph on
  Sod with 14,400 particles took 145 ms per step, 7.8 ms with one BLAS thread.  So BLAS gets
  one thread unless OPENBLAS_NUM_THREADS / MKL_NUM_THREADS / OMP_NUM_THREADS is set: by
  environment before numpy loads, and through threadpoolctl if numpy is already loaded.

numba's disk cache is shared by a sweep's parallel jobs; `jit.CacheLock` (registered on import
of the engine, before any kernel is called) makes them take turns with it.
"""

import os
import sys

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

if not any(os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["MKL_NUM_THREADS"] = "1"
    if "numpy" in sys.modules:  # loaded already (a notebook, a test runner): limit it now
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")

from . import jit  # noqa: E402,F401  (registers the cross-process cache lock)
