"""
The realistic plant: flap limits, sensors, spreading and turn limits
====================================================================

The ideal plant of the paper against a realistic one (:doc:`/realistic`): the flaps'
stops and rate limits (:meth:`fshv.FlapLimits.typical`), noisy, quantised and delayed
sensors (:meth:`fshv.Sensors.typical`), a short-crested ``cos2`` sea, and the reference
limited to MODEL.md §16's turn rate and acceleration, the controllers clamped so as not
to wind up against the stops.
"""

import matplotlib.pyplot as plt
import numpy as np

import fshv

limits = fshv.FlapLimits.typical()
ideal = fshv.Simulator()
realistic = fshv.Simulator(
    plant_limits=limits,
    sensors=fshv.Sensors.typical(),
    delta_max=limits.delta_max,  # the controllers know where the stops are
    u_max=1.0,
    **fshv.DEFAULTS["turn_limits_typical"],  # ≤ 5°/s, ≤ 2°/s² (MODEL.md §16)
)
a = ideal.run(60, 60, sea=fshv.Sea(1.5, 30, 50, seed=1), seed=0)
b = realistic.run(60, 60, sea=fshv.Sea(1.5, 30, 50, seed=1, spreading="cos2"), seed=0)

# %%
# The same metrics on both plants:
ma, mb = a.metrics(), b.metrics()
for name in ("rms_heading_error_deg", "rms_roll_deg", "settling_time_s", "rate_limit_fraction_r"):
    print(f"{name:24s} ideal {ma[name]:8.4g}   realistic {mb[name]:8.4g}")

# %%
# Both runs on the same axes: the sensors' noise shows in the flap deflections, the
# turn limits in a slower reference.
fig, ax = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
for traj, label in ((a, "ideal"), (b, "realistic")):
    ax[0].plot(traj.t, np.degrees(traj.yaw - traj.yaw_ref), label=label)
    ax[1].plot(traj.t, np.degrees(traj.roll), label=label)
    ax[2].plot(traj.t, np.degrees(traj.delta[:, 0]), label=label, lw=0.8)
ax[0].set_ylabel("ψ − ψ_d (°)")
ax[1].set_ylabel("roll (°)")
ax[2].set_ylabel("rudder δ_R (°)")
ax[2].set_xlabel("t (s)")
ax[0].legend()
fig.suptitle("60° turn, Hs = 1.5 m: ideal and realistic plant")
fig.tight_layout()
