"""Binary glTF 2.0 (GLB) of rigid parts: written deterministically, read back into the same parts.

A model is a root node whose children are named parts; each part has a rest pose (translation,
rotation) and one mesh of pieces (one glTF primitive each: triangles and a material of one colour
and opacity). Positions are float32 in metres, indices uint32. Colours are given as sRGB 0..255 and
stored linear in `baseColorFactor`, as glTF defines it; a piece with opacity < 1 is `BLEND`.
The file holds nothing that changes from one build to the next (no dates, sorted JSON keys,
vertices rounded to 1 µm), so a rebuilt model is byte-for-byte the checked-in one.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass

import numpy as np

MAGIC, VERSION = 0x46546C67, 2  # "glTF"
CHUNK_JSON, CHUNK_BIN = 0x4E4F534A, 0x004E4942
FLOAT, UINT = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
ROUND_M = 6  # decimals of a metre kept in the vertices


@dataclass(frozen=True)
class Piece:
    vertices: np.ndarray  # (n, 3) in the part's frame, metres
    faces: np.ndarray  # (m, 3) vertex indices, counter-clockwise seen from outside
    color_rgb: tuple[int, int, int]  # sRGB 0..255
    opacity: float = 1.0


@dataclass(frozen=True)
class Part:
    name: str
    pieces: tuple[Piece, ...]
    translation_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rest pose in the model's frame
    wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


def _to_linear(c: int) -> float:
    """sRGB 0..255 → linear 0..1 (IEC 61966-2-1)."""
    s = c / 255.0
    return s / 12.92 if s <= 0.04045 else ((s + 0.055) / 1.055) ** 2.4


def _to_srgb(v: float) -> int:
    s = 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1.0 / 2.4) - 0.055
    return int(round(255.0 * min(max(s, 0.0), 1.0)))


def write_glb(root: str, parts: list[Part]) -> bytes:
    """The GLB of `parts` under one root node named `root`."""
    blob = bytearray()
    views: list[dict] = []
    accessors: list[dict] = []
    materials: list[dict] = []
    meshes: list[dict] = []
    nodes: list[dict] = [{"name": root, "children": list(range(1, len(parts) + 1))}]

    def view(data: bytes, target: int) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        return len(views) - 1

    for part in parts:
        primitives = []
        for k, piece in enumerate(part.pieces):
            v = np.round(np.asarray(piece.vertices, np.float64), ROUND_M).astype("<f4").reshape(-1, 3)
            f = np.asarray(piece.faces, "<u4").reshape(-1, 3)
            if f.size and int(f.max()) >= len(v):
                raise ValueError(f"{part.name}: a face refers to vertex {int(f.max())} of {len(v)}")
            accessors.append({"bufferView": view(v.tobytes(), ARRAY_BUFFER), "componentType": FLOAT,
                              "count": len(v), "type": "VEC3",
                              "min": [float(x) for x in v.min(axis=0)], "max": [float(x) for x in v.max(axis=0)]})
            accessors.append({"bufferView": view(f.tobytes(), ELEMENT_ARRAY_BUFFER), "componentType": UINT,
                              "count": int(f.size), "type": "SCALAR"})
            rgba = [round(_to_linear(c), 6) for c in piece.color_rgb] + [round(float(piece.opacity), 6)]
            materials.append({"name": f"{part.name}_{k}", "alphaMode": "BLEND" if piece.opacity < 1.0 else "OPAQUE",
                              "doubleSided": False,
                              "pbrMetallicRoughness": {"baseColorFactor": rgba, "metallicFactor": 0.0,
                                                       "roughnessFactor": 0.8}})
            primitives.append({"attributes": {"POSITION": len(accessors) - 2}, "indices": len(accessors) - 1,
                               "material": len(materials) - 1})
        meshes.append({"name": part.name, "primitives": primitives})
        w, x, y, z = part.wxyz
        nodes.append({"name": part.name, "mesh": len(meshes) - 1,
                      "translation": [round(float(t), ROUND_M) for t in part.translation_m],
                      "rotation": [round(float(q), 9) for q in (x, y, z, w)]})
    while len(blob) % 4:
        blob.append(0)
    doc = {"asset": {"version": "2.0", "generator": "floatgs"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": nodes, "meshes": meshes, "materials": materials, "accessors": accessors,
           "bufferViews": views, "buffers": [{"byteLength": len(blob)}]}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (struct.pack("<III", MAGIC, VERSION, total) + struct.pack("<II", len(text), CHUNK_JSON) + text
            + struct.pack("<II", len(blob), CHUNK_BIN) + bytes(blob))


def read_glb(data: bytes) -> tuple[str, list[Part]]:
    """The root's name and parts of a GLB written by `write_glb`; a ValueError saying what is wrong else."""
    if len(data) < 20:
        raise ValueError("GLB: too short")
    magic, version, total = struct.unpack_from("<III", data, 0)
    if magic != MAGIC or version != VERSION or total != len(data):
        raise ValueError("GLB: not a glTF 2.0 binary of this length")
    json_len, kind = struct.unpack_from("<II", data, 12)
    if kind != CHUNK_JSON:
        raise ValueError("GLB: the first chunk is not JSON")
    doc = json.loads(data[20:20 + json_len])
    bin_at = 20 + json_len
    bin_len, kind = struct.unpack_from("<II", data, bin_at)
    if kind != CHUNK_BIN:
        raise ValueError("GLB: the second chunk is not binary")
    blob = data[bin_at + 8:bin_at + 8 + bin_len]

    def array(index: int, dtype: str, width: int) -> np.ndarray:
        acc = doc["accessors"][index]
        bv = doc["bufferViews"][acc["bufferView"]]
        start = bv.get("byteOffset", 0) + acc.get("byteOffset", 0)
        count = acc["count"] * (3 if acc["type"] == "VEC3" else 1)
        return np.frombuffer(blob, dtype, count, start).reshape(-1, width).copy()

    root = doc["nodes"][doc["scenes"][doc.get("scene", 0)]["nodes"][0]]
    parts = []
    for i in root.get("children", []):
        node = doc["nodes"][i]
        pieces = []
        for prim in doc["meshes"][node["mesh"]]["primitives"]:
            mat = doc["materials"][prim["material"]]
            r, g, b, a = mat["pbrMetallicRoughness"]["baseColorFactor"]
            pieces.append(Piece(array(prim["attributes"]["POSITION"], "<f4", 3), array(prim["indices"], "<u4", 3),
                                (_to_srgb(r), _to_srgb(g), _to_srgb(b)), float(a)))
        x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
        parts.append(Part(node["name"], tuple(pieces), tuple(node.get("translation", (0.0, 0.0, 0.0))), (w, x, y, z)))
    return root["name"], parts
