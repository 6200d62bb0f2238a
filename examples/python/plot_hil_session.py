"""
A hardware-in-the-loop session over UDP
=======================================

:class:`fshv.hil.PlantServer` serves the simulated plant over UDP on loopback, lock-stepped
to its client: every sensor frame waits for the firmware's command. The firmware here is a
few lines of Python speaking the documented frames (:func:`fshv.hil.encode` and
:func:`fshv.hil.decode`): a deliberately crude proportional autopilot at the slow rate,
which sends δ_cmd every T_s while the server runs the configured fast loop. The server's
record holds every frame and command. The protocol, the pacing and the counters:
:doc:`/hil`.
"""

import socket

import matplotlib.pyplot as plt
import numpy as np

import fshv
from fshv.hil import DELTA_CMD, END, HELLO, PlantServer, decode, encode

course = np.radians(20.0)
sim = fshv.Simulator()
sea = fshv.Sea(1.0, 30, 20, seed=1)
with PlantServer(sim, 20.0, host="127.0.0.1", sea=sea, rate="slow") as server:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.settimeout(10.0)
        s.connect(server.address)
        s.send(encode(HELLO, 0))  # starts the session
        while True:
            kind, seq, (t, roll, yaw, p, r, *_flaps) = decode(s.recv(200))
            if kind == END:
                break
            # rudder towards the course, damped by the yaw rate; ailerons level the roll
            rudder = np.clip(0.6 * (yaw - course) + 1.5 * r, -0.3, 0.3)
            aileron = np.clip(-2.0 * roll - 0.5 * p, -0.3, 0.3)
            s.send(encode(DELTA_CMD, seq, (float(rudder), float(aileron))))
    report = server.wait(timeout=60.0)

# %%
# What the server counted (nothing lost on loopback):
print(report["steps"], "steps;", report["stopped"] or "ran to its end")
print({k: report["counters"][k] for k in ("frames_sent", "applied", "held", "lost")})

# %%
# The session as the plant saw it:
rec = report["record"]
frames = rec["sensors"]
fig, ax = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
ax[0].plot(frames[:, 0], np.degrees(frames[:, 2]))
ax[0].axhline(np.degrees(course), color="k", lw=0.5)
ax[0].set_ylabel("heading (°)")
ax[1].plot(frames[:, 0], np.degrees(frames[:, 1]))
ax[1].set_ylabel("roll (°)")
ax[2].plot(frames[1:, 0], np.degrees(rec["commands"]), label=["rudder", "aileron"])
ax[2].set_ylabel("δ_cmd (°)")
ax[2].set_xlabel("t (s)")
ax[2].legend()
fig.suptitle("a Python autopilot against the UDP plant server")
fig.tight_layout()
