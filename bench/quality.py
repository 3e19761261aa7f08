#!/usr/bin/env python3
"""The quality report: vct against the path tracer, scene by scene (docs/quality.md).

For each scene of bench/quality/ and each bounce count B it renders vct at B and vct's direct
light (`vct render --mode direct`, the same --aa and seed: vct's B = 0), takes the path tracer's
images at B and at 0 (one seed for both, so that their direct parts cancel) from a cache,
rendering the ones it lacks, and measures with `vct compare` (every metric is C++,
src/vct/image/metrics.h). It prints one Markdown block: a measured-on line, the table, the
settings. Each scene's picture (vct | truth | signed difference of the indirect light) goes to
docs/images/quality/NAME.png.

Usage: bench/quality.sh [--write] [--refresh] [--scenes a,b] [path/to/vct]
  path/to/vct   default build/release/src/apps/vct
  --write       replace the block between <!-- quality:table --> and <!-- /quality:table --> in
                docs/quality.md and the headline rows between <!-- quality:headline --> and
                <!-- /quality:headline --> in README.md
  --refresh     render the path tracer's images again even where the cache has them
  --scenes a,b  only these scenes (names as in SCENES below)
Environment:
  VCT_QUALITY_CACHE  the path tracer's images (default ~/.cache/vct-quality). An entry is keyed
                     by the scene file's content, the content of its mesh files (and .mtl files),
                     the derivation applied to it, `vct --version`, and the path tracer's options
                     (size, spp, bounces, seed), so a rerun renders nothing the cache holds; pass
                     --refresh after a change to the path tracer itself.
  QUICK=1            a smoke test: 64 pixels wide, 32 spp (QUICK_WIDTH, QUICK_SPP), pictures into
                     out/quality-quick/ (not for the docs: --write is refused).

Expected time on the project's machine (2 cores): a first full run about 25 minutes, nearly all of
it the path tracer (from its rates measured there at a small size: the point-lit Cornell box about
4 minutes, the lamp-lit one 6.5, Sponza 8, each room 2); a rerun with the cache about 2 minutes
(vct's renders, frame timings and comparisons). QUICK=1: about 1.5 minutes. Scenes whose files are
absent (../shared/scenes) are skipped with a message.
"""
import argparse
import datetime
import hashlib
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE_DIR = os.path.join(ROOT, "bench", "quality")
DOC = os.path.join(ROOT, "docs", "quality.md")
README = os.path.join(ROOT, "README.md")
IMAGES = os.path.join(ROOT, "docs", "images", "quality")
QUICK = os.environ.get("QUICK", "") not in ("", "0")

VCT_AA = 4  # primary samples per pixel of vct (the path tracer's paths cover the pixel anyway)
VCT_SEED = 1
TRUTH_SEED = 2  # the path tracer's seed, for B and for 0 alike
BLOCK = 4  # the block MAE's block size
BENCH_FRAMES = 3  # vct bench: the median of 3 frames after a warm-up

# name, title, scene file, bounce counts, size, truth spp, PNG exposure (EV) of the picture, and
# what is done to the scene before rendering:
#   derive "nolamp": the Cornell box's ceiling lamp (material `light`) is removed, in a copy of the
#     OBJ written into the cache (the scene JSON can only replace every material of a file, and
#     the third-party OBJ is not in the repo).
#   leak: the sealed room whose truth is black inside; the table's leak is vct's mean radiance
#     over the image (the camera sees only the interior) / the sunlit ground's radiance.
SCENES = [
    dict(name="cornell-point", title="Cornell box, a point light under the ceiling", file="cornell-point.json",
         bounces=[1, 2], size=(256, 256), spp=4096, ev=0.0, derive="nolamp"),
    dict(name="cornell-lamp", title="Cornell box, its ceiling lamp", file="cornell-lamp.json", bounces=[1, 2],
         size=(256, 256), spp=4096, ev=1.0),
    dict(name="sponza-sun", title="Crytek Sponza, sun + sky", file="sponza-sun.json", bounces=[1], size=(320, 180),
         spp=1024, ev=0.0),
    dict(name="room-sun", title="sealed room, sun + sky outside", file="room-sun.json", bounces=[1],
         size=(320, 240), spp=1024, ev=0.0, leak=True),
    dict(name="room-lamp", title="sealed room, a point light inside", file="room-lamp.json", bounces=[1],
         size=(320, 240), spp=1024, ev=0.0),
    dict(name="room-window", title="room with a window, sun + sky", file="room-window.json", bounces=[1],
         size=(320, 240), spp=1024, ev=0.0),
]
SETTINGS = [("default", []), ("interactive", ["--gather-scale", "2", "--sky-light", "cones"])]
# The sealed room's truth is black: its signed difference saturates at a quarter of the ground's radiance.
LEAK_DIFF_SCALE = 0.25


def log(msg):
    print(f"quality: {msg}", file=sys.stderr, flush=True)


def run(args, capture=True):
    r = subprocess.run(args, cwd=ROOT, capture_output=capture, text=True)
    if r.returncode != 0:
        err = r.stderr[-2000:] if capture else ""
        sys.exit(f"quality: `{shlex.join(args)}` failed ({r.returncode}):\n{err}")
    return r


def sha256_file(path, h):
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)


def mtl_files(obj):
    """The .mtl files an OBJ names (mtllib), those that exist."""
    out = []
    with open(obj, "rb") as f:
        for line in f:
            if line.startswith(b"mtllib"):
                for name in line.split()[1:]:
                    p = os.path.join(os.path.dirname(obj), name.decode("utf-8", "replace"))
                    if os.path.isfile(p):
                        out.append(p)
    return out


def derive_nolamp(obj, out_dir):
    """A copy of the Cornell box OBJ without the faces of material `light` (the ceiling lamp), beside a
    copy of its .mtl files; returns the copy's path."""
    os.makedirs(out_dir, exist_ok=True)
    material, kept, dropped = None, [], 0
    with open(obj, encoding="utf-8", errors="replace") as f:
        for line in f:
            words = line.split()
            if words[:1] == ["usemtl"]:
                material = words[1] if len(words) > 1 else None
            if words[:1] == ["f"] and material == "light":
                dropped += 1
                continue
            kept.append(line)
    if dropped == 0:
        sys.exit(f"quality: {obj} has no faces of material 'light' to remove")
    for m in mtl_files(obj):
        shutil.copyfile(m, os.path.join(out_dir, os.path.basename(m)))
    path = os.path.join(out_dir, os.path.splitext(os.path.basename(obj))[0] + "-nolamp.obj")
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.writelines(kept)
    os.replace(path + ".tmp", path)
    return path


def prepare_scene(scene, cache):
    """The scene file as vct renders it (mesh paths absolute, derivations applied), in the cache;
    returns (path, key material for the cache) or None when a mesh file is absent."""
    src = os.path.join(SCENE_DIR, scene["file"])
    with open(src, "rb") as f:
        text = f.read()
    doc = json.loads(text)
    h = hashlib.sha256()
    h.update(b"vct-quality 1\0" + text + b"\0" + scene.get("derive", "").encode() + b"\0")
    for mesh in doc["meshes"]:
        path = os.path.normpath(os.path.join(os.path.dirname(src), mesh["file"]))
        if not os.path.isfile(path):
            log(f"{scene['name']}: {os.path.relpath(path, ROOT)} is absent; skipping (the shared scenes are not in "
                "the repo)")
            return None
        sha256_file(path, h)
        for m in mtl_files(path) if path.lower().endswith(".obj") else []:
            sha256_file(m, h)
        if scene.get("derive") == "nolamp":
            path = derive_nolamp(path, os.path.join(cache, "derived", scene["name"]))
        mesh["file"] = path
    scenes = os.path.join(cache, "scenes")
    os.makedirs(scenes, exist_ok=True)
    out = os.path.join(scenes, scene["name"] + ".json")
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)
    return out, h, doc


def ground_radiance(doc):
    """The sunlit ground's luminance far from the room, analytically: a diffuse ground of albedo
    rho under the sun (irradiance E, at angle theta from the zenith) and a uniform sky L:
    rho * (Y(E) cos(theta) / pi + Y(L)). The light the room's outer walls reflect onto it is left out."""
    Y = lambda c: 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
    ground = next(m for m in doc["meshes"] if os.path.basename(m["file"]) == "ground.obj")
    rho = Y(ground["material"]["albedo"])
    sun = next(l for l in doc["lights"] if l["type"] == "directional")
    d = sun["direction"]
    cos_theta = -d[1] / math.sqrt(sum(x * x for x in d))
    return rho * (Y(sun["irradiance"]) * max(cos_theta, 0.0) / math.pi + Y(doc["environment"]["radiance"]))


def truth(vct, scene_json, entry, size, spp, bounces, refresh):
    """The path tracer's image at `bounces` from the cache, rendered if absent (or --refresh)."""
    w, h = size
    path = os.path.join(entry, f"truth-{w}x{h}-{spp}spp-b{bounces}-seed{TRUTH_SEED}.exr")
    if os.path.isfile(path) and os.path.isfile(path + ".json") and not refresh:
        log(f"  path tracer, B = {bounces}: cached ({os.path.basename(path)})")
        return path, json.load(open(path + ".json"))["seconds"], True
    os.makedirs(entry, exist_ok=True)
    args = [vct, "render", scene_json, "--mode", "reference", "--width", str(w), "--height", str(h), "--spp",
            str(spp), "--bounces", str(bounces), "--seed", str(TRUTH_SEED), "-o", path]
    log(f"  path tracer, B = {bounces}, {w}x{h}, {spp} spp ...")
    t0 = time.monotonic()
    run(args)
    seconds = time.monotonic() - t0
    with open(path + ".json", "w") as f:
        json.dump({"seconds": seconds, "command": args[1:]}, f)
    return path, seconds, False


def compare(vct, a, b, da, db, *extra):
    return json.loads(run([vct, "compare", a, b, "--direct", da, db] + list(extra)).stdout)


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}f}"


def measure_scene(vct, scene, cache, work, images, refresh):
    prepared = prepare_scene(scene, cache)
    if prepared is None:
        return None
    scene_json, h, doc = prepared
    size, spp = scene["size"], scene["spp"]
    if QUICK:
        qw = int(os.environ.get("QUICK_WIDTH", "64"))
        size, spp = (qw, max(1, round(qw * size[1] / size[0]))), int(os.environ.get("QUICK_SPP", "32"))
    w, hgt = size
    version = run([vct, "--version"]).stdout.strip()
    h.update(version.encode())
    entry = os.path.join(cache, f"{scene['name']}-{h.hexdigest()[:16]}")
    log(f"{scene['name']}: {w}x{hgt}, cache {entry}")
    t0_path, t0_s, t0_cached = truth(vct, scene_json, entry, size, spp, 0, refresh)
    dims = ["--width", str(w), "--height", str(hgt)]
    vct_common = [scene_json] + dims + ["--aa", str(VCT_AA), "--seed", str(VCT_SEED)]
    direct = os.path.join(work, scene["name"] + "-direct.exr")
    run([vct, "render"] + vct_common + ["--mode", "direct", "-o", direct])
    ground = ground_radiance(doc) if scene.get("leak") else None
    rows, truth_info = [], []
    for b in scene["bounces"]:
        tb_path, tb_s, tb_cached = truth(vct, scene_json, entry, size, spp, b, refresh)
        truth_info.append((b, tb_s, tb_cached))
        for setting, flags in SETTINGS:
            log(f"  vct, B = {b}, {setting}")
            img = os.path.join(work, f"{scene['name']}-{setting}-b{b}.exr")
            run([vct, "render"] + vct_common + ["--bounces", str(b)] + flags + ["-o", img])
            extra = []
            if setting == "default" and b == scene["bounces"][0]:
                os.makedirs(images, exist_ok=True)
                extra = ["--strip", os.path.join(images, scene["name"] + ".png"), "--exposure", str(scene["ev"])]
                if ground is not None:
                    extra += ["--diff-scale", str(LEAK_DIFF_SCALE * ground)]
            blocks = compare(vct, img, tb_path, direct, t0_path, "--block", str(BLOCK), *extra)
            pixels = compare(vct, img, tb_path, direct, t0_path)
            bench = json.loads(run([vct, "bench"] + vct_common + ["--bounces", str(b)] + flags +
                                   ["--frames", str(BENCH_FRAMES), "--json"]).stdout)
            rows.append(dict(scene=scene, bounces=b, setting=setting, whole=pixels, blocks=blocks["indirect"],
                             pixels=pixels["indirect"], grain=pixels["indirect_grain"],
                             truth_grain=pixels["reference_indirect_grain"],
                             leak=None if ground is None else pixels["mean"] / ground,
                             truth_leak=None if ground is None else pixels["reference_mean"] / ground,
                             frame_ms=bench["frame_ms"]))
    info = dict(scene=scene, size=size, spp=spp, b0=(t0_s, t0_cached), truths=truth_info, ground=ground,
                res=doc.get("render", {}).get("voxel_resolution", 256))
    return rows, info


def table(rows):
    out = ["| scene | B | vct | energy | MAE | SSIM | indirect energy | indirect MAE 4×4 | indirect MAE px | "
           "grain vct (truth) | leak vct (truth) | frame ms |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        w = r["whole"]
        leak = "—" if r["leak"] is None else f"{100 * r['leak']:.2f} % ({100 * r['truth_leak']:.2f} %)"
        out.append(f"| {r['scene']['title']} | {r['bounces']} | {r['setting']} | {fmt(w['energy_ratio'])} | "
                   f"{fmt(w['mae_rel'])} | {fmt(w['ssim'])} | {fmt(r['pixels']['energy_ratio'])} | "
                   f"{fmt(r['blocks']['mae_rel'])} | {fmt(r['pixels']['mae_rel'])} | "
                   f"{fmt(r['grain'])} ({fmt(r['truth_grain'])}) | {leak} | {r['frame_ms']:,.0f} |")
    return out


def headline(rows):
    out = ["| scene | indirect energy | indirect MAE 4×4 | SSIM | grain vct (truth) | leak | frame ms |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if r["setting"] != "default" or r["bounces"] != 1:
            continue
        leak = "—" if r["leak"] is None else f"{100 * r['leak']:.2f} %"
        out.append(f"| {r['scene']['title']} | {fmt(r['pixels']['energy_ratio'])} | {fmt(r['blocks']['mae_rel'])} | "
                   f"{fmt(r['whole']['ssim'])} | {fmt(r['grain'])} ({fmt(r['truth_grain'])}) | {leak} | "
                   f"{r['frame_ms']:,.0f} |")
    return out


def settings_table(infos):
    out = ["| scene | size | R | truth spp | truth seconds (B = 0; B = …) | sunlit ground, W/(m²·sr) |",
           "| --- | --- | --- | --- | --- | --- |"]
    for i in infos:
        seconds = lambda s: f"{s:,.0f}" if s >= 10 else f"{s:.1f}"
        times = [seconds(i["b0"][0])] + [seconds(s) for _, s, _ in i["truths"]]
        ground = "—" if i["ground"] is None else f"{i['ground']:.3f}"
        out.append(f"| {i['scene']['title']} | {i['size'][0]}×{i['size'][1]} | {i['res']} | {i['spp']} | "
                   f"{'; '.join(times)} | {ground} |")
    return out


def machine_line(vct):
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    commit = run(["git", "rev-parse", "--short", "HEAD"]).stdout.strip()
    dirty = run(["git", "status", "--porcelain", "--", "src", "bench"]).stdout.strip()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    return (f"Measured on: {cpu}, {os.cpu_count()} cores; {date}; commit {commit}"
            f"{' (with uncommitted changes)' if dirty else ''}.")


def replace_block(path, name, lines):
    with open(path) as f:
        text = f.read()
    begin, end = f"<!-- {name} -->", f"<!-- /{name} -->"
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        sys.exit(f"quality: {os.path.relpath(path, ROOT)} has no {begin} … {end} markers")
    text = pattern.sub(lambda _: begin + "\n" + "\n".join(lines) + "\n" + end, text, count=1)
    with open(path, "w") as f:
        f.write(text)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vct", nargs="?", default=os.path.join("build", "release", "src", "apps", "vct"))
    p.add_argument("--write", action="store_true")
    p.add_argument("--refresh", action="store_true")
    p.add_argument("--scenes", default="")
    a = p.parse_args()
    vct = os.path.abspath(os.path.join(ROOT, a.vct)) if not os.path.isabs(a.vct) else a.vct
    if not os.access(vct, os.X_OK):
        sys.exit(f"quality: {vct} is not an executable; build it first (cmake --build --preset release)")
    if a.write and QUICK:
        sys.exit("quality: QUICK=1 is a smoke test; --write is refused")
    names = [n for n in a.scenes.split(",") if n]
    unknown = set(names) - {s["name"] for s in SCENES}
    if unknown:
        sys.exit(f"quality: unknown scene(s) {', '.join(sorted(unknown))}; known: "
                 f"{', '.join(s['name'] for s in SCENES)}")
    cache = os.path.expanduser(os.environ.get("VCT_QUALITY_CACHE", "~/.cache/vct-quality"))
    images = os.path.join(ROOT, "out", "quality-quick") if QUICK else IMAGES
    rows, infos = [], []
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="vct-quality-") as work:
        for scene in SCENES:
            if names and scene["name"] not in names:
                continue
            r = measure_scene(vct, scene, cache, work, images, a.refresh)
            if r is not None:
                rows += r[0]
                infos.append(r[1])
    if not rows:
        sys.exit("quality: no scene was measured")
    note = (f"vct: `--aa {VCT_AA} --seed {VCT_SEED}`, R and the rest from each scene file; \"interactive\" adds "
            f"`{' '.join(SETTINGS[1][1])}`. Truth: `vct render --mode reference --seed {TRUTH_SEED}` at B and at 0 "
            f"bounces. Frame ms: `vct bench --frames {BENCH_FRAMES} --json` frame_ms (the median frame after a "
            "warm-up, with its light injected and filtered again; the octree build is setup, untimed).")
    block = [machine_line(vct), "", note, ""] + table(rows) + ["", "Settings (`QUICK=1`)" if QUICK else "Settings:",
                                                              ""] + settings_table(infos)
    print("\n".join(block))
    log(f"done in {time.monotonic() - start:,.0f} s; pictures in {os.path.relpath(images, ROOT)}/")
    if a.write:
        replace_block(DOC, "quality:table", block)
        replace_block(README, "quality:headline", [machine_line(vct), ""] + headline(rows))
        log(f"wrote {os.path.relpath(DOC, ROOT)} and {os.path.relpath(README, ROOT)}")


if __name__ == "__main__":
    main()
