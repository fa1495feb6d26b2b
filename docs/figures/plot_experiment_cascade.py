#!/usr/bin/env python3
"""Figure of docs/theory.md, "Section 5 experiment configuration": scenario 5.3 (attach 50 g at
20 s, detach at 65 s) in the experiment configuration, paper_experiment and robust presets.

Usage:
  build/default/src/cli/quadctl-sim run examples/scenarios/experiment_5_3_attach_detach.yaml \
      --quiet --out /tmp/cascade/paper
  build/default/src/cli/quadctl-sim run examples/scenarios/experiment_5_3_attach_detach.yaml \
      --quiet --set controller.position.preset=robust --out /tmp/cascade/robust
  python3 docs/figures/plot_experiment_cascade.py /tmp/cascade docs/figures
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path, every=5):
    keys = ("time", "x", "y", "z", "x_ref", "y_ref", "z_ref", "mass_hat", "mass", "phi", "theta")
    out = {k: [] for k in keys}
    with open(path) as f:
        for i, row in enumerate(csv.DictReader(f)):
            if i % every == 0:
                for k in keys:
                    out[k].append(float(row[k]))
    return out


def main(src, dst):
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, label in (("paper", "Section 5 gains, mass rate 0.6"), ("robust", "robust (default)")):
        d = read(f"{src}/{name}/log.csv")
        err = [1e3 * math.sqrt(sum((d[a + "_ref"][i] - d[a][i]) ** 2 for a in "xyz"))
               for i in range(len(d["time"]))]
        ax[0].plot(d["time"], err, lw=0.7, label=label)
        ax[1].plot(d["time"], d["mass_hat"], lw=1.0, label=label)
        ax[2].plot(d["time"], [math.degrees(max(abs(p), abs(t))) for p, t in zip(d["phi"], d["theta"])],
                   lw=0.7, label=label)
    ax[1].plot(d["time"], d["mass"], "k--", lw=1.0, label="true mass")
    ax[0].set_ylabel("|eta_d - eta| [mm]")
    ax[1].set_ylabel("mass estimate [kg]")
    ax[2].set_ylabel("max(|roll|, |pitch|) [deg]")
    ax[2].set_xlabel("t [s]")
    ax[0].set_title("Scenario 5.3 in the experiment configuration (mocap 100 Hz, 8.33 ms, 1 mm; IMU 1 kHz)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.axvline(20, color="grey", lw=0.5)
        a.axvline(65, color="grey", lw=0.5)
    ax[1].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{dst}/experiment_5_3_cascade.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
