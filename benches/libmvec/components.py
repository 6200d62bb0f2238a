"""Write the floor's sea and constants for ``wave_sums.c`` (run by ``run.sh``).

The sea of ``WaveField::floor_workload`` in ``examples/profile_run``: ITTC, Hs 1.5 m, 50
components towards 30°, seed 1, on fshv's default plant and wave geometry. One header
line ``n u0 kappa_r kappa_a d_s d_f y_f B00 B01 B10 B11``, then ``omega a mu eps`` per
component, every value to 17 significant digits.
"""

from __future__ import annotations

import sys

import fshv


def main() -> int:
    cfg = fshv.Simulator().config()
    v = cfg["plant_vessel"] or cfg["vessel"]
    g = cfg["wave_geometry"]
    c = fshv.Sea(1.5, direction_deg=30.0, n_components=50, seed=1).components()
    head = [
        v["u0"],
        g["kappa_r"],
        g["kappa_a"],
        g["d_s"],
        g["d_f"],
        g["y_f"],
        v["k_delta_r"],
        v["k_delta_a"],
        v["n_delta_r"],
        v["n_delta_a"],
    ]
    out = [" ".join([str(len(c["omega"]))] + [f"{x:.17g}" for x in head])]
    for row in zip(c["omega"], c["amplitude"], c["direction"], c["phase"]):
        out.append(" ".join(f"{float(x):.17g}" for x in row))
    sys.stdout.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
