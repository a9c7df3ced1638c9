"""analysis.step_breakdown: the per-stage timing of a step (it measures; it asserts no speed)."""
from analysis import step_breakdown
from sphflow.schemes.vsph import VolumeSPH


def test_breakdown_times_every_stage_and_puts_the_engine_back():
    correct = VolumeSPH.correct
    best = step_breakdown.main(["--size", "100", "--steps", "3", "--rounds", "1"])   # the README's, small
    assert set(best) == {"disph", "vsph/evolve"}
    stages = best["vsph/evolve"][1]
    assert {"vsph correct", "kernel_matrix", "redblack_sweeps", "volume_sums", "force_sums"} <= set(stages)
    assert "vsph correct" not in best["disph"][1]
    # the stages inside correct add up to no more than correct itself
    inner = sum(stages[k] for k in step_breakdown.INSIDE_CORRECT if k in stages)
    assert 0 < inner <= stages["vsph correct"]
    assert VolumeSPH.correct is correct                       # the wrappers are gone again
    assert "1.3 x disph allows" in step_breakdown.table(best, "vsph/evolve")
