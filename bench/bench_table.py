#!/usr/bin/env python3
"""Markdown table (and optionally a bar chart) of `vct bench --json` outputs.

    vct bench cornell --mode vct --json > vct.json
    vct bench cornell --mode direct --json > direct.json
    python3 bench/bench_table.py vct.json direct.json [--plot stages.png]

One row per file: mode, scene, image size, R, bounces, light (moving / static), timed frames,
threads, the median frame time and the median of each stage (ms), then the untimed setup stages
(vct, ao). With --plot FILE and matplotlib installed, writes a stacked bar chart of the stage
medians per file (PNG); without matplotlib the table is still printed and the plot is skipped
with a message.
"""
import argparse
import json
import os
import sys

# Stages in pipeline order; others follow alphabetically.
ORDER = ["bvh", "voxelize", "build", "gbuffer", "inject", "inject_emitters_sky", "bounce", "filter", "direct",
         "gather_plan", "gather_diffuse", "gather_glossy", "ao", "total"]


def stage_key(name):
    return (ORDER.index(name), "") if name in ORDER else (len(ORDER), name)


def fmt_ms(v):
    if v is None:
        return "—"
    return f"{v:,.1f}" if v < 1000 else f"{v:,.0f}"


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            run = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"bench_table: {path}: {e}")
    for key in ("frame_ms", "stages", "mode", "width", "height"):
        if key not in run:
            sys.exit(f"bench_table: {path}: not a `vct bench --json` output (no '{key}')")
    return run


def light(run):
    """vct, ao: 'moving' (every frame re-filters all the light) or 'static' (--static-light)."""
    if "static_light" not in run:
        return "—"
    return "static" if run["static_light"] else "moving"


def table(runs):
    stages = sorted({s for r in runs for s in r["stages"]}, key=stage_key)
    setup = sorted({s for r in runs for s in r.get("setup", {})}, key=stage_key)
    head = (["mode", "scene", "size", "R", "bounces", "light", "frames", "threads", "frame ms"] + stages +
            [f"setup: {s}" for s in setup])
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for r in runs:
        res = r.get("voxel_res")
        row = [r["mode"], str(r.get("scene", "")), f"{r['width']}×{r['height']}",
               "—" if res is None else str(res), str(r.get("bounces", "")), light(r), str(r.get("frames", "")),
               str(r.get("threads", "")), fmt_ms(r["frame_ms"])]
        row += [fmt_ms(r["stages"].get(s)) for s in stages]
        row += [fmt_ms(r.get("setup", {}).get(s)) for s in setup]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines), stages


def plot(runs, stages, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"bench_table: matplotlib is not installed: {path} not written", file=sys.stderr)
        return False
    # One bar per file, its stages stacked ("total" is the only stage of direct / reference).
    def label(i, r):
        text = f"{i + 1}: {os.path.basename(str(r.get('scene', '')))} {r['mode']} {r['width']}×{r['height']}"
        if r.get("voxel_res") is not None:
            text += f" R={r['voxel_res']} {light(r)} light"
        if r.get("gather_scale", 1) != 1:
            text += f" gather 1/{r['gather_scale']}"
        if r.get("sky_light") == "cones":
            text += " sky by cones"
        return text
    labels = [label(i, r) for i, r in enumerate(runs)]
    fig, ax = plt.subplots(figsize=(10, 1.6 + 0.6 * len(runs)))
    left = [0.0] * len(runs)
    for s in stages:
        widths = [r["stages"].get(s, 0.0) for r in runs]
        ax.barh(labels, widths, left=left, label=s)
        left = [a + b for a, b in zip(left, widths)]
    ax.set_xlabel("median ms per frame")
    ax.invert_yaxis()
    ax.legend(fontsize="small", ncol=min(4, len(stages)), loc="upper center", bbox_to_anchor=(0.5, -0.12 - 0.3 / len(runs)),
              frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="`vct bench --json` outputs")
    ap.add_argument("--plot", metavar="FILE", help="write a bar chart of the stages (PNG; needs matplotlib)")
    args = ap.parse_args()
    runs = [load(p) for p in args.files]
    text, stages = table(runs)
    print(text)
    if args.plot:
        plot(runs, stages, args.plot)


if __name__ == "__main__":
    main()
