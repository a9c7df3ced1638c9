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


def test_a_compile_holds_the_cross_process_cache_lock():
    """While numba compiles (or loads from its cache), sphflow.engine.jit.CacheLock holds the
    file lock that every process sharing the cache takes: a second process can neither load
    nor save an index entry then (numba #4807).  Probed from a second open file description,
    which flock treats as another holder."""
    import fcntl

    from numba.core import event

    from sphflow.engine.jit import CACHE_LOCK

    def probe():
        with open(CACHE_LOCK.path, "a") as other:
            try:
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return "held"
            fcntl.flock(other, fcntl.LOCK_UN)
            return "free"

    seen = []

    class Probe(event.Listener):
        def on_start(self, e):
            seen.append(probe())

        def on_end(self, e):
            pass

    @njit
    def fresh(x):
        return 2.0 * x - 1.0

    with event.install_listener("numba:compile", Probe()):
        fresh(1.5)
    assert seen == ["held"]
    assert probe() == "free"
