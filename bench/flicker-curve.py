#!/usr/bin/env python3
"""Draws the flicker curve of tests/vct/flicker_test.cpp as an SVG (no plotting library needed).

    VCT_FLICKER_CSV=build/flicker.csv build/release/tests/vct/vct_tests --gtest_filter='VctFlicker*'
    bench/flicker-curve.py build/flicker.csv docs/images/flicker.svg
"""
import csv
import sys

def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    values = [100.0 * float(r["relative_change"]) for r in rows]  # percent of the indirect light
    w, h, left, bottom, top, right = 640, 320, 70, 50, 30, 20
    ymax = max(values) * 1.15
    def x(i):
        return left + (w - left - right) * i / max(1, len(values) - 1)
    def y(v):
        return h - bottom - (h - bottom - top) * v / ymax
    median = sorted(values)[len(values) // 2]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="18" text-anchor="middle">Frame-to-frame change of indirect light, cube moving 0.1 voxel per frame</text>',
           f'<line x1="{left}" y1="{y(0)}" x2="{w - right}" y2="{y(0)}" stroke="black"/>',
           f'<line x1="{left}" y1="{y(0)}" x2="{left}" y2="{top}" stroke="black"/>']
    for k in range(5):
        v = ymax * k / 4
        out.append(f'<text x="{left - 6}" y="{y(v) + 4}" text-anchor="end">{v:.3f}</text>')
        out.append(f'<line x1="{left}" y1="{y(v)}" x2="{w - right}" y2="{y(v)}" stroke="#ddd"/>')
    for i in range(0, len(values), 5):
        out.append(f'<text x="{x(i)}" y="{h - bottom + 16}" text-anchor="middle">{i}</text>')
    out.append(f'<text x="{w / 2}" y="{h - 12}" text-anchor="middle">step (frame k to k+1; a voxel every 10 steps)</text>')
    out.append(f'<text x="16" y="{h / 2}" transform="rotate(-90 16 {h / 2})" text-anchor="middle">mean |Δ indirect| / mean indirect (%)</text>')
    out.append(f'<line x1="{left}" y1="{y(median)}" x2="{w - right}" y2="{y(median)}" stroke="#888" stroke-dasharray="4 3"/>')
    out.append(f'<text x="{w - right}" y="{y(median) - 4}" text-anchor="end" fill="#666">median</text>')
    pts = " ".join(f"{x(i):.1f},{y(v):.1f}" for i, v in enumerate(values))
    out.append(f'<polyline points="{pts}" fill="none" stroke="#c03020" stroke-width="2"/>')
    out += [f'<circle cx="{x(i):.1f}" cy="{y(v):.1f}" r="2.5" fill="#c03020"/>' for i, v in enumerate(values)]
    out.append("</svg>")
    open(sys.argv[2], "w").write("\n".join(out) + "\n")

if __name__ == "__main__":
    main()
