"""Paper Fig. 7b: the period-one branch of the default beam on the time section, omega 6.0 -> 6.6
by pseudo-arclength through its two folds (validation/paper/fig07b.json), drawn from the returned
arrays: the impact velocity at the contact node against omega = Omega / omega0, stable points
solid, unstable dotted, the located bifurcations marked.

Usage: python fig07b_branch.py [OUTDIR]   (default target/python-figures)
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import vibroimpact as vi  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target" / "python-figures")
out.mkdir(parents=True, exist_ok=True)

branch = vi.run_scene(str(ROOT / "validation/paper/fig07b.json"))
pts = branch.points
omega = branch.param  # float64 (n,)
v = pts["section_velocities"]  # float64 (n, k) when every point has k impacts, else a list
v1 = np.array([np.max(np.abs(x)) for x in v]) if isinstance(v, list) else np.max(np.abs(v), axis=1)
stable = branch.stable  # bool (n,)

fig, ax = plt.subplots(figsize=(7, 4.5))
ax.plot(np.where(stable, omega, np.nan), np.where(stable, v1, np.nan), "k-", lw=1.2, label="stable")
ax.plot(np.where(~stable, omega, np.nan), np.where(~stable, v1, np.nan), "k:", lw=1.0, label="unstable")
for i, b in enumerate(branch.bifurcations):
    ax.axvline(b["param"], color="tab:red", lw=0.6, alpha=0.6, label="located bifurcations" if i == 0 else None)
ax.set_xlabel(r"$\omega = \Omega / \omega_0$")
ax.set_ylabel(r"largest impact velocity $|dx/d\tau|$ (units of $X_0 \omega_0$)")
ax.set_title("Fig. 7b: period-one branch on $\\Sigma_t$ (default beam)")
ax.legend(loc="lower left")
fig.tight_layout()
fig.savefig(out / "fig07b.png", dpi=120)
print(f"wrote {out / 'fig07b.png'}: {len(omega)} points, {len(branch.bifurcations)} bifurcations")
