"""Light meshes for a page: each mesh file read once, simplified to a shared face budget.

A page carries every visual mesh of the robot; example-robot-data's CAD meshes reach 350,000
faces in one file (121 MB pages). `LightMeshes` reads a file with trimesh (DAE, STL, OBJ),
keeps its materials' colours (a DAE's own, else the URDF's), reduces the faces with
fast-simplification's quadric decimation so that all distinct files of a robot together hold
about `FACE_BUDGET` faces, and hands meshcat a binary mesh instead of the file's text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import meshcat.geometry as mg
import numpy as np
import umsgpack

#: Faces of all distinct meshes of a page together (≈ 2.5 MB of page); a file with fewer
#: faces than its share keeps them all.
FACE_BUDGET = 120_000
#: A mesh this small is never simplified (screws, cameras: simplifying them gains nothing).
KEEP_FACES = 1_500
#: Edges sharper than this stay sharp (vertices split there), as the CAD files draw them.
CREASE = math.radians(35.0)


@dataclass(frozen=True)
class Part:
    """Triangles of one colour: vertices (V, 3) in the file's frame and units, faces (F, 3)."""

    vertices: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]


def read_parts(path: str, own_colors: bool) -> list[Part] | None:
    """The triangles of a mesh file by colour (the file's own colours when `own_colors`);
    None for a file trimesh cannot read (Pinocchio's loader then draws it)."""
    import trimesh

    try:
        scene = trimesh.load(path, force="scene")
    except Exception:  # trimesh's readers raise many kinds (XML, struct, value, key errors)
        return None
    by_color: dict[tuple, list[tuple[np.ndarray, np.ndarray]]] = {}
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        mesh = scene.geometry[name]
        if len(mesh.faces) == 0:
            continue
        rgba = _color(mesh) if own_colors else (1.0, 1.0, 1.0, 1.0)
        vertices = trimesh.transformations.transform_points(mesh.vertices, transform)
        by_color.setdefault(rgba, []).append((vertices, np.asarray(mesh.faces)))
    if not by_color:
        return None
    parts = []
    for rgba, pieces in by_color.items():
        offsets = np.cumsum([0] + [len(v) for v, _ in pieces[:-1]])
        vertices = np.vstack([v for v, _ in pieces])
        faces = np.vstack([f + o for (_, f), o in zip(pieces, offsets, strict=True)])
        # Welded by position alone (a file's per-corner normals and texture coordinates keep
        # trimesh from welding), so that decimation sees the surface; creases come back after.
        welded = trimesh.Trimesh(vertices, faces, process=True)
        parts.append(Part(np.asarray(welded.vertices), np.asarray(welded.faces), rgba))
    return parts


def _color(mesh: object) -> tuple[float, float, float, float]:
    """The main colour of a trimesh mesh: its material's, or the mean of a texture's."""
    visual = mesh.visual
    if visual.kind == "texture" and getattr(visual.material, "image", None) is not None:
        visual = visual.to_color()  # sampled from the texture at the vertices
    main = visual.material.main_color if visual.kind == "texture" else visual.main_color
    rgba = np.asarray(main, dtype=float) / 255.0
    return tuple(round(float(c), 4) for c in rgba)  # type: ignore[return-value]


def simplify(part: Part, faces: int) -> Part:
    """`part` with at most about `faces` triangles (fast-simplification's quadric decimation)."""
    if len(part.faces) <= max(faces, 64):
        return part
    import fast_simplification

    reduction = 1.0 - faces / len(part.faces)
    vertices, tris = fast_simplification.simplify(
        part.vertices.astype(np.float32), part.faces.astype(np.int32), target_reduction=reduction
    )
    return Part(vertices, tris, part.rgba)


def split_creases(part: Part) -> Part:
    """Vertices duplicated along edges sharper than `CREASE`, so that the viewer's smooth
    normals keep the CAD file's hard edges.

    The corners of a vertex are joined across each edge they share with a smooth neighbour
    face; every connected set of corners becomes one vertex.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces = np.asarray(part.faces, dtype=np.int64)
    v = np.asarray(part.vertices, dtype=float)
    normals = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    m = len(faces)
    # each directed edge k of face f: corners (f, k) and (f, k+1), vertices a < b as its key
    face = np.repeat(np.arange(m), 3)
    k = np.tile(np.arange(3), m)
    a, b = faces[face, k], faces[face, (k + 1) % 3]
    key = np.minimum(a, b) * (len(v) + 1) + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    same = key[order][1:] == key[order][:-1]
    e1, e2 = order[:-1][same], order[1:][same]  # two faces' copies of one edge
    f1, f2 = face[e1], face[e2]
    smooth = np.einsum("ij,ij->i", normals[f1], normals[f2]) > math.cos(CREASE)
    e1, e2 = e1[smooth], e2[smooth]
    rows, cols = [], []
    for end in (0, 1):  # join the corners of each end vertex of a smooth edge
        c1 = 3 * face[e1] + (k[e1] + end) % 3
        vertex = faces[face[e1], (k[e1] + end) % 3]
        c2 = 3 * face[e2] + np.argmax(faces[face[e2]] == vertex[:, None], axis=1)
        rows.append(c1)
        cols.append(c2)
    rows_, cols_ = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows_)), (rows_, cols_)), shape=(3 * m, 3 * m))
    n, label = connected_components(graph, directed=False)
    corner_vertex = faces.ravel()
    new_vertices = np.empty((n, 3))
    new_vertices[label] = v[corner_vertex]
    return Part(new_vertices, label.reshape(m, 3), part.rgba)


class LightMesh(mg.Mesh):
    """A meshcat object of `Part`s: one binary buffer geometry, one material per colour."""

    def __init__(self, parts: list[Part]) -> None:
        super().__init__(mg.Box([1, 1, 1]))  # geometry and material are lowered by hand
        self.parts = parts
        vertices = np.vstack([p.vertices for p in parts]).astype(np.float32)
        offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
        faces = np.vstack([p.faces + o for p, o in zip(parts, offsets, strict=True)])
        self._position = mg.pack_numpy_array(vertices.T)
        self._index = _pack_index(faces, len(vertices))
        self._groups = []
        start = 0
        for k, p in enumerate(parts):
            self._groups.append({"start": start, "count": 3 * len(p.faces), "materialIndex": k})
            start += 3 * len(p.faces)

    @property
    def n_faces(self) -> int:
        return sum(len(p.faces) for p in self.parts)

    def lower(self) -> dict:
        materials = []
        for p in self.parts:
            m = mg.MeshPhongMaterial(color=_hex(p.rgba), opacity=p.rgba[3])
            materials.append(m.lower(None))
        geometry = {
            "uuid": self.uuid + "-geometry",
            "type": "BufferGeometry",
            "data": {
                "attributes": {"position": self._position},
                "index": self._index,
                "groups": self._groups,
            },
        }
        return {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [geometry],
            "materials": materials,
            "object": {
                "uuid": self.uuid,
                "type": "Mesh",
                "geometry": geometry["uuid"],
                "material": [m["uuid"] for m in materials],
                "matrix": list(np.eye(4).flatten()),
            },
        }


def _pack_index(faces: np.ndarray, n_vertices: int) -> dict:
    """The index attribute: 16-bit when the vertices allow it (half the bytes of meshcat's
    32-bit one; msgpack-lite's extension 0x14 is a Uint16Array)."""
    if n_vertices > 2**16:
        return mg.pack_numpy_array(faces.astype(np.uint32).T)
    data = faces.astype("<u2").tobytes()
    return {
        "itemSize": 3,
        "type": "Uint16Array",
        "array": umsgpack.Ext(0x14, data),
        "normalized": False,
    }


def _hex(rgba: tuple[float, ...]) -> int:
    r, g, b = (min(255, max(0, round(255 * c))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


Color = tuple[float, float, float, float]


class LightMeshes:
    """The light meshes of one robot: each file read once, all files sharing `FACE_BUDGET`."""

    def __init__(self, uses: list[tuple[str, Color]]) -> None:
        """`uses`: (mesh file, the URDF's colour) of each geometry drawn. A DAE keeps its own
        colours (as meshcat draws it), an STL or OBJ takes the URDF's (as Pinocchio does)."""
        parts = {p: read_parts(p, own_colors=_own_colors(p)) for p, _ in dict.fromkeys(uses)}
        shares = _shares({f: sum(len(x.faces) for x in ps) for f, ps in parts.items() if ps})
        # Built here, not when Pinocchio asks: its loader turns any error into a warning.
        self._objects: dict[tuple[str, Color], LightMesh] = {}
        for path, color in dict.fromkeys(uses):
            if not parts[path]:
                continue
            light = [
                split_creases(simplify(p, math.ceil(shares[path] * len(p.faces))))
                for p in parts[path]
            ]
            if not _own_colors(path):
                light = [Part(p.vertices, p.faces, color) for p in light]
            self._objects[(path, color)] = LightMesh(light)

    def object(self, path: str, urdf_color: Color) -> LightMesh | None:
        """The light meshcat object of a file (one object for every use), or None."""
        return self._objects.get((path, urdf_color))


def _own_colors(path: str) -> bool:
    return Path(path).suffix.lower() == ".dae"


def _shares(counts: dict[str, int]) -> dict[str, float]:
    """The share of its faces each file keeps: all for small files, else one common ratio."""
    small = sum(n for n in counts.values() if n <= KEEP_FACES)
    large = sum(n for n in counts.values() if n > KEEP_FACES)
    ratio = 1.0 if large == 0 else min(1.0, max(FACE_BUDGET - small, KEEP_FACES) / large)
    return {f: 1.0 if n <= KEEP_FACES else max(ratio, KEEP_FACES / n) for f, n in counts.items()}


def file_of(path: str) -> str | None:
    """`path` if it names a mesh file on disk (a primitive's meshPath names a shape)."""
    return path if path and Path(path).is_file() else None


def packed_size(obj: object) -> int:
    """Bytes of a meshcat object once packed (what the page stores, before base64)."""
    return len(umsgpack.packb(obj.lower()))  # type: ignore[attr-defined]
