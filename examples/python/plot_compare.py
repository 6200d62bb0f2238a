"""
Comparing two controllers with confidence intervals
===================================================

:func:`fshv.compare` runs both controllers on the same draws and, per metric, bootstraps
a 95 % confidence interval of the paired difference (a − b). A claim "a is better"
holds when the interval excludes 0 on a's side. The forest plot shows each metric's
mean difference with its interval, as a percentage of b's mean. The statistics:
:doc:`/comparison`.
"""

import fshv

sea = fshv.SeaDistribution(hs=(0.5, 2.5), n_components=20)
c = fshv.compare(
    fshv.Simulator(controller="rise_dob"),
    fshv.Simulator(controller="state_feedback"),
    16,
    60.0,
    10.0,  # n_runs, course_deg, duration (s)
    sea=sea,
    uncertainty=fshv.Uncertainty(),
    seed=0,
    n_boot=499,
)

# %%
# One metric in detail, and its verdict:
p = c.paired["rms_roll_deg"]
print(f"mean a − b = {p.mean_diff:.4f}° in [{p.ci_low:.4f}, {p.ci_high:.4f}] (95 %)")
print(f"p = {p.p_value:.3g}, a better in {p.frac_a_better:.0%} of the pairs")
print("rise_dob rolls less:", c.verdict("rms_roll_deg"))

# %%
# Every metric at once:
fig = c.plot()
