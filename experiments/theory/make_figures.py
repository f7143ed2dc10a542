"""Regenerate the thesis's theory figures 3-1 to 3-5 and 4-1 to 4-3 as PNGs.

    python experiments/theory/make_figures.py            # all figures
    python experiments/theory/make_figures.py 3-4 4-1    # some of them

Writes ``fig_3-1.png`` ... next to this script and prints the numbers quoted in README.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vhip_wbc import pendulum as pd  # noqa: E402
from vhip_wbc.exceptions import PendulumInputError  # noqa: E402
from vhip_wbc.pendulum import bangbang, dimensionless, flywheel  # noqa: E402
from vhip_wbc.pendulum import orbital_energy as oe  # noqa: E402

OUT = Path(__file__).resolve().parent
G, Z0, XD0 = 9.81, 1.0, 1.0
ROBOTS = [(1.0, "human $\\ddot z'_c=1$", "tab:green"), (0.5, "Atlas $\\ddot z'_c=1/2$", "tab:orange"),
          (0.25, "Valkyrie $\\ddot z'_c=1/4$", "tab:blue")]  # fmt: skip


def _save(fig, name: str) -> None:
    fig.tight_layout()
    fig.savefig(OUT / f"fig_{name}.png", dpi=110)
    plt.close(fig)
    print(f"wrote fig_{name}.png")


def _capture_cubic(x_cp: float, z_f: float):
    """Koolen's capture cubic (ẋ_f = 0) from x0 = −x_cp, or None if it is not admissible.

    Admissible: ẋ² > 0 on the way, z > 0 and unilateral contact z̈ ≥ −g (section 3-1).
    """
    try:
        traj = oe.cubic_trajectory(-x_cp, XD0, Z0, z_f=z_f)
    except PendulumInputError:
        return None
    x = np.linspace(-x_cp, -1e-4 * x_cp, 300)
    z = traj.height(x)
    if np.any(np.isnan(traj.horizontal_velocity(x))) or z.min() <= 0.0:
        return None
    if np.nanmin(traj.vertical_acceleration(x)) < -G:
        return None
    return x + x_cp, z  # drawn from the start at 0 to the final point x_cp


def fig_3_1() -> None:
    x_bal = pd.ballistic_touchdown(Z0, XD0)
    x_lip = pd.lip_capture_point(Z0, XD0)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.axvspan(0.0, x_bal, color="0.85", label="unilateral region $(0, x_{bal})$ (3-7)")
    for z_f in (1.0, 0.6, 0.3):  # lower final heights reach farther
        for x_cp in np.linspace(0.03, 0.99, 30) * x_bal:
            path = _capture_cubic(x_cp, z_f)
            if path is not None:
                ax.plot(*path, color="k", lw=0.5)
    ax.plot([x_lip], [Z0], "o", color="tab:red", label=f"LIPCP {x_lip:.3f} m")
    ax.plot([x_bal], [0.0], "s", color="k", label=f"$x_{{bal}}$ = {x_bal:.3f} m")
    ax.set(xlabel="x [m] (start at 0, final point above the base)", ylabel="z [m]", ylim=(0, 3.0),
           title="Fig. 3-1: unilateral contact constrained capture region")  # fmt: skip
    ax.legend(loc="upper right", fontsize=8)
    _save(fig, "3-1")


def fig_3_2() -> None:
    zmin, zmax = 0.7, 1.1
    b = pd.height_bounds(Z0, zmin, zmax, XD0)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.axvspan(0.0, b.ballistic, color="0.88", label="unilateral region (3-7)")
    ax.axvspan(b.zmax_bound, b.zmin_bound, color="0.6", label="height constrained region (Lemma 1)")
    finals = []
    for z_f in np.linspace(zmin, zmax, 9):
        for x_cp in np.linspace(0.02, 0.98, 60) * b.ballistic:
            path = _capture_cubic(x_cp, z_f)
            if path is None or path[1].min() < zmin or path[1].max() > zmax:
                continue
            finals.append(x_cp)
            ax.plot(*path, ":", color="k", lw=0.7)
    ax.axhline(zmin, color="tab:purple", lw=0.8, ls="--")
    ax.axhline(zmax, color="tab:purple", lw=0.8, ls="--", label="$z_{min}$, $z_{max}$")
    ax.plot([b.lip], [Z0], "o", color="tab:red", label="LIPCP")
    ax.set(xlabel="x [m]", ylabel="z [m]", ylim=(0.0, 1.4),
           title="Fig. 3-2: analytic capture regions, 0.7 < z < 1.1 m")  # fmt: skip
    ax.legend(loc="lower left", fontsize=8)
    _save(fig, "3-2")
    print(f"  bounds x_zmax={b.zmax_bound:.4f} lip={b.lip:.4f} x_zmin={b.zmin_bound:.4f} "
          f"x_bal={b.ballistic:.4f}; {len(finals)} orbital-energy cubics inside [0.7, 1.1], final "
          f"points {min(finals):.4f}..{max(finals):.4f} m")  # fmt: skip


def fig_3_3() -> None:
    dz = 0.065
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    zdds = [1.0, 2.4, 5.0, 9.81, 30.0, 100.0]
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(zdds)))
    for z_bound in (Z0 + dz, Z0 - dz):
        for zdd, color in zip(zdds, colors, strict=True):
            x_cp = pd.capture_position(Z0, z_bound, zdd, XD0)
            profile = pd.bangbang_profile(Z0, z_bound, zdd)
            path = bangbang.simulate(profile, -x_cp, XD0, duration_s=profile.t2 + 1.5, dt=2e-3)
            label = f"$\\ddot z_c$ = {zdd:g} m/s²" if z_bound > Z0 else None
            ax.plot(path["x"] + x_cp, path["z"], color=color, lw=1.2, label=label)
            ax.axvline(x_cp, color=color, ls="--", lw=0.7)
    b = pd.height_bounds(Z0, Z0 - dz, Z0 + dz, XD0)
    ax.axvline(b.zmax_bound, color="k", lw=1.5, label="height bounds (3-17, 3-24)")
    ax.axvline(b.zmin_bound, color="k", lw=1.5)
    ax.axvline(b.lip, color="tab:red", lw=1.0, ls=":", label="LIPCP")
    ax.set(xlabel="x [m] (start at 0)", ylabel="z [m]", xlim=(0.0, 0.36),
           title="Fig. 3-3: vertical force constrained capture, $\\delta z_{min}=\\delta z_{max}$=0.065 m")  # fmt: skip
    ax.legend(fontsize=7, loc="lower left")
    _save(fig, "3-3")


def fig_3_4() -> dict[str, float]:
    ratios = np.round(np.arange(0.60, 1.4001, 0.02), 4)
    ratios = ratios[np.abs(ratios - 1.0) > 1e-9]
    up, down = ratios[ratios > 1.0], ratios[ratios < 1.0]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 4.4), sharey=True)
    bound_x = np.array([dimensionless.bounds(0.5, r, 1.0).zmax_bound for r in up])
    bound_n = np.array([dimensionless.bounds(r, 1.5, 1.0).zmin_bound for r in down])
    for ax, invert in ((left, False), (right, True)):

        def t(v, invert=invert):
            return 1.0 / v if invert else v  # capture velocity for x'0 = 1 is 1/x'_cp

        ax.plot(t(bound_x), up, "k-", lw=1.6, label="height constrained bounds")
        ax.plot(t(bound_n), down, "k-", lw=1.6)
        for zdd, label, color in ROBOTS:
            x_up = np.array([dimensionless.capture_position(r, zdd) for r in up])
            x_dn = np.array([dimensionless.capture_position(r, zdd) for r in down])
            ax.plot(t(x_up), up, ".-", color=color, ms=3, label=label)
            ax.plot(t(x_dn), down, ".-", color=color, ms=3)
        ax.plot([1.0], [1.0], "o", color="tab:red", label="LIPCP [1, 1]")
        ax.axhline(1.0, color="0.7", lw=0.5)
    left.set(xlabel="capture position $x'_{cp}$ for $\\dot x'_0$ = 1", ylabel="$z'_{max}$ (>1) / $z'_{min}$ (<1)")
    right.set(xlabel="capture velocity $\\dot x'_0$ for $x'_0$ = 1")
    left.legend(fontsize=7)
    fig.suptitle("Fig. 3-4: dimensionless capture positions (left) and capture velocities (right)")
    _save(fig, "3-4")
    valk = dimensionless.capture_position(1.065, 0.25)
    atlas = dimensionless.capture_position(1.064, 0.5)
    numbers = {"valkyrie_x": valk, "atlas_x": atlas, "zmax_1065": dimensionless.bounds(0.5, 1.065).zmax_bound}
    print(f"  Valkyrie z''=1/4, z'max=1.065: x'={valk:.4f} ({(1 - valk) * 100:.2f} % closer), capture "
          f"velocity {1 / valk:.4f}; Atlas 1/2, 1.064: x'={atlas:.4f}; height bound at 1.065: "
          f"{numbers['zmax_1065']:.4f}")  # fmt: skip
    return numbers


def fig_3_5() -> None:
    dz = 0.065
    offsets = np.linspace(0.005, 0.15, 60)
    fig, ax = plt.subplots(figsize=(9.0, 4.4))
    for theta, ls in ((0.3, "-"), (0.6, "--")):
        eff = np.array([flywheel.average_cmp_offset(flywheel.BEAM_INERTIA_RATIO, theta, d) for d in offsets])
        ax.plot(offsets, 1.0 - eff, color="tab:gray", ls="-", lw=2 if theta == 0.3 else 1,
                label=f"LIP+flywheel, $\\theta_{{max}}$={theta} rad: first bound")  # fmt: skip
        ax.plot(offsets, 1.0 + eff, color="tab:gray", ls=":", lw=2 if theta == 0.3 else 1,
                label=f"LIP+flywheel, $\\theta_{{max}}$={theta} rad: second bound")  # fmt: skip
        del ls
    for zdd, label, color in ROBOTS:
        ax.axhline(dimensionless.capture_position(1 + dz, zdd), color=color, ls="-", label=f"VHIP {label}")
        ax.axhline(dimensionless.capture_position(1 - dz, zdd), color=color, ls=":")
    b = dimensionless.bounds(1 - dz, 1 + dz)
    ax.axhline(b.zmax_bound, color="k", lw=1.2, label="VHIP height bounds")
    ax.axhline(b.zmin_bound, color="k", lw=1.2, ls=":")
    ax.set(xlabel="$\\delta x'_{cmp,max}$", ylabel="capture position $x'_{cp}$ ($\\dot x'_0$=1)",
           title="Fig. 3-5: angular momentum vs vertical force, $\\delta z'$=0.065, $I'_y$=1/6")  # fmt: skip
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    _save(fig, "3-5")


def _cubic_plot(ax, traj, x_lo, x_hi, color, label):
    x_all = np.linspace(x_lo, x_hi, 400)
    x_used = np.linspace(traj.x0, x_hi, 300)
    ax.plot(x_all, traj.height(x_all), color=color, ls="--", lw=0.8)
    ax.plot(x_used, traj.height(x_used), color=color, lw=1.8, label=label)


def fig_4_1() -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for final, color in (("height", "tab:blue"), ("gradient", "tab:red")):
        traj = oe.height_constrained_trajectory(-0.25, XD0, Z0, 1.1, final=final)
        _cubic_plot(ax, traj, -0.5, 0.15, color, f"{final} row: $\\dot x_f$ = {traj.xd_f:.3f} m/s")
        print(f"  Algorithm 1 ({final} row): xd_f = {traj.xd_f:.4f} m/s after {traj.iterations} steps")
    literal = oe.height_constrained_trajectory(-0.25, XD0, Z0, 1.1, final="gradient", zd_f=1.1)
    print(f"  Algorithm 1 (gradient row read literally, f'(0) = z_f/xd_f): xd_f = {literal.xd_f:.4f}")
    ax.axhline(1.1, color="k", ls="-.", lw=1, label="$z_{max}$ = 1.1 m")
    ax.set(xlabel="x [m]", ylabel="z = f(x) [m]", ylim=(0.8, 1.3),
           title="Fig. 4-1: Algorithm 1, $x_0$=-0.25 m, $\\dot x_0$=1 m/s")  # fmt: skip
    ax.legend(fontsize=8)
    _save(fig, "4-1")


def fig_4_2() -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for x0, color in ((-0.25, "tab:blue"), (-0.35, "tab:red")):
        traj = oe.leg_length_constrained_trajectory(x0, 1.4, Z0, 1.15, 1.0)
        _cubic_plot(ax, traj, -0.5, 0.1, color, f"$x_0$={x0} m: $\\dot x_f$ = {traj.xd_f:.3f} m/s")
        x = np.linspace(x0, 0.0, 2001)
        print(f"  Algorithm 2 x0={x0}: xd_f = {traj.xd_f:.4f} m/s, max leg {traj.leg_length(x).max():.4f} m")
    angle = np.linspace(-np.pi / 2, np.pi / 2, 300)
    ax.plot(1.15 * np.sin(angle), 1.15 * np.cos(angle), "k-.", lw=1, label="$l_{max}$ = 1.15 m")
    ax.set(xlabel="x [m]", ylabel="z = f(x) [m]", xlim=(-0.5, 0.1), ylim=(0.8, 1.3),
           title="Fig. 4-2: Algorithm 2, $z_f$=1.0 m, $\\dot x_0$=1.4 m/s")  # fmt: skip
    ax.legend(fontsize=8)
    _save(fig, "4-2")


def fig_4_3() -> None:
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    for x0, color in ((-0.3, "tab:blue"), (-0.2, "tab:red")):
        traj = oe.cubic_trajectory(x0, XD0, Z0, z_f=Z0)
        x = np.linspace(x0, -1e-3, 400)
        top.plot(x, traj.height(x), color=color, label=f"$x_0$ = {x0} m")
        zdd = traj.vertical_acceleration(x) / G
        bottom.plot(x, zdd, color=color)
        print(f"  Koolen x0={x0}: peak z={traj.height(x).max():.3f} m, z''/g from {zdd[0]:.2f} to {zdd[-1]:.2f}")
    for zdd, label, color in ROBOTS:
        bottom.axhline(zdd, color=color, ls=":", lw=0.8, label=label)
    top.set(ylabel="z [m]", title="Fig. 4-3: capture cubics ($\\dot x_f$ = 0) and their $\\ddot z$")
    bottom.set(xlabel="x [m]", ylabel="$\\ddot z / g$")
    top.legend(fontsize=8)
    bottom.legend(fontsize=7)
    _save(fig, "4-3")


FIGURES = {"3-1": fig_3_1, "3-2": fig_3_2, "3-3": fig_3_3, "3-4": fig_3_4, "3-5": fig_3_5,
           "4-1": fig_4_1, "4-2": fig_4_2, "4-3": fig_4_3}  # fmt: skip


def main(names: list[str]) -> None:
    for name in names or list(FIGURES):
        FIGURES[name]()


if __name__ == "__main__":
    main(sys.argv[1:])
