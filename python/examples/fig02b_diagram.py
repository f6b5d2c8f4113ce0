"""Paper Fig. 2b: the brute-force bifurcation diagram of the default beam, impact velocity against
omega in [5.75, 8.25], each omega started from the previous final state (follow), drawn from the
returned arrays. ``--coarse`` runs 125 omegas with 400 transient and 100 kept iterates instead of
the scene's 500 / 800 / 200 (validation/paper/fig02b.json).

Usage: python fig02b_diagram.py [--coarse] [OUTDIR]   (default target/python-figures)
"""

import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import vibroimpact as vi  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
args = [a for a in sys.argv[1:] if a != "--coarse"]
coarse = "--coarse" in sys.argv[1:]
out = pathlib.Path(args[0] if args else ROOT / "target" / "python-figures")
out.mkdir(parents=True, exist_ok=True)

scene = ROOT / "validation/paper/fig02b.json"
if coarse:
    task = json.loads(scene.read_text())["task"]
    task.pop("kind")
    task.update(steps=125, transient=400, keep=100)
    diagram = vi.Model().diagram(**task)
else:
    diagram = vi.run_scene(str(scene))

omega, v = diagram.scatter("v")  # two flat float64 arrays

fig, ax = plt.subplots(figsize=(8, 4.5))
ax.plot(omega, v, ",", color="k", alpha=0.6)
ax.set_xlabel(r"$\omega = \Omega / \omega_0$")
ax.set_ylabel(r"impact velocity $v$ at the contact node")
ax.set_title("Fig. 2b: bifurcation diagram (default beam, followed upward)" + (" [coarse]" if coarse else ""))
fig.tight_layout()
name = "fig02b-coarse.png" if coarse else "fig02b.png"
fig.savefig(out / name, dpi=120)
print(f"wrote {out / name}: {len(diagram.points['param'])} omegas, {len(v)} points")
