"""How the engine's numba loops are compiled and threaded.

- `specialised(maker, kid, dim, ...)`: a pair loop compiled for one kernel and dimension
  (closure constants that numba folds, each with its own disk-cache entry), so a run
  compiles and loads only the variants it uses.
- `calling(loop, **functions)`: a cached specialised loop that calls per-particle compiled
  functions through its globals, so that numba finds its cache entry again in a new process.
- `run_loop(fn, n, threshold, ...)`: below `threshold` particles a prange loop runs on one
  thread, since a fork/join costs more than such a loop (docs/engine.md, "threads").

- `CacheLock`: numba's in-process compiler lock extended across processes (one file lock per
  cache directory), so that parallel jobs sharing a cold cache cannot corrupt its index.

Writes through a NamedTuple field inside a prange body are lost (numba issues #5872, #7135,
#10338), so every parallel loop either unpacks the arrays it writes before its prange or
calls a per-particle function that is not inlined at numba IR level (`per_particle`).
"""

import fcntl
import os
import tempfile
import threading
import time
import types

import numba
from numba.core import event as numba_event

# particles below which a loop runs on one thread: pair loops, per-particle loops, solves
PARALLEL_MIN_PAIRS = 4_000
PARALLEL_MIN_SIMPLE = 100_000
PARALLEL_MIN_SOLVE = 100_000

_COMPILED = {}


def run_loop(fn, n, threshold, *args):
    """fn(*args), on numba's threads only if n >= threshold (else with the thread count set
    to 1 for the call: the same compiled prange function, not a serial compile, which was
    6x slower)."""
    if n < threshold:
        threads = numba.get_num_threads()
        if threads > 1:
            numba.set_num_threads(1)
            try:
                return fn(*args)
            finally:
                numba.set_num_threads(threads)
    return fn(*args)


def calling(loop, **functions):
    """`loop` (a plain function) with `functions` (numba dispatchers) among its globals.

    A cached specialised loop must not hold a compiled function in its closure: numba keys a
    closure's disk cache on its pickled cells, and a dispatcher pickles with a random
    per-process uuid, so the loop would miss its cache in every new process and be compiled
    again (~2 CPU-s each, issue 18).  Called through a global, the per-particle function does
    not enter the key; the loop must then name every constant of its specialisation (which
    the closure cells do enter) so that two variants never share an entry."""
    scope = dict(loop.__globals__)
    scope.update(functions)
    bound = types.FunctionType(loop.__code__, scope, loop.__name__, loop.__defaults__, loop.__closure__)
    bound.__qualname__ = loop.__qualname__
    return bound


def specialised(maker, *key):
    """maker(*key), built once per process; numba compiles it or loads it from its cache."""
    fn = _COMPILED.get((maker, key))
    if fn is None:
        fn = _COMPILED[(maker, key)] = maker(*key)
    return fn


class CompileClock(numba_event.Listener):
    """Time spent compiling or loading compiled kernels from numba's disk cache while active
    (`with CompileClock() as clock: ...`; clock.cpu_s, clock.wall_s): the time under numba's
    compiler lock, outermost acquisitions only.  A run records it apart (`compile_time_s`) and
    keeps it out of its rates: a cold cache would otherwise show as a slow first run."""

    def __init__(self):
        self.cpu_s = 0.0
        self.wall_s = 0.0
        self._depth = 0
        self._start = (0.0, 0.0)
        self._scope = None

    def on_start(self, event):
        if self._depth == 0:
            self._start = (time.process_time(), time.perf_counter())
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            self.cpu_s += time.process_time() - self._start[0]
            self.wall_s += time.perf_counter() - self._start[1]

    def __enter__(self):
        self._scope = numba_event.install_listener("numba:compiler_lock", self)
        self._scope.__enter__()
        return self

    def __exit__(self, *exc):
        self._scope.__exit__(*exc)


class CacheLock(numba_event.Listener):
    """Holds an exclusive file lock while this process holds numba's compiler lock, i.e. while
    it loads a kernel from the disk cache or compiles and saves one.

    numba guards its cache index against threads, not processes: `IndexDataCacheFile.save`
    reads the index, takes the next free data-file number and writes the index back, so two
    processes compiling different specialisations of one function on a cold cache can both
    take number 1, and the surviving index maps one signature to the other's machine code
    (numba #4807).  A sweep's parallel jobs (joblib, dask workers) share one cache, and the
    symptom was `SystemError: CPUDispatcher(...) returned a result with an exception set`, or
    wrong numbers.  With the lock the jobs take turns: the second loads what the first
    compiled instead of compiling it again.  The lock file lives in the cache directory
    (NUMBA_CACHE_DIR, else the package's __pycache__), or in the temp directory where that is
    not writable, so processes sharing a cache share a lock."""

    def __init__(self, path):
        self.path = path
        self._depth = 0
        self._file = None
        self._mutex = threading.Lock()  # the start event fires before numba's RLock is taken

    def on_start(self, event):
        with self._mutex:
            if self._depth == 0:
                try:
                    self._file = open(self.path, "a")
                    fcntl.flock(self._file, fcntl.LOCK_EX)
                except OSError:  # no lock is no worse than numba alone
                    self._file = None
            self._depth += 1

    def on_end(self, event):
        with self._mutex:
            self._depth -= 1
            if self._depth == 0 and self._file is not None:
                fcntl.flock(self._file, fcntl.LOCK_UN)
                self._file.close()
                self._file = None


def cache_lock_path():
    """Where the processes that share this process's numba cache take their lock."""
    root = numba.config.CACHE_DIR or os.path.join(os.path.dirname(os.path.dirname(__file__)), "__pycache__")
    try:
        os.makedirs(root, exist_ok=True)
        if os.access(root, os.W_OK):
            return os.path.join(root, "sphflow-compile.lock")
    except OSError:
        pass
    return os.path.join(tempfile.gettempdir(), f"sphflow-compile-{os.getuid()}.lock")


CACHE_LOCK = CacheLock(cache_lock_path())
numba_event.register("numba:compiler_lock", CACHE_LOCK)
