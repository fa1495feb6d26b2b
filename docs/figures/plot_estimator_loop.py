#!/usr/bin/env python3
"""Figure of docs/estimation.md, "Closed loop": the Section 4 pick-up on realistic sensing.

Tracking error (true position minus reference), the error of the position and velocity the
controller was given (estimate minus truth) and the mass estimate, from a quadctl-sim log.

Usage:
  build/default/src/cli/quadctl-sim run examples/scenarios/paper_pickup_realistic_sensing.yaml \
      --out /tmp/realistic --quiet
  /usr/bin/python3 docs/figures/plot_estimator_loop.py /tmp/realistic/log.csv \
      docs/figures/estimator_in_loop.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path, keys):
    out = {k: [] for k in keys}
    with open(path) as f:
        for row in csv.DictReader(f):
            for k in keys:
                out[k].append(float(row[k]))
    return out


def main(src, dst):
    axes = ("x", "y", "z")
    keys = ["time", "phase", "mass_hat", "mass"]
    for a in axes:
        keys += [a, a + "_ref", a + "_meas", "v" + a, "v" + a + "_meas"]
    d = read(src, keys)
    t = d["time"]
    events = [t[i] for i in range(1, len(t)) if d["phase"][i] != d["phase"][i - 1]]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for a in axes:
        ax[0].plot(t, [1e3 * (p - r) for p, r in zip(d[a], d[a + "_ref"])], lw=0.8, label=a)
        ax[1].plot(t, [1e3 * (m - p) for m, p in zip(d[a + "_meas"], d[a])], lw=0.6, label=a)
        ax[2].plot(t, [1e3 * (m - v) for m, v in zip(d["v" + a + "_meas"], d["v" + a])], lw=0.6,
                   label=a)
    ax[3].plot(t, d["mass_hat"], label="estimate")
    ax[3].plot(t, d["mass"], "k--", label="true")
    ax[0].set_ylabel("tracking error\n(true - ref) [mm]")
    ax[1].set_ylabel("position estimate\nerror [mm]")
    ax[2].set_ylabel("velocity estimate\nerror [mm/s]")
    ax[3].set_ylabel("mass [kg]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8, ncol=3)
        for e in events:
            a.axvline(e, color="grey", ls=":")
    fig.suptitle("Section 4 pick-up on motion capture (100 Hz, 8.33 ms, 1 mm) + IMU (1 kHz),\n"
                 "position and velocity from the delay-compensated estimator, default preset")
    fig.tight_layout()
    fig.savefig(dst, dpi=90)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
