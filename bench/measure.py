#!/usr/bin/env python3
"""Measures the figures of docs/PERFORMANCE.md and writes its tables.

Each section runs the commands it names, several rounds where the machine's drift matters, and
prints a Markdown block: a "measured on" line (machine, date, commit), the commands, a table.
With --write, every block replaces the text between the markers
`<!-- measure:NAME -->` and `<!-- /measure:NAME -->` in docs/PERFORMANCE.md, so the doc's
figures are the script's output and nothing is copied by hand.

Usage: bench/measure.py [--vct PATH] [--rounds N] [--write] [SECTION ...]
  sections: see SECTIONS below (default: all). Sponza sections need ../shared/scenes and are
  skipped (their block left as it is) without it; `cycles` needs Debian's blender.
Run it on a quiet machine: every figure is wall-clock time on all cores.
"""
import argparse
import json
import math
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPONZA = os.path.join(ROOT, "..", "shared", "scenes", "crytek-sponza", "sponza.obj")
DOC = os.path.join(ROOT, "docs", "PERFORMANCE.md")
SUN = "bench/sponza-sun-nosky.json"  # Crytek Sponza, scale 0.01, a sun, no sky


class Skip(Exception):
    pass


def run(args, **kw):
    r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"measure.py: `{shlex.join(args)}` failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return r


def timed(args):
    """Runs args under /usr/bin/time; returns (stdout, stderr, peak RSS in MiB)."""
    r = run(["/usr/bin/time", "-f", "peak_rss_kib %M"] + args)
    rss = int(re.search(r"peak_rss_kib (\d+)", r.stderr).group(1)) / 1024
    return r.stdout, r.stderr, rss


def span(values, fmt="{:,.1f}"):
    lo, hi = min(values), max(values)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}–{fmt.format(hi)}"


def med(values, fmt="{:,.1f}"):
    return fmt.format(statistics.median(values))


def need_sponza():
    if not os.path.isfile(SPONZA):
        raise Skip(f"{SPONZA} is absent (the shared scenes are not in the repo)")


class Measure:
    def __init__(self, vct, rounds, tmp):
        self.vct, self.rounds, self.tmp = vct, rounds, tmp

    def bench(self, args):
        return json.loads(run([self.vct, "bench"] + args + ["--json"]).stdout)

    def cmd(self, args):
        return "`vct " + " ".join(args) + "`"

    # --- sections -------------------------------------------------------------------------------

    def sun(self):
        """A moving sun: its injection and the re-filter of its light (target <= 100 ms)."""
        need_sponza()
        args = ["bench", SUN, "--width", "320", "--height", "180", "--voxel-res", "512", "--frames", "5"]
        js = [self.bench(args[1:]) for _ in range(self.rounds)]
        inj = [j["stages"]["inject"] for j in js]
        fil = [j["stages"]["filter"] for j in js]
        both = [a + b for a, b in zip(inj, fil)]
        rows = [("inject", inj), ("filter (leaves' light + inner levels)", fil), ("**inject + filter**", both),
                ("whole frame (+ G-buffer, direct, gather)", [j["frame_ms"] for j in js])]
        out = [f"{self.cmd(args)}, {self.rounds} runs (each the median of 5 frames):", "",
               "| stage | ms, min–max over the runs | median |", "| --- | --- | --- |"]
        out += [f"| {name} | {span(v)} | {med(v)} |" for name, v in rows]
        nodes = js[0]
        out += ["", f"Each frame forgets the last light, so it re-injects the sun and re-filters all its light "
                f"({nodes['refiltered_nodes']:,} of {nodes['octree_nodes']:,} nodes)."]
        return out

    def interactive(self):
        """The interactive setting: a moving camera at 640x360 (target >= 8 frames/s at scale 2)."""
        need_sponza()
        out = ["`vct bench " + SUN + " --width 640 --height 360 --voxel-res 512 --frames 5 --static-light "
               f"--gather-scale N`, {self.rounds} runs each:", "",
               "| gather scale | frame ms | frames/s | gather_diffuse ms | gbuffer ms | direct ms |",
               "| --- | --- | --- | --- | --- | --- |"]
        for scale in (1, 2, 4):
            js = [self.bench([SUN, "--width", "640", "--height", "360", "--voxel-res", "512", "--frames", "5",
                              "--static-light", "--gather-scale", str(scale)]) for _ in range(self.rounds)]
            f = [j["frame_ms"] for j in js]
            fps = span([1e3 / x for x in f])
            name = f"**{scale}**" if scale == 2 else str(scale)
            out.append(f"| {name} | {span(f)} | {fps} | {med([j['stages']['gather_diffuse'] for j in js])} | "
                       f"{med([j['stages']['gbuffer'] for j in js])} | {med([j['stages']['direct'] for j in js])} |")
        out += ["", "The still lights keep their light in the octree: such a frame is the G-buffer, the direct "
                "light and the gather (its error against the full-resolution gather is bounded by "
                "`tests/vct/gather_scale_test.cpp`)."]
        return out

    def build(self):
        """The static build of Sponza at R = 512 (target <= 1 s)."""
        need_sponza()
        args = ["info", SUN, "--octree", "--voxel-res", "512"]
        ms = [json.loads(run([self.vct] + args).stdout)["octree"]["ms"] for _ in range(max(self.rounds, 5))]
        tot = [m["voxelize"] + m["build"] + m["filter"] for m in ms]
        out = [f"{self.cmd(args)}, {len(ms)} runs:", "", "| stage | ms, min–max | median |", "| --- | --- | --- |"]
        for k in ("voxelize", "build", "filter"):
            out.append(f"| {k} | {span([m[k] for m in ms])} | {med([m[k] for m in ms])} |")
        out.append(f"| **total** | {span(tot)} | {med(tot)} |")
        return out

    def frame720(self):
        """A full frame of Sponza with a glossy floor at 1280x720: the sky by rays and by cones."""
        need_sponza()
        out = ["`vct bench bench/sponza-glossy.json --width 1280 --height 720 --voxel-res 512 --frames 3 "
               "--sky-light S` (sun + sky + a glossy floor, 1 bounce, each frame re-injects the sun and "
               f"re-filters all the light; the run with the median frame of {max(1, self.rounds // 2)}):", "",
               "| --sky-light | frame ms | inject | filter | gbuffer | direct | gather_diffuse | gather_glossy "
               "| setup ms (voxelize + build + the sky's voxel light) |",
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for sky in ("rays", "cones"):
            js = [self.bench(["bench/sponza-glossy.json", "--width", "1280", "--height", "720", "--voxel-res", "512",
                              "--frames", "3", "--sky-light", sky]) for _ in range(max(1, self.rounds // 2))]
            j = min(js, key=lambda x: abs(x["frame_ms"] - statistics.median(y["frame_ms"] for y in js)))
            s = j["stages"]
            cells = [f"{s.get(k, 0.0):,.0f}" for k in ("inject", "filter", "gbuffer", "direct", "gather_diffuse",
                                                      "gather_glossy")]
            name = sky + (" (default)" if sky == "rays" else "")
            out.append(f"| {name} | **{j['frame_ms']:,.0f}** | " + " | ".join(cells) +
                       f" | {sum(j['setup'].values()):,.0f} |")
        out += ["", "With `rays` the direct light samples the sky by 16 shadow rays per pixel; with `cones` the "
                "sky's light on surfaces comes from the unoccluded part of the diffuse cones already traced."]
        return out

    def octree(self):
        """The octree's size against a dense grid (targets: < 20 % at R = 512, < 10 % at R = 1024)."""
        need_sponza()
        out = ["`vct info bench/sponza-sun.json --octree --voxel-res R --anisotropic A` (peak RSS by "
               "`/usr/bin/time`; dense: an R³ grid of the same attributes with its mip pyramid):", "",
               "| R | anisotropic | fragments | nodes | bricks | voxelize + build + filter ms | pools MiB "
               "(nodes + bricks) | dense MiB | ratio | peak RSS GiB |",
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in (256, 512, 1024):
            for a in ("false", "true"):
                stdout, _, rss = timed([self.vct, "info", "bench/sponza-sun.json", "--octree", "--voxel-res", str(r),
                                        "--anisotropic", a])
                o = json.loads(stdout)["octree"]
                b, m = o["bytes"], o["ms"]
                out.append(f"| {r} | {a} | {o['fragments']:,} | {o['nodes']:,} | {o['bricks']:,} | "
                           f"{m['voxelize']:,.0f} + {m['build']:,.0f} + {m['filter']:,.0f} | "
                           f"{b['node_pool'] / 2**20:,.1f} + {b['brick_pool'] / 2**20:,.1f} | "
                           f"{o['dense_bytes'] / 2**20:,.0f} | {b['total'] / o['dense_bytes']:.1%} | {rss / 1024:.2f} |")
        return out

    def equal(self):
        """Equal error: the path tracer's time to reach vct's error on Sponza (target >= 20x)."""
        need_sponza()
        scene, moving, small = "bench/sponza-sun.json", "bench/sponza-sun-moving.json", ["--width", "320", "--height",
                                                                                         "180"]
        truth = os.environ.get("TRUTH") or os.path.join(self.tmp, "truth.exr")
        if not os.path.isfile(truth):
            run([self.vct, "render", scene] + small + ["--mode", "reference", "--spp", "1024", "--bounces", "1",
                                                       "-o", truth])

        def compare(image):
            return json.loads(run([self.vct, "compare", image, truth]).stdout)

        ref = []
        for spp in (1, 2, 4, 8, 16, 32, 64):
            img = os.path.join(self.tmp, "r.exr")
            err = run([self.vct, "render", scene] + small + ["--mode", "reference", "--spp", str(spp), "--bounces", "1",
                                                             "--seed", "77", "-o", img])
            err = err.stdout + err.stderr
            seconds = float(re.findall(r"spp, ([0-9.]+) s", err)[-1])
            c = compare(img)
            ref.append((spp, seconds, c["mae_rel"], c["ssim"]))

        def reach(col, target, falling):
            # the path tracer's sample count at vct's error, log-log between the bracketing counts; its time linear
            for a, b in zip(ref, ref[1:]):
                x, y = a[col], b[col]
                if (falling and x >= target >= y) or (not falling and x <= target <= y):
                    f = math.log(x / target) / math.log(x / y) if falling else (target - x) / (y - x)
                    spp = a[0] * (b[0] / a[0]) ** f
                    return spp, a[1] + (spp - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
            return None

        out = ["vct's frame: `vct bench bench/sponza-sun-moving.json --width 320 --height 180 --voxel-res 256 --aa 8 "
               "--sky-light cones --gather-scale N --frames 5` (the sun moves over the static sky: the sun re-injected, "
               "its light re-filtered, the gather); its error: `vct render bench/sponza-sun.json` with the same "
               "options against the path tracer at 1024 spp (`vct compare`); the path tracer's time: its render as "
               "it prints it at 1–64 spp, interpolated to vct's error:", "",
               "| vct | frame s | mae_rel | SSIM | path tracer at vct's mae_rel | at vct's SSIM |",
               "| --- | --- | --- | --- | --- | --- |"]
        for scale in (2, 4):
            opts = ["--voxel-res", "256", "--aa", "8", "--sky-light", "cones", "--gather-scale", str(scale)]
            img = os.path.join(self.tmp, "v.exr")
            run([self.vct, "render", scene] + small + opts + ["-o", img])
            frames = [self.bench([moving] + small + opts + ["--frames", "5"])["frame_ms"] / 1e3
                      for _ in range(self.rounds)]
            t = statistics.median(frames)
            c = compare(img)
            cells = []
            for col, falling, value in ((2, True, c["mae_rel"]), (3, False, c["ssim"])):
                hit = reach(col, value, falling)
                cells.append(f"{hit[0]:.1f} spp, {hit[1]:.2f} s: **{hit[1] / t:.1f}×**" if hit else "beyond 64 spp")
            out.append(f"| `--gather-scale {scale}` | {t:.3f} | {c['mae_rel']:.4f} | {c['ssim']:.4f} | "
                       + " | ".join(cells) + " |")
        out += ["", "The path tracer's series: " + ", ".join(f"{s} spp {t:.2f} s" for s, t, _, _ in ref) + "."]
        return out

    def dynamic(self):
        """A moving object's octree update against the full build (target < 10 %)."""
        need_sponza()
        out = ["`bench/make-sphere.py N sphere.obj`, a UV sphere of radius 1 m crossing Sponza's atrium at 3 m/s "
               "with the sun, `vct render SCENE --voxel-res 512 --width 320 --height 180 --frames 0:5 --stats-json` "
               "(frame 0 builds the octree, frames 1–5 update its dynamic part; the later frames' medians, "
               f"then the median over {max(1, self.rounds // 2)} runs):", "",
               "| sphere triangles | frame 0: voxelize + build ms | later: octree update ms | update / full build "
               "| later frame ms | inject | filter | BVH | gather |",
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for tris in (5000, 20000, 50000):
            sphere = os.path.join(self.tmp, "sphere.obj")
            n = int(run(["python3", "bench/make-sphere.py", str(tris), sphere]).stdout.split()[0])
            scene = os.path.join(self.tmp, "moving.json")
            with open(scene, "w") as f:
                json.dump({"camera": {"position": [-11, 2.0, -0.4], "target": [0, 3.5, 0.3], "up": [0, 1, 0],
                                      "fov_y_deg": 60},
                           "lights": [{"type": "directional", "direction": [0.25, -1, 0.15], "irradiance": [20, 19, 17]}],
                           "meshes": [{"file": os.path.abspath(SPONZA), "scale": 0.01},
                                      {"file": sphere, "dynamic": True, "material": {"albedo": [0.8, 0.3, 0.2]},
                                       "animation": {"keys": [{"t": 0, "translate": [-6, 1.5, 0]},
                                                              {"t": 4, "translate": [6, 1.5, 0]}]}}]}, f)
            stats = os.path.join(self.tmp, "stats.json")
            runs = []
            for _ in range(max(1, self.rounds // 2)):
                run([self.vct, "render", scene, "--voxel-res", "512", "--width", "320", "--height", "180", "--frames",
                     "0:5", "--fps", "24", "-o", os.path.join(self.tmp, "f_%02d.png"), "--stats-json", stats])
                frames = json.load(open(stats))["frames"]
                first, rest = frames[0]["ms"], [f["ms"] for f in frames[1:]]
                later = {k: statistics.median(r.get(k, 0.0) for r in rest)
                         for k in ("octree", "inject", "filter", "rays", "gather")}
                later["total"] = statistics.median(f["total_ms"] for f in frames[1:])
                runs.append((first.get("voxelize", 0.0) + first.get("build", 0.0), later))
            full = statistics.median(r[0] for r in runs)

            def later(k):
                return statistics.median(r[1][k] for r in runs)

            out.append(f"| {n:,} | {full:,.0f} | {later('octree'):,.1f} | {later('octree') / full:.1%} | "
                       f"{later('total'):,.0f} | {later('inject'):,.0f} | {later('filter'):,.0f} | "
                       f"{later('rays'):,.0f} | {later('gather'):,.0f} |")
        return out

    def gather(self):
        """The gather's cost per surface sample in a 30-triangle box and a 262,249-triangle palace."""
        need_sponza()
        out = ["`vct bench SCENE --width 640 --height 360 --voxel-res R --frames 5 --static-light` (a moving camera: "
               "no injection, no filter; 6 diffuse cones of 60°):", "",
               "| scene | R | gathered samples | gather ms | µs per sample | lookups per sample | ns per lookup "
               "(wall, all threads) |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in (256, 512):
            for name, scene in (("Cornell box (built-in)", "cornell"), ("Crytek Sponza, sun", SUN)):
                j = self.bench([scene, "--width", "640", "--height", "360", "--voxel-res", str(r), "--frames", "5",
                                "--static-light"])
                g, n, look = j["stages"]["gather_diffuse"], j["gathered_samples"], j["cone_lookups"]
                out.append(f"| {name} | {r} | {n:,} | {g:,.1f} | {g * 1e3 / n:.2f} | {look / n:.1f} | "
                           f"{g * 1e6 / look:.1f} |")
        return out

    def reference(self):
        """The reference path tracer's throughput and the loading of Sponza."""
        out = ["| what | command | figure |", "| --- | --- | --- |"]
        args = ["render", "--mode", "reference", "--width", "1280", "--height", "720", "--spp", "16", "--bounces", "1",
                "-o", os.path.join(self.tmp, "c.exr")]
        r = run([self.vct] + args)
        err = r.stdout + r.stderr
        out.append(f"| path tracer, built-in Cornell box, 1280×720, 16 spp, 1 bounce | `vct {' '.join(args[:-2])}` | "
                   f"{self.throughput(err, 1280 * 720, 16)} |")
        need_sponza()
        args = ["render", "bench/sponza-sun.json", "--mode", "reference", "--spp", "4", "--bounces", "1", "-o",
                os.path.join(self.tmp, "s.exr")]
        out_, err, rss = timed([self.vct] + args)
        err = out_ + err
        out.append(f"| path tracer, Sponza + sun + sky, 1280×720, 4 spp, 1 bounce | `vct {' '.join(args[:-2])}` | "
                   f"{self.throughput(err, 1280 * 720, 4)}; peak RSS {rss:,.0f} MiB |")
        r = run(["/usr/bin/time", "-f", "%e %M", self.vct, "info", SPONZA])
        wall, kib = r.stderr.strip().splitlines()[-1].split()
        out.append(f"| load Sponza: OBJ + MTL + 86 textures with their mip chains | `vct info sponza.obj` | "
                   f"{float(wall):.2f} s wall, peak RSS {int(kib) / 1024:,.0f} MiB |")
        return out

    def throughput(self, stderr, pixels, spp):
        m = re.search(r"spp, ([0-9.]+) s, ([0-9.]+) Mrays/s", stderr)
        seconds = float(m.group(1))
        return f"{seconds:.2f} s: {pixels * spp / seconds / 1e6:.2f} M paths/s, {m.group(2)} M rays/s"

    def cycles(self):
        """vct's frame against Blender Cycles' one-sample render of the same scene (target < 1)."""
        need_sponza()
        if run(["bash", "-c", "command -v blender || true"]).stdout.strip() == "":
            raise Skip("blender is not on PATH (Debian: apt-get install blender)")
        r = subprocess.run(["bash", "bench/cycles-compare.sh", self.vct], cwd=ROOT, capture_output=True, text=True,
                           env=dict(os.environ, VCT_ARGS="--sky-light cones"))
        if r.returncode != 0:
            sys.exit(f"measure.py: bench/cycles-compare.sh failed:\n{r.stderr[-2000:]}")
        rows = ["| renderer | frame ms | ms per spp | frame / vct's | first call ms | setup ms |",
                "| --- | --- | --- | --- | --- | --- |"]
        for line in r.stdout.splitlines():
            m = re.match(r"(vct \(.*?\)|Cycles \d+ spp)\s+(.*)", line)
            if not m:
                continue
            cells = m.group(2).split()
            if m.group(1).startswith("vct"):  # frame, x vct, setup, threads
                rows.append(f"| {m.group(1)} | **{float(cells[0]):,.0f}** | | 1.00 | | {float(cells[2]):,.0f} |")
            else:  # frame, ms/spp, x vct, first, setup, threads
                rows.append(f"| {m.group(1)} | {float(cells[0]):,.0f} | {float(cells[1]):,.0f} | {cells[2]} | "
                            f"{float(cells[3]):,.0f} | {float(cells[4]):,.0f} |")
        version = next((l for l in r.stdout.splitlines() if l.startswith("machine:")), "").rsplit(",", 1)[-1].strip()
        # The same scene in both: the direct light (no bounce) of the sun and sky, converged in each.
        small = ["--width", "320", "--height", "180"]
        cy, pt = os.path.join(self.tmp, "cycles.exr"), os.path.join(self.tmp, "pt.exr")
        run(["blender", "-b", "--factory-startup", "--python", "bench/cycles_scene.py", "--", "bench/sponza-sun.json",
             "--out", cy, "--spp", "256", "--bounces", "0"] + small)
        run([self.vct, "render", "bench/sponza-sun.json", "--mode", "reference", "--spp", "256", "--bounces", "0", "-o",
             pt] + small)
        agree = json.loads(run([self.vct, "compare", pt, cy]).stdout)
        return (["`VCT_ARGS=\"--sky-light cones\" bench/cycles-compare.sh build/release/src/apps/vct` "
                 f"(bench/sponza-glossy.json, 1280×720, R = 512, 1 bounce; {version}, Cycles on the CPU, no denoising, "
                 "no adaptive sampling; vct's setup, untimed per frame: voxelize, build, the sky's voxel light):", ""]
                + rows + ["", "The same scene in both: `vct render bench/sponza-sun.json --mode reference --spp 256 --bounces 0 "
                          "--width 320 --height 180` against `blender -b --factory-startup --python bench/cycles_scene.py -- "
                          "bench/sponza-sun.json --spp 256 --bounces 0 --width 320 --height 180`: energy "
                          f"{agree['energy_ratio']:.3f} of Cycles', per-pixel relative MAE {agree['mae_rel']:.3f}."])


SECTIONS = ["sun", "interactive", "build", "frame720", "equal", "dynamic", "octree", "gather", "reference", "cycles"]


def machine_line(vct):
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    simd = json.loads(run([vct, "bench", "cornell", "--width", "16", "--height", "16", "--voxel-res", "16", "--frames",
                           "1", "--json"]).stdout)["simd"]
    commit = run(["git", "rev-parse", "--short", "HEAD"]).stdout.strip()
    dirty = " (with uncommitted changes)" if run(["git", "status", "--porcelain", "--", "src"]).stdout.strip() else ""
    date = run(["date", "-u", "+%F"]).stdout.strip()
    return f"Measured on: {cpu}, {os.cpu_count()} cores, {simd} kernels; {date}; commit {commit}{dirty}."


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vct", default=os.path.join(ROOT, "build", "release", "src", "apps", "vct"))
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--write", action="store_true", help="replace the blocks in docs/PERFORMANCE.md")
    p.add_argument("sections", nargs="*", metavar="SECTION", help=" ".join(SECTIONS))
    a = p.parse_args()
    for name in a.sections:
        if name not in SECTIONS:
            p.error(f"no section {name!r}; the sections: {' '.join(SECTIONS)}")
    vct = os.path.abspath(a.vct)
    if not os.access(vct, os.X_OK):
        sys.exit(f"measure.py: {vct} is not an executable (build the release preset, or pass --vct)")
    head = machine_line(vct)
    doc = open(DOC).read() if a.write else None
    with tempfile.TemporaryDirectory() as tmp:
        m = Measure(vct, a.rounds, tmp)
        for name in a.sections or SECTIONS:
            try:
                lines = getattr(m, name)()
            except Skip as s:
                print(f"== {name}: skipped: {s}\n", flush=True)
                continue
            block = "\n".join([head, ""] + lines)
            print(f"== {name}\n{block}\n", flush=True)
            if doc is not None:
                begin, end = f"<!-- measure:{name} -->", f"<!-- /measure:{name} -->"
                if begin not in doc or end not in doc:
                    sys.exit(f"measure.py: {DOC} has no {begin} … {end} block")
                pre, rest = doc.split(begin, 1)
                doc = pre + begin + "\n" + block + "\n" + end + rest.split(end, 1)[1]
                with open(DOC, "w") as f:
                    f.write(doc)


if __name__ == "__main__":
    main()
