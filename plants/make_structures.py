#!/usr/bin/env python3
"""Writes the large linear plant files of issue 15 (plants/chain-N.toml and
plants/shear-building-20.toml) from their closed-form matrices.

* chain-N: N unit masses joined by unit springs, mass 1 tied to a wall by a
  unit spring, mass N free; one force on mass N (under-actuated, m = 1).
  K is tridiagonal [-1, 2, -1] with K[N][N] = 1, M = I, B = e_N.
* shear-building-20: a 20-storey shear frame, floor masses from 1.2 (first
  floor) to 0.8 (roof) and storey stiffnesses from 1800 to 1000 (linear in
  the storey; units 1e5 kg and 1e5 N/m), with an actuator in every storey
  pushing its floor up and the floor below down (B upper bidiagonal, fully
  actuated). Its lowest mode is at 3.15 rad/s (0.50 Hz), its highest at 75 rad/s.

designer/tests/structures.rs checks the files against these formulas.
Re-run with:  python3 plants/make_structures.py
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def fmt(x):
    return repr(float(x))


def matrix(rows):
    return "[\n" + "".join("    [" + ", ".join(fmt(v) for v in r) + "],\n" for r in rows) + "]"


def write(name, description, m, k, b):
    text = f'name = "{name}"\ndescription = "{description}"\n\n[linear]\n'
    text += "mass = " + matrix(m) + "\n"
    text += "stiffness = " + matrix(k) + "\n"
    text += "input = " + matrix(b) + "\n"
    with open(os.path.join(HERE, name + ".toml"), "w") as f:
        f.write(text)


def shear_stiffness(ks):
    """K of a shear frame with storey stiffnesses ks (storey 1 on the ground)."""
    n = len(ks)
    k = [[0.0] * n for _ in range(n)]
    for i in range(n):
        k[i][i] = ks[i] + (ks[i + 1] if i + 1 < n else 0.0)
        if i + 1 < n:
            k[i][i + 1] = k[i + 1][i] = -ks[i + 1]
    return k


def identity(n):
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


for n in (10, 25, 50, 100, 200):
    write(
        f"chain-{n}",
        f"{n} unit masses joined by unit springs, mass 1 tied to a wall, one force on the free mass {n}",
        identity(n),
        shear_stiffness([1.0] * n),
        [[1.0 if i == n - 1 else 0.0] for i in range(n)],
    )

storeys = 20
masses = [1.2 - 0.4 * i / (storeys - 1) for i in range(storeys)]
stiffnesses = [1800.0 - 800.0 * i / (storeys - 1) for i in range(storeys)]
write(
    "shear-building-20",
    "20-storey shear frame (masses 1.2 to 0.8 x 1e5 kg, storey stiffnesses 1800 to 1000 x 1e5 N/m), an actuator in every storey",
    [[masses[i] if i == j else 0.0 for j in range(storeys)] for i in range(storeys)],
    shear_stiffness(stiffnesses),
    [[1.0 if i == j else (-1.0 if j == i + 1 else 0.0) for j in range(storeys)] for i in range(storeys)],
)
