"""A receptance criterion for the reduced model's `m`, tried against the eigenfrequency one of
`reduction.tolerance` and not kept (docs/supports.md, "Tried and not kept: a receptance
criterion").

The sites stay physical coordinates of a Craig-Bampton model and every contact acts on them
alone, so a reduced model whose site receptance is exact is exact in every contact state. For
each model this prints, per `m` and band `w_b`, the largest relative (Frobenius) error over
`(0, w_b]` (400 frequencies; open state and stiffest state, every site's stiffer face engaged)
of the receptance from unit site forces and the force's shape to the site displacements,
`(K - w^2 M + i w C)^-1`, reduced against full, both from `vibroimpact export`.

    python3 validation/reduction/receptance_criterion.py BIN CASE BANDS MODES

BIN the vibroimpact binary; CASE `rod80x8` (80 elements, 8 two-sided sites at nodes 10 k),
`tip16` (16 elements, the site at the tip) or `pwr28` (the PWR rod of validation/rods on 28
elements, its sites at nodes 4 (k + 1)); BANDS and MODES comma lists. Needs numpy.
"""

import json
import pathlib
import subprocess
import sys

import numpy as np


def case_sets(case):
    if case == "rod80x8":
        sets = ["beam.elements=80", "contact.node=80"]
        sets += [f"contacts.{k}.node={10 * k}" for k in range(1, 8)]
        return sets
    if case == "tip16":
        return ["beam.elements=16", "contact.node=16"]
    if case == "pwr28":
        scene = pathlib.Path(__file__).resolve().parents[1] / "rods" / "pwr17x17.json"
        with open(scene) as f:
            model = json.load(f)["model"]
        sets = [f"beam.{k}={v}" for k, v in model["beam"].items() if k != "elements"]
        sets += ["beam.elements=28", f"gravity={model['gravity']}"]
        sets += [f"force.{k}={v}" for k, v in model["force"].items()]
        sets += [f"contact.{k}={v}" for k, v in model["contact"].items() if k != "node"]
        sets += ["contact.node=4"]
        for k, site in enumerate(model["contacts"]):
            for key, v in site.items():
                sets.append(f"contacts.{k}.{key}={4 * (k + 1) if key == 'node' else v}")
        return sets
    raise SystemExit(f"unknown case {case}: rod80x8, tip16 or pwr28")


def export(binary, sets):
    args = [binary, "export"]
    for s in sets:
        args += ["--set", s]
    d = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    m, c, k = (np.array(d[key]) for key in ("mass", "damping", "stiffness"))
    f = np.array(d["force"])
    if "contact_dof" in d:
        return m, c, k, f, [d["contact_dof"]], np.array([d["contact_stiffness"]])
    sites = [s["dof"] for s in d["sites"]]
    stiff = [max((s.get(side) or {}).get("stiffness", 0.0) for side in ("pos", "neg")) for s in d["sites"]]
    return m, c, k, f, sites, np.array(stiff)


def receptance(model, w, engaged):
    m, c, k, f, sites, kc = model
    k = k.copy()
    if engaged:
        for j, s in enumerate(sites):
            k[s, s] += kc[j]
    rhs = np.zeros((len(m), len(sites) + 1))
    for j, s in enumerate(sites):
        rhs[s, j] = 1.0
    rhs[:, -1] = f
    return np.linalg.solve(k - w * w * m + 1j * w * c, rhs)[sites, :]


def criterion(full, reduced, band, points=400):
    worst = 0.0
    for engaged in (False, True):
        for w in np.linspace(band / points, band, points):
            a, b = receptance(full, w, engaged), receptance(reduced, w, engaged)
            worst = max(worst, np.linalg.norm(b - a) / np.linalg.norm(a))
    return worst


def main():
    binary, case, bands, modes = sys.argv[1:5]
    bands = [float(b) for b in bands.split(",")]
    sets = case_sets(case)
    full = export(binary, sets)
    print("residuals m " + " ".join(f"w_b={b:g}" for b in bands))
    for residuals in ("true", "false"):
        for m in (int(x) for x in modes.split(",")):
            red = export(binary, sets + [f"reduction.modes={m}", f"reduction.residuals={residuals}"])
            print(residuals, m, " ".join(f"{criterion(full, red, b):.2e}" for b in bands), flush=True)


if __name__ == "__main__":
    main()
