"""Render a vct scene JSON (docs/scene-format.md) with Blender Cycles, for timing and image comparisons.

    blender -b --factory-startup --python bench/cycles_scene.py -- SCENE.json --out OUT.png \
        [--spp N] [--bounces B] [--width W] [--height H] [--threads T] [--repeat K] [--seed S] \
        [--linear-textures] [--json times.json]

--width/--height/--bounces default to the scene's `render` values (640x360, 1 bounce), --spp to 1,
--threads to all cores. OUT ending in .exr is written linear (float; `vct compare OUT.exr REF.exr`
against `vct render SCENE --mode reference -o REF.exr`); .png is 8-bit sRGB with Blender's
'Standard' view transform, as vct writes PNGs (clamp, sRGB curve).
--json writes {"import_s", "render_s": [...], "first_render_s", "warm_render_s", ...}: import_s is the
scene build in Python (mesh import, materials, lights); each render_s entry is one bpy render call.
The first call does everything Cycles does for a frame (scene sync, BVH build, texture loading,
sampling); with --repeat K > 1 the scene is rendered K times with persistent data, the later calls
reuse the BVH and the textures, so warm_render_s (their median) is the sampling cost, as `vct bench`
times frames after an untimed setup. Only the last render is written to OUT (persistent data does not
change it). bench/cycles-compare.sh drives this script for its table. Glossy materials from glTF files
need numpy in Blender's Python (Debian: apt-get install python3-numpy).

How the vct scene maps onto Cycles (Blender 3.4.1; each point checked against `vct render --mode
reference` on small test scenes):
- Coordinates: vct is +Y up, Blender +Z up; the world point (x, y, z) becomes (x, -z, y), the axis
  conversion the OBJ and glTF importers apply to files, so a mesh's T*R*S is conjugated by it.
- Camera: position/target/up as given, sensor fit VERTICAL so that fov_y_deg is the vertical field
  of view at any aspect; without a camera, vct's framing camera from the transformed vertices.
- Bounces: vct's --bounces B counts the reflections after the first visible surface (B = 1: light ->
  surface -> visible surface). Cycles' max_bounces counts the same (0 = direct light only), so
  max_bounces = diffuse = glossy = transmission = B (max_bounces = B + 1 renders untextured Sponza
  15% brighter than vct). Alpha-mask hits are Cycles' transparent bounces, counted apart, set to
  64: vct's rays pass holes without a limit.
- Material: vct's model is f = albedo/pi + ks*(n+2)/(2pi)*cos^n(alpha) (Lambert + normalized Phong
  about the mirror direction, no Fresnel). It becomes Diffuse BSDF(albedo) + Glossy BSDF(GGX) +
  Emission through Add shaders (not Principled, whose Fresnel and diffuse/specular split differ).
  Roughness: vct's own glTF conversion (exponentFromRoughness, scene.h) is n = (1/a^2 - 1)/2 with
  GGX a = roughness^2; inverted, roughness = (2n + 1)^(-1/4) (n = 200 -> 0.224, n = 10 -> 0.467,
  n = 1 -> 0.760), so a glTF roughness round-trips, clamped as vct clamps n to 1..10000. The Phong
  lobe reflects ks*cos(theta_o) in all (theta_o: view to normal), GGX about ks at any angle, so the
  Glossy colour is ks*|cos theta_o| (see _phong_energy; without it a glossy floor seen at grazing
  angles is 2-4x brighter in Cycles). Emission strength 1: radiance = colour, W/(m^2 sr), both sides.
- MTL (read here, with tinyobjloader's defaults, not from the importer's Principled values):
  Kd x map_Kd (sRGB), Ks, Ns, Ke x map_Ke, map_d masks (cutoff 0.5; the alpha channel if the file
  has one, else the first channel), bump/map_bump/norm as tangent-space normal maps only when the
  image is bluish on average (vct's test); map_Ks and height maps are ignored, as by vct. Unknown
  material names and faces without one are diffuse 0.8.
- Lights (measured: a diffuse plane under each light in Cycles): a Sun of strength S gives
  irradiance S W/m^2, so strength = irradiance. A point light of power P W has radiant intensity
  P/(4 pi) W/sr, so P = 4 pi * intensity, with radius 0 (Blender's 0.25 m default softens shadows).
  A spot has the same intensity on its axis, but Cycles 3.4 also scales it by cos(theta) to the
  axis, which a light node (strength 1/cos(theta)) undoes; spot_size = 2*outer_deg and
  spot_blend = (cos inner - cos outer)/(1 - cos outer) give vct's smoothstep exactly. Colours above 1
  go into the power (colour = value / max component).
- Environment: uniform radiance -> Background colour, strength 1 (radiance); a map -> Environment
  Texture turned -90 deg about Blender's Z so that vct's layout (centre column -Z, 3/4 across +X)
  holds, strength = scale.
- Render: Cycles CPU, fixed seed, no denoising, no adaptive sampling, no path guiding, no light tree
  (Blender >= 3.5: vct samples its few lights without one), no clamping, no glossy blur, light
  threshold 0, box pixel filter 1 px (vct jitters uniformly in the pixel), 'Standard' view transform,
  no dither.
Agreement (`vct compare` energy_ratio, Cycles over vct, small renders of 16-256 spp): a plane under
point, spot, sun and an emitter 1.000; a glossy floor (ks 0.5, n 200) under sun and sky 1.003;
environment maps 1.000; Sponza, sky only, untextured, B = 0: 1.000 (every third of the image within
0.6%); untextured Sponza with sun, sky and the glossy floor, B = 1: 0.987 (vct against itself:
0.996); the Damaged Helmet (glTF) 0.999; bench/sponza-glossy.json B = 0: 0.995, B = 1: 0.976
(top/middle/bottom thirds 0.954/0.937/1.002; vct against itself with another seed: 1.002, thirds
within 0.8%).
Limitations: what remains on textured Sponza is texture filtering and normal maps: Cycles filters
8-bit sRGB textures before decoding them, without mip-maps (--linear-textures decodes them first:
0.979 at B = 1), and builds its normal-map tangents with MikkTSpace; the lobe shapes of GGX and Phong
differ at grazing angles. Animations are rendered at their first key (t >= 0 only). glTF materials
are rebuilt from the importer's Principled BSDF inputs (base colour, metallic, roughness, emission,
alpha, normal); glTF lights are kept as Blender's importer converts them. OBJ vertex colours are not
imported. The spot-light compensation was measured on 3.4.1; other versions need the check again.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import sys
import tempfile
import time
import warnings

import bpy
from mathutils import Matrix, Vector

# vct world (+Y up) -> Blender world (+Z up).
C = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))
C_INV = C.inverted()
MAX_EXPONENT = 10000.0
TRANSPARENT_BOUNCES = 64


def die(msg):
    print(f"cycles_scene.py: error: {msg}", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(2)  # sys.exit inside --python leaves Blender running in some versions


def warn(msg):
    print(f"cycles_scene.py: warning: {msg}", file=sys.stderr)


def to_b(v):
    """A vct position or direction in Blender's frame."""
    return Vector((v[0], -v[2], v[1]))


def roughness_from_exponent(n):
    n = min(max(float(n), 0.0), MAX_EXPONENT)
    return (2.0 * n + 1.0) ** -0.25


def colour_power(rgb, factor=1.0):
    """(colour with max component 1, scalar) for Blender's light colour x energy."""
    m = max(rgb)
    if m <= 0.0:
        return (1.0, 1.0, 1.0), 0.0
    return tuple(c / m for c in rgb), m * factor


def grey3(v, default):
    if v is None:
        return tuple(default)
    if isinstance(v, (int, float)):
        return (float(v),) * 3
    return tuple(float(x) for x in v)


def at_first_key(owner, what):
    """The owner's values at t = 0 where its animation allows reading them off the first key."""
    anim = owner.get("animation")
    if not anim:
        return owner
    keys = anim["keys"]
    t0 = float(keys[0]["t"])
    if t0 < 0.0 or (anim.get("loop") and t0 != 0.0):
        die(f"{what}: an animation whose t = 0 is not its first key is not supported")
    warn(f"{what}: animated; rendering t = 0 (its first key)")
    out = dict(owner)
    out.update({k: v for k, v in keys[0].items() if k != "t"})
    return out


# ---- materials -------------------------------------------------------------------------------------


def parse_mtl(path):
    """{name: dict} with tinyobjloader's defaults (Kd 0, Ks 0, Ns 1, Ke 0), as vct's loader reads it."""
    mats = {}
    cur = None
    base = os.path.dirname(path)

    def tex(rest):
        # The file name is the last token; earlier tokens are options such as -bm 1.
        name = rest.split()[-1].replace("\\", "/")
        return os.path.normpath(os.path.join(base, name))

    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.split(None, 1)
            key, rest = parts[0], (parts[1] if len(parts) > 1 else "")
            if key == "newmtl":
                cur = {"Kd": (0.0,) * 3, "Ks": (0.0,) * 3, "Ke": (0.0,) * 3, "Ns": 1.0}
                mats[rest.strip()] = cur
            elif cur is None or not rest:
                continue
            elif key in ("Kd", "Ks", "Ke"):
                nums = [float(x) for x in rest.split()[:3]]
                cur[key] = tuple(nums * 3 if len(nums) == 1 else nums)
            elif key == "Ns":
                cur["Ns"] = float(rest.split()[0])
            elif key in ("map_Kd", "map_Ke", "map_d"):
                cur[key] = tex(rest)
            elif key in ("map_bump", "map_Bump", "bump"):
                cur["bump"] = tex(rest)
            elif key == "norm":
                cur["norm"] = tex(rest)
    for m in mats.values():
        for k in ("Kd", "Ks", "Ke"):
            m[k] = tuple(max(0.0, x) if math.isfinite(x) else 0.0 for x in m[k])
        m["Ns"] = max(0.0, m["Ns"]) if math.isfinite(m["Ns"]) else 0.0
    return mats


_images = {}
LINEAR_TEXTURES = {"dir": None}  # set by --linear-textures: a temporary folder for the EXR copies


def load_image(path, srgb):
    key = (path, srgb)
    if key not in _images:
        if not os.path.isfile(path):
            warn(f"texture {path} is missing; ignored")
            _images[key] = None
        else:
            img = bpy.data.images.load(path, check_existing=False)
            img.colorspace_settings.name = "sRGB" if srgb else "Non-Color"
            if srgb and LINEAR_TEXTURES["dir"] and not img.is_float:
                img = linear_copy(img)
            _images[key] = img
    return _images[key]


def linear_copy(img):
    """A half-float linear copy of an 8-bit sRGB texture. Cycles keeps 8-bit sRGB textures as bytes
    and interpolates them before decoding, which darkens contrasty textures (decode is convex);
    vct decodes first and filters linear values. Saving as EXR decodes at C speed."""
    scene = bpy.context.scene
    fmt = scene.render.image_settings
    saved = (fmt.file_format, fmt.color_mode, fmt.color_depth)
    fmt.file_format, fmt.color_mode, fmt.color_depth = "OPEN_EXR", "RGBA", "16"
    path = os.path.join(LINEAR_TEXTURES["dir"], f"{len(_images)}_{bpy.path.clean_name(img.name)}.exr")
    img.save_render(path, scene=scene)
    fmt.file_format, fmt.color_mode, fmt.color_depth = saved
    bpy.data.images.remove(img)
    return bpy.data.images.load(path, check_existing=False)


def file_channels(img):
    bits = img.depth
    per = 8 if bits <= 32 else (16 if bits <= 64 else 32)
    return max(1, bits // per)


def looks_like_normal_map(img):
    """vct's test (load_obj.cpp): the image's mean has blue clearly above red and green."""
    if img is None or file_channels(img) < 3:
        return False
    # A small copy averages the image well enough, without numpy (Debian's Blender has none).
    small = img.copy()
    small.scale(16, 16)
    px = small.pixels[:]
    bpy.data.images.remove(small)
    n = len(px) // 4
    mean = [sum(px[c::4]) / n for c in range(3)]
    return mean[2] > max(mean[0], mean[1]) + 0.15


def build_material(name, albedo=(0.8,) * 3, specular=(0.0,) * 3, roughness=None, emission=(0.0,) * 3):
    """vct's material from constants: Diffuse(albedo) + Glossy GGX(ks) + Emission. `roughness` None
    is vct's default exponent 1. Textures and masks are wired in afterwards (mtl_material)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*albedo, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert, not Oren-Nayar
    shader = diffuse.outputs[0]
    if max(specular) > 0.0:
        glossy = nt.nodes.new("ShaderNodeBsdfGlossy")
        glossy.distribution = "GGX"
        glossy.inputs["Color"].default_value = (*specular, 1.0)
        glossy.inputs["Roughness"].default_value = roughness_from_exponent(1.0) if roughness is None else roughness
        shader = _add(nt, shader, glossy.outputs[0])
    if max(emission) > 0.0:
        e = nt.nodes.new("ShaderNodeEmission")
        e.inputs["Color"].default_value = (*emission, 1.0)
        e.inputs["Strength"].default_value = 1.0  # strength 1: radiance = colour, W/(m^2 sr)
        shader = _add(nt, shader, e.outputs[0])
    nt.links.new(shader, out.inputs["Surface"])
    return mat


def _phong_energy(nt):
    """Scales each Glossy colour by cos(theta_o), the angle of the view to the shading normal.

    vct's normalized Phong lobe about the mirror direction reflects ks*cos(theta_o) in all (the
    cosine of the incident angle follows the mirror direction), GGX about ks at every angle: without
    this a glossy floor seen at grazing angles is 2-4x brighter in Cycles than in vct."""
    for g in [n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfGlossy"]:
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        dot = nt.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        nt.links.new(geo.outputs["Incoming"], dot.inputs[0])
        normal = g.inputs["Normal"].links[0].from_socket if g.inputs["Normal"].links else geo.outputs["Normal"]
        nt.links.new(normal, dot.inputs[1])
        cos = nt.nodes.new("ShaderNodeMath")
        cos.operation = "ABSOLUTE"
        nt.links.new(dot.outputs["Value"], cos.inputs[0])
        scale = nt.nodes.new("ShaderNodeVectorMath")
        scale.operation = "SCALE"
        colour = g.inputs["Color"]
        if colour.links:
            nt.links.new(colour.links[0].from_socket, scale.inputs[0])
        else:
            scale.inputs[0].default_value = tuple(colour.default_value[:3])
        nt.links.new(cos.outputs[0], scale.inputs["Scale"])
        nt.links.new(scale.outputs[0], colour)


def _add(nt, a, b):
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(a, add.inputs[0])
    nt.links.new(b, add.inputs[1])
    return add.outputs[0]


def mtl_material(label, m):
    albedo_img = load_image(m["map_Kd"], True) if "map_Kd" in m else None
    emis_img = load_image(m["map_Ke"], True) if "map_Ke" in m and max(m["Ke"]) > 0.0 else None
    alpha_img = load_image(m["map_d"], False) if "map_d" in m else None
    bump = m.get("norm") or m.get("bump")
    normal_img = load_image(bump, False) if bump else None
    if normal_img is not None and not looks_like_normal_map(normal_img):
        warn(f"material '{label}': bump map {bump} is a height map, not a normal map; ignored")
        normal_img = None
    mat = build_material(label, albedo=m["Kd"], specular=m["Ks"], roughness=roughness_from_exponent(m["Ns"]),
                         emission=m["Ke"] if emis_img is None else (0.0,) * 3)
    nt = mat.node_tree
    diffuse = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfDiffuse")
    if albedo_img is not None:
        _wire_mul(nt, _tex(nt, albedo_img).outputs["Color"], m["Kd"], diffuse.inputs["Color"])
    if normal_img is not None:
        nm = nt.nodes.new("ShaderNodeNormalMap")
        nm.space = "TANGENT"
        nt.links.new(_tex(nt, normal_img).outputs["Color"], nm.inputs["Color"])
        for n in nt.nodes:
            if n.bl_idname in ("ShaderNodeBsdfDiffuse", "ShaderNodeBsdfGlossy"):
                nt.links.new(nm.outputs["Normal"], n.inputs["Normal"])
    if emis_img is not None:
        _add_emission(nt, _tex(nt, emis_img).outputs["Color"], m["Ke"])
    if alpha_img is not None:
        t = _tex(nt, alpha_img)
        src = t.outputs["Alpha"] if file_channels(alpha_img) in (2, 4) else _first_channel(nt, t)
        _add_alpha_mask(nt, src, 0.5)
    _phong_energy(nt)
    return mat


def _tex(nt, img):
    n = nt.nodes.new("ShaderNodeTexImage")
    n.image = img
    n.interpolation = "Linear"
    return n


def _wire_mul(nt, socket, const, dest):
    n = nt.nodes.new("ShaderNodeVectorMath")
    n.operation = "MULTIPLY"
    nt.links.new(socket, n.inputs[0])
    n.inputs[1].default_value = tuple(const)
    nt.links.new(n.outputs[0], dest)


def _first_channel(nt, tex):
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tex.outputs["Color"], sep.inputs[0])
    return sep.outputs["X"]


def _surface_link(nt):
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    return out, out.inputs["Surface"].links[0].from_socket


def _add_emission(nt, colour_socket, const):
    out, shader = _surface_link(nt)
    e = nt.nodes.new("ShaderNodeEmission")
    e.inputs["Strength"].default_value = 1.0
    _wire_mul(nt, colour_socket, const, e.inputs["Color"])
    nt.links.new(_add(nt, shader, e.outputs[0]), out.inputs["Surface"])


def _add_alpha_mask(nt, alpha_socket, cutoff):
    out, shader = _surface_link(nt)
    hole = nt.nodes.new("ShaderNodeMath")
    hole.operation = "LESS_THAN"
    nt.links.new(alpha_socket, hole.inputs[0])
    hole.inputs[1].default_value = cutoff
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(hole.outputs[0], mix.inputs[0])
    nt.links.new(shader, mix.inputs[1])
    nt.links.new(nt.nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])


def override_material(label, spec):
    mat = build_material(label, albedo=grey3(spec.get("albedo"), (0.8, 0.8, 0.8)),
                          specular=grey3(spec.get("specular"), (0.0, 0.0, 0.0)),
                          roughness=roughness_from_exponent(spec.get("exponent", 1.0)),
                          emission=grey3(spec.get("emission"), (0.0, 0.0, 0.0)))
    _phong_energy(mat.node_tree)
    return mat


def gltf_material(label, src):
    """vct's glTF conversion of the importer's Principled BSDF: albedo = base(1 - metallic),
    ks = mix(0.04, base, metallic), roughness as is (clamped as vct clamps the exponent)."""
    if src is None or not src.use_nodes:
        return build_material(label)
    p = next((n for n in src.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if p is None:
        warn(f"material '{src.name}' has no Principled BSDF; diffuse 0.8 instead")
        return build_material(label)
    mat = src.copy()
    mat.name = label
    nt = mat.node_tree
    p = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")

    def source(name):
        s = p.inputs[name]
        return s.links[0].from_socket if s.links else None

    def value_node(name):
        s = p.inputs[name]
        if s.links:
            return s.links[0].from_socket
        n = nt.nodes.new("ShaderNodeValue")
        v = s.default_value
        n.outputs[0].default_value = v if isinstance(v, float) else v[0]
        return n.outputs[0]

    def colour_node(name):
        s = p.inputs[name]
        if s.links:
            return s.links[0].from_socket
        n = nt.nodes.new("ShaderNodeRGB")
        n.outputs[0].default_value = tuple(s.default_value)
        return n.outputs[0]

    base, metallic = colour_node("Base Color"), value_node("Metallic")
    one_minus = nt.nodes.new("ShaderNodeMath")
    one_minus.operation = "SUBTRACT"
    one_minus.inputs[0].default_value = 1.0
    nt.links.new(metallic, one_minus.inputs[1])
    albedo = nt.nodes.new("ShaderNodeVectorMath")
    albedo.operation = "SCALE"
    nt.links.new(base, albedo.inputs[0])
    nt.links.new(one_minus.outputs[0], albedo.inputs["Scale"])
    ks = nt.nodes.new("ShaderNodeMix") if bpy.app.version >= (3, 4, 0) else nt.nodes.new("ShaderNodeMixRGB")
    if ks.bl_idname == "ShaderNodeMix":
        ks.data_type = "RGBA"
        nt.links.new(metallic, ks.inputs["Factor"])
        ks.inputs[6].default_value = (0.04, 0.04, 0.04, 1.0)
        nt.links.new(base, ks.inputs[7])
        ks_out = ks.outputs[2]
    else:
        nt.links.new(metallic, ks.inputs["Fac"])
        ks.inputs["Color1"].default_value = (0.04, 0.04, 0.04, 1.0)
        nt.links.new(base, ks.inputs["Color2"])
        ks_out = ks.outputs[0]
    rough = nt.nodes.new("ShaderNodeClamp")
    nt.links.new(value_node("Roughness"), rough.inputs["Value"])
    rough.inputs["Min"].default_value = roughness_from_exponent(MAX_EXPONENT)
    rough.inputs["Max"].default_value = roughness_from_exponent(1.0)
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    nt.links.new(albedo.outputs[0], diffuse.inputs["Color"])
    glossy = nt.nodes.new("ShaderNodeBsdfGlossy")
    glossy.distribution = "GGX"
    nt.links.new(ks_out, glossy.inputs["Color"])
    nt.links.new(rough.outputs[0], glossy.inputs["Roughness"])
    normal = source("Normal")
    if normal is not None:
        nt.links.new(normal, diffuse.inputs["Normal"])
        nt.links.new(normal, glossy.inputs["Normal"])
    shader = _add(nt, diffuse.outputs[0], glossy.outputs[0])
    emis_name = "Emission" if "Emission" in p.inputs else "Emission Color"
    strength = p.inputs["Emission Strength"].default_value if "Emission Strength" in p.inputs else 1.0
    emis = p.inputs[emis_name]
    if emis.links or max(emis.default_value[:3]) > 0.0:
        e = nt.nodes.new("ShaderNodeEmission")
        e.inputs["Strength"].default_value = strength
        if emis.links:
            nt.links.new(emis.links[0].from_socket, e.inputs["Color"])
        else:
            e.inputs["Color"].default_value = tuple(emis.default_value)
        shader = _add(nt, shader, e.outputs[0])
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(shader, out.inputs["Surface"])
    alpha = source("Alpha")
    if alpha is not None or p.inputs["Alpha"].default_value < 1.0:
        if alpha is None:
            v = nt.nodes.new("ShaderNodeValue")
            v.outputs[0].default_value = p.inputs["Alpha"].default_value
            alpha = v.outputs[0]
        # The importer keeps a MASK material's cutoff there (Blender < 4.2); BLEND is cut at 0.5 by vct.
        cutoff = getattr(mat, "alpha_threshold", 0.5) if getattr(mat, "blend_method", "") == "CLIP" else 0.5
        _add_alpha_mask(nt, alpha, cutoff)
    nt.nodes.remove(p)
    _phong_energy(nt)
    return mat


# ---- scene -------------------------------------------------------------------------------------------


def placement(spec):
    t = spec.get("translate", [0, 0, 0])
    r = [math.radians(float(a)) for a in spec.get("rotate_deg", [0, 0, 0])]
    s = grey3(spec.get("scale"), (1, 1, 1))
    scale = Matrix.Diagonal((s[0], s[1], s[2], 1.0))
    rot = Matrix.Rotation(r[2], 4, "Z") @ Matrix.Rotation(r[1], 4, "Y") @ Matrix.Rotation(r[0], 4, "X")
    return Matrix.Translation(Vector(t)) @ rot @ scale


def import_mesh(path, pointer):
    ext = os.path.splitext(path)[1].lower()
    if not os.path.isfile(path):
        die(f"{pointer}/file: {path}: no such file")
    before = set(bpy.data.objects)
    mats_before = set(bpy.data.materials)
    if ext == ".obj":
        # Both importers map file +Y to Blender +Z and file -Z to +Y by default: the matrix C.
        if hasattr(bpy.ops.wm, "obj_import"):
            bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
        else:
            bpy.ops.import_scene.obj(filepath=path, axis_forward="-Z", axis_up="Y")
    elif ext in (".gltf", ".glb"):
        try:
            import numpy
        except ImportError:
            die(f"{pointer}/file: Blender's glTF importer needs numpy (Debian: apt-get install python3-numpy)")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            missing = not hasattr(numpy, "bool")
        if missing:
            numpy.bool = bool  # Blender 3.4's importer uses the alias that numpy 1.24 (Debian 12) removed
        bpy.ops.import_scene.gltf(filepath=path)
    else:
        die(f"{pointer}/file: unsupported extension {ext}")
    new = [o for o in bpy.data.objects if o not in before]
    new_mats = [m for m in bpy.data.materials if m not in mats_before]
    return new, new_mats


def setup_meshes(doc, base):
    gltf_cameras, gltf_lights = [], []
    mesh_objects = []
    for i, spec in enumerate(doc["meshes"]):
        pointer = f"/meshes/{i}"
        spec = at_first_key(spec, pointer)
        path = spec["file"] if os.path.isabs(spec["file"]) else os.path.join(base, spec["file"])
        path = os.path.normpath(path)
        objs, imported_mats = import_mesh(path, pointer)
        k = C @ placement(spec) @ C_INV
        for o in objs:
            if o.parent is None or o.parent not in objs:
                o.matrix_world = k @ o.matrix_world
        gltf = path.lower().endswith((".gltf", ".glb"))
        gltf_cameras += [o for o in objs if o.type == "CAMERA"]
        gltf_lights += [o for o in objs if o.type == "LIGHT"]
        meshes = [o for o in objs if o.type == "MESH"]
        mesh_objects += meshes
        label = f"{os.path.basename(path)}:{pointer}"
        if "material" in spec:
            m = override_material(f"{label}/material", spec["material"])
            for o in meshes:
                o.data.materials.clear()
                o.data.materials.append(m)
        elif gltf:
            made = {}
            for o in meshes:
                if not o.data.materials:
                    o.data.materials.append(None)
                for s in o.material_slots:
                    key = s.material.name if s.material else None
                    if key not in made:
                        made[key] = gltf_material(f"{label}:{key}", s.material)
                    s.material = made[key]
        else:
            mtl = {}
            with open(path, encoding="utf-8", errors="replace") as f:
                for line in f:
                    if line.startswith("mtllib"):
                        for name in line.split(None, 1)[1].split():
                            p = os.path.join(os.path.dirname(path), name)
                            if os.path.isfile(p):
                                mtl.update(parse_mtl(p))
                            else:
                                warn(f"{p}: missing; its materials are diffuse 0.8")
            made = {}

            def ours(name):
                key = name if name in mtl else None  # vct: an unknown name is the default material
                if key not in made:
                    made[key] = mtl_material(f"{label}:{key}", mtl[key]) if key else build_material(f"{label}:default")
                return made[key]

            for o in meshes:
                for s in o.material_slots:
                    name = s.material.name if s.material else None
                    if name not in mtl and name is not None:
                        name = re.sub(r"\.\d{3}$", "", name)  # Blender's suffix for a name taken
                    s.material = ours(name)
                if not o.material_slots:
                    o.data.materials.append(ours(None))
        for m in imported_mats:
            if m.users == 0:
                bpy.data.materials.remove(m)
    return mesh_objects, gltf_cameras, gltf_lights


def world_bounds(objs):
    """Bounds of the vertices in vct's frame (for the framing camera)."""
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for o in objs:
        m = C_INV @ o.matrix_world
        for v in o.data.vertices:
            w = m @ v.co
            for i in range(3):
                lo[i], hi[i] = min(lo[i], w[i]), max(hi[i], w[i])
    return Vector(lo), Vector(hi)


def setup_camera(doc, scene, mesh_objects, gltf_cameras):
    if "camera" not in doc and gltf_cameras:
        warn("using the glTF file's camera as Blender's importer sets it up")
        scene.camera = gltf_cameras[0]
        return
    cam = at_first_key(doc.get("camera", {}), "/camera")
    if "camera" in doc:
        pos = Vector(cam.get("position", [0, 1, 3]))
        target = Vector(cam.get("target", [0, 1, 0]))
        fov = float(cam.get("fov_y_deg", 40.0))
    else:  # vct's framing camera (scene_json.cpp, framingCamera)
        lo, hi = world_bounds(mesh_objects)
        centre = (lo + hi) / 2
        r = 0.5 * (hi - lo).length
        r = max(r, 1e-6) if r > 0.0 else 1.0
        fov = 40.0
        target, pos = centre, centre + Vector((0, 0, r / math.sin(math.radians(fov) / 2)))
    up = Vector(cam.get("up", [0, 1, 0])).normalized()
    f = (target - pos).normalized()
    right = f.cross(up).normalized()
    u = right.cross(f)
    m = Matrix.Identity(4)
    for i in range(3):  # a Blender camera looks along its -Z with +Y up
        m[i][0], m[i][1], m[i][2], m[i][3] = right[i], u[i], -f[i], pos[i]
    data = bpy.data.cameras.new("vct camera")
    data.sensor_fit = "VERTICAL"
    data.sensor_height = 24.0
    data.lens = data.sensor_height / (2.0 * math.tan(math.radians(fov) / 2.0))
    data.clip_start = 1e-4
    data.clip_end = 1e7  # vct's rays are not clipped
    obj = bpy.data.objects.new("vct camera", data)
    scene.collection.objects.link(obj)
    obj.matrix_world = C @ m
    scene.camera = obj


def spot_cos_compensation(light, axis_b):
    """Cycles 3.4 scales a spot's intensity by cos(theta) to its axis; vct does not."""
    light.use_nodes = True
    nt = light.node_tree
    emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    dot = nt.nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    nt.links.new(geo.outputs["Incoming"], dot.inputs[0])
    dot.inputs[1].default_value = tuple(axis_b)
    absn = nt.nodes.new("ShaderNodeMath")
    absn.operation = "ABSOLUTE"
    nt.links.new(dot.outputs["Value"], absn.inputs[0])
    floor = nt.nodes.new("ShaderNodeMath")
    floor.operation = "MAXIMUM"
    nt.links.new(absn.outputs[0], floor.inputs[0])
    floor.inputs[1].default_value = 1e-4
    inv = nt.nodes.new("ShaderNodeMath")
    inv.operation = "DIVIDE"
    inv.inputs[0].default_value = 1.0
    nt.links.new(floor.outputs[0], inv.inputs[1])
    nt.links.new(inv.outputs[0], emission.inputs["Strength"])


def setup_lights(doc, scene, gltf_lights):
    if "lights" not in doc:
        if gltf_lights:
            warn(f"using {len(gltf_lights)} glTF light(s) with Blender's importer's unit conversion")
        return
    for o in gltf_lights:
        bpy.data.objects.remove(o)
    for i, spec in enumerate(doc["lights"]):
        spec = at_first_key(spec, f"/lights/{i}")
        kind = spec["type"]
        if kind == "directional":
            colour, power = colour_power(spec["irradiance"])
            light = bpy.data.lights.new(f"light {i}", "SUN")
            light.angle = 0.0
        elif kind in ("point", "spot"):
            colour, power = colour_power(spec["intensity"], 4.0 * math.pi)
            light = bpy.data.lights.new(f"light {i}", "POINT" if kind == "point" else "SPOT")
            light.shadow_soft_size = 0.0
            if kind == "spot":
                outer = math.radians(float(spec["outer_deg"]))
                inner = math.radians(float(spec.get("inner_deg", spec["outer_deg"])))
                light.spot_size = 2.0 * outer
                light.spot_blend = (math.cos(inner) - math.cos(outer)) / max(1.0 - math.cos(outer), 1e-12)
        else:
            die(f"/lights/{i}/type: unknown light type {kind!r}")
        light.color = colour
        light.energy = power
        if hasattr(light, "use_shadow"):
            light.use_shadow = True
        obj = bpy.data.objects.new(f"light {i}", light)
        scene.collection.objects.link(obj)
        if "position" in spec:
            obj.location = to_b(spec["position"])
        if "direction" in spec:
            d = to_b(spec["direction"]).normalized()
            obj.rotation_mode = "QUATERNION"
            obj.rotation_quaternion = d.to_track_quat("-Z", "Y")  # lights shine along their -Z
            if kind == "spot":
                spot_cos_compensation(light, d)


def setup_world(doc, scene, base):
    env = doc.get("environment", {})
    world = bpy.data.worlds.new("vct environment")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    bg = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBackground")
    bg.inputs["Strength"].default_value = 1.0
    if "map" in env:
        path = env["map"] if os.path.isabs(env["map"]) else os.path.join(base, env["map"])
        tex = nt.nodes.new("ShaderNodeTexEnvironment")
        tex.image = bpy.data.images.load(os.path.normpath(path))
        tex.interpolation = "Linear"
        coords = nt.nodes.new("ShaderNodeTexCoord")
        rot = nt.nodes.new("ShaderNodeMapping")
        rot.vector_type = "VECTOR"
        # vct's centre column looks along -Z (Blender +Y), Blender's along +X: turn -90 deg about Z.
        rot.inputs["Rotation"].default_value = (0.0, 0.0, -math.pi / 2)
        nt.links.new(coords.outputs["Generated"], rot.inputs["Vector"])
        nt.links.new(rot.outputs[0], tex.inputs["Vector"])
        nt.links.new(tex.outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = float(env.get("scale", 1.0))
    else:
        rad = env.get("radiance", [0.0, 0.0, 0.0])
        bg.inputs["Color"].default_value = (*[float(c) for c in rad], 1.0)


def setup_render(scene, args):
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = args.spp
    cy.seed = args.seed
    cy.use_animated_seed = False
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.time_limit = 0.0
    b = args.bounces
    cy.max_bounces = b
    cy.diffuse_bounces = b
    cy.glossy_bounces = b
    cy.transmission_bounces = b
    cy.volume_bounces = 0
    cy.transparent_max_bounces = TRANSPARENT_BOUNCES
    cy.caustics_reflective = True  # vct's path tracer has diffuse -> glossy paths
    cy.caustics_refractive = True
    cy.blur_glossy = 0.0
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.light_sampling_threshold = 0.0
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    cy.film_exposure = 1.0
    for attr, value in (("use_guiding", False), ("use_light_tree", False), ("use_fast_gi", False)):
        if hasattr(cy, attr):
            setattr(cy, attr, value)
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = args.width, args.height, 100
    r.film_transparent = False
    r.dither_intensity = 0.0
    r.use_persistent_data = args.repeat > 1
    if args.threads:
        r.threads_mode = "FIXED"
        r.threads = args.threads
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = "sRGB"
    fmt = r.image_settings
    if args.out.lower().endswith(".exr"):
        fmt.file_format, fmt.color_mode, fmt.color_depth, fmt.exr_codec = "OPEN_EXR", "RGB", "32", "ZIP"
    else:
        fmt.file_format, fmt.color_mode, fmt.color_depth = "PNG", "RGB", "8"


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="cycles_scene.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--out", required=True)
    ap.add_argument("--spp", type=int, default=1)
    ap.add_argument("--bounces", type=int)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--threads", type=int, default=0, help="0: Blender's default (all cores)")
    ap.add_argument("--repeat", type=int, default=1, help="render calls; the later ones reuse the BVH")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--linear-textures", action="store_true",
                    help="decode 8-bit sRGB textures to half floats before Cycles filters them, as vct does")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    with open(args.scene, encoding="utf-8") as f:
        doc = json.load(f)
    render = doc.get("render", {})
    args.width = args.width or int(render.get("width", 640))
    args.height = args.height or int(render.get("height", 360))
    args.bounces = int(render.get("bounces", 1)) if args.bounces is None else args.bounces
    if args.spp < 1 or args.repeat < 1 or args.bounces < 0:
        die("--spp and --repeat must be >= 1, --bounces >= 0")
    base = os.path.dirname(os.path.abspath(args.scene))

    t0 = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if args.linear_textures:
        LINEAR_TEXTURES["dir"] = tempfile.mkdtemp(prefix="cycles_scene_")
    scene = bpy.context.scene
    mesh_objects, gltf_cameras, gltf_lights = setup_meshes(doc, base)
    if not mesh_objects:
        die("/meshes: no triangles imported")
    setup_camera(doc, scene, mesh_objects, gltf_cameras)
    setup_lights(doc, scene, gltf_lights)
    setup_world(doc, scene, base)
    setup_render(scene, args)
    import_s = time.perf_counter() - t0

    times = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        bpy.ops.render.render(write_still=False)
        times.append(time.perf_counter() - t)
    bpy.data.images["Render Result"].save_render(os.path.abspath(args.out), scene=scene)
    if LINEAR_TEXTURES["dir"]:
        shutil.rmtree(LINEAR_TEXTURES["dir"], ignore_errors=True)

    tris = sum(sum(len(p.vertices) - 2 for p in o.data.polygons) for o in mesh_objects)
    result = {
        "blender": bpy.app.version_string,
        "scene": args.scene,
        "width": args.width,
        "height": args.height,
        "spp": args.spp,
        "bounces": args.bounces,
        "threads": scene.render.threads,
        "triangles": tris,
        "import_s": import_s,
        "render_s": times,
        "first_render_s": times[0],
        "warm_render_s": statistics.median(times[1:]) if len(times) > 1 else None,
    }
    print("cycles_scene.py: " + json.dumps(result))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=2)
            f.write("\n")


try:
    main()
except SystemExit as e:  # argparse: --help or a usage error
    sys.stdout.flush()
    os._exit(e.code if isinstance(e.code, int) else 2)
except Exception:
    import traceback

    traceback.print_exc()
    sys.stderr.flush()
    os._exit(1)
sys.stdout.flush()
os._exit(0)  # without it Blender returns 0 even when the script failed, and keeps running after -b
