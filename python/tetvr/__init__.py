"""tetvr: volume rendering, cell projection and isosurfaces of unstructured tetrahedral meshes.

numpy in, numpy out, one call to a picture::

    import tetvr
    mesh = tetvr.load("mesh.vtu")                  # or tetvr.Mesh(points, tets, point_data={...})
    image = mesh.render("p", tf="cool-warm", range="p2:p98")
    image.save("p.png")                            # the PNG `tetvr render` writes, legend included

Every render goes through the same library pipeline as the ``tetvr`` command line and window, so
the same options give the same picture, byte for byte. The work runs without the GIL: renders in
several threads run side by side, and Ctrl-C stops a long one with KeyboardInterrupt.
"""

from __future__ import annotations

import inspect
import json
import math
import os
from typing import Any, Dict, Iterable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _tetvr
from ._tetvr import Error

__all__ = ["Error", "Mesh", "Image", "Surface", "Camera", "load", "animate_series", "default_scene", "diff", "CELL_NODES"]

#: VTK cell types tetvr reads, with their node counts (quadratic cells keep their corners).
CELL_NODES = {10: 4, 12: 8, 13: 6, 14: 5, 24: 10, 25: 20, 26: 15, 27: 13, 29: 27, 11: 8}
VTK_TETRA = 10


def _warn(note: Optional[str]) -> None:
    """A backend that fell back to the CPU says why, once per call site (``Image.note`` keeps
    every choice's line)."""
    if note and note.startswith("backend cpu"):
        import warnings

        warnings.warn(f"tetvr: {note}", RuntimeWarning, stacklevel=3)


def _float_array(values: Any, what: str, columns: Optional[int] = None) -> np.ndarray:
    """`values` as a C-contiguous float64 array (a view where it already is one), checked."""
    array = np.asarray(values)
    if array.dtype.kind not in "fiu":
        raise Error(f"{what}: expected numbers, got an array of dtype {array.dtype}")
    array = np.ascontiguousarray(array, dtype=np.float64)
    if columns is not None and (array.ndim != 2 or array.shape[1] != columns):
        raise Error(f"{what}: expected shape (N, {columns}), got {array.shape}")
    return array


def _index_array(values: Any, what: str) -> np.ndarray:
    array = np.asarray(values)
    if array.dtype.kind not in "iu":
        raise Error(f"{what}: expected integer indices, got an array of dtype {array.dtype}")
    if array.dtype.kind == "u" and array.size and array.max() > np.iinfo(np.int64).max:
        raise Error(f"{what}: index {array.max()} is too large")
    return np.ascontiguousarray(array, dtype=np.int64)


def _field_arrays(data: Optional[Dict[str, Any]], count: int, kind: str) -> list:
    """Fields as (name, (n, components) float64) pairs, each checked against its count."""
    out = []
    for name, values in (data or {}).items():
        array = _float_array(values, f"{kind} field '{name}'")
        if array.ndim == 1:
            array = array.reshape(-1, 1)
        elif array.ndim != 2:
            raise Error(f"{kind} field '{name}': expected shape ({count},) or ({count}, components), got {array.shape}")
        if array.shape[0] != count:
            raise Error(f"{kind} field '{name}': {array.shape[0]} values for {count} {kind}s")
        out.append((str(name), np.ascontiguousarray(array)))
    return out


def _cells(cells: Any, cell_types: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(connectivity, offsets, types) of tets (M, 4), or of VTK-style cells with their types: an
    (M, k) array of one type, or a flat array [n0, i0, ..., n1, j0, ...] as VTK and PyVista keep them."""
    array = _index_array(cells, "cells")
    if cell_types is None:
        if array.ndim != 2 or array.shape[1] != 4:
            raise Error(f"cells: without cell_types, expected tets of shape (M, 4), got {array.shape}")
        types = np.full(array.shape[0], VTK_TETRA, dtype=np.uint8)
        return array.reshape(-1), np.arange(0, array.size + 1, 4, dtype=np.int64), types
    types_in = np.asarray(cell_types)
    if types_in.dtype.kind not in "iu" or types_in.ndim != 1:
        raise Error(f"cell_types: expected a 1-D array of VTK cell type codes, got dtype {types_in.dtype} shape {types_in.shape}")
    if types_in.size and (types_in.min() < 0 or types_in.max() > 255):
        raise Error(f"cell_types: {int(types_in.min() if types_in.min() < 0 else types_in.max())} is not a VTK cell type")
    types = np.ascontiguousarray(types_in, dtype=np.uint8)
    if array.ndim == 2:
        if array.shape[0] != types.size:
            raise Error(f"cells: {array.shape[0]} cells for {types.size} cell types")
        offsets = np.arange(0, array.size + 1, array.shape[1], dtype=np.int64)
        return array.reshape(-1), offsets, types
    if array.ndim != 1:
        raise Error(f"cells: expected (M, 4), (M, k) or a flat VTK cell array, got shape {array.shape}")
    # VTK's flat layout: each cell's node count, then its nodes.
    connectivity, offsets, at = [], [0], 0
    for i in range(types.size):
        if at >= array.size:
            raise Error(f"cells: the flat array ends before cell {i} of {types.size}")
        n = int(array[at])
        if n < 1 or at + 1 + n > array.size:
            raise Error(f"cells: cell {i} claims {n} nodes; the array has {array.size - at - 1} left")
        connectivity.append(array[at + 1 : at + 1 + n])
        offsets.append(offsets[-1] + n)
        at += 1 + n
    if at != array.size:
        raise Error(f"cells: {array.size - at} values after the last of {types.size} cells")
    flat = np.concatenate(connectivity) if connectivity else np.zeros(0, dtype=np.int64)
    return np.ascontiguousarray(flat, dtype=np.int64), np.asarray(offsets, dtype=np.int64), types


class Camera:
    """A view in VTK's terms: ``position``, ``focal_point``, ``view_up`` and ``view_angle`` (vertical,
    degrees), as ParaView's and PyVista's cameras give them. ``None`` parts are framed from the mesh."""

    def __init__(self, position=None, focal_point=None, view_up=None, view_angle: float = 30.0):
        self.position = None if position is None else tuple(float(v) for v in position)
        self.focal_point = None if focal_point is None else tuple(float(v) for v in focal_point)
        self.view_up = None if view_up is None else tuple(float(v) for v in view_up)
        self.view_angle = float(view_angle)

    @classmethod
    def from_pyvista(cls, camera) -> "Camera":
        """The camera of a PyVista plotter (``plotter.camera``)."""
        return cls(camera.position, camera.focal_point, camera.up, camera.view_angle)

    @classmethod
    def framing(cls, mesh_or_bounds, azimuth: float = 30.0, elevation: float = 20.0, view_angle: float = 30.0, size: Tuple[int, int] = (512, 512), zoom: float = 1.0) -> "Camera":
        """The camera `tetvr render --azimuth --elevation` frames a mesh (or bounds ((lo), (hi)))
        by: ``azimuth`` degrees around +z (0 looks along +y), ``elevation`` above the xy plane. Turn
        it and pass it back as ``camera=``."""
        bounds = mesh_or_bounds.bounds if isinstance(mesh_or_bounds, Mesh) else mesh_or_bounds
        lo, hi = (tuple(float(v) for v in b) for b in bounds)
        position, focal, up, angle = _tetvr.framing((lo, hi), float(azimuth), float(elevation), float(view_angle), tuple(size), float(zoom))
        return cls(position, focal, up, angle)

    def azimuth(self, degrees: float) -> "Camera":
        """VTK's Azimuth: the position turned about the view up through the focal point."""
        return self._turned(np.asarray(self.view_up, float), degrees)

    def elevation(self, degrees: float) -> "Camera":
        """VTK's Elevation: the position turned about the view's right axis through the focal point."""
        position, focal = np.asarray(self.position, float), np.asarray(self.focal_point, float)
        right = np.cross(focal - position, np.asarray(self.view_up, float))
        return self._turned(right, degrees)

    def _turned(self, axis: np.ndarray, degrees: float) -> "Camera":
        if self.position is None or self.focal_point is None or self.view_up is None:
            raise Error("camera: turning needs a position, focal point and view up (use Camera.framing)")
        axis = axis / np.linalg.norm(axis)
        focal = np.asarray(self.focal_point, float)
        turn = lambda v: v * math.cos(math.radians(degrees)) + np.cross(axis, v) * math.sin(math.radians(degrees)) + axis * np.dot(axis, v) * (1 - math.cos(math.radians(degrees)))
        position = focal + turn(np.asarray(self.position, float) - focal)
        return Camera(position, focal, turn(np.asarray(self.view_up, float)), self.view_angle)

    def __repr__(self) -> str:
        return f"Camera(position={self.position}, focal_point={self.focal_point}, view_up={self.view_up}, view_angle={self.view_angle})"


class Image:
    """A rendered picture and its statistics.

    ``array``: (H, W, 4) float32, linear RGB premultiplied by alpha, no legend (a read-only view).
    ``to_uint8()``: (H, W, 4) uint8, sRGB over the background, as the PNG holds it.
    ``stats``: the statistics `tetvr render --stats` writes. ``save(path)``: that command's PNG or EXR.
    """

    def __init__(self, frame, note: Optional[str] = None):
        self._frame = frame
        self.note = note

    @property
    def array(self) -> np.ndarray:
        array = self._frame.linear()
        array.flags.writeable = False
        return array

    def to_uint8(self, legend: bool = False) -> np.ndarray:
        return self._frame.rgba8(legend)

    @property
    def stats(self) -> Dict[str, Any]:
        return json.loads(self._frame.stats_json())

    @property
    def summary(self) -> str:
        return self._frame.summary

    @property
    def library_ms(self) -> float:
        """Wall milliseconds the library took for this render (scene, renderer, frame), without
        Python's part: the call's wall time less this is the Python layer's overhead."""
        return self._frame.library_ms

    @property
    def shape(self) -> Tuple[int, int, int]:
        return self.array.shape

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Write ``.png`` (8-bit sRGB with the colour legend, unless rendered with legend=False) or
        ``.exr`` (linear float, for measuring): byte for byte what `tetvr render -o` writes."""
        self._frame.save(os.fspath(path))

    def _repr_png_(self) -> bytes:
        return self._frame.png()

    def __repr__(self) -> str:
        h, w, _ = self.shape
        return f"<tetvr.Image {w}x{h}: {self.summary}>"


class Surface:
    """An isosurface: ``vertices`` (V, 3) float64, ``triangles`` (T, 3) uint32, ``normals`` (V, 3)
    float32, ``surface_of`` (T,) the isovalue index of each triangle, and ``stats``."""

    def __init__(self, core, note: Optional[str] = None):
        self._core = core
        self.note = note
        self.vertices = core.vertices()
        self.triangles = core.triangles()
        self.normals = core.normals()
        self.surface_of = core.surface_of()
        self.colour_values = core.colour_values()

    @property
    def stats(self) -> Dict[str, Any]:
        return json.loads(self._core.stats_json())

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Write ``.ply``, ``.obj`` or ``.stl`` as `tetvr iso -o` does."""
        self._core.save(os.fspath(path))

    def to_pyvista(self):
        """A ``pyvista.PolyData`` with the normals (and the colour field) as point data."""
        import pyvista as pv

        faces = np.hstack([np.full((len(self.triangles), 1), 3, dtype=np.int64), self.triangles.astype(np.int64)]).ravel()
        poly = pv.PolyData(self.vertices, faces)
        poly.point_data["Normals"] = self.normals
        if self.colour_values is not None:
            poly.point_data["colour"] = self.colour_values
        return poly

    def __repr__(self) -> str:
        return f"<tetvr.Surface {len(self.vertices)} vertices, {len(self.triangles)} triangles>"


def _iso_spec(iso) -> str:
    """One isosurface as ``VALUE:COLOUR:OPACITY``: a number, a string in that form, or a tuple
    (value, colour, opacity) with colour a name, ``#rrggbb`` or an sRGB triple in 0..1."""
    if isinstance(iso, str):
        return iso
    if isinstance(iso, (int, float, np.number)):
        return repr(float(iso))
    parts = list(iso)
    if not 1 <= len(parts) <= 3:
        raise Error(f"iso {iso!r}: give a value, or (value, colour[, opacity])")
    spec = [repr(float(parts[0]))]
    if len(parts) > 1:
        colour = parts[1]
        if not isinstance(colour, str):
            rgb = [float(c) for c in colour]
            if len(rgb) != 3 or not all(0.0 <= c <= 1.0 for c in rgb):
                raise Error(f"iso colour {colour!r}: give a name, #rrggbb or three values in 0..1")
            colour = "#" + "".join(f"{round(c * 255):02x}" for c in rgb)
        spec.append(colour)
    if len(parts) > 2:
        spec.append(repr(float(parts[2])))
    return ":".join(spec)


def _bound_render_options(field: Optional[str], options: Dict[str, Any]) -> Dict[str, Any]:
    """:meth:`Mesh.render`'s keywords ``options`` with its defaults for the rest (an unknown one is a
    TypeError naming it, as a render's would be)."""
    bound = inspect.signature(Mesh.render).bind(None, field, **options)
    bound.apply_defaults()
    arguments = dict(bound.arguments)
    del arguments["self"]
    return arguments


def _render_options(o: Dict[str, Any]):
    """The compiled core's checked options from :meth:`Mesh.render`'s arguments ``o``."""
    camera = o["camera"] or Camera()
    iso = o["iso"]
    if isinstance(iso, (int, float, str, np.number)):
        iso = [iso]
    iso_specs = None if iso is None else [_iso_spec(i) for i in iso]
    preint, early = o["preint"], o["early_termination"]
    return _tetvr.render_options(
        o["field"], o["method"], o["backend"], tuple(int(s) for s in o["size"]), camera.position, camera.focal_point, camera.view_up,
        camera.view_angle, float(o["azimuth"]), float(o["elevation"]), float(o["zoom"]), bool(o["ortho"]), str(o["tf"]), _range_spec(o["range"]),
        o["scale"], float(o["opacity"]), o["opacity_unit"], iso_specs, bool(o["flat_shading"]), o["context"], o["sort"], o["interpolation"],
        o["compositing"], o["opacity_model"], bool(o["cell_to_point"]), float(o["tolerance"]), None if preint is None else tuple(int(p) for p in preint),
        o["samples"], bool(o["reference"]), None if early is None else float(early), tuple(float(c) for c in o["background"]), bool(o["legend"]),
        None if o["font_size"] is None else float(o["font_size"]), int(o["frames"]), o["gpu_table"], bool(o["shade"]), float(o["ambient"]),
        float(o["diffuse"]), float(o["specular"]), float(o["shininess"]), tuple(float(a) for a in o["light"]), bool(o["shadows"]),
        float(o["light_size"]), float(o["ambient_occlusion"]), o["empty_space"],
    )


def _range_spec(range_) -> Optional[str]:
    """``(lo, hi)`` with each end a number or a percentile string ``"p2"``, or ``"lo:hi"``."""
    if range_ is None or isinstance(range_, str):
        return range_
    lo, hi = range_
    end = lambda v: v if isinstance(v, str) else repr(float(v))
    return f"{end(lo)}:{end(hi)}"


class Mesh:
    """A tetrahedral mesh with fields, from numpy arrays.

    ``points``: (N, 3) coordinates (any float or int dtype). ``cells``: (M, 4) tets; or, with
    ``cell_types`` (VTK codes: 10 tet, 12 hexahedron, 13 wedge, 14 pyramid, 24 quadratic tet, ...),
    an (M, k) array of one node count or VTK's flat ``[n, i0, ..., n, j0, ...]`` array. Hexahedra,
    wedges and pyramids are split into tets exactly as tetvr's file readers split them; quadratic
    cells keep their corners. ``point_data`` / ``cell_data``: name -> (N,) or (N, components) values
    (vectors are kept as their magnitude, as the readers keep them).

    Bad arrays (wrong shape or dtype, indices out of range, NaN) raise ``tetvr.Error``. The mesh is
    immutable; ``points`` is a copy (the mesh keeps float32 offsets from its centre), ``tets`` and
    ``fields`` are read-only views of its own arrays.
    """

    def __init__(self, points, cells, cell_types=None, point_data=None, cell_data=None, *, label: str = "numpy mesh"):
        points = _float_array(points, "points", columns=3)
        connectivity, offsets, types = _cells(cells, cell_types)
        point_fields = _field_arrays(point_data, points.shape[0], "point")
        cell_fields = _field_arrays(cell_data, types.size, "cell")
        self._core = _tetvr.Mesh.from_arrays(points, connectivity, offsets, types, point_fields, cell_fields, label)

    @classmethod
    def _wrap(cls, core) -> "Mesh":
        mesh = cls.__new__(cls)
        mesh._core = core
        return mesh

    @classmethod
    def from_pyvista(cls, grid, *, label: str = "pyvista grid") -> "Mesh":
        """An ``UnstructuredGrid`` (or any dataset ``cast_to_unstructured_grid`` converts) with its
        point and cell data."""
        if not hasattr(grid, "celltypes"):
            grid = grid.cast_to_unstructured_grid()
        point_data = {name: np.asarray(grid.point_data[name]) for name in grid.point_data.keys()}
        cell_data = {name: np.asarray(grid.cell_data[name]) for name in grid.cell_data.keys()}
        for data in (point_data, cell_data):
            for name in [n for n, v in data.items() if v.dtype.kind not in "fiu"]:
                del data[name]
        return cls(np.asarray(grid.points), np.asarray(grid.cells), np.asarray(grid.celltypes), point_data, cell_data, label=label)

    @classmethod
    def from_meshio(cls, mesh, *, label: str = "meshio mesh") -> "Mesh":
        """A ``meshio.Mesh``: its volume cell blocks with their VTK types, point data and cell data."""
        from meshio._vtk_common import meshio_to_vtk_type

        blocks, types, cell_data = [], [], {}
        kept = [i for i, block in enumerate(mesh.cells) if meshio_to_vtk_type.get(block.type) in CELL_NODES]
        if not kept:
            raise Error(f"{label}: no volume cells (tetra, hexahedron, wedge, pyramid) among {[b.type for b in mesh.cells]}")
        for i in kept:
            block = mesh.cells[i]
            data = np.asarray(block.data, dtype=np.int64)
            blocks.append(np.hstack([np.full((len(data), 1), data.shape[1], dtype=np.int64), data]).ravel())
            types.append(np.full(len(data), meshio_to_vtk_type[block.type], dtype=np.uint8))
        for name, per_block in mesh.cell_data.items():
            cell_data[name] = np.concatenate([np.asarray(per_block[i]) for i in kept])
        return cls(mesh.points, np.concatenate(blocks), np.concatenate(types), dict(mesh.point_data), cell_data, label=label)

    @property
    def points(self) -> np.ndarray:
        """(N, 3) float64 world coordinates (a copy)."""
        return self._core.points()

    @property
    def tets(self) -> np.ndarray:
        """(M, 4) uint32, positively oriented (a read-only view)."""
        array = self._core.tets()
        array.flags.writeable = False
        return array

    @property
    def fields(self) -> Dict[str, np.ndarray]:
        """name -> float32 values, one per point or per tet (read-only views)."""
        out = {}
        for name, _, _ in self._core.field_info():
            array = self._core.field(name)
            array.flags.writeable = False
            out[name] = array
        return out

    @property
    def point_fields(self) -> Tuple[str, ...]:
        return tuple(name for name, where, _ in self._core.field_info() if where == "point")

    @property
    def cell_fields(self) -> Tuple[str, ...]:
        return tuple(name for name, where, _ in self._core.field_info() if where == "cell")

    @property
    def n_points(self) -> int:
        return self._core.point_count

    @property
    def n_tets(self) -> int:
        return self._core.tet_count

    @property
    def bounds(self):
        return self._core.bounds

    @property
    def warnings(self) -> Tuple[str, ...]:
        """What loading repaired or noticed (reoriented tets, skipped surface cells, ...)."""
        return tuple(self._core.warnings)

    def render(
        self,
        field: Optional[str] = None,
        *,
        method: str = "raycast",
        backend: str = "cpu",
        size: Tuple[int, int] = (512, 512),
        camera: Optional[Camera] = None,
        azimuth: float = 30.0,
        elevation: float = 20.0,
        zoom: float = 1.0,
        ortho: bool = False,
        tf: str = "viridis",
        range: Union[None, str, Tuple[Union[float, str], Union[float, str]]] = None,
        scale: str = "linear",
        opacity: float = 0.6,
        opacity_unit: Optional[float] = None,
        iso: Optional[Iterable] = None,
        flat_shading: bool = False,
        context: Optional[str] = None,
        sort: str = "mpvo",
        interpolation: str = "perspective",
        compositing: str = "linear",
        opacity_model: str = "slab",
        cell_to_point: bool = False,
        tolerance: float = 1.0 / 255.0,
        preint: Optional[Tuple[int, int, int]] = None,
        samples: Optional[int] = None,
        reference: bool = False,
        early_termination: Optional[float] = None,
        background: Tuple[float, float, float] = (1.0, 1.0, 1.0),
        legend: bool = True,
        font_size: Optional[float] = None,
        frames: int = 1,
        gpu_table: str = "buffer",
        shade: bool = False,
        ambient: float = 0.1,
        diffuse: float = 0.7,
        specular: float = 0.2,
        shininess: float = 10.0,
        light: Tuple[float, float] = (0.0, 0.0),
        shadows: bool = False,
        light_size: float = 0.0,
        ambient_occlusion: float = 0.0,
        empty_space: str = "auto",
    ) -> Image:
        """Render ``field`` (default: the first) as `tetvr render` does, with its options by the same names.

        field: a field name, or ``"quality:min_dihedral"`` (any quality metric) computed as a cell field.
        method: ``"raycast"`` (cell-to-cell ray casting) or ``"project"`` (Shirley-Tuchman cell projection).
        backend: ``"cpu"``, ``"gpu"`` (wgpu compute shaders) or ``"auto"`` (the GPU where a hardware one opens).
        size: (width, height) in pixels.
        camera: a :class:`Camera` (VTK's position, focal point, view up, view angle); without one the
            view is framed from ``azimuth`` (degrees around +z) and ``elevation`` (above the xy plane).
        zoom: VTK's Zoom (above 1 narrows the view). ortho: orthographic projection.
        tf: a preset (``"viridis"``, ``"cool-warm"``, ``"grayscale"``) or a ParaView colour map ``.json``.
        range: the transfer function's span, ``(lo, hi)`` or ``"lo:hi"``, each end a value or a
            percentile ``"p2"``; default the field's min and max.
        scale: ``"linear"`` or ``"log"`` (log10 of a positive field).
        opacity: opacity at the top of the range. opacity_unit: the length that opacity refers to
            (default: from the mesh's mean chord).
        iso: isosurfaces drawn in the volume: values, ``"350:orange:0.5"`` strings or
            ``(value, colour, opacity)`` tuples (colour a name, ``#rrggbb`` or an sRGB triple);
            default none (the default scene: its two), ``[]`` none at all. They are shaded smoothly
            from vertex gradients; ``flat_shading=True`` gives one normal per tet (each facet shows).
        context: ``"none"``, ``"surface"`` or ``"outline"`` (the mesh's feature edges).
        sort: projection's visibility order, ``"mpvo"`` (exact) or ``"centroid"``.
        interpolation: projection's, ``"perspective"`` (exact) or ``"linear"``.
        compositing: ``"linear"`` (linear light) or ``"display"`` (ParaView's colour blending).
        opacity_model: ``"slab"`` or ``"vtk"`` (extinction = opacity / unit, as VTK).
        cell_to_point: render a cell field as a point field (volume-weighted mean around each point).
        tolerance: the largest error per channel of the linear premultiplied RGBA against the f64
            reference; it sets where rays stop and the table's size (``stats["accuracy"]`` says
            what was kept). Default one 8-bit level.
        preint: a fixed pre-integration table size (scalar, scalar, length) instead of the
            tolerance's (which is then not guaranteed).
        samples: post-classification with this many samples per segment instead of the table.
        reference: the f64 ground truth (exact segments, no early termination).
        early_termination: stop a ray at this opacity instead of the tolerance's.
        background: sRGB triple in 0..1 behind the volume in 8-bit output.
        legend: draw the colour legend into PNG output. font_size: its text in pixels (default: a
        fortieth of the image height, 11 to 32). frames: time this many frames, keep the fastest.
        gpu_table: ``"buffer"``, ``"texture-f16"`` or ``"texture-f32"``.
        shade: light the volume by its field's gradient (Blinn-Phong, exact per tet; flat regions
            stay unlit), with ParaView's ``ambient``, ``diffuse``, ``specular`` and ``shininess``
            (VTK's volume defaults) and ``light`` = (azimuth, elevation) in degrees relative to the
            camera, (0, 0) a headlight. A cell field needs ``cell_to_point=True``.
        shadows: with ``shade``, volumetric shadows (the light's transmittance at every vertex, one
            shadow ray each); ``light_size``: the light's diameter in degrees for soft shadows.
        ambient_occlusion: with ``shade``, the radius in mesh units within which the volume
            occludes the ambient light at every vertex (16 rays over the hemisphere around the
            gradient, made once per scene); it darkens ``ambient`` only, so raise that (0.3..0.5).
        empty_space: skip the tets the transfer function makes wholly transparent (rays jump over
            them, projection leaves them out):
            ``"auto"`` (where a tenth or more are hidden, and for ray casting deep enough that a
            jump pays), ``"on"`` or ``"off"``; the same picture.
        """
        options = dict(locals())
        del options["self"]
        frame, note = self._core.render(_render_options(options))
        _warn(note)
        return Image(frame, note)

    def animate(self, path: Union[str, os.PathLike], *, orbit: Optional[float] = None, iso_sweep: Optional[Tuple[float, float]] = None,
                frames: int = 72, fps: float = 24.0, field: Optional[str] = None, **render_options) -> Dict[str, Any]:
        """Write a movie as `tetvr animate` does: a turn of ``orbit`` degrees around the part, or one
        isosurface swept over ``iso_sweep`` = (from, to), in ``frames`` frames at ``fps``. ``path`` ends
        in ``.mp4`` (H.264 through ffmpeg), ``.png``/``.apng`` (an animated PNG that loops) or holds a
        ``%04d`` (one PNG per frame). Every frame is :meth:`render`'s picture with ``render_options``
        (its keywords, by the same names), its legend included; the renderer, the table and the GPU
        upload are built once for an orbit. Returns what recording took: frames, width, height, fps,
        render_ms (the frames') and wall_ms (all of it). A time series: :func:`animate_series`."""
        options = _bound_render_options(field, render_options)
        stats, note = self._core.animate(_render_options(options), os.fspath(path), None if orbit is None else float(orbit),
                                         None if iso_sweep is None else tuple(float(v) for v in iso_sweep), int(frames), float(fps))
        _warn(note)
        return json.loads(stats)

    def isosurface(self, field: str, values: Union[float, Sequence[float]], backend: str = "cpu", *, index: bool = False, colour_by: Optional[str] = None) -> Surface:
        """Marching Tetrahedra at ``values`` of the point field ``field``, as `tetvr iso` extracts
        them (the GPU gives the CPU's surface, vertex for vertex). ``index`` uses an interval tree."""
        values = [float(values)] if np.isscalar(values) else [float(v) for v in values]
        core, note = self._core.isosurface(field, values, backend, index, colour_by)
        _warn(note)
        return Surface(core, note)

    def quality(self) -> Dict[str, np.ndarray]:
        """Per-tet quality, float64 each: volume, radius_ratio, min_dihedral, max_dihedral (degrees), edge_ratio."""
        return self._core.quality()

    def to_pyvista(self):
        """A ``pyvista.UnstructuredGrid`` of the tets with every field."""
        import pyvista as pv

        tets = self.tets.astype(np.int64)
        cells = np.hstack([np.full((len(tets), 1), 4, dtype=np.int64), tets]).ravel()
        grid = pv.UnstructuredGrid(cells, np.full(len(tets), VTK_TETRA, dtype=np.uint8), self.points)
        for name, values in self.fields.items():
            (grid.point_data if name in self.point_fields else grid.cell_data)[name] = np.array(values)
        return grid

    def __repr__(self) -> str:
        return f"<tetvr.Mesh {self._core.label}: {self.n_points} points, {self.n_tets} tets, fields {list(self.fields)}>"


def load(path: Union[str, os.PathLike], fields: Optional[Sequence[str]] = None, time: Optional[float] = None, step: Optional[int] = None,
         displacement_scale: float = 1.0, cell_data: bool = False, base: Optional[str] = None, solution: Optional[str] = None) -> Mesh:
    """Read any format the CLI reads (.vtu, .pvtu, .pvd, .vtk, .msh, .node/.ele, Exodus II, an OpenFOAM
    case directory, .case EnSight Gold, .cgns). ``fields``: only these (decoding is the slow part of a big
    file); ``time`` / ``step``: a time series' step (.pvd, Exodus, OpenFOAM, EnSight). Exodus:
    ``displacement_scale`` times the displacements is added to the coordinates (0 leaves them). OpenFOAM:
    ``cell_data`` keeps cell values instead of interpolating them to the points. CGNS: ``base`` and
    ``solution`` by name."""
    return Mesh._wrap(_tetvr.load(os.fspath(path), None if fields is None else list(fields), time, step,
                                  displacement_scale, cell_data, base, solution))


def animate_series(path: Union[str, os.PathLike], output: Union[str, os.PathLike], *, fps: float = 24.0, field: Optional[str] = None,
                   displacement_scale: float = 1.0, cell_data: bool = False, base: Optional[str] = None, solution: Optional[str] = None,
                   **render_options) -> Dict[str, Any]:
    """Write a movie of every step of the time series in ``path`` (.pvd, Exodus, OpenFOAM, EnSight), as
    `tetvr animate --series` does: each step read in turn (only the fields the picture needs) and
    rendered with :meth:`Mesh.render`'s keywords ``render_options``; one colour range over all steps
    (``range``, or the union of every step's, which the legend says), the first step's opacity unit
    and camera, each frame captioned with its time. ``output`` as for :meth:`Mesh.animate`; the
    reading options as for :func:`load`. Returns what recording took."""
    options = _bound_render_options(field, render_options)
    stats, note = _tetvr.animate_series(os.fspath(path), _render_options(options), os.fspath(output), float(fps), float(displacement_scale),
                                        bool(cell_data), base, solution)
    _warn(note)
    return json.loads(stats)


def default_scene() -> Mesh:
    """The built-in default scene of `tetvr render` (VTK's wavelet on 163,840 tets); rendered with no
    options it draws the CLI's two isosurfaces and the outline."""
    return Mesh._wrap(_tetvr.default_scene())


def _linear(image) -> np.ndarray:
    if isinstance(image, Image):
        return image.array
    if isinstance(image, (str, os.PathLike)):
        return _tetvr.read_image(os.fspath(image))
    return np.ascontiguousarray(image, dtype=np.float32)


def diff(a, b) -> Dict[str, Any]:
    """RMSE, ``max_abs`` and where it is (``max_at``, (x, y)), and ``psnr_db`` between two images:
    :class:`Image`, (H, W, 4) linear arrays, or ``.exr``/``.png`` paths (as `tetvr diff`)."""
    return _tetvr.diff(_linear(a), _linear(b))
