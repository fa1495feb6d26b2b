#!/usr/bin/env python3
"""Linear analysis of the vertical loop of the adaptive backstepping controller around hover
(docs/theory.md, "Hover analysis"). Plain Python (no numpy): closed-loop poles from the cubic,
loop gain crossover and phase margin with the delay on the measured position and velocity.

Vertical error dynamics at hover with m_hat = m + delta, F = m_hat Fbar,
Fbar = g - a e - b e', a = 1 + k1 k2, b = k1 + k2, and delta' = -gamma g (e' + k1 e):
  characteristic polynomial  s^3 + b s^2 + (a + gamma g^2/m) s + gamma g^2 k1 / m.
Loop broken at the measurement (e, e' delayed by tau):
  L(s) = e^{-s tau} [ (a + b s)/s^2 + gamma g^2 (s + k1) / (m s^3) ].
"""
import cmath
import math

G = 9.8


def roots_cubic(c2, c1, c0):
    # Durand-Kerner for s^3 + c2 s^2 + c1 s + c0.
    r = [complex(0.4, 0.9) ** k for k in range(3)]
    for _ in range(500):
        r = [x - (x**3 + c2 * x**2 + c1 * x + c0) /
             math.prod((x - y) for j, y in enumerate(r) if y is not x) for x in r]
    return sorted(r, key=lambda z: z.real)


def loop(s, k1, k2, gamma, m):
    a, b = 1 + k1 * k2, k1 + k2
    return (a + b * s) / s**2 + gamma * G**2 * (s + k1) / (m * s**3)


def delay_margin(k1, k2, gamma, m):
    # Smallest tau at which some crossover |L(jw)| = 1 has phase + ... = -pi (mod 2 pi).
    best = math.inf
    ws = [10 ** (k / 2000.0) for k in range(-4000, 6000)]
    mags = [abs(loop(1j * w, k1, k2, gamma, m)) for w in ws]
    for i in range(len(ws) - 1):
        if (mags[i] - 1) * (mags[i + 1] - 1) <= 0:
            # bisection on |L| = 1
            lo, hi = ws[i], ws[i + 1]
            for _ in range(60):
                mid = math.sqrt(lo * hi)
                if (abs(loop(1j * lo, k1, k2, gamma, m)) - 1) * (abs(loop(1j * mid, k1, k2, gamma, m)) - 1) <= 0:
                    hi = mid
                else:
                    lo = mid
            w = math.sqrt(lo * hi)
            phase = cmath.phase(loop(1j * w, k1, k2, gamma, m))
            margin = phase + math.pi  # phase margin in (-pi, pi]
            while margin < 0:
                margin += 2 * math.pi
            best = min(best, margin / w)
    return best


def report(name, k1, k2, gamma, m=1.0):
    a, b = 1 + k1 * k2, k1 + k2
    poles = roots_cubic(b, a + gamma * G**2 / m, gamma * G**2 * k1 / m)
    desc = []
    for p in poles:
        if abs(p.imag) > 1e-9:
            if p.imag > 0:
                wn = abs(p)
                desc.append(f"{wn:.2f} rad/s at damping {-p.real / wn:.3f}")
        else:
            desc.append(f"{p.real:.2f}")
    tau = delay_margin(k1, k2, gamma, m)
    print(f"{name}: poles {', '.join(desc)}; delay margin {tau * 1e3:.1f} ms")


if __name__ == "__main__":
    report("Section 4 (k1z 5, k2z 2, gamma_m 1.5)", 5.0, 2.0, 1.5)
    report("Section 5 (k1z 2, k2z 5, gamma_m 1.5)", 2.0, 5.0, 1.5)
    report("robust (k1z 6, k2z 5, gamma_m 0.3)", 6.0, 5.0, 0.3)
    report("robust at 1.2 kg", 6.0, 5.0, 0.3, 1.2)
    report("horizontal x, Section 4 (k1 6.10, k2 0.90, no adaptation)", 6.10, 0.90, 0.0)
    report("horizontal y, Section 4 (k1 6.37, k2 0.63, no adaptation)", 6.37, 0.63, 0.0)
