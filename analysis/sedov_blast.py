"""The point blast per scheme and resolution (issue 21): shock radius error (mass density; the
scheme's own density in brackets), the error against the similarity solution sampled on the same
lattice and measured alike (shock_radius_sampled_error), escaped fraction, own-density L1, status.

    PYTHONPATH=. python -m analysis.sedov_blast [--sizes 32,64,128] [--dim 2] [--schemes ...] [overrides ...]

One run at a time on one thread, in-process; prints one JSON line per run and a markdown table
at the end.  The experiment's defaults (conf/experiment/sedov.yaml: conduction.alpha 1).
"""

import argparse
import json
import time

SCHEMES = {
    "ssph": ("scheme=ssph",),
    "disph": ("scheme=disph",),
    "zsph 0.5": ("scheme=zsph", "scheme.alpha=0.5"),
    "zsph 0.1": ("scheme=zsph", "scheme.alpha=0.1"),
    "vsph": ("scheme=vsph", "kernel=wendland_c2"),
}


def run(size, dim, extra, overrides):
    from sphflow.config import compose
    from sphflow.run import build, simulate

    t0 = time.time()
    cfg = compose(
        [
            "+experiment=sedov",
            f"scene.dim={dim}",
            f"scene.n_per_side={size}",
            "run.threads=1",
            "run.progress=false",
            *extra,
            *overrides,
        ]
    )
    result = simulate(build(cfg), progress=False)
    err = result.errors
    keys = (
        "shock_radius_error",
        "shock_radius_own_error",
        "shock_radius_sampled_error",
        "escaped_fraction",
        "l1_density",
    )
    values = {k: err.get(k, err.get(f"{k}_at_failure", float("nan"))) for k in keys}
    return {"status": result.status, "wall_s": round(time.time() - t0, 1), **{k: float(v) for k, v in values.items()}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="32,64,128")
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--schemes", default=",".join(SCHEMES))
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    import numba

    numba.set_num_threads(1)
    rows = []
    for size in [int(s) for s in args.sizes.split(",")]:
        for name in args.schemes.split(","):
            row = {"size": f"{size}^{args.dim}", "scheme": name, **run(size, args.dim, SCHEMES[name], args.overrides)}
            print(json.dumps(row), flush=True)
            rows.append(row)
    print(
        "\n| size | scheme | radius error (own) | against the sampled blast | escaped | L1 rho (own) | status |"
        "\n|---|---|---|---|---|---|---|"
    )
    for r in rows:
        print(
            f"| {r['size']} | {r['scheme']} | {100 * r['shock_radius_error']:+.1f}% ({100 * r['shock_radius_own_error']:+.1f}%) "
            f"| {100 * r['shock_radius_sampled_error']:+.1f}% | {100 * r['escaped_fraction']:.1f}% | {r['l1_density']:.3g} | {r['status'][:60]} |"
        )


if __name__ == "__main__":
    main()
