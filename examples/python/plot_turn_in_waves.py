"""
A turn in waves
===============

A 60° course change in an irregular sea of significant wave height 1.5 m, waves
travelling towards 30°, 50 components (MODEL.md §8), with the paper's proposed
controller (RISE slow loop, disturbance-observer fast loop). The figure shows the
heading against its reference and command, the roll, the flap deflections and the
servo commands.
"""

import fshv

sim = fshv.Simulator()  # controller="rise_dob", the default gains
traj = sim.run(course_deg=60, duration=60, sea=fshv.Sea(1.5, 30, 50, seed=1))
print(traj)

# %%
# A few of the run's metrics (every name is in ``fshv.METRIC_NAMES``):
m = traj.metrics()
for name in ("rms_heading_error_deg", "max_roll_deg", "settling_time_s"):
    print(f"{name:24s} {m[name]:.4g}")

# %%
# The overview figure:
fig = traj.plot(title="60° turn, Hs = 1.5 m")
