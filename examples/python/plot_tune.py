"""
Robust gain tuning at a small budget
====================================

:func:`fshv.tune` searches a controller's gains (optuna's CMA-ES here) for the best
statistic of a metric over Monte Carlo draws, the same draws in every trial, under
constraints; the best gains then run again on fresh draws to show any overfitting. The
budget here is tiny (8 trials of 4 runs of 10 s): the figure shows each trial's
objective and the best so far.
"""

import fshv

r = fshv.tune(
    fshv.Simulator(controller="state_feedback"),
    4,
    60.0,
    10.0,  # n_runs per trial, course_deg, duration (s)
    sea=fshv.SeaDistribution(hs=(0.5, 2.5), n_components=20),
    uncertainty=fshv.Uncertainty(),
    objective="p95:rms_heading_error_deg",
    constraints={"p95:max_delta_r_deg": 25.0},
    gains=["kp_sf", "kd_sf"],
    trials=8,
    seed=0,
)

# %%
# The simulator's own gains (trial 0), the tuned ones and the tuned ones on fresh draws:
print(r.summary())

# %%
fig = r.plot()
