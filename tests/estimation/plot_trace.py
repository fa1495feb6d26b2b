#!/usr/bin/env python3
"""Plot the estimator trace written by estimation_test (docs/estimation.md figure).

    QUADCTL_ESTIMATION_TRACE=/tmp/trace.csv ./build/default/tests/estimation/estimation_test \
        --gtest_filter='*DelayCompensation*'
    /usr/bin/python3 tests/estimation/plot_trace.py /tmp/trace.csv docs/estimation-delay.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(source, target):
    with open(source, newline="") as handle:
        rows = list(csv.DictReader(handle))
    t = [float(r["t"]) for r in rows]
    col = {k: [float(r[k]) for r in rows] for k in rows[0] if k != "t"}
    cases = [("compensated", "Kalman filter, delay compensated", "C0"),
             ("naive", "Kalman filter, not compensated", "C1"),
             ("filtered_difference", "filtered difference (20 ms)", "C2")]
    fig, (ax_v, ax_ev, ax_p) = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    ax_v.plot(t, col["v_true"], "k", lw=2.0, label="truth")
    for key, label, colour in cases:
        ax_v.plot(t, col["v_" + key], colour, lw=1.0, label=label)
        ax_ev.plot(t, [1e3 * (a - b) for a, b in zip(col["v_" + key], col["v_true"])], colour,
                   lw=1.0, label=label)
        ax_p.plot(t, [1e3 * (a - b) for a, b in zip(col["p_" + key], col["p_true"])], colour,
                  lw=1.0, label=label)
    ax_v.set_ylabel("x velocity [m/s]")
    ax_v.legend(loc="best", fontsize=8)
    ax_ev.set_ylabel("x velocity error [mm/s]")
    ax_p.set_ylabel("x position error [mm]")
    ax_p.set_xlabel("time [s]")
    for axis in (ax_v, ax_ev, ax_p):
        axis.grid(True, alpha=0.3)
    fig.suptitle("Motion capture 100 Hz, 8.33 ms delay, 1 mm noise (synthetic truth, seed 1)")
    fig.tight_layout()
    fig.savefig(target, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
