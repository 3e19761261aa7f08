#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/reliability (the files beside this script).

The files are committed; this script documents how the binary ones were made and rewrites them
all when run again (python3 tests/data/malformed/make_corpus.py). Each file is small and has one
defect; tests/reliability/malformed_test.cpp lists what vct must answer for each.
"""
import base64
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write(rel, data):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    with open(path, "wb") as f:
        f.write(data)


# ---- OBJ / MTL ---------------------------------------------------------------------------------

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
OBJ = {
    "obj/truncated_face.obj": TRI + "f 1 2",
    "obj/truncated_vertex.obj": "v 0 0 0\nv 1 0 0\nv 0 1",
    "obj/index_out_of_range.obj": TRI + "f 1 2 9\n",
    "obj/negative_index_out_of_range.obj": TRI + "f -1 -2 -4\n",
    "obj/index_zero.obj": TRI + "f 0 1 2\n",
    "obj/texcoord_index_out_of_range.obj": TRI + "vt 0 0\nvt 1 0\nf 1/1 2/2 3/3\n",
    "obj/normal_index_out_of_range.obj": TRI + "vn 0 0 1\nf 1//1 2//1 3//2\n",
    "obj/huge_index.obj": TRI + "f 1 2 123456789012345678901234567890\n",
    "obj/nan_vertex.obj": "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    "obj/inf_vertex.obj": "v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n",
    "obj/overflow_vertex.obj": "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n",
    "obj/garbage_vertex.obj": "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n",
    "obj/nan_normal.obj": TRI + "vn nan 0 1\nf 1//1 2//1 3//1\n",
    "obj/inf_texcoord.obj": TRI + "vt inf 0\nf 1/1 2/1 3/1\n",
    "obj/no_triangles.obj": TRI + "l 1 2\n",
    "obj/mtl_truncated.obj": "mtllib mtl_truncated.mtl\n" + TRI + "usemtl red\nf 1 2 3\n",
    "obj/mtl_truncated.mtl": "newmtl red\nKd 0.8 0.1",
    "obj/mtl_nan.obj": "mtllib mtl_nan.mtl\n" + TRI + "usemtl hot\nf 1 2 3\n",
    "obj/mtl_nan.mtl": "newmtl hot\nKd 0.5 0.5 0.5\nKe nan 1 1\n",
    # Loads and renders (exit 0).
    "obj/degenerate.obj": TRI + "v 2 0 0\nv 0 0 1\n"
    # a real triangle, one with a repeated corner, one with three collinear corners, one point
    "f 1 2 3\nf 1 1 2\nf 1 2 4\nf 3 3 3\n",
    "obj/only_degenerate.obj": TRI + "v 2 0 0\nf 1 1 2\nf 1 2 4\n",
    "obj/huge_coordinates.obj": "v 0 0 0\nv 1e30 0 0\nv 0 1e30 0\nf 1 2 3\n",
    "obj/tiny.obj": "v 0 0 0\nv 1e-30 0 0\nv 0 1e-30 0\nf 1 2 3\n",
    "obj/zero_normal.obj": TRI + "v 1 1 0\nvn 0 0 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2//2 4//1 3//2\n",
    "obj/missing_mtl.obj": "mtllib not_there.mtl\n" + TRI + "usemtl a\nf 1 2 3\n",
    "obj/missing_texture.obj": "mtllib missing_texture.mtl\n" + TRI + "v 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
    "usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2/2 4/1 3/3\n",
    # Two materials, one missing file: said once.
    "obj/missing_texture.mtl": "newmtl a\nKd 0.6 0.3 0.2\nmap_Kd not_there.png\n"
    "newmtl b\nKd 0.6 0.3 0.2\nmap_Kd not_there.png\n",
    "obj/no_texture.obj": "mtllib no_texture.mtl\n" + TRI + "v 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
    "usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2/2 4/1 3/3\n",
    "obj/no_texture.mtl": "newmtl a\nKd 0.6 0.3 0.2\nnewmtl b\nKd 0.6 0.3 0.2\n",
}
for name, text in OBJ.items():
    write(name, text)
# Found by fuzz_obj (scripts/fuzz.sh): tinyobjloader ends lines at a lone "\r" too, the line check
# only at "\n", so "f 1 2 3" after CRs reached the loader unchecked (an out-of-bounds read).
write("obj/fuzz_cr_line_ends.obj", base64.b64decode(
    "bXRsbGliIG5vdF9gYHR2IDAgIDAuICI1IDAuLiAgNSBub3RfYGBgYGBgYGBgYGBgdHYgMCAgMC4gIjUgMC4uICA1IDAuSzAgIDEgMCAwMiAtNEsw"
    "ICBLMCApMSBLMCAgSzAgIA3z8g0NDQ0NNQ0NDWYgMSAyIDMK"))
write("obj/cr_index_out_of_range.obj", "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 9\r")
write("obj/cr_line_ends.obj", "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r")  # valid: loads
# Found by fuzz_obj: tinyobjloader converts the joints of `vw` (skin weight) lines to int unchecked,
# undefined behaviour for 3.3e18.
write("obj/fuzz_vw_joint.obj", base64.b64decode(
    "djAgMHZ2ggp2dyCfdyAxdmcyIJ8gMCAwIDAgMDAkMCAwIDAgMDIwJHZ2ggp2dyCfdyAxdoIKdncgn3cgMXZnMmcyIJ8gMCAwIDAg"
    "MDAkMCAwMDAkMCAwIDAKICBsMTIwJHZ2ggp2dyCfdyAxdmcyIJ8gMCAwIDAgMDAkMCAwIDAgMCAwMCQwIDAgMAogIGwxMwoxIDAK"
    "IDB2doIKdncgn3cgMXZnMiCfIDAgMCAwIDAwJDAgMCAwIDAyMCR2doIKdncgn3cgMXaCdiA1IDMzMzMzMzMzNjY2NjY2NjY2NjAg"
    "MCAxIDAKbCEyCiAwCiAgbDEyMCR2doIKdncgn3cgMXZnMiCfIDAgMCAwIDAwJDAgMCAwIDAgMDAkMCAwMCD//10wIDAg//9dMCA="))
write("obj/vw_joint_overflow.obj", TRI + "vw 1 1e30 1\nf 1 2 3\n")
# tinyobjloader's number parser makes NaN of 0e999 and infinity of 1 followed by 400 zeros and
# e-400; both then reach the unchecked int conversion (a crash of fuzz_obj in CI).
write("obj/vw_joint_nan.obj", TRI + "vw 1 0e999 1\nf 1 2 3\n")
write("obj/vw_joint_long_mantissa.obj", TRI + "vw 1 1" + "0" * 400 + "e-400 1\nf 1 2 3\n")
write("obj/vw_valid.obj", TRI + "vw 1 0 0.5 1 0.5\nf 1 2 3\n")  # valid: loads
# Names that are not UTF-8 (Latin-1 and stray continuation bytes): they are only labels.
write("obj/non_utf8_names.obj",
      b"mtllib non_utf8_names.mtl\no caf\xe9\ng \x80\xff\n" + TRI.encode() + b"usemtl m\xe9tal\nf 1 2 3\n")
write("obj/non_utf8_names.mtl", b"newmtl m\xe9tal\nKd 0.5 0.5 0.5\n")

# ---- glTF / GLB --------------------------------------------------------------------------------


def floats(values):
    return struct.pack("<%df" % len(values), *values)


def data_uri(data):
    return "data:application/octet-stream;base64," + base64.b64encode(data).decode()


TRI_POS = [0, 0, 0, 1, 0, 0, 0, 1, 0]


def gltf(positions=TRI_POS, indices=None, normals=None, extra_accessors=(), **overrides):
    """A one-primitive glTF with its buffer in a data URI; overrides replace top-level keys."""
    blob = floats(positions)
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(blob)}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(positions) // 3, "type": "VEC3",
                  "min": [0, 0, 0], "max": [1, 1, 0]}]
    attributes = {"POSITION": 0}
    primitive = {"attributes": attributes}
    if normals is not None:
        nb = floats(normals)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(nb)})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": len(normals) // 3,
                          "type": "VEC3"})
        attributes["NORMAL"] = len(accessors) - 1
        blob += nb
    if indices is not None:
        ib = struct.pack("<%dH" % len(indices), *indices)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(ib)})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5123, "count": len(indices),
                          "type": "SCALAR"})
        primitive["indices"] = len(accessors) - 1
        blob += ib
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [primitive]}],
        "buffers": [{"byteLength": len(blob), "uri": data_uri(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    doc.update(overrides)
    return doc


def dump(doc):
    return json.dumps(doc, indent=1)


def glb(doc, bin_chunk=b""):
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    out = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_chunk:
        bin_chunk += b"\0" * (-len(bin_chunk) % 4)
        out += struct.pack("<II", len(bin_chunk), 0x004E4942) + bin_chunk
    return struct.pack("<4sII", b"glTF", 2, 12 + len(out)) + out


write("gltf/index_out_of_range.gltf", dump(gltf(indices=[0, 1, 7])))
bad = gltf()
bad["accessors"][0]["type"] = "VEC2"
write("gltf/wrong_accessor_type.gltf", dump(bad))
bad = gltf(indices=[0, 1, 2])
bad["accessors"][1]["componentType"] = 5126
write("gltf/wrong_index_component_type.gltf", dump(bad))
bad = gltf()
bad["accessors"][0]["count"] = 4294967295
write("gltf/huge_count.gltf", dump(bad))
bad = gltf()
del bad["accessors"][0]["bufferView"]
bad["accessors"][0]["count"] = 1000000000
write("gltf/huge_count_without_view.gltf", dump(bad))
bad = gltf()
bad["bufferViews"][0]["byteOffset"] = 1000000
write("gltf/view_outside_buffer.gltf", dump(bad))
bad = gltf()
bad["buffers"][0]["byteLength"] = 1000000000000
write("gltf/huge_byte_length.gltf", dump(bad))
bad = gltf()
bad["buffers"][0]["uri"] = "missing.bin"
write("gltf/missing_bin.gltf", dump(bad))
write("gltf/nan_position.gltf", dump(gltf(positions=[0, 0, 0, math.nan, 0, 0, 0, 1, 0])))
write("gltf/inf_normal.gltf", dump(gltf(normals=[0, 0, 1, 0, math.inf, 1, 0, 0, 1])))
write("gltf/node_cycle.gltf", dump(gltf(nodes=[{"mesh": 0, "children": [1]}, {"children": [0]}])))
write("gltf/self_child.gltf", dump(gltf(nodes=[{"mesh": 0, "children": [0]}])))
write("gltf/deep_nodes.gltf",
      json.dumps(gltf(nodes=[{"children": [i + 1]} for i in range(1499)] + [{"mesh": 0}])))
write("gltf/missing_node.gltf", dump(gltf(scenes=[{"nodes": [7]}])))
write("gltf/missing_mesh.gltf", dump(gltf(nodes=[{"mesh": 3}])))
bad = gltf()
bad["meshes"][0]["primitives"][0]["material"] = 2
write("gltf/missing_material.gltf", dump(bad))
bad = gltf()
bad["meshes"][0]["primitives"][0]["mode"] = 9
write("gltf/unknown_mode.gltf", dump(bad))
bad = gltf()
bad["accessors"][0]["count"] = "three"
write("gltf/wrong_json_type.gltf", dump(bad))
bad = gltf()
bad["nodes"] = {"mesh": 0}
write("gltf/nodes_not_an_array.gltf", dump(bad))
text = dump(gltf())
write("gltf/truncated.gltf", text[: len(text) // 2])
# A node name that is Latin-1, not UTF-8: the JSON is then invalid.
write("gltf/non_utf8.gltf", dump(gltf(nodes=[{"mesh": 0, "name": "@NAME@"}])).replace(
    "@NAME@", "caf\xe9").encode("latin-1"))

doc = gltf()
blob = floats(TRI_POS)
del doc["buffers"][0]["uri"]
full = glb(doc, blob)
write("gltf/truncated.glb", full[: len(full) - 20])
write("gltf/glb_huge_length.glb", full[:8] + struct.pack("<I", 0xFFFFFFF0) + full[12:])
write("gltf/glb_huge_chunk.glb", full[:12] + struct.pack("<I", 0x7FFFFFF0) + full[16:])
write("gltf/glb_version_1.glb", full[:4] + struct.pack("<I", 1) + full[8:])
write("gltf/glb_header_only.glb", full[:12])
cut = full[: len(full) - 20]
write("gltf/glb_bin_past_end.glb", cut[:8] + struct.pack("<I", len(cut)) + cut[12:])

# Missing texture: one warning, the base colour factor instead; no_texture.gltf is its twin.
textured = gltf(positions=[0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0], indices=[0, 1, 2, 1, 3, 2])
uv = floats([0, 0, 1, 0, 0, 1, 1, 1])
blob = base64.b64decode(textured["buffers"][0]["uri"].split(",")[1]) + uv
textured["buffers"][0] = {"byteLength": len(blob), "uri": data_uri(blob)}
textured["bufferViews"].append({"buffer": 0, "byteOffset": len(blob) - len(uv), "byteLength": len(uv)})
textured["accessors"].append({"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"})
textured["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 2
textured["meshes"][0]["primitives"][0]["material"] = 0
plain = json.loads(json.dumps(textured))
plain["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.3, 0.2, 1], "metallicFactor": 0}}]
textured["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.3, 0.2, 1], "metallicFactor": 0,
                                                   "baseColorTexture": {"index": 0}}}]
textured["textures"] = [{"source": 0}]
textured["images"] = [{"uri": "not_there.png"}]
write("gltf/missing_texture.gltf", dump(textured))
write("gltf/no_texture.gltf", dump(plain))
write("gltf/degenerate.gltf",
      dump(gltf(positions=[0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0], indices=[0, 1, 2, 0, 0, 1, 0, 1, 3])))

# ---- scene JSON --------------------------------------------------------------------------------

MESH = [{"file": "../obj/degenerate.obj"}]
JSON = {
    "json/wrong_type_width.json": {"meshes": MESH, "render": {"width": "640"}},
    "json/width_zero.json": {"meshes": MESH, "render": {"width": 0}},
    "json/absurd_size.json": {"meshes": MESH, "render": {"width": 1000000, "height": 1000000}},
    "json/voxel_res_3.json": {"meshes": MESH, "render": {"voxel_resolution": 3}},
    "json/voxel_res_absurd.json": {"meshes": MESH, "render": {"voxel_resolution": 1048576}},
    "json/negative_bounces.json": {"meshes": MESH, "render": {"bounces": -1}},
    "json/camera_position_is_target.json": {"meshes": MESH, "camera": {"position": [1, 2, 3],
                                                                        "target": [1, 2, 3]}},
    "json/camera_up_along_view.json": {"meshes": MESH, "camera": {"position": [0, 0, 5], "target": [0, 0, 0],
                                                                   "up": [0, 0, 1]}},
    "json/camera_fov_zero.json": {"meshes": MESH, "camera": {"position": [0, 0, 5], "target": [0, 0, 0],
                                                              "fov_y_deg": 0}},
    "json/wrong_type_meshes.json": {"meshes": {"file": "a.obj"}},
    "json/no_meshes.json": {"meshes": []},
    "json/missing_mesh_file.json": {"meshes": [{"file": "not_there.obj"}]},
    "json/bad_mesh_inside.json": {"meshes": [{"file": "../obj/index_out_of_range.obj"}]},
    "json/bad_gltf_inside.json": {"meshes": [{"file": "../gltf/node_cycle.gltf"}]},
    "json/negative_scale.json": {"meshes": [{"file": "../obj/degenerate.obj", "scale": [1, -1, 1]}]},
    "json/unknown_light_type.json": {"meshes": MESH, "lights": [{"type": "laser"}]},
    "json/light_wrong_type.json": {"meshes": MESH, "lights": [{"type": "point", "position": [0, 1, 0],
                                                                "intensity": "bright"}]},
    "json/spot_absurd_angle.json": {"meshes": MESH, "lights": [{"type": "spot", "position": [0, 1, 0],
                                                                 "direction": [0, -1, 0],
                                                                 "intensity": [1, 1, 1], "outer_deg": 720}]},
    "json/zero_light_direction.json": {"meshes": MESH, "lights": [{"type": "directional", "direction": [0, 0, 0],
                                                                    "irradiance": [1, 1, 1]}]},
    "json/huge_coordinates.json": {"meshes": [{"file": "../obj/degenerate.obj", "translate": [1e19, 0, 0]}]},
    "json/albedo_above_one.json": {"meshes": [{"file": "../obj/degenerate.obj",
                                               "material": {"albedo": [2, 0.5, 0.5]}}]},
    "json/env_map_missing.json": {"meshes": MESH, "environment": {"map": "not_there.exr"}},
    "json/env_map_corrupt.json": {"meshes": MESH, "environment": {"map": "../image/truncated.png"}},
}
for name, doc in JSON.items():
    write(name, json.dumps(doc, indent=1) + "\n")
write("json/overflow_number.json",
      '{"meshes": [{"file": "../obj/degenerate.obj"}],\n "lights": [{"type": "point", "position": [0, 1, 0],\n'
      '  "intensity": [1e400, 1, 1]}]}\n')
write("json/float_overflow.json",
      '{"meshes": [{"file": "../obj/degenerate.obj", "translate": [1e300, 0, 0]}]}\n')
write("json/nan_literal.json", '{"meshes": [{"file": "../obj/degenerate.obj"}],\n "render": {"width": NaN}}\n')
write("json/truncated.json", '{"meshes": [{"file": "../obj/degenerate.obj"}],\n "render": {"width": 6')
write("json/duplicate_key.json", '{"meshes": [{"file": "../obj/degenerate.obj"}],\n "render": {"width": 64,'
      ' "width": 32}}\n')
write("json/deep_nesting.json", '{"meshes": ' + "[" * 200 + "]" * 200 + "}\n")
write("json/non_utf8.json", b'{"meshes": [{"file": "caf\xe9.obj"}]}\n')
write("json/not_an_object.json", "[1, 2, 3]\n")

# ---- images ------------------------------------------------------------------------------------


def png(width, height, declared=None):
    """An 8-bit RGB PNG; `declared` overrides the size written in IHDR."""
    w, h = declared or (width, height)
    raw = b"".join(b"\0" + b"".join(bytes([x * 60 % 256, y * 60 % 256, 128]) for x in range(width))
                   for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def exr(width, height, window=None, lines=None):
    """An uncompressed scanline RGB float EXR; `window` overrides the dataWindow (xmin, ymin, xmax, ymax)
    and `lines` the number of line offsets written (the scanlines themselves then stop at `height`)."""
    def attr(name, kind, data):
        return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(data)) + data

    channels = b"".join(c + b"\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) for c in (b"B", b"G", b"R"))
    channels += b"\0"
    box = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    header = (attr("channels", "chlist", channels) + attr("compression", "compression", b"\0") +
              attr("dataWindow", "box2i", struct.pack("<iiii", *window) if window else box) +
              attr("displayWindow", "box2i", box) + attr("lineOrder", "lineOrder", b"\0") +
              attr("pixelAspectRatio", "float", struct.pack("<f", 1)) +
              attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)) +
              attr("screenWindowWidth", "float", struct.pack("<f", 1)) + b"\0")
    start = 8 + len(header) + 8 * height
    line = 8 + 3 * 4 * width
    start += 8 * ((lines or height) - height)
    offsets = b"".join(struct.pack("<Q", start + y * line) for y in range(lines or height))
    lines = b"".join(struct.pack("<ii", y, 12 * width) + floats([0.25] * (3 * width)) for y in range(height))
    return b"\x76\x2f\x31\x01" + struct.pack("<I", 2) + header + offsets + lines


good_png = png(4, 4)
write("image/good.png", good_png)
write("image/truncated.png", good_png[: len(good_png) // 2])
write("image/huge_dimensions.png", png(4, 4, declared=(1000000, 1000000)))
write("image/huge_but_valid_dimensions.png", png(4, 4, declared=(20000, 20000)))
good_exr = exr(4, 4)
write("image/good.exr", good_exr)
write("image/truncated.exr", good_exr[: len(good_exr) - 40])
write("image/huge_window.exr", exr(4, 4, window=(0, 0, 2000000000, 2000000000)))
# 2^29 pixels with a complete line offset table: without a limit, 6 GiB of floats are allocated
# before the missing scanlines are noticed.
write("image/over_limit.exr", exr(4, 4, window=(0, 0, 1048575, 511), lines=512))
write("image/lines_past_end.exr", exr(4, 4, window=(0, 0, 3, 99999)))  # 100000 line offsets in 569 bytes
# Found by fuzz_image: an attribute that declares 1.8 GB, which OpenEXR allocated before reading it.
write("image/fuzz_huge_attribute.exr", base64.b64decode(
    "di8xAQIAAABjaGFubmVscwBjaGxpc3QANwAAAEIAAgAAAAAAAAABAAAAAQAAAEcAAgAAAAAAAAABAAAAAQAAAFIAAgAAAAAAAAAB"
    "AAAAAQAAAABjb21wcmVzc2lvbgBjb21wcmVzc2lvbgABAAAAAGRhYHRhV2luZG93AGJveDJpABAAAAAAAAAAAAAAAE9yZGVyAGxp"
    "bmVPcmRlcgABAAAAAHBpeGVsQXNwZWN0UmF0aW8AZmxvYXQABAAAAAAAgD9zY3JlZW5XaW5kb3dDZW50ZXIAdjJmAAgAAAAAAAAA"
    "AAAAiVBORw0KGgoAcmVlbldpbmRvd0NlbnRlcgB2MmYACAAAAAAAAAAAAACJUE5HDQoaCgAAAA1JSERSAAAABAAAAAQIAACAPgAA"
    "gD4DAAAAMAAAAAAAgD4AAIA+AACAPgAAgD4AAIA+AACAPgAAgD4AAIA+AACAPgAAgD4AAIA+AACAPg=="))
# Found by fuzz_image: an empty IDAT chunk makes stb_image call memcpy(NULL, p, 0) (benign undefined
# behaviour in Debian's header), and its message for the unknown chunk that follows quoted raw bytes;
# the chunk check now stops it earlier (that chunk declares more bytes than the file has).
write("image/fuzz_empty_idat.png", base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAQAAAAECAIAAAABAAAAAAAAAElEQVR4nAhVMAEAAAzCMIRVGGdFIXDLlyQSGxcTBIvjU6mt62cy"
    "OzcPp2MTQTYdST8AAAAArkRQTkcNChoKAAAADUlIRFIAAAAEAAAABAgCAAAAJpMJKQAAAClJREFUeJwIVTABAAAMwjCEVRhnRSFw"
    "y5ckEhsXEwSL41OpretnMjs3D6djE0E2HUk/AEVOSUJggg=="))
# Found by fuzz_image (in its slowest inputs): an IDAT chunk that declares 1.3 GB, which stb_image
# reserved before reading it.
write("image/fuzz_huge_idat.png", base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAQAAAAECAIAAAAmkwlTUEI4KUlEQVR4eJwNxzEAAEcNChoKAAAADUlIRFIAAAAEAAAQAAQAACkAACaTCSkAAAApSQAAJpMJKQA="))
# Found by fuzz_image (slowest inputs): a channel list that runs past its declared size; OpenEXR's C++
# reader follows it into the next bytes and allocates a 1.8 GB "attribute" there.
write("image/fuzz_chlist_overrun.exr", base64.b64decode(
    "di8xAQIAAABjaGFubmVscwBjaGxpc3QANAAAAEIAAgAAAAAAAAABAAAAAQAAAEcAAgAAAAAAAAABAAAAAf8BAFIAAgAAAAAAAAAB"
    "AAAAAQAAAABjb21wcmVzc2lvbgBjb21wcmVzc2lvbgABAAAAAGRhdGFXaW5kb3cAYm94MmkAEAAAAAAAAAAAAAAAAwAAAAMAAABk"
    "aXNwbGF5V2luZG93AGJveDJpABAAAAAAAAAAAAAAAAMAAAADAAAAbGluZU9yZGVyAGxpbmVPcmRlcgABAAAAAHBpeGVsQXNwCEw0"
    "uf1/AAAAZmxvYXQABAAAAAAAgD9zY3JlZW5XaW5kb3dDZW50ZXIAAAAAAAAAAHNjcmVlAACAPgAAgD4AAIA+AACAPgAAgD4AAIA+"
    "AwAAADAAAAAAAIA+AACAPg=="))
write("image/inverted_window.exr", exr(4, 4, window=(3, 3, 0, 0)))
write("image/garbage.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 99999 +X 99999\n\x02\x02\x00")
write("image/empty.png", b"")

# ---- a valid scene with NaN-prone content, for tests/reliability/numeric_guard_test.cpp ---------

# A point light on a vertex (distance 0), a spot whose cone ends on the surface, a light grazing it,
# a zero-length normal, a mirror-like lobe, a 179° field of view and an environment map.
write("../reliability/nan_prone.json", json.dumps({
    "camera": {"position": [0.3, 0.3, 2], "target": [0.3, 0.3, 0], "fov_y_deg": 179},
    "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [10, 10, 10]},
               {"type": "spot", "position": [1, 0, 0], "direction": [-1, 0, 0], "intensity": [5, 5, 5],
                "inner_deg": 90, "outer_deg": 90},
               {"type": "directional", "direction": [1, 0, 0], "irradiance": [2, 2, 2]}],
    "environment": {"map": "../malformed/image/good.exr", "scale": 1},
    "meshes": [{"file": "../malformed/obj/zero_normal.obj",
                "material": {"albedo": [1, 1, 1], "specular": 1, "exponent": 10000}}],
    "render": {"width": 32, "height": 24, "voxel_resolution": 32},
}, indent=1) + "\n")
