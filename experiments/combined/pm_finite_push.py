"""The VHIP point mass under the thesis's push (0.15 s, constant force), not an impulse.

Chapter 3's capture positions (Eq. 3-17, the force-constrained bang-bang of Eqs. 3-29 to 3-31)
assume an instantaneous push: the CoM starts at the base with ẋ0 and the CoP already on the
edge. The robot is pushed for 0.15 s from rest while its CoP travels to the edge through the ICP
law. This integrates the point mass of Eq. (2-6) with that push:

    ẍ = (x − r_cop)(g + z̈)/z + F/m (0 after the push),  r_cop = clamp(ξ_r + k_ξ (ξ − ξ_r)) (Eq. 2-12)

with the CoM starting ``D`` behind the polygon's front edge, and finds by bisection the
largest normalized impulse i = F T/m that is captured (the CoM comes to rest behind the edge)
for: constant height (LIP, the ``default``), the bang-bang of section 5-1 fired ``tb`` after the
push's onset (exact switch, α = 1: the apex is z_max; then held at z_max), and the height
bound's motion (Eq. 3-9/3-10: an impulsive vertical velocity √(2 g δz) at ``tb``, ballistic to
z_max, then held). Gains are against the LIP of the same push.

    python experiments/combined/pm_finite_push.py [--D 0.12] [--z-max 1.065] [--zdd-c 2.4]
"""

from __future__ import annotations

import argparse
import math

G = 9.81


def captured(i: float, mode: str, tb: float, D: float, T: float, z0: float, zmax: float,
             zddc: float, k_xi: float, dt: float = 5e-4, t_end: float = 3.0) -> bool:
    """One point-mass trial (x relative to the front edge; the CoM's reference at −D)."""
    x, xd, z, zd = -D, 0.0, z0, 0.0
    a_push = i / T
    phase = 0  # 0 before the fire, 1 rise (bang up / ballistic), 2 bang down, 3 held
    t = 0.0
    while t < t_end:
        xi = x + xd / math.sqrt(G / z)
        r = min(-D + k_xi * (xi + D), 0.0)  # clamped on the front edge (the heel is far)
        u = 0.0
        if mode == "bang" and t >= tb and phase < 3:
            if phase == 0:
                phase = 1
            if phase == 1 and z + zd * abs(zd) / (2.0 * zddc) >= zmax:
                phase = 2
            if phase == 2 and zd <= 0.0:
                phase, zd = 3, 0.0
            u = zddc if phase == 1 else (-zddc if phase == 2 else 0.0)
        elif mode == "bound" and t >= tb and phase < 3:
            if phase == 0:  # Eq. (3-9), (3-10): the leg's impulse along CoP → CoM
                dzd = math.sqrt(2.0 * G * (zmax - z))
                xd += (x - r) / z * dzd
                zd, phase = dzd, 1
            u = -G  # ballistic: no ground force
            if zd <= 0.0:
                phase, zd, z, u = 3, 0.0, zmax, 0.0
        xdd = (x - r) * (G + u) / z + (a_push if t < T else 0.0)
        x += xd * dt
        xd += xdd * dt
        z += zd * dt
        zd += u * dt
        t += dt
        if x > 0.05:
            return False
    return xd < 0.05 and x < 0.0


def max_impulse(mode: str, tb: float, **kw) -> float:
    lo, hi = 0.05, 1.0
    for _ in range(30):
        m = 0.5 * (lo + hi)
        if captured(m, mode, tb, **kw):
            lo = m
        else:
            hi = m
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--D", type=float, default=0.12, help="CoM behind the front edge at rest [m]")
    ap.add_argument("--T", type=float, default=0.15, help="push duration [s]")
    ap.add_argument("--z0", type=float, default=1.0)
    ap.add_argument("--z-max", type=float, default=1.065)
    ap.add_argument("--zdd-c", type=float, default=2.4)
    ap.add_argument("--k-xi", type=float, default=2.0)
    a = ap.parse_args()
    kw = dict(D=a.D, T=a.T, z0=a.z0, zmax=a.z_max, zddc=a.zdd_c, k_xi=a.k_xi)
    lip = max_impulse("lip", 0.0, **kw)
    print(f"D {a.D} m, push {a.T} s, z0 {a.z0} m, z_max {a.z_max} m, z̈_c {a.zdd_c} m/s²: LIP {lip:.4f} m/s")
    for tb in (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.15):
        b, h = max_impulse("bang", tb, **kw), max_impulse("bound", tb, **kw)
        print(f"fire {tb:.2f} s after the onset: bang-bang {b:.4f} ({(b / lip - 1) * 100:+.2f} %), "
              f"impulsive rise {h:.4f} ({(h / lip - 1) * 100:+.2f} %)")


if __name__ == "__main__":
    main()
