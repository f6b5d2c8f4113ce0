"""Overhead of the Python module: N orbit solves of the default beam at nearby omegas
(6.3 + k 1e-4, k = 0..N-1) through ``vibroimpact.orbit`` (each result's multipliers read as a
complex128 array), against the same N solves in Rust through ``scene::run`` with the report's
``--json`` document made (the binary ``orbit-bench`` of python/, ``cargo build --release -p
vibroimpact-python --bin orbit-bench``). Alternates Rust, Python ``ROUNDS`` times and prints
each time and the ratio of the medians. Not a timed assertion: run it on an idle machine.

Usage: python orbit_overhead.py [N] [ROUNDS]   (default 1000, 3)
"""

import pathlib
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


def python_round() -> float:
    model = vi.Model()
    t0 = time.perf_counter()
    for k in range(N):
        r = model.orbit(omega=FROM + k * STEP)
        r.multipliers
    return time.perf_counter() - t0


def rust_round() -> float:
    out = subprocess.run([str(BENCH), str(N), repr(FROM), repr(STEP)], capture_output=True, text=True, check=True)
    return float(out.stdout.split()[0])


rust, py = [], []
for i in range(ROUNDS):
    rust.append(rust_round())
    py.append(python_round())
    print(f"round {i + 1}: Rust {rust[-1]:.3f} s, Python {py[-1]:.3f} s, ratio {py[-1] / rust[-1]:.3f}")
ratio = statistics.median(py) / statistics.median(rust)
print(f"{N} orbit solves: Rust median {statistics.median(rust):.3f} s, Python median {statistics.median(py):.3f} s; ratio {ratio:.3f}")
