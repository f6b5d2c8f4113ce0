"""Ctrl-C cancels the task (the worker stops, the next task runs at once), and the progress
callback: called from the waiting thread, at most ten times a second, with (done, total)."""

import json
import signal
import subprocess
import sys
import threading
import time

import pytest
import vibroimpact as vi
from conftest import ROOT

SHORT = {"from": 6.0, "to": 6.5, "steps": 40, "transient": 200, "keep": 20}

STOPS = """
import json, sys, time, vibroimpact as vi
short = %r
t0 = time.monotonic(); vi.diagram(**short); first = time.monotonic() - t0
print("started", flush=True)
try:
    vi.diagram(**{"from": 5.75, "to": 8.25, "steps": 40000, "transient": 1000, "keep": 200})
except KeyboardInterrupt:
    c0 = time.process_time()
    time.sleep(1.0)
    idle = time.process_time() - c0
    t0 = time.monotonic(); vi.diagram(**short); second = time.monotonic() - t0
    print(json.dumps({"idle_cpu": idle, "first": first, "second": second}), flush=True)
    sys.exit(0)
print("finished", flush=True)
""" % (SHORT,)


def test_ctrl_c_stops_the_worker_and_the_next_task_runs_in_its_normal_time():
    p = subprocess.Popen([sys.executable, "-c", STOPS], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)  # well inside the long diagram
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    r = json.loads(out)
    # A diagram still running on the worker (rayon, 2 cores here) would burn about a second of
    # CPU per second of sleep; a stopped one burns nothing but the interpreter's idle wake-ups.
    assert r["idle_cpu"] < 0.2, r
    # The second short diagram does not share the cores with an abandoned one: within 3x the
    # first (plus 0.5 s for a loaded machine), where a running worker would double it or more.
    assert r["second"] < 3 * r["first"] + 0.5, r


def test_progress_callback_gets_done_and_total_from_the_calling_thread_at_most_ten_a_second():
    calls = []
    me = threading.get_ident()

    def progress(done, total):
        calls.append((time.monotonic(), done, total, threading.get_ident()))

    steps = 400
    t0 = time.monotonic()
    r = vi.diagram(**{"from": 6.0, "to": 6.5, "steps": steps, "transient": 1000, "keep": 20}, progress=progress)
    elapsed = time.monotonic() - t0
    assert r.to_json() == vi.diagram(**{"from": 6.0, "to": 6.5, "steps": steps, "transient": 1000, "keep": 20}).to_json()
    assert elapsed > 0.5, f"the diagram took {elapsed:.2f} s: too short to see progress"
    assert calls, "no progress call"
    assert all(c[3] == me for c in calls)
    assert all(c[2] == steps for c in calls)
    assert all(0 < c[1] <= steps for c in calls)
    assert [c[1] for c in calls] == sorted(c[1] for c in calls)
    # At most ten a second: successive calls at least 100 ms apart (the monotonic clock's
    # resolution aside).
    gaps = [b[0] - a[0] for a, b in zip(calls, calls[1:])]
    assert all(g >= 0.099 for g in gaps), gaps


def test_simulate_progress_counts_periods():
    calls = []
    vi.simulate(omega=6.5, periods=200000, progress=lambda d, t: calls.append((d, t)))
    assert calls and all(t == 200000 for _, t in calls), calls[:3]


def test_an_exception_in_the_progress_callback_cancels_the_task_and_is_raised():
    def progress(done, total):
        raise ValueError("stop here")

    t0 = time.monotonic()
    with pytest.raises(ValueError, match="stop here"):
        vi.diagram(**{"from": 5.75, "to": 8.25, "steps": 40000, "transient": 1000, "keep": 200}, progress=progress)
    assert time.monotonic() - t0 < 5.0
    # The request was withdrawn: the next task runs to its end.
    assert len(vi.diagram(**SHORT).points["param"]) > 0
