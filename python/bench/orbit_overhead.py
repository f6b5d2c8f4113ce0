"""Overhead of the Python module: N orbit solves of the default beam at nearby omegas
(6.3 + k 1e-4, k = 0..N-1) through ``vibroimpact.orbit`` (each result's multipliers read as a
complex128 array), against the same N solves in Rust through ``scene::run`` with the report's
``--json`` document made (the binary ``orbit-bench`` of python/, ``cargo build --release -p
vibroimpact-python --bin orbit-bench``). Alternates Rust, Python ``ROUNDS`` times and prints
each time and the ratio of the medians, of the wall time and of the CPU time (user + system of
the process: the Python side counts its worker thread, the Rust side is the child's rusage), the
CPU ratio being the one that a loaded machine does not blur. Not a timed assertion.

Usage: python orbit_overhead.py [N] [ROUNDS]   (default 1000, 3)
"""

import pathlib
import resource
import statistics
import subprocess
import sys
import time

import vibroimpact as vi

ROOT = pathlib.Path(__file__).resolve().parents[2]
BENCH = ROOT / "target" / "release" / "orbit-bench"
N = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
FROM, STEP = 6.3, 1e-4


def python_round():
    model = vi.Model()
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(N):
        r = model.orbit(omega=FROM + k * STEP)
        r.multipliers
    return time.perf_counter() - t0, time.process_time() - c0


def child_cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def rust_round():
    c0 = child_cpu()
    out = subprocess.run([str(BENCH), str(N), repr(FROM), repr(STEP)], capture_output=True, text=True, check=True)
    return float(out.stdout.split()[0]), child_cpu() - c0


rust, py = [], []
for i in range(ROUNDS):
    rust.append(rust_round())
    py.append(python_round())
    (rw, rc), (pw, pc) = rust[-1], py[-1]
    print(f"round {i + 1}: wall Rust {rw:.3f} s, Python {pw:.3f} s (ratio {pw / rw:.3f}); "
          f"CPU Rust {rc:.3f} s, Python {pc:.3f} s (ratio {pc / rc:.3f})")
for j, what in ((0, "wall"), (1, "CPU")):
    r = statistics.median(x[j] for x in rust)
    p = statistics.median(x[j] for x in py)
    print(f"{N} orbit solves, {what} time: Rust median {r:.3f} s, Python median {p:.3f} s; ratio {p / r:.3f}")
