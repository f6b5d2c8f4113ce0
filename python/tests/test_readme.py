"""Every example of README.md reproduced from Python: the result's ``to_json()`` equals the CLI's
``--json`` document for the same input, byte for byte."""

import json
import os
import re

import pytest
import vibroimpact as vi
from conftest import ROOT

SDOF_FOCUS = json.loads((ROOT / "validation/states/sdof_focus_4_4.json").read_text())
SLOW = os.environ.get("VIBROIMPACT_SLOW") == "1"

# (the README's command line, the same input through the Python API)
EXAMPLES = [
    ("run validation/paper/fig07b.json", lambda: vi.run_scene("validation/paper/fig07b.json")),
    ("modes", lambda: vi.modes()),
    ("orbit --omega 6.3", lambda: vi.orbit(omega=6.3)),
    (
        "orbit --model sdof --omega 4.4 --mirror --transient 100 --initial validation/states/sdof_focus_4_4.json",
        lambda: vi.Model("sdof").orbit(omega=4.4, mirror=True, transient=100, initial=SDOF_FOCUS),
    ),
    ("orbit --model sdof --omega 4.4 --search", lambda: vi.Model("sdof").orbit(omega=4.4, search=True)),
    ("lyapunov --omega 6.515", lambda: vi.lyapunov(omega=6.515)),
    ("run validation/paper/fig13b.json", lambda: vi.run_scene("validation/paper/fig13b.json")),
    (
        "continue --model sdof --param omega --from 4.80 --to 4.40 --transient 3000 --switch 1",
        lambda: vi.Model("sdof").continuation(**{"param": "omega", "from": 4.8, "to": 4.4, "transient": 3000, "switch": 1}),
    ),
    (
        "run validation/continuation/sdof_flip_cascade.json",
        lambda: vi.run_scene("validation/continuation/sdof_flip_cascade.json"),
    ),
    (
        "curve --kind grazing --param omega --param2 sdof.beta --from2 0.5 --to2 0.2 --start 0.5 --search 0.3 --model sdof --steps 15",
        lambda: vi.Model("sdof").curve(
            curve="grazing", param="omega", param2="sdof.beta", from2=0.5, to2=0.2, start=0.5, search=0.3, steps=15
        ),
    ),
    (
        "random --band 0.2,8 --rms 0.015 --seed 3 --batch-factor 5",
        lambda: vi.random(spectrum={"kind": "band", "lo": 0.2, "hi": 8.0, "rms": 0.015}, seed=3, batch_factor=5),
    ),
    (
        "montecarlo --band 0.2,8 --rms 0.015 --seed 4 --samples 8 --vary contact.gap1=normal:1,0.05 --batch-factor 0.05 --transient-factor 0.5 --quiet",
        lambda: vi.montecarlo(
            spectrum={"kind": "band", "lo": 0.2, "hi": 8.0, "rms": 0.015},
            seed=4,
            samples=8,
            vary=[{"key": "contact.gap1", "dist": "normal", "mean": 1.0, "sd": 0.05}],
            batch_factor=0.05,
            transient_factor=0.5,
        ),
    ),
    (
        "simulate --omega 6.5 --periods 4 --set beam.elements=8 --set contact.node=4 --set contacts.1.node=8 --set contacts.1.gap_pos=-0.1 --set contacts.1.gap_neg=none",
        lambda: vi.Model(
            "beam",
            {"beam.elements": 8, "contact.node": 4, "contacts.1.node": 8, "contacts.1.gap_pos": -0.1, "contacts.1.gap_neg": "none"},
        ).simulate(omega=6.5, periods=4),
    ),
    ("orbit --model sdof --omega 2.0 --set contact.gap2=none", lambda: vi.Model("sdof", {"contact.gap2": None}).orbit(omega=2.0)),
    (
        "lyapunov --omega 6.3 --set beam.elements=8 --set contacts.1.node=8",
        lambda: vi.Model("beam", {"beam.elements": 8, "contacts.1.node": 8}).lyapunov(omega=6.3),
    ),
    ("run validation/rods/pwr17x17.json", lambda: vi.run_scene("validation/rods/pwr17x17.json")),
    (
        "simulate --omega 6.5 --periods 20 --set beam.elements=80 --set contact.node=80 "
        + " ".join(f"--set contacts.{k}.node={10 * k}" for k in range(1, 8))
        + " --set reduction.modes=8",
        lambda: vi.Model(
            "beam",
            {"beam.elements": 80, "contact.node": 80, **{f"contacts.{k}.node": 10 * k for k in range(1, 8)}, "reduction.modes": 8},
        ).simulate(omega=6.5, periods=20),
    ),
    (
        "basin --omega 5.407 --set beam.omega0=fe_fundamental --set force.node=4 --continue-from 5.45 --section time --grid 8 --max-iter 300",
        lambda: vi.Model("beam", {"beam.omega0": "fe_fundamental", "force.node": 4}).basin(
            omega=5.407, continue_from=5.45, section="time", grid=8, max_iter=300
        ),
    ),
]

# The README marks this one unchecked (45-56 s on 2 cores): run with VIBROIMPACT_SLOW=1.
SLOW_EXAMPLES = {"run validation/continuation/sdof_flip_cascade.json"}


def readme_commands():
    """The ``$ vibroimpact ...`` lines of README.md, continuation lines joined."""
    text = (ROOT / "README.md").read_text()
    text = re.sub(r"\\\n\s*", "", text)
    return [m.group(1).strip() for m in re.finditer(r"^\$ vibroimpact (.*)$", text, re.M)]


def test_every_readme_example_is_reproduced_here():
    assert sorted(readme_commands()) == sorted(c for c, _ in EXAMPLES)


@pytest.mark.parametrize("command,python", EXAMPLES, ids=[c[:60] for c, _ in EXAMPLES])
def test_readme_example_json_equals_the_cli(cli, command, python):
    if command in SLOW_EXAMPLES and not SLOW:
        pytest.skip("45-56 s on 2 cores; VIBROIMPACT_SLOW=1 runs it")
    expected = cli(*command.split(), "--json")
    got = python().to_json()
    assert got == expected
