"""How the engine's numba loops are compiled and threaded.

- `specialised(maker, kid, dim, ...)`: a pair loop compiled for one kernel and dimension
  (closure constants that numba folds, each with its own disk-cache entry), so a run
  compiles and loads only the variants it uses.
- `calling(loop, **functions)`: a cached specialised loop that calls per-particle compiled
  functions through its globals, so that numba finds its cache entry again in a new process.
- `run_loop(fn, n, threshold, ...)`: below `threshold` particles a prange loop runs on one
  thread, since a fork/join costs more than such a loop (docs/engine.md, "threads").

- `CacheLock`: parallel processes that share numba's disk cache take turns per kernel variant,
  so that a cold cache's index is not corrupted and each variant is compiled once; and the
  cache key of sphflow's kernels carries a hash of every file with numba code, since numba
  does not see a change in a callee's file (`keyed_on_sources`).

Writes through a NamedTuple field inside a prange body are lost (numba issues #5872, #7135,
#10338), so every parallel loop either unpacks the arrays it writes before its prange or
calls a per-particle function that is not inlined at numba IR level (`per_particle`).
Such a call passes the index as `np.int64(i)`: numba types the prange body twice, once with
the index an int64 and once, in the parfor's gufunc, a uint64, and would compile the
per-particle function (the bulk of a variant's compile time) for each.
"""

import fcntl
import glob
import hashlib
import itertools
import os
import secrets
import time
import types

import numba
from numba.core import event as numba_event

# particles below which a loop runs on one thread: pair loops, per-particle loops, solves
PARALLEL_MIN_PAIRS = 4_000
PARALLEL_MIN_SIMPLE = 100_000
PARALLEL_MIN_SOLVE = 100_000

_COMPILED = {}

# the pair loops' compile options.  fastmath assumes no NaN, so numba's zero-division check
# (`x == 0`, which on x86 then reads only the zero flag) also fires on a NaN divisor and raised
# ZeroDivisionError mid-loop (zsph's NaN first Z on water | air); with numpy's error model a
# division gives inf or NaN, and the NaN checks between steps (sphflow.run) report it
FAST = {"fastmath": True, "error_model": "numpy", "cache": True}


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
    """Makes the processes that share a numba disk cache take turns per kernel variant.

    numba guards its cache index against threads, not processes: `IndexDataCacheFile.save`
    reads the index, takes the next free data-file number and writes the index back, so two
    processes compiling different specialisations of one function on a cold cache can both take
    number 1, and the surviving index maps one signature to the other's machine code (numba
    #4807; seen here as `SystemError: CPUDispatcher(...) returned a result with an exception
    set`).  A sweep's parallel jobs and `make test`'s workers share one cache.  So each process
    takes, in a lock file of the cache directory (POSIX record locks, one byte per slot):
    - the variant's slot (its index key: signature, target, code and closure hashes) from the
      cache lookup that misses until the compiled result is saved, so a second process that
      wants the same variant waits and loads it instead of compiling it again, while variants
      that differ compile side by side;
    - the index's slot around the index's read-modify-write.
    The listener on numba's compiler lock releases what a failed compile left held.  Two slots
    may share a byte (hash collision): the cost is a wait or a duplicate compile, never a wrong
    entry, since the index slot is taken in a range of its own."""

    INDEX_SLOTS = 1 << 28  # slots [0, 2^28) are variants', [2^28, 2^29) indexes'

    def __init__(self):
        self._files = {}  # cache directory -> open lock file (kept open: closing any fd of a
        # file drops the process's record locks on it)
        self._held = []  # (cache, sig, (file, slot)) of the variants this process compiles now
        self._depth = 0

    def _file(self, directory):
        f = self._files.get(directory)
        if f is None:
            try:
                os.makedirs(directory, exist_ok=True)  # as numba's locator does before a save
                f = open(os.path.join(directory, "sphflow-compile.lock"), "a")
            except OSError:  # an unwritable cache: numba will not save to it either
                return None
            self._files[directory] = f
        return f

    @staticmethod
    def _slot(text, base=0):
        return base + int(hashlib.sha256(text.encode()).hexdigest()[:7], 16)

    def take(self, directory, text, base=0):
        f = self._file(directory)
        if f is None:
            return None
        slot = self._slot(text, base)
        try:
            fcntl.lockf(f, fcntl.LOCK_EX, 1, slot)
        except OSError:  # a file system without record locks (some NFS): numba's behaviour
            return None
        return f, slot

    @staticmethod
    def give(held):
        if held is not None:
            try:
                fcntl.lockf(held[0], fcntl.LOCK_UN, 1, held[1])
            except OSError:
                pass

    # numba's Cache methods, wrapped (install()); all run under numba's compiler lock
    def load_overload(self, cache, sig, target_context, load):
        held = self.take(
            cache._cache_path, f"{cache._cache_file._index_name} {cache._index_key(sig, target_context.codegen())!r}"
        )
        data = load(cache, sig, target_context)
        if data is None and held is not None:
            self._held.append((cache, sig, held))  # compiled next, then saved: hold until then
        else:
            self.give(held)
        return data

    def save_overload(self, cache, sig, data, save):
        try:
            save(cache, sig, data)
        finally:
            for entry in [e for e in self._held if e[0] is cache and e[1] == sig]:
                self._held.remove(entry)
                self.give(entry[2])

    def save_index_entry(self, cache_file, key, data, save):
        held = self.take(cache_file._cache_path, cache_file._index_name, self.INDEX_SLOTS)
        try:
            save(cache_file, key, data)
        finally:
            self.give(held)

    def on_start(self, event):
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            while self._held:  # a compile that raised never saved
                self.give(self._held.pop()[2])

    def install(self):
        """Wrap numba's cache (where it has the methods this relies on; else leave it)."""
        from numba.core import caching

        cache, index = caching.Cache, caching.IndexDataCacheFile
        if not all(hasattr(cache, a) for a in ("load_overload", "save_overload", "_index_key")) or not hasattr(
            index, "save"
        ):
            return
        load, save, save_entry, index_key = cache.load_overload, cache.save_overload, index.save, cache._index_key
        digest = compiled_sources_digest()
        cache._index_key = lambda c, sig, codegen: keyed_on_sources(c, index_key(c, sig, codegen), digest)
        cache.load_overload = lambda c, sig, ctx: self.load_overload(c, sig, ctx, load)
        cache.save_overload = lambda c, sig, data: self.save_overload(c, sig, data, save)
        index.save = lambda f, key, data: self.save_index_entry(f, key, data, save_entry)
        numba_event.register("numba:compiler_lock", self)


def compiled_sources_digest(package=None):
    """A hash of the package's source files that hold numba code (engine, kernels, EOS, volume
    solvers, surface): what a cached sphflow kernel may have inlined from another file."""
    package = package or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(package, "**", "*.py"), recursive=True)):
        with open(path, "rb") as f:
            text = f.read()
        if b"numba" in text:
            digest.update(os.path.relpath(path, package).encode() + b"\0" + text)
    return digest.hexdigest()[:16]


def keyed_on_sources(cache, key, digest):
    """numba's index key, for sphflow's (and its tests') functions with `digest` appended.

    numba invalidates a cached function when its own file changes, not when a function it calls
    and inlines from another file does (numba's documented caching limitation): a loop in
    gather.py would keep the kernel of an old kernels.py.  With the digest in the key, any
    change to a file with numba code makes every sphflow kernel miss and compile afresh."""
    if getattr(cache._py_func, "__module__", "").startswith(("sphflow.", "tests.")):
        return (*key, digest)
    return key


def unique_ids_across_processes():
    """Start numba's function-id counter at a random 62-bit number in this process.

    numba names a compiled function `qualname$uid` in its machine code, with uid from a
    counter that every process starts at 1.  Two variants of one specialised loop
    (`specialised`: same qualname, other constants) compiled in two processes at the same
    count get the same symbol, and a process that loads both from the cache runs one
    variant's code for the other (numba #10486): seen here as the ssph Sedov blast 20% short
    after a vsph KHI run in the same process, both loaded from a cache that two test workers
    had filled.  With a random start the two processes' ids do not meet."""
    from numba.core import bytecode

    bytecode.FunctionIdentity._unique_ids = itertools.count(secrets.randbits(62))


unique_ids_across_processes()
CACHE_LOCK = CacheLock()
CACHE_LOCK.install()
