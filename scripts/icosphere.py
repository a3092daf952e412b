#!/usr/bin/env python3
"""Writes an icosphere (an icosahedron subdivided N times, projected on the unit sphere) as a
Wavefront OBJ file, faces oriented outward. Used for scenes/meshes/icosphere.obj:

    python3 scripts/icosphere.py 2 > scenes/meshes/icosphere.obj
"""
import math
import sys


def icosphere(n):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(float(c) for c in p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(n):
        mid = {}

        def split(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p, q = v[a], v[b]
                v.append(tuple((p[k] + q[k]) / 2.0 for k in range(3)))
                mid[key] = len(v) - 1
            return mid[key]

        g = []
        for a, b, c in f:
            ab, bc, ca = split(a, b), split(b, c), split(c, a)
            g += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = g
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    return v, f


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    v, f = icosphere(n)
    print(f"# icosphere: icosahedron subdivided {n} times, unit radius, {len(v)} vertices, {len(f)} faces")
    print("# written by scripts/icosphere.py")
    for p in v:
        print("v {:.6f} {:.6f} {:.6f}".format(*p))
    for a, b, c in f:
        print(f"f {a + 1} {b + 1} {c + 1}")


if __name__ == "__main__":
    main()
