#!/usr/bin/env python3
"""Side-by-side cross-check and timing of the Rust integrators against scipy and diffrax.

The same dimensionless beam (eq. 1 of the paper) is integrated from rest by
- the Rust binary (`vibroimpact simulate --json`, exact integrator), the reference;
- scipy's solve_ivp with DOP853 (explicit Runge-Kutta of order 8), terminal events with a
  direction, restarted at each contact switch;
- diffrax (JAX, float64) with Dopri8 and a PID step controller, diffrax.Event with an
  optimistix Newton root finder on the dense interpolant, restarted at each switch;
at several tolerances. The matrices come from `vibroimpact export --json` (M, C, K, f, contact
dof, stiffness and gaps in the scaling of src/model/mod.rs); the first-order system
`y' = A_s y + g_s + b cos(omega tau)` of each contact state is built here from them.

Reported per run: the contact-switch sequence (must match the Rust one), the max event-time
difference |tau - tau_rust| over all switches and the max section-velocity difference over the
impacts on Sigma (site 1, enter), and the run time per forcing period. Rust's own error is
~1e-11 or less over this horizon (tests/integrate/beam_vs_rk.rs, docs/validation.md), so the differences
are the peers' errors. Rust's time per period is measured by the binary itself as the
difference of two runs (`--periods P` and `--periods 101 P`, min of 3 each) divided by 100 P,
which removes process start and model set-up. The timed runs print the text summary, not the
JSON events (encoding ~1e4 events and parsing them here had been timed with the
integration, 2-3x its cost; the peers' times do not include their output either).

A multi-site model (`--set contacts.1.node=8 ...`: the export then lists every site
and face) is integrated by scipy with one terminal event per face and compared in the same way
(the switch sequence names site and face; scipy only). `run.sh` runs the paper's model and
then the two-span beam of docs/supports.md ("Command line").

Exit status 1 if scipy at its tightest tolerance disagrees with Rust by more than `TOL_TAU`
in any event time (or the switch sequences differ), 0 otherwise.
"""

import argparse
import json
import math
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

# scipy DOP853 at rtol = atol = 1e-12 reaches ~1e-10 in the event times over 20 periods
# (measured, printed); 1e-7 leaves a margin of ~1000 for other machines and versions while
# still catching a wrong model (a wrong matrix gives O(1e-2) differences after one period).
TOL_TAU = 1e-7


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


class Model:
    """First-order systems of the three contact states (0 free, 1 site 1, 2 site 2)."""

    def __init__(self, ex, omega):
        n = ex["ndof"]
        m = np.array(ex["mass"])
        c = np.array(ex["damping"])
        k = np.array(ex["stiffness"])
        f = np.array(ex["force"])
        self.n, self.c, self.omega = n, ex["contact_dof"], omega
        self.gap1, self.gap2 = ex["gap1"], ex["gap2"]
        kc = ex["contact_stiffness"]
        # Contact dashpot of an engaged spring (0 unless contact.damping is on).
        cd = ex.get("contact_damping", 0.0)
        minv = np.linalg.inv(m)
        self.a, self.g = [], []
        # Contact force on dof c: site 1 -kc (x_c - gap1) - cd v_c, site 2 -kc (x_c + gap2) - cd v_c.
        for s, preload in enumerate([0.0, kc * self.gap1, -kc * self.gap2]):
            ks = k.copy()
            cs = c.copy()
            if s:
                ks[self.c, self.c] += kc
                cs[self.c, self.c] += cd
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -minv @ ks
            a[n:, n:] = -minv @ cs
            g = np.zeros(2 * n)
            g[n:] = minv[:, self.c] * preload
            self.a.append(a)
            self.g.append(g)
        self.b = np.zeros(2 * n)
        self.b[n:] = minv @ f

    def threshold(self, frm, to):
        return self.gap1 if 1 in (frm, to) else -self.gap2


def events_of(rust):
    return [(e["tau"], e["site"], e["kind"], e["v"]) for e in rust["events"]]


def compare(ev, ref):
    """(err_tau, err_v, first differing switch index or None)."""
    et, evel = 0.0, 0.0
    for i, (a, b) in enumerate(zip(ev, ref)):
        if a[1] != b[1] or a[2] != b[2]:
            return et, evel, i
        et = max(et, abs(a[0] - b[0]))
        # Impacts on Sigma (site 1 entering); of a multi-site model, impacts on every face.
        if (a[1] == 1 or isinstance(a[1], tuple)) and a[2] == "enter":
            evel = max(evel, abs(a[3] - b[3]))
    if len(ev) != len(ref):
        return et, evel, min(len(ev), len(ref))
    return et, evel, None


def switch_event(frm, to, tau, v):
    site = to if frm == 0 else frm
    return (tau, site, "enter" if frm == 0 else "leave", v)


def run_scipy(mdl, tau_end, tol):
    n, c = mdl.n, mdl.c
    y = np.zeros(2 * n)
    tau, s = 0.0, 0
    out = []
    w = mdl.omega

    def rhs_for(s):
        a, g, b = mdl.a[s], mdl.g[s], mdl.b
        return lambda t, y: a @ y + g + b * math.cos(w * t)

    def ev(thr, direction, target):
        def e(t, y):
            return y[c] - thr

        e.terminal = True
        e.direction = direction
        e.target = target
        return e

    evs = {
        0: [ev(mdl.gap1, 1, 1), ev(-mdl.gap2, -1, 2)],
        1: [ev(mdl.gap1, -1, 0)],
        2: [ev(-mdl.gap2, 1, 0)],
    }
    while tau < tau_end:
        sol = solve_ivp(rhs_for(s), (tau, tau_end), y, method="DOP853", rtol=tol, atol=tol, events=evs[s])
        if sol.status == 1:
            k = next(i for i, t in enumerate(sol.t_events) if len(t))
            to = evs[s][k].target
            tau = sol.t_events[k][0]
            y = sol.y_events[k][0].copy()
            y[c] = mdl.threshold(s, to)
            out.append(switch_event(s, to, tau, y[n + c]))
            s = to
        elif sol.status == 0:
            tau = tau_end
        else:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return out

class MultiModel:
    """A model of several sites (`export --json` with `sites`): the contact state is
    the set of engaged faces, each face (site i, side +/-) with its own gap, stiffness and
    dashpot; loads `force cos + force_sin sin + omega^2 base cos`."""

    def __init__(self, ex, omega):
        n = ex["ndof"]
        self.n, self.omega = n, omega
        self.m = np.array(ex["mass"])
        self.c0 = np.array(ex["damping"])
        self.k0 = np.array(ex["stiffness"])
        self.minv = np.linalg.inv(self.m)
        f = np.array(ex["force"]) + omega * omega * np.array(ex["base"])
        self.bc = np.zeros(2 * n)
        self.bc[n:] = self.minv @ f
        self.bs = np.zeros(2 * n)
        self.bs[n:] = self.minv @ np.array(ex["force_sin"])
        # faces: (site, side, dof, gap, k, c); side "pos" engaged while x_d > gap, "neg" while x_d < -gap
        self.faces = []
        for i, st in enumerate(ex["sites"]):
            for side in ("pos", "neg"):
                fc = st[side]
                if fc is not None:
                    self.faces.append((i, side, st["dof"], fc["gap"], fc["stiffness"], fc["damping"]))
        self.cache = {}

    def system(self, engaged):
        if engaged not in self.cache:
            n = self.n
            ks, cs, g = self.k0.copy(), self.c0.copy(), np.zeros(n)
            for j in engaged:
                _, side, d, gap, k, c = self.faces[j]
                ks[d, d] += k
                cs[d, d] += c
                g[d] += k * gap if side == "pos" else -k * gap
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -self.minv @ ks
            a[n:, n:] = -self.minv @ cs
            gg = np.zeros(2 * n)
            gg[n:] = self.minv @ g
            self.cache[engaged] = (a, gg)
        return self.cache[engaged]

    def at_rest(self):
        return frozenset(j for j, f in enumerate(self.faces)
                         if (f[1] == "pos" and 0.0 > f[3]) or (f[1] == "neg" and 0.0 < -f[3]))


def run_scipy_multi(mdl, tau_end, tol):
    """scipy DOP853 from rest, one terminal event per face (its threshold, crossed inwards when
    open, outwards when engaged), restarted at each switch; events as (tau, site, side, kind, v)."""
    n, w = mdl.n, mdl.omega
    y = np.zeros(2 * n)
    tau, eng = 0.0, mdl.at_rest()
    out = []
    while tau < tau_end:
        a, g = mdl.system(eng)
        evs = []
        for j, (_, side, d, gap, _, _) in enumerate(mdl.faces):
            thr = gap if side == "pos" else -gap
            inward = 1 if side == "pos" else -1
            def e(t, y, d=d, thr=thr):
                return y[d] - thr
            e.terminal = True
            e.direction = -inward if j in eng else inward
            e.face = j
            evs.append(e)
        rhs = lambda t, y: a @ y + g + mdl.bc * math.cos(w * t) + mdl.bs * math.sin(w * t)
        sol = solve_ivp(rhs, (tau, tau_end), y, method="DOP853", rtol=tol, atol=tol, events=evs)
        if sol.status == 1:
            k = next(i for i, t in enumerate(sol.t_events) if len(t))
            j = evs[k].face
            site, side, d, gap, _, _ = mdl.faces[j]
            tau = sol.t_events[k][0]
            y = sol.y_events[k][0].copy()
            y[d] = gap if side == "pos" else -gap
            out.append((tau, (site, side), "leave" if j in eng else "enter", y[n + d]))
            eng = eng - {j} if j in eng else eng | {j}
        elif sol.status == 0:
            tau = tau_end
        else:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return out


def multi_events_of(rust):
    return [(e["tau"], (e["site"], e["side"]), e["kind"], e["v"]) for e in rust["events"]]


def make_diffrax(mdl):
    import jax

    jax.config.update("jax_enable_x64", True)
    import diffrax
    import equinox as eqx
    import jax.numpy as jnp
    import optimistix as optx

    n, c, w = mdl.n, mdl.c, mdl.omega
    gap1, gap2 = mdl.gap1, mdl.gap2
    b = jnp.asarray(mdl.b)

    def field(t, y, args):
        a, g, _ = args
        return a @ y + g + b * jnp.cos(w * t)

    def cond(t, y, args, **kwargs):
        # Distance into the current contact state: positive inside, zero on the threshold.
        _, _, sid = args
        xc = y[c]
        return jnp.where(sid == 0, jnp.minimum(gap1 - xc, xc + gap2), jnp.where(sid == 1, xc - gap1, -gap2 - xc))

    term = diffrax.ODETerm(field)
    solver = diffrax.Dopri8()

    @eqx.filter_jit
    def piece(t0, t1, y0, a, g, sid, tol):
        ctrl = diffrax.PIDController(rtol=tol, atol=tol)
        event = diffrax.Event(cond, root_finder=optx.Newton(rtol=1e-13, atol=1e-13), direction=False)
        sol = diffrax.diffeqsolve(
            term, solver, t0, t1, 1e-3, y0, args=(a, g, sid), stepsize_controller=ctrl, event=event,
            saveat=diffrax.SaveAt(t1=True), max_steps=200_000,
        )
        return sol.ts[-1], sol.ys[-1]

    amats = [jnp.asarray(a) for a in mdl.a]
    gvecs = [jnp.asarray(g) for g in mdl.g]

    def run(tau_end, tol):
        y = np.zeros(2 * n)
        tau, s = 0.0, 0
        out = []
        while tau < tau_end:
            # Every argument an array: eqx.filter_jit treats Python scalars as static, and a new
            # t0 would trigger a new compilation for every piece.
            t, yn = piece(jnp.asarray(tau), jnp.asarray(tau_end), jnp.asarray(y), amats[s], gvecs[s], jnp.asarray(s), jnp.asarray(tol))
            t = float(t)
            yn = np.asarray(yn).copy()
            if t >= tau_end:
                break
            xc = yn[c]
            to = 0 if s else (1 if abs(xc - gap1) < abs(xc + gap2) else 2)
            yn[c] = mdl.threshold(s, to)
            out.append(switch_event(s, to, t, yn[n + c]))
            tau, y, s = t, yn, to
        return out

    return run, jax.__version__ + " / diffrax " + diffrax.__version__


def time_min(fn, reps):
    best = math.inf
    res = None
    for _ in range(reps):
        t = time.perf_counter()
        res = fn()
        best = min(best, time.perf_counter() - t)
    return best, res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True, help="the vibroimpact binary")
    ap.add_argument("--omega", type=float, default=6.505)
    ap.add_argument("--periods", type=int, default=20)
    ap.add_argument("--no-diffrax", action="store_true")
    ap.add_argument("--out", help="write the results as JSON here")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="model override passed to the binary (repeatable), e.g. "
                         "beam.omega0=fe_fundamental force.node=2 for the uncalibrated model")
    args = ap.parse_args()
    w, periods = args.omega, args.periods
    tp = 2 * math.pi / w
    tau_end = periods * tp

    sets = [a for kv in args.set for a in ("--set", kv)]
    ex = run_json([args.bin, "export", "--json"] + sets)
    # A multi-site model (`export` lists `sites`) is compared with scipy alone.
    multi = "sites" in ex
    mdl = MultiModel(ex, w) if multi else Model(ex, w)
    if multi:
        args.no_diffrax = True
    sim = [args.bin, "simulate", "--omega", str(w), "--json"] + sets
    rust = run_json(sim + ["--periods", str(periods)])
    ref = multi_events_of(rust) if multi else events_of(rust)
    # Timed without --json: the integration and a one-paragraph summary, output discarded.
    sim_t = [args.bin, "simulate", "--omega", str(w), "--quiet"] + sets

    def run_quiet(extra):
        subprocess.run(sim_t + extra, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=True)

    t1, _ = time_min(lambda: run_quiet(["--periods", str(periods)]), 3)
    t2, _ = time_min(lambda: run_quiet(["--periods", str(101 * periods)]), 3)
    rust_pp = (t2 - t1) / (100 * periods)
    print(f"omega = {w}, {periods} forcing periods from rest, {len(ref)} contact switches (Rust exact)")
    print(f"Rust exact: {rust_pp * 1e6:.1f} us per period (process start and set-up removed: "
          f"{t1 * 1e3:.1f} ms for {periods} periods, {t2 * 1e3:.1f} ms for {101 * periods})")

    rows = []
    ok = True

    def report(name, tol, secs, ev):
        et, evel, diff = compare(ev, ref)
        pp = secs / periods
        seq = "same" if diff is None else f"differs from switch {diff} on ({len(ev)} vs {len(ref)})"
        rows.append({"method": name, "tol": tol, "s_per_period": pp, "err_tau": et, "err_v": evel,
                     "sequence": seq, "rust_speedup": pp / rust_pp})
        print(f"| {name} | {tol:.0e} | {pp * 1e3:.3f} | {et:.2e} | {evel:.2e} | {seq} | {pp / rust_pp:.0f}x |")
        return et, diff

    print("\n| method | rtol = atol | ms per period | err_tau (max) | err_v on Sigma (max) | switch sequence | Rust exact faster by |")
    print("|---|---|---|---|---|---|---|")
    tols = [1e-6, 1e-9, 1e-12]
    for tol in tols:
        secs, ev = time_min(lambda: (run_scipy_multi if multi else run_scipy)(mdl, tau_end, tol), 1)
        et, diff = report("scipy DOP853", tol, secs, ev)
        if tol == tols[-1] and (diff is not None or et > TOL_TAU):
            print(f"FAIL: scipy DOP853 at {tol:.0e} differs from Rust by {et:.2e} > {TOL_TAU:.0e} (or sequence)")
            ok = False
    diffrax_note = None
    if multi:
        diffrax_note = f"multi-site model ({len(ex['sites'])} sites, {len(mdl.faces)} faces): scipy only"
    elif args.no_diffrax:
        diffrax_note = "diffrax skipped (--no-diffrax)"
    else:
        try:
            run_dfx, version = make_diffrax(mdl)
        except ImportError as e:
            run_dfx, diffrax_note = None, f"diffrax NOT available ({e}); only scipy was compared"
        if run_dfx is not None:
            tc = time.perf_counter()
            run_dfx(tp, tols[0])  # compile (one jit trace; shapes and dtypes equal for all pieces)
            compile_s = time.perf_counter() - tc
            print(f"(diffrax: jax {version}, first call incl. compilation {compile_s:.1f} s, excluded below)")
            for tol in tols:
                secs, ev = time_min(lambda: run_dfx(tau_end, tol), 1)
                report("diffrax Dopri8", tol, secs, ev)
    if diffrax_note:
        print(diffrax_note)
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"omega": w, "periods": periods, "rust_s_per_period": rust_pp, "rows": rows,
                       "note": diffrax_note}, fh, indent=1)
    print("crosscheck:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
