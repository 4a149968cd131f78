#!/usr/bin/env python3
"""Reference solutions for designer's `care` and `lyap` from an independent solver.

Generates random systems with a fixed seed, solves them with SciPy's
LAPACK-based `solve_continuous_are` (ordered QZ of the extended Hamiltonian
pencil) and `solve_continuous_lyapunov` (Bartels-Stewart via LAPACK `trsyl`),
both independent of the Rust code, and writes `care_lyapunov_reference.json`
next to this script.

Conventions (they match designer::care and designer::lyapunov):

* CARE:  A^T X + X A - X B R^-1 B^T X + Q = 0   (SciPy's convention as well).
* Lyapunov:  A X + X A^T + Q = 0   (python-control's `lyap`).  SciPy's
  `solve_continuous_lyapunov(a, q)` solves A X + X A^H = q, so it is called
  with -Q here.

Re-run with:  python3 designer/tests/data/make_care_lyapunov_reference.py
(needs numpy and scipy; the output is deterministic for a given NumPy/SciPy).
"""

import json
import os

import numpy as np
import scipy
import scipy.linalg as sl

SEED = 20080312
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "care_lyapunov_reference.json")


def spd(rng, m):
    """A well-conditioned random symmetric positive definite m x m matrix."""
    d = rng.standard_normal((m, m))
    return d.T @ d / m + np.eye(m)


def random_system(rng, n, m, kind):
    """(A, B, Q, R) of the given kind: 'random', 'unstable', 'light' or 'marginal'."""
    if kind in ("random", "unstable"):
        a = rng.standard_normal((n, n)) / np.sqrt(n)
        if kind == "unstable":
            # Shift so that roughly a third of the spectrum is in the right half plane.
            re = np.sort(np.linalg.eigvals(a).real)
            a = a - re[(2 * n) // 3 - 1] * np.eye(n) if n > 2 else a + 0.5 * np.eye(n)
        else:
            # Keep it away from the imaginary axis but not necessarily stable.
            re = np.linalg.eigvals(a).real
            a = a - (re.max() - 0.3) * np.eye(n) if rng.random() < 0.5 else a
    else:
        # A chain of n/2 unit masses and springs: lightly damped ('light',
        # zeta ~ 1e-3) or undamped ('marginal', eigenvalues on the imaginary axis).
        k = n // 2
        stiff = 2.0 * np.eye(k) - np.eye(k, k, 1) - np.eye(k, k, -1)
        stiff = stiff * (1.0 + 0.2 * rng.random(k))[:, None]
        stiff = (stiff + stiff.T) / 2.0
        damp = 1e-3 * stiff if kind == "light" else np.zeros((k, k))
        a = np.block([[np.zeros((k, k)), np.eye(k)], [-stiff, -damp]])
    b = rng.standard_normal((n, m))
    p = max(1, n // 2) if kind == "random" else n
    c = rng.standard_normal((p, n))
    q = c.T @ c / p
    if kind in ("light", "marginal"):
        q = q + np.eye(n)
    r = spd(rng, m)
    return a, b, q, r


def rel_care_residual(a, b, q, r, x):
    g = b @ np.linalg.solve(r, b.T)
    res = a.T @ x + x @ a - x @ g @ x + q
    den = 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ g @ x) + np.linalg.norm(q)
    return np.linalg.norm(res) / den


def rel_lyap_residual(a, x, q):
    res = a @ x + x @ a.T + q
    den = 2 * np.linalg.norm(a) * np.linalg.norm(x) + np.linalg.norm(q)
    return np.linalg.norm(res) / den


def rows(mat):
    return [[float(v) for v in row] for row in np.atleast_2d(mat)]


CASES = [
    # (states, inputs, kind)
    (2, 1, "unstable"),
    (3, 1, "random"),
    (4, 2, "random"),
    (4, 1, "marginal"),
    (5, 1, "unstable"),
    (6, 1, "light"),
    (6, 2, "random"),
    (8, 1, "unstable"),
    (10, 3, "random"),
    (12, 1, "random"),
    (15, 2, "unstable"),
    (18, 4, "random"),
    (20, 1, "light"),
    (25, 3, "random"),
    (30, 2, "unstable"),
    (35, 5, "random"),
    (40, 1, "random"),
    (40, 4, "unstable"),
]


def main():
    rng = np.random.default_rng(SEED)
    cases = []
    for idx, (n, m, kind) in enumerate(CASES):
        a, b, q, r = random_system(rng, n, m, kind)
        x = sl.solve_continuous_are(a, b, q, r)
        x = (x + x.T) / 2.0
        # Lyapunov data: a stable A (the shifted open loop, or the closed loop
        # for the oscillator chains) and a symmetric Q; every third case uses a
        # nonsymmetric Q to exercise the general solver.
        if kind in ("light", "marginal"):
            k = np.linalg.solve(r, b.T @ x)
            al = a - b @ k
        else:
            al = a - (np.linalg.eigvals(a).real.max() + 0.5) * np.eye(n)
        ql = rng.standard_normal((n, n))
        if idx % 3 != 2:
            ql = ql + ql.T
        xl = sl.solve_continuous_lyapunov(al, -ql)
        case = {
            "name": f"case{idx:02}_{kind}_n{n}_m{m}",
            "states": n,
            "inputs": m,
            "kind": kind,
            "a": rows(a),
            "b": rows(b),
            "q": rows(q),
            "r": rows(r),
            "x_care": rows(x),
            "scipy_care_residual": float(rel_care_residual(a, b, q, r, x)),
            "lyap_a": rows(al),
            "lyap_q": rows(ql),
            "x_lyap": rows(xl),
            "scipy_lyap_residual": float(rel_lyap_residual(al, xl, ql)),
        }
        cases.append(case)
        print(f"{case['name']:<28} care residual {case['scipy_care_residual']:.2e}"
              f"  lyap residual {case['scipy_lyap_residual']:.2e}")
    doc = {
        "description": "Reference CARE (A'X + XA - XBR^-1B'X + Q = 0) and Lyapunov "
                       "(A X + X A' + Q = 0) solutions from SciPy; made by "
                       "make_care_lyapunov_reference.py",
        "generator": {"seed": SEED, "numpy": np.__version__, "scipy": scipy.__version__},
        "cases": cases,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    print(f"wrote {len(cases)} cases to {OUT} ({os.path.getsize(OUT)} bytes)")


if __name__ == "__main__":
    main()
