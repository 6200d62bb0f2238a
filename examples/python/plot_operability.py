"""
The operability polar
=====================

:func:`fshv.operability` runs a small Monte Carlo batch for every significant wave height
and relative wave heading of a grid and counts the runs that meet every criterion. In the
polar plot head seas are up and starboard beam seas to the right; beam seas roll the
vessel most.
"""

import fshv

o = fshv.operability(
    fshv.Simulator(),
    hs=[1.0, 2.0, 3.0],
    wave_heading_deg=[0, 45, 90, 135, 180],
    criteria={"rms_roll_deg": 0.15, "max_heading_error_deg": 5.0},
    n_runs=4,
    course_deg=0.0,
    duration=10.0,
    n_components=20,
)

# %%
# The fraction of operable runs, rows Hs, columns the relative heading:
print(o.table())

# %%
fig = o.plot()
