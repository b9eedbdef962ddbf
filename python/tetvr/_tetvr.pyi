"""Type stubs of the compiled core; the documented API is ``tetvr`` itself (``tetvr/__init__.py``)."""

from os import PathLike
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Vec3 = Tuple[float, float, float]

class Error(Exception):
    """A mesh, a file or an option tetvr cannot use; the message names it."""

class Mesh:
    @staticmethod
    def from_arrays(
        points: npt.NDArray[np.float64],
        connectivity: npt.NDArray[np.int64],
        offsets: npt.NDArray[np.int64],
        cell_types: npt.NDArray[np.uint8],
        point_data: List[Tuple[str, npt.NDArray[np.float64]]],
        cell_data: List[Tuple[str, npt.NDArray[np.float64]]],
        label: str,
    ) -> "Mesh": ...
    @property
    def label(self) -> str: ...
    @property
    def point_count(self) -> int: ...
    @property
    def tet_count(self) -> int: ...
    @property
    def bounds(self) -> Tuple[Vec3, Vec3]: ...
    @property
    def warnings(self) -> List[str]: ...
    def points(self) -> npt.NDArray[np.float64]: ...
    def tets(self) -> npt.NDArray[np.uint32]: ...
    def field_info(self) -> List[Tuple[str, str, int]]: ...
    def field(self, name: str) -> npt.NDArray[np.float32]: ...
    def quality(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def render(
        self,
        field: Optional[str],
        method: str,
        backend: str,
        size: Tuple[int, int],
        position: Optional[Vec3],
        focal_point: Optional[Vec3],
        view_up: Optional[Vec3],
        view_angle: float,
        azimuth: float,
        elevation: float,
        zoom: float,
        ortho: bool,
        tf: str,
        range: Optional[str],
        scale: str,
        opacity: float,
        opacity_unit: Optional[float],
        iso: Optional[List[str]],
        context: Optional[str],
        sort: str,
        interpolation: str,
        compositing: str,
        opacity_model: str,
        cell_to_point: bool,
        tolerance: float,
        preint: Optional[Tuple[int, int, int]],
        samples: Optional[int],
        reference: bool,
        early_termination: Optional[float],
        background: Vec3,
        legend: bool,
        frames: int,
        gpu_table: str,
        shade: bool,
        ambient: float,
        diffuse: float,
        specular: float,
        shininess: float,
        light: Tuple[float, float],
        shadows: bool,
        light_size: float,
    ) -> Tuple["Frame", Optional[str]]: ...
    def isosurface(self, field: str, values: List[float], backend: str = "cpu", index: bool = False, colour_by: Optional[str] = None) -> Tuple["Surface", Optional[str]]: ...

class Frame:
    @property
    def summary(self) -> str: ...
    @property
    def library_ms(self) -> float: ...
    def linear(self) -> npt.NDArray[np.float32]: ...
    def rgba8(self, legend: bool) -> npt.NDArray[np.uint8]: ...
    def stats_json(self) -> str: ...
    def save(self, path: Union[str, PathLike]) -> None: ...
    def png(self) -> bytes: ...

class Surface:
    def vertices(self) -> npt.NDArray[np.float64]: ...
    def triangles(self) -> npt.NDArray[np.uint32]: ...
    def normals(self) -> npt.NDArray[np.float32]: ...
    def surface_of(self) -> npt.NDArray[np.uint32]: ...
    def colour_values(self) -> Optional[npt.NDArray[np.float32]]: ...
    def stats_json(self) -> str: ...
    def save(self, path: Union[str, PathLike]) -> None: ...

def load(path: Union[str, PathLike], fields: Optional[Sequence[str]], time: Optional[float], step: Optional[int]) -> Mesh: ...
def default_scene() -> Mesh: ...
def diff(a: npt.NDArray[np.float32], b: npt.NDArray[np.float32]) -> Dict[str, object]: ...
def read_image(path: Union[str, PathLike]) -> npt.NDArray[np.float32]: ...
def framing(bounds: Tuple[Vec3, Vec3], azimuth: float, elevation: float, view_angle: float, size: Tuple[int, int], zoom: float) -> Tuple[Vec3, Vec3, Vec3, float]: ...
