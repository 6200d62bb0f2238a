"""
A durable Monte Carlo batch, resumed
====================================

With ``store=PATH`` (``pip install fshv[store]``: pyarrow) :func:`fshv.monte_carlo` writes
every finished chunk to ``PATH`` as a Parquet part file, durably. Calling the same batch
again runs only the runs the store lacks: here a first call stops at 40 runs (as if it had
been interrupted), and the second, asking for 120, runs only the 80 new ones and returns
the whole batch, bitwise equal to a batch run in one go. The store's layout and its
resume rules: :doc:`/montecarlo`.
"""

import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import fshv

tmp = tempfile.TemporaryDirectory()
path = os.path.join(tmp.name, "mc_store")
sea = fshv.SeaDistribution(hs=(0.5, 2.5), n_components=20)
kw = dict(sea=sea, seed=3, store=path, chunk_size=20, progress=False)

first = fshv.monte_carlo(40, 60, 20, **kw)
print(sorted(f for f in os.listdir(path) if f.endswith(".parquet")))

# %%
# The batch grown to 120 runs: the 40 stored runs are read back, 80 run now.
whole = fshv.monte_carlo(120, 60, 20, **kw)
stored = fshv.MonteCarloResult.load(path)
print(len(whole), "runs;", stored.missing, "missing from the store")

one_go = fshv.monte_carlo(120, 60, 20, sea=sea, seed=3, progress=False)
name = "rms_heading_error_deg"
print("bitwise equal to one batch:", np.array_equal(whole.metrics[name], one_go.metrics[name]))

# %%
# The stored runs against the drawn wave height:
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(stored.params["hs"][:40], stored.metrics[name][:40], "o", label="first call")
ax.plot(stored.params["hs"][40:], stored.metrics[name][40:], ".", label="resumed")
ax.set_xlabel("Hs (m)")
ax.set_ylabel("rms heading error (°)")
ax.legend()
fig.tight_layout()
tmp.cleanup()
