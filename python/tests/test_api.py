"""The Python surface: array dtypes and shapes, the two exception types with the CLI's messages,
scenes run from Python equal to ``run SCENE --json``, no file written unless asked, Ctrl-C."""

import json
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import vibroimpact as vi
from conftest import ROOT

def test_orbit_arrays_have_documented_dtypes_and_shapes():
    r = vi.orbit(omega=6.3)
    ndof = vi.export().data["ndof"]
    assert r.x.dtype == np.float64 and r.x.shape == (ndof,)
    assert r.v.dtype == np.float64 and r.v.shape == (ndof,)
    assert r.multipliers.dtype == np.complex128 and r.multipliers.shape == (2 * ndof,)
    doc = json.loads(r.to_json())
    assert np.array_equal(r.multipliers.real, [m[0] for m in doc["multipliers"]])
    assert np.array_equal(r.multipliers.imag, [m[1] for m in doc["multipliers"]])


def test_export_matrices_are_square_float64():
    e = vi.export()
    n = e.data["ndof"]
    for a in (e.M, e.C, e.K):
        assert a.dtype == np.float64 and a.shape == (n, n)
        assert np.array_equal(a, a.T)
    assert e.f.dtype == np.float64 and e.f.shape == (n,)


def test_modes_are_float64_vectors():
    m = vi.modes()
    assert m.frequencies_rad_s.dtype == np.float64 and m.frequencies_rad_s.ndim == 1
    assert m.data["elements"] == 4 and isinstance(m.data["elements"], int)


def test_simulate_event_table_columns():
    s = vi.simulate(omega=6.5, periods=20)
    ev = s.events
    doc = json.loads(s.to_json())
    n = len(doc["events"])
    assert n > 0
    assert ev["tau"].dtype == np.float64 and ev["tau"].shape == (n,)
    assert ev["site"].dtype == np.int64 and ev["site"].shape == (n,)
    assert ev["v"].dtype == np.float64 and ev["x"].dtype == np.float64
    assert list(ev["kind"]) == [e["kind"] for e in doc["events"]]
    assert np.array_equal(ev["tau"], [e["tau"] for e in doc["events"]])
    assert np.all(np.diff(ev["tau"]) >= 0)
    assert s.final_x.shape == (vi.export().data["ndof"],)


def test_continuation_points_as_arrays():
    r = vi.run_scene("validation/paper/fig07b.json")
    doc = json.loads(r.to_json())
    n = len(doc["points"])
    assert r.param.dtype == np.float64 and r.param.shape == (n,)
    assert r.stable.dtype == np.bool_ and r.stable.shape == (n,)
    assert r.points["impacts"].dtype == np.int64
    assert r.multipliers.dtype == np.complex128 and r.multipliers.shape == (n, 20)
    assert r.points["tests"]["fold"].shape == (n,)
    assert [b["kind"] for b in r.bifurcations] == [b["kind"] for b in doc["bifurcations"]]


def test_diagram_points_and_scatter():
    r = vi.diagram(**{"from": 5.75, "to": 8.25, "steps": 10, "transient": 50, "keep": 8, "follow": True})
    p, v = r.scatter()
    assert p.dtype == np.float64 and p.shape == v.shape
    assert r.points["param"].shape == (10,)
    assert r.points["index"].dtype == np.int64


def test_bad_input_is_a_value_error_with_the_cli_message(cli):
    with pytest.raises(vi.BadInput) as e:
        vi.orbit(omega=-1.0)
    assert isinstance(e.value, ValueError)
    stderr = cli("orbit", "--omega=-1", expect_rc=2)
    assert stderr == f"error: {e.value}\n"


def test_bad_model_key_names_the_key():
    with pytest.raises(vi.BadInput, match="unknown key `contact.gap9`"):
        vi.Model("beam", {"contact.gap9": 1.0})
    with pytest.raises(vi.BadInput, match="beam.elements"):
        vi.Model("beam", {"beam.elements": 0})


def test_unknown_task_field_is_bad_input():
    with pytest.raises(vi.BadInput, match="unknown field `omegax`"):
        vi.orbit(omegax=6.3)


def test_numerical_failure_is_a_runtime_error_with_the_cli_message(cli):
    # Newton from rest without a transient in the chaotic band does not converge (docs/bad-input.md).
    stderr = cli("orbit", "--omega", "6.515", "--transient", "0", expect_rc=3)
    with pytest.raises(vi.NumericalFailure) as e:
        vi.orbit(omega=6.515, transient=0)
    assert isinstance(e.value, RuntimeError)
    assert stderr == f"error: numerical failure: {e.value}\n"


SCENES = [
    "validation/paper/fig03.json",  # trajectory
    "validation/paper/fig06.json",  # psd
    "validation/paper/fig19a.json",  # manifold
    "validation/paper/fig05a.json",  # simulate
    "validation/paper/fig13b.json",  # wear
    "validation/slurm/cases/map.json",  # map
    "validation/regress/fixtures/calibrate-small.json",  # calibrate
]


def without_seconds(doc):
    def drop(v):
        if isinstance(v, dict):
            return {k: drop(x) for k, x in v.items() if k != "seconds"}
        if isinstance(v, list):
            return [drop(x) for x in v]
        return v

    return json.dumps(drop(json.loads(doc)))


@pytest.mark.parametrize("scene", SCENES)
def test_scene_from_python_equals_run_scene_json(cli, tmp_path, scene):
    # A copy in a temporary directory: the CLI writes the scene's figures next to it.
    copy = tmp_path / "cli" / "scene.json"
    copy.parent.mkdir()
    shutil.copy(ROOT / scene, copy)
    expected = cli("run", str(copy), "--json")
    py = tmp_path / "py" / "scene.json"
    py.parent.mkdir()
    shutil.copy(ROOT / scene, py)
    m = vi.Model.from_scene(str(py))
    assert m.scene_task["kind"] == json.loads(copy.read_text())["task"]["kind"]
    got = m.run_scene_task().to_json()
    if m.scene_task["kind"] == "calibrate":
        # The calibration's document holds its wall time (`seconds`): equal but for it.
        got, expected = without_seconds(got), without_seconds(expected)
    assert got == expected
    # Nothing written by the Python API unless asked.
    assert [p.name for p in py.parent.iterdir()] == ["scene.json"]


def test_write_true_writes_the_task_outputs(tmp_path):
    svg = tmp_path / "branch.svg"
    r = vi.Model("sdof").continuation(
        **{"param": "omega", "from": 4.8, "to": 4.4, "transient": 3000, "svg": str(svg)}, write=True
    )
    assert r.written == [str(svg)] and svg.read_text().startswith("<svg")


def test_fixed_stops_switch_from_python_equals_the_cli(cli):
    keys = {"base.amplitude": 0.3, "base.fixed_stops": True}
    m = vi.Model("sdof", keys)
    assert json.loads(m.to_json())["base"] == {"amplitude": 0.3, "fixed_stops": True}
    doc = json.loads(m.export().to_json())
    assert doc["base_sin"] == [-0.3 * doc["damping"][0][0]]
    sets = ["--model", "sdof", "--set", "base.amplitude=0.3", "--set", "base.fixed_stops=true"]
    got = json.loads(m.simulate(omega=1.3, periods=20).to_json())
    want = json.loads(cli("simulate", "--omega", "1.3", "--periods", "20", "--json", *sets))
    assert got == want
    with pytest.raises(vi.BadInput, match="base.fixed_stops"):
        vi.Model("sdof", {"base.fixed_stops": "yes"})


def test_random_base_with_fixed_stops_from_python_equals_the_cli(cli):
    keys = {"base.amplitude": 1e-3, "base.fixed_stops": True, "force.amplitude": 0}
    band = {"kind": "band", "lo": 1.0, "hi": 8.0, "rms": 1.0}
    got = json.loads(vi.Model("beam", keys).random(spectrum=band, seed=2, batch_factor=5).to_json())
    sets = ["--set", "base.amplitude=1e-3", "--set", "base.fixed_stops=true", "--set", "force.amplitude=0"]
    want = json.loads(cli("random", "--band", "1,8", "--rms", "1", "--seed", "2", "--batch-factor", "5", "--json", *sets))
    assert got == want
    with pytest.raises(vi.BadInput, match="spectrum.lo"):
        vi.Model("beam", keys).random(spectrum={**band, "lo": 0.0}, seed=2, batch_factor=5)


def test_model_keys_match_the_cli_set():
    m = vi.Model("beam", {"contact.gap1": 1.2, "contacts.1.node": 2})
    cfg = json.loads(m.to_json())
    assert cfg["contact"]["gap1"] == 1.2
    assert "contact.gap1" in vi.valid_keys()
    assert m.with_keys({"contact.gap1": 1.3}).to_json() != m.to_json()


def _many_sites(elements, sites):
    """A beam with two-sided sites (gaps 0.05) at nodes 4, 8, ...: it enters many states."""
    sets = {"beam.elements": elements}
    for k in range(sites):
        sets[f"contacts.{k}.node"] = 4 * k + 4
        sets[f"contacts.{k}.gap_pos"] = 0.05
        sets[f"contacts.{k}.gap_neg"] = 0.05
    return vi.Model("beam", sets)


def test_the_table_bound_is_checked_and_changes_no_result():
    m = _many_sites(16, 4)
    default = m.simulate(omega=6.5, periods=3).to_json()
    for bad in (0, 15, 16385, -1):
        with pytest.raises(vi.BadInput, match="16..=16384"):
            vi.set_table_memory(bad)
    vi.set_table_memory(16)
    try:
        assert m.simulate(omega=6.5, periods=3).to_json() == default
    finally:
        vi.set_table_memory(None)


def test_table_rebuilds_count_the_bounds_cost_and_name_the_bound_that_holds_them():
    m = _many_sites(32, 8)
    before, _ = vi.table_rebuilds()
    vi.set_table_memory(16)
    try:
        small = m.simulate(omega=6.5, periods=30).to_json()
    finally:
        vi.set_table_memory(None)
    rebuilt, need = vi.table_rebuilds()
    # Measured from the CLI: 1614 rebuilds, 192 MiB for every state entered.
    assert rebuilt - before > 100 and need > 16
    vi.set_table_memory(need + need // 8)
    try:
        assert m.simulate(omega=6.5, periods=30).to_json() == small
        assert vi.table_rebuilds()[0] == rebuilt
    finally:
        vi.set_table_memory(None)


def test_a_task_takes_its_share_of_the_tables_until_a_bound_is_set():
    # The 48-element beam with eight sites at nodes 6, 12, ..., 48 over 60 periods enters
    # states whose tables need 475 MiB (measured from the CLI): `simulate` runs one integrator,
    # whose share is 2 GiB, so nothing is rebuilt; under the library's 256 MiB it rebuilds.
    sets = {"beam.elements": 48}
    for k in range(8):
        sets[f"contacts.{k}.node"] = 6 * k + 6
        sets[f"contacts.{k}.gap_pos"] = 0.05
        sets[f"contacts.{k}.gap_neg"] = 0.05
    m = vi.Model("beam", sets)
    vi.set_table_memory(None)
    before, _ = vi.table_rebuilds()
    share = m.simulate(omega=6.5, periods=60).to_json()
    assert vi.table_rebuilds()[0] == before
    vi.set_table_memory(256)
    try:
        assert m.simulate(omega=6.5, periods=60).to_json() == share
        assert vi.table_rebuilds()[0] - before > 100
    finally:
        vi.set_table_memory(None)


CTRL_C = """
import sys, time, vibroimpact as vi
print("started", flush=True)
t0 = time.monotonic()
try:
    vi.diagram(**{"from": 5.75, "to": 8.25, "steps": 40000, "transient": 1000, "keep": 200})
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(0)
print("finished", flush=True)
"""


def test_ctrl_c_raises_keyboard_interrupt_within_a_second():
    p = subprocess.Popen([sys.executable, "-c", CTRL_C], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)  # well inside the task
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    elapsed = time.monotonic() - t0
    assert out.strip() == "interrupted"
    assert p.returncode == 0
    assert elapsed < 2.0, f"{elapsed:.2f} s from SIGINT to KeyboardInterrupt and exit"
