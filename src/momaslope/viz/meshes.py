"""Mesh files of URDF visuals for the animation: meshcat geometry (the file inlined) and the vertices.

The HTML viewer gets each file's bytes as a meshcat ``_meshfile_geometry`` (three.js parses it in the page:
``ColladaLoader``, ``STLLoader``, ``OBJLoader2``). The video cannot hand a file to three.js, so
:func:`read_mesh_vertices` reads the vertices here (Collada: every ``<instance_geometry>`` of the visual
scene with its nodes' ``<matrix>``/``<translate>``/``<rotate>``/``<scale>``; STL binary or ASCII; OBJ ``v``
lines). Like meshcat's ``merge_geometries``, the Collada ``<unit>`` and ``<up_axis>`` of the scene root are
not applied (meshcat merges the node transforms only, which is what ROS-style URDF meshes expect).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["MESH_FORMATS", "ThreeGeometry", "MeshFile", "mesh_format", "mesh_geometry", "read_mesh_vertices"]

#: File suffixes the viewer can draw, and meshcat's name of the format.
MESH_FORMATS = {".dae": "dae", ".stl": "stl", ".obj": "obj"}


def mesh_format(path: str | Path) -> str | None:
    """meshcat's format name for ``path`` (``"dae"``, ``"stl"``, ``"obj"``), or None if it cannot be drawn."""
    return MESH_FORMATS.get(Path(path).suffix.lower())


class ThreeGeometry:
    """A three.js geometry in meshcat's scene tree (the protocol of meshcat's geometry classes): its JSON is
    ``{"uuid", "type": TYPE, **fields()}``; meshcat sets ``uuid`` when the object is added."""

    TYPE = ""

    def __init__(self):
        self.uuid = ""

    def fields(self) -> dict:
        raise NotImplementedError

    def intrinsic_transform(self):
        return np.eye(4)

    def lower_in_object(self, object_data):
        object_data.setdefault("geometries", []).append({"uuid": self.uuid, "type": self.TYPE, **self.fields()})
        return self.uuid


class MeshFile(ThreeGeometry):
    """A meshcat ``_meshfile_geometry`` (the file's contents, parsed by three.js in the page)."""

    TYPE = "_meshfile_geometry"

    def __init__(self, data, fmt: str):
        super().__init__()
        self.data, self.format = data, fmt

    def fields(self) -> dict:
        return {"format": self.format, "data": self.data}


def mesh_geometry(path: str | Path) -> MeshFile:
    """The meshcat geometry of a mesh file, its contents inlined (text for Collada/OBJ, bytes for STL).

    Raises
    ------
    OSError
        If the file cannot be read; ValueError if its suffix is not in :data:`MESH_FORMATS`.
    """
    fmt = mesh_format(path)
    if fmt is None:
        raise ValueError(f"mesh {path}: the viewer draws {', '.join(MESH_FORMATS)} files only")
    if fmt == "stl":
        import umsgpack
        from meshcat.geometry import threejs_type
        _, code = threejs_type(np.uint8)
        return MeshFile(umsgpack.Ext(code, Path(path).read_bytes()), fmt)
    return MeshFile(Path(path).read_text(encoding="utf-8", errors="replace"), fmt)


# ------------------------------------------------------------------------------------------ vertices
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _numbers(text: str | None) -> np.ndarray:
    return np.array((text or "").split(), dtype=float)


def _node_matrix(node: ET.Element) -> np.ndarray:
    """A Collada node's transform: its transform children composed in document order."""
    matrix = np.eye(4)
    for child in node:
        kind, values = _local(child.tag), None
        if kind not in ("matrix", "translate", "rotate", "scale"):
            continue
        values = _numbers(child.text)
        step = np.eye(4)
        if kind == "matrix" and values.size == 16:
            step = values.reshape(4, 4)
        elif kind == "translate" and values.size == 3:
            step[:3, 3] = values
        elif kind == "scale" and values.size == 3:
            step[:3, :3] = np.diag(values)
        elif kind == "rotate" and values.size == 4:
            axis, angle = values[:3] / max(np.linalg.norm(values[:3]), 1e-300), math.radians(values[3])
            skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            step[:3, :3] = np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew
        matrix = matrix @ step
    return matrix


def _collada_vertices(path: Path) -> np.ndarray:
    root = ET.parse(path).getroot()
    by_id = {element.get("id"): element for element in root.iter() if element.get("id")}

    def positions(geometry: ET.Element) -> list[np.ndarray]:
        found = []
        for vertices in (e for e in geometry.iter() if _local(e.tag) == "vertices"):
            for entry in vertices:
                if _local(entry.tag) == "input" and entry.get("semantic") == "POSITION":
                    source = by_id.get(entry.get("source", "").lstrip("#"))
                    array = None if source is None else next(
                        (e for e in source.iter() if _local(e.tag) == "float_array"), None)
                    if array is not None:
                        values = _numbers(array.text)
                        found.append(values[:values.size // 3 * 3].reshape(-1, 3))
        return found

    out: list[np.ndarray] = []

    def visit(node: ET.Element, parent: np.ndarray) -> None:
        matrix = parent @ _node_matrix(node)
        for child in node:
            kind = _local(child.tag)
            if kind == "instance_geometry":
                geometry = by_id.get(child.get("url", "").lstrip("#"))
                for points in ([] if geometry is None else positions(geometry)):
                    out.append(points @ matrix[:3, :3].T + matrix[:3, 3])
            elif kind == "node":
                visit(child, matrix)
            elif kind == "instance_node":
                target = by_id.get(child.get("url", "").lstrip("#"))
                if target is not None:
                    visit(target, matrix)

    scenes = [e for e in root.iter() if _local(e.tag) == "visual_scene"]
    for scene in scenes[:1]:
        for node in scene:
            if _local(node.tag) == "node":
                visit(node, np.eye(4))
    return np.vstack(out) if out else np.zeros((0, 3))


def _stl_vertices(path: Path) -> np.ndarray:
    data = path.read_bytes()
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        if 84 + 50 * count == len(data):
            records = np.frombuffer(data, dtype=np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)),
                                                          ("attr", "<u2")]), count=count, offset=84)
            return records["v"].reshape(-1, 3).astype(float)
    text = data.decode("ascii", errors="replace")
    rows = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _obj_vertices(path: Path) -> np.ndarray:
    rows = [line.split()[1:4] for line in path.read_text(encoding="utf-8", errors="replace").splitlines()
            if line.startswith("v ")]
    return np.array(rows, dtype=float).reshape(-1, 3)


def read_mesh_vertices(path: str | Path) -> np.ndarray:
    """The vertices (N, 3) of a mesh file in its own coordinates (as the viewer places them).

    Raises
    ------
    OSError
        If the file cannot be read; ValueError if it is malformed or its format is not supported.
    """
    path = Path(path)
    fmt = mesh_format(path)
    try:
        if fmt == "dae":
            return _collada_vertices(path)
        if fmt == "stl":
            return _stl_vertices(path)
        if fmt == "obj":
            return _obj_vertices(path)
    except ET.ParseError as exc:
        raise ValueError(f"mesh {path}: not valid XML ({exc})") from None
    raise ValueError(f"mesh {path}: the viewer draws {', '.join(MESH_FORMATS)} files only")
