"""Type stubs of the native module (the documented wrappers are in ``pointweave/__init__.py``)."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class PointweaveError(ValueError): ...

def read(path: str) -> Dict[str, Any]: ...
def write(
    path: str,
    points: npt.NDArray[np.float64],
    normals: Optional[npt.NDArray[np.float64]] = None,
    colors: Optional[npt.NDArray[np.uint8]] = None,
    faces: Optional[npt.NDArray[np.uint32]] = None,
    ascii: bool = False,
) -> None: ...
def normals(
    points: npt.NDArray[np.float64],
    k: int = 16,
    orient: str = "mst",
    viewpoint: Optional[Tuple[float, float, float]] = None,
) -> npt.NDArray[np.float64]: ...
def check(
    vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.uint32], weld: str = "exact"
) -> Dict[str, Any]: ...
def boundary_loops(
    points: npt.NDArray[np.float64],
    normals: Optional[npt.NDArray[np.float64]] = None,
    k: Optional[int] = None,
) -> Dict[str, Any]: ...
def mesh(
    points: npt.NDArray[np.float64],
    normals: Optional[npt.NDArray[np.float64]] = None,
    method: str = "auto",
    k: int = 16,
    weights: str = "mean-value",
    voxel_size: Optional[float] = None,
    resolution: Optional[float] = None,
) -> Tuple[npt.NDArray[np.uint32], Dict[str, Any]]: ...
def smooth(
    points: npt.NDArray[np.float64],
    faces: Optional[npt.NDArray[np.uint32]] = None,
    sigma: Optional[float] = None,
    sse: Optional[float] = None,
    lam: Optional[float] = None,
    max_deviation: Optional[float] = None,
    laplacian: str = "isotropic",
    k: Optional[int] = None,
    fixed_boundary: bool = False,
    fixed: Optional[npt.NDArray[np.uint32]] = None,
    data_weights: Optional[npt.NDArray[np.float64]] = None,
    minimal_surface: bool = False,
) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
def parameterize(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.uint32],
    weights: str = "mean-value",
    border: str = "circle",
    spacing: str = "chord",
) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
def render(
    points: npt.NDArray[np.float64],
    faces: Optional[npt.NDArray[np.uint32]] = None,
    normals: Optional[npt.NDArray[np.float64]] = None,
    loops: Optional[List[List[int]]] = None,
    view: str = "iso",
    width: int = 1024,
    height: int = 768,
    shading: str = "flat",
    wireframe: bool = False,
    point_radius: Optional[float] = None,
) -> npt.NDArray[np.uint8]: ...
