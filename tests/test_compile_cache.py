"""numba's disk cache serves every kernel of a run in a new process (issue 18: two specialised
loops were compiled afresh in every process, ~2 CPU-s each), and the time numba spends
compiling or loading is recorded apart from the loop's rates."""

import os
import subprocess
import sys

from numba import njit

from sphflow.engine.jit import CompileClock

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# counts the compiles (cache misses) of a short Sod run with each scheme's 1D and 2D loops
COUNT_COMPILES = """
from numba.core import event
from sphflow.config import compose
from sphflow.run import build, simulate
missed = []
class Count(event.Listener):
    def on_start(self, e):
        missed.append(e.data["dispatcher"].py_func.__qualname__)
    def on_end(self, e):
        pass
with event.install_listener("numba:compile", Count()):
    for case in (["+experiment=sod", "scene.n_left=100"], ["+experiment=square", "scene.n_per_side=16"]):
        simulate(build(compose(case + ["run.progress=false", "run.max_steps=3"])), progress=False)
print("MISSED", sorted(set(missed)))
"""


def _missed():
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    done = subprocess.run(
        [sys.executable, "-c", COUNT_COMPILES], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return [ln for ln in done.stdout.splitlines() if ln.startswith("MISSED")][-1]


def test_a_second_process_compiles_nothing():
    _missed()  # fills the cache where it is cold
    assert _missed() == "MISSED []"


def test_the_compile_clock_sees_a_compile_and_not_a_call():
    @njit
    def fresh(x):  # not cached: compiled on the first call
        return x * x + 1.0

    with CompileClock() as first:
        fresh(2.0)
    with CompileClock() as again:
        fresh(3.0)
    assert first.cpu_s > 1e-3 and first.wall_s > 1e-3
    assert again.cpu_s == 0.0 and again.wall_s == 0.0


PROBE = """
import fcntl, sys
with open(sys.argv[1], "a") as f:
    try:
        fcntl.lockf(f, fcntl.LOCK_EX | fcntl.LOCK_NB, 1, int(sys.argv[2]))
    except OSError:
        print("held")
    else:
        print("free")
"""


def _probe(held):
    """What another process finds at a (lock file, slot) this process holds or held."""
    done = subprocess.run([sys.executable, "-c", PROBE, held[0].name, str(held[1])], capture_output=True, text=True)
    return done.stdout.strip()


def test_a_compile_holds_its_variants_slot_for_other_processes(tmp_path):
    """While numba compiles a cached function's variant that the cache lacks, the variant's slot
    of sphflow.engine.jit.CacheLock is held for every other process that shares the cache: it
    waits and loads the result instead of compiling it again or writing the index at the same
    time (numba #4807).  After the save the slot is free."""
    import importlib

    from numba.core import event

    from sphflow.engine.jit import CACHE_LOCK

    (tmp_path / "probe_kernel.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return 2.0 * x - 1.0\n"
    )
    sys.path.insert(0, str(tmp_path))
    try:
        module = importlib.import_module("probe_kernel")
    finally:
        sys.path.remove(str(tmp_path))
    during = []

    class Probe(event.Listener):
        def on_start(self, e):
            during.extend((held, _probe(held)) for *_, held in CACHE_LOCK._held)

        def on_end(self, e):
            pass

    with event.install_listener("numba:compile", Probe()):
        assert module.f(1.5) == 2.0
    assert [state for _, state in during] == ["held"]
    assert during[0][0][0].name.startswith(str(tmp_path / "__pycache__"))
    assert CACHE_LOCK._held == [] and _probe(during[0][0]) == "free"


def test_a_change_to_any_file_with_numba_code_makes_every_kernel_miss(tmp_path):
    """numba invalidates a cached function only when its own file changes; a sphflow kernel's
    cache key also carries compiled_sources_digest, a hash of every package file with numba
    code, so a loop does not keep a callee of an old version of another file."""
    import numpy as np

    from sphflow.engine import integrate, jit

    integrate.min_timestep(np.ones(3), np.ones(3), 0.3)  # any cached kernel
    fn = integrate.min_timestep
    key = fn._cache._index_key(fn.signatures[0], fn.targetctx.codegen())
    assert key[-1] == jit.compiled_sources_digest()
    package = tmp_path / "pkg"
    (package / "engine").mkdir(parents=True)
    (package / "engine" / "kernels.py").write_text("import numba\nX = 1\n")
    (package / "config.py").write_text("X = 1\n")
    before = jit.compiled_sources_digest(str(package))
    (package / "config.py").write_text("X = 2\n")  # no numba code: no new compile
    assert jit.compiled_sources_digest(str(package)) == before
    (package / "engine" / "kernels.py").write_text("import numba\nX = 2\n")
    assert jit.compiled_sources_digest(str(package)) != before


VARIANT = """
import sys
import sphflow.engine  # noqa: F401  (numba's function ids, engine.jit)
sys.path.insert(0, sys.argv[1])
import variant_kernel
names = []
for k in sys.argv[2:]:
    f = variant_kernel.make(float(k))
    assert f(1.0) == float(k)
    names.append(f.overloads[f.signatures[0]].fndesc.mangled_name)
print(" ".join(names))
"""


def test_variants_compiled_in_two_processes_keep_their_own_names(tmp_path):
    """Two variants of one specialised function (same qualname, other closure constants)
    compiled in two processes must not share a machine-code symbol: a process that loads both
    from the cache would run one for the other (numba #10486; measured 2026-12-18: the ssph
    Sedov blast 20% short after a vsph KHI run, their force loops' per-particle functions both
    named per_particle$52).  engine.jit starts numba's id counter at random per process."""
    (tmp_path / "variant_kernel.py").write_text(
        "from numba import njit\n\n\ndef make(k):\n    @njit(cache=True)\n    def f(x):\n        return x * k\n\n    return f\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def names(*ks):
        done = subprocess.run(
            [sys.executable, "-c", VARIANT, str(tmp_path), *ks], cwd=ROOT, env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout.split()

    first, second = names("2")[0], names("3")[0]  # each compiled at the same point of its process
    assert first != second
    assert names("2", "3") == [first, second]  # both loaded from the cache, each its own


def test_each_per_particle_function_is_compiled_once_per_variant(monkeypatch):
    """A prange body is typed with its index an int64 and, in the parfor's gufunc, a uint64; a
    per-particle function called with the bare index was compiled for both, twice the bulk of
    a variant's compile time (measured 2026-12-18, cold 1D Sod: 17 of 77 CPU-s).  The loops
    that call one are compiled afresh here, uncached, and must ask it for one signature."""
    import numba

    from sphflow.config import compose
    from sphflow.engine import force, gather, jit
    from sphflow.run import build

    fresh = {}
    specialised = jit.specialised

    def uncached(maker, *key):
        fn = specialised(maker, *key)
        # the gathers of both variants (1D listed, 2D scratch) and the 1D force loop: the 2D
        # force loop calls its per-particle function the same way (3 CPU-s more to compile)
        wanted = maker is gather._make_volume_sums or (maker is force._make_force_sums and key[1] == 1)
        if wanted:
            if (maker, key) not in fresh:  # the engine's options, without its disk cache
                fresh[maker, key] = numba.njit(parallel=True, **{**jit.FAST, "cache": False})(fn.py_func)
            fn = fresh[maker, key]
        return fn

    monkeypatch.setattr(jit, "specialised", uncached)
    for case in (["+experiment=sod", "scene.n_left=100"], ["+experiment=square", "scene.n_per_side=16"]):
        build(compose(case)).hydro.start()
    assert {maker for maker, _ in fresh} == {force._make_force_sums, gather._make_volume_sums}
    called = 0
    for fn in fresh.values():
        for name in ("one", "one_listed", "one_scratch"):
            callee = fn.py_func.__globals__.get(name)
            if callee is not None and callee.signatures:
                called += 1
                assert len(callee.signatures) == 1, (name, callee.signatures)
    assert called >= 3  # the force loop's, and the gather's listed (1D) and scratch (2D) ones
