"""
Stability margins and the Bode diagram
======================================

:mod:`fshv.analysis` linearises the closed loop about straight running and hands it to
python-control (``pip install fshv[analysis]``): :func:`fshv.analysis.margins` gives the
gain, phase, delay and disk margins of the loops broken at the servo inputs, and
:func:`fshv.analysis.bode_figure` draws both broken loops for both controllers. The conventions: :doc:`/analysis`.
"""

import os
import tempfile

import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np

import fshv
from fshv import analysis

sim = fshv.Simulator()
print(analysis.margins(sim))

# %%
# The time scales of the two loops (numpy only):
ts = analysis.time_scales(simulator=sim)
print("fast poles (rad/s):", np.round(ts["fast_poles"].real, 1))
print("slow poles (rad/s):", np.round(ts["slow_poles"], 2))
print("separation min|fast| / max|slow|:", round(ts["separation"], 2))

# %%
# :func:`~fshv.analysis.bode_figure` writes an image file; shown here:
with tempfile.TemporaryDirectory() as tmp:
    path = analysis.bode_figure(os.path.join(tmp, "bode.png"), sim)
    image = mpimg.imread(path)
fig, ax = plt.subplots(figsize=(11, 7))
ax.imshow(image)
ax.set_axis_off()
fig.tight_layout()
