"""40-digit first impact from rest of the FE beam, for tests/integrate/beam_vs_rk.rs.

Reads the model's f64 matrices (`vibroimpact export`, round-trip exact JSON) and computes, in
mpmath at `mp.dps = 40`, the free-flight solution from rest

    y(tau) = y_p(tau) - expm(A tau) y_p(0),   y_p(tau) = Re(Y exp(i omega tau)),
    (i omega I - A) Y = b,   A = [[0, I], [-M^-1 K, -M^-1 C]],   b = (0, M^-1 f),

and the first root of x_c(tau) = gap1 or -gap2 (site 1 or 2 entered) by a scan at 1/400 of the forcing period
(the free part stepped by expm(A h)) then `findroot` on the full expm solution. Prints the
matrix fingerprint the test guards the references with and one line (omega, tau1, v_c(tau1))
per frequency, to 20 digits, with the site. Check: on the uncalibrated model (`--set beam.omega0=fe_fundamental
--set force.node=2`) it reproduces the earlier references to 5e-18.

Usage (from the repository root; needs mpmath, not part of CI):

    cargo run --release --quiet -- export > /tmp/m.json
    python3 validation/crosscheck/first_impact_reference.py /tmp/m.json 6.505 7.8 5.61 7.3
"""

import json
import sys

import mpmath as mp

mp.mp.dps = 40


def main() -> None:
    d = json.load(open(sys.argv[1]))
    omegas = [mp.mpf(w) for w in sys.argv[2:]]
    n = d["ndof"]
    m = mp.matrix(d["mass"])
    c = mp.matrix(d["damping"])
    k = mp.matrix(d["stiffness"])
    f = mp.matrix(d["force"])
    cdof = d["contact_dof"]
    gap1 = mp.mpf(d["gap1"])
    gap2 = mp.mpf(d["gap2"])
    minv = mp.inverse(m)
    a = mp.zeros(2 * n, 2 * n)
    mk = minv * k
    mc = minv * c
    for i in range(n):
        a[i, n + i] = 1
        for j in range(n):
            a[n + i, j] = -mk[i, j]
            a[n + i, n + j] = -mc[i, j]
    b = mp.zeros(2 * n, 1)
    mf = minv * f
    for i in range(n):
        b[n + i] = mf[i]
    fingerprint = [
        sum(abs(z) for row in d[key] for z in row) for key in ("mass", "damping", "stiffness")
    ] + [sum(abs(z) for z in d["force"]), d["contact_stiffness"]]
    print("fingerprint [M, C, K, f, k_c] =", fingerprint)
    for w in omegas:
        y_amp = mp.lu_solve(mp.mpc(0, w) * mp.eye(2 * n) - a, b)
        yp0 = mp.matrix([mp.re(z) for z in y_amp])

        def state(tau):
            e = mp.expm(a * tau)
            ph = mp.exp(mp.mpc(0, w * tau))
            yp = mp.matrix([mp.re(z * ph) for z in y_amp])
            return yp - e * yp0

        def xc(tau):
            return state(tau)[cdof] - gap1

        # Scan: the homogeneous part steps by one matrix-vector product with expm(A h).
        period = 2 * mp.pi / w
        h = period / 400
        step = mp.expm(a * h)
        z = -yp0
        t = mp.mpf(0)
        while True:
            z = step * z
            t += h
            ph = mp.exp(mp.mpc(0, w * t))
            x = mp.re(y_amp[cdof] * ph) + z[cdof]
            if x >= gap1 or x <= -gap2:
                break
        site = 1 if x >= gap1 else 2
        thr = gap1 if site == 1 else -gap2
        tau1 = mp.findroot(lambda tau: xc(tau) + gap1 - thr, (t - h, t), solver="anderson")
        v1 = state(tau1)[n + cdof]
        print(f"{mp.nstr(w, 6)}: site {site}, {mp.nstr(tau1, 20)}, {mp.nstr(v1, 20)}", flush=True)


if __name__ == "__main__":
    main()
