#!/usr/bin/env python3
"""Writes a UV sphere of about N triangles as OBJ: the moving object of bench/measure.py's `dynamic` section.

Usage: bench/make-sphere.py TRIANGLES OUT.obj   (unit radius, centred on the origin)
"""
import math
import sys

def main():
    target, out = int(sys.argv[1]), sys.argv[2]
    rings = max(2, round(math.sqrt(target / 4)))  # 2·rings·(2·rings) triangles less the poles'
    segments = 2 * rings
    lines = []
    for i in range(rings + 1):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            lines.append(f"v {math.sin(theta) * math.cos(phi):.6f} {math.cos(theta):.6f} "
                         f"{math.sin(theta) * math.sin(phi):.6f}")
    triangles = 0
    for i in range(rings):
        for j in range(segments):
            a = i * segments + j + 1
            b = i * segments + (j + 1) % segments + 1
            c, d = a + segments, b + segments
            if i > 0:
                lines.append(f"f {a} {b} {c}")
                triangles += 1
            if i < rings - 1:
                lines.append(f"f {b} {d} {c}")
                triangles += 1
    with open(out, "w") as f:
        f.write(f"# UV sphere, {triangles} triangles (bench/make-sphere.py)\n" + "\n".join(lines) + "\n")
    print(triangles)

if __name__ == "__main__":
    main()
