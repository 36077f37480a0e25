"""asperity: rough implicit surfaces (Hart 1995).

Type stubs for the extension module built from python/module.cpp.
"""
from typing import Optional, Sequence, Tuple, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

Vec3 = Tuple[float, float, float]

class SceneError(ValueError):
    """An error in a scene file or in the parameters given for it."""

    file: str
    line: int  # 1-based; 0 when the error has no position
    column: int
    message: str
    hint: str

class Param(TypedDict):
    value: float
    file_value: float
    min: Optional[float]
    max: Optional[float]

class Field:
    """A named field of a scene: f(x, y, z), negative inside the surface."""

    @property
    def name(self) -> str: ...
    @property
    def nodes(self) -> int: ...
    @property
    def tape_length(self) -> int: ...
    def values(self, points: npt.ArrayLike, exact: bool = True) -> np.ndarray:
        """f at points of shape (..., 3) -> shape (...): float64 exact (bit for bit the C++
        exact evaluator), or float32 from the SIMD batch evaluator with exact=False."""
    def gradients(self, points: npt.ArrayLike) -> np.ndarray:
        """The gradient at points of shape (..., 3) -> shape (..., 3)."""
    def intervals(self, lo: npt.ArrayLike, hi: npt.ArrayLike) -> np.ndarray:
        """Enclosures of f over boxes (corners of shape (..., 3)) -> shape (..., 2)."""
    def interval(self, lo: Optional[Vec3] = None, hi: Optional[Vec3] = None) -> Tuple[float, float]:
        """An enclosure of f over the box (default: the scene bounds)."""
    def lipschitz(self, lo: Optional[Vec3] = None, hi: Optional[Vec3] = None) -> float:
        """A proved Lipschitz bound over the box (default: the scene bounds); inf if none."""

class RenderStats(TypedDict):
    seconds: float
    rays: int
    hits: int
    evaluations: int
    tracer: str

class Scene:
    """A loaded scene file."""

    path: str
    title: str
    description: str
    @property
    def fields(self) -> list[str]: ...
    @property
    def surface(self) -> Optional[str]: ...
    @property
    def params(self) -> dict[str, Param]: ...
    @property
    def bounds(self) -> Tuple[Vec3, Vec3]: ...
    @property
    def camera(self) -> dict:
        """eye, look_at, up, fov_degrees, orthographic, ortho_width, and matrix (4x4
        camera-to-world, looking along -Z, +Y up); asperity's world is y-up."""
    @property
    def light(self) -> dict:
        """directional, direction, position, intensity, ambient, shadows."""
    @property
    def color(self) -> Vec3: ...
    def field(self, name: str) -> Field: ...
    def mesh(self, field: Optional[str] = None, cell: Optional[float] = None) -> dict:
        """positions, normals (n, 3), triangles (m, 3), corner_normals (m, 3, 3), cell."""
    def render(
        self,
        field: Optional[str] = None,
        size: Optional[Tuple[int, int]] = None,
        tracer: Optional[str] = None,
        aov: Optional[str] = None,
        spp: Optional[int] = None,
    ) -> dict:
        """rgba (h, w, 4), normal (h, w, 3), depth, evals, status (h, w) float32 arrays and
        stats (RenderStats). tracer: sphere, segment, march, pov, hierarchy; aov: shaded,
        normal, depth, evals, status."""
    def export_pov(
        self,
        path: str,
        field: Optional[str] = None,
        mode: str = "shaded",
        size: Optional[Tuple[int, int]] = None,
    ) -> str: ...
    def export_vdb(self, path: str, field: Optional[str] = None, voxel: float = 0.01) -> dict: ...
    def export_mesh(self, path: str, field: Optional[str] = None, cell: Optional[float] = None) -> dict: ...

def read_image(path: str) -> dict[str, np.ndarray]:
    """An image file as channel name -> float32 array (h, w)."""

def load(path: str, params: dict[str, float] = ...) -> Scene:
    """Load a scene file; params sets [params] values."""

def parse(text: str, path: str = "<string>", params: dict[str, float] = ...) -> Scene:
    """Load a scene from TOML text."""
