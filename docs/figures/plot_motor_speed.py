#!/usr/bin/env python3
"""Figures of docs/theory.md, "Motor-speed input (Section 3.3)".

Usage:
  mkdir -p /tmp/motor_csv
  QUADCTL_MOTOR_CSV=/tmp/motor_csv build/default/tests/closed_loop/closed_loop_motor_speed_pickup_test
  python3 docs/figures/plot_motor_speed.py /tmp/motor_csv docs/figures
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main(src, dst):
    true_inertia = (3.2e-3, 3.2e-3, 5e-3)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, label in (("pickup_robust_x1.3", "robust"), ("pickup_paper_x1.3", "paper_simulation")):
        d = read(f"{src}/{name}.csv")
        ax[0].plot(d["t"], [1e3 * e for e in d["error"]], label=label)
        ax[1].plot(d["t"], d["mass"], label=label)
        if label == "paper_simulation":
            for i, axis in enumerate("xyz"):
                ax[2].plot(d["t"], [v / true_inertia[i] for v in d[f"inertia_{axis}"]],
                           label=f"{axis}: implied inertia / true")
    ax[0].set_ylabel("|e1| [mm]")
    ax[0].set_ylim(0, 40)
    ax[1].axhline(1.0, color="grey", lw=0.5)
    ax[1].axhline(1.2, color="grey", lw=0.5)
    ax[1].set_ylabel("m_F kF_true [kg]")
    ax[2].axhline(1.0, color="grey", lw=0.5)
    ax[2].set_ylabel("estimate / truth")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.legend(loc="best", fontsize=8)
        a.grid(alpha=0.3)
    fig.suptitle("Section 4 pick-up (0.2 kg at 10 s), kF, kM, d 30 % high in the controller")
    fig.tight_layout()
    fig.savefig(f"{dst}/motor_speed_pickup.png", dpi=110)

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, label in (("limit_hold", "hold saturated channels (default)"),
                        ("limit_plain", "plain laws")):
        d = read(f"{src}/{name}.csv")
        ax[0].plot(d["t"], d["mass"], label=label)
        ax[1].plot(d["t"], d["z_error"], label=label)
    hold = read(f"{src}/limit_hold.csv")
    for a in ax:
        a.fill_between(hold["t"], 0, 1, where=[s > 0 for s in hold["saturated"]],
                       transform=a.get_xaxis_transform(), color="red", alpha=0.1,
                       label="motors saturated (hold run)")
        a.axvspan(3.0, 5.0, ymin=0.97, ymax=1.0, color="black")
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
    ax[0].set_ylabel("m_F kF_true [kg]")
    ax[1].set_ylabel("z error [m]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle("Motor limit: 0.6 kg payload on during [3, 5] s needs more than max speed")
    fig.tight_layout()
    fig.savefig(f"{dst}/motor_speed_limit.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
