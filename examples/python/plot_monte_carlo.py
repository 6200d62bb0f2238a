"""
Monte Carlo: both controllers on the same draws
===============================================

:func:`fshv.monte_carlo` runs a batch of course changes, each in a sea and with a plant
drawn for that run; the run's draws depend on the seed and the run's index alone, so the
two controllers below meet the same seas and plants (common random numbers). The
histograms (top) and empirical distribution functions (bottom) are
:meth:`fshv.MonteCarloResult.plot`'s.
"""

import fshv

draws = dict(
    sea=fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0, 360), n_components=20),
    uncertainty=fshv.Uncertainty(vessel=0.2, servo=0.1),
    seed=0,
)
rise = fshv.monte_carlo(
    60, 60, 30, **draws, simulator=fshv.Simulator(controller="rise_dob"), progress=False
)
base = fshv.monte_carlo(
    60, 60, 30, **draws, simulator=fshv.Simulator(controller="state_feedback"), progress=False
)

# %%
# Each metric's mean, standard deviation and percentiles over the batch:
for res in (rise, base):
    s = res.summary()["rms_heading_error_deg"]
    print(f"{res.controller:15s} rms heading error: {s}")
print("diverged:", rise.n_diverged, base.n_diverged)

# %%
# Histograms and ECDFs of the main metrics, both controllers on the same axes:
fig = rise.plot(others=[base])
