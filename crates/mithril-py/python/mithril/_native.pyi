"""Type hints of the Rust extension `mithril._native` (see the Python wrappers in `mithril`)."""

from typing import Any

import numpy as np
import numpy.typing as npt

FIELDS: list[str]

class ParameterError(ValueError): ...
class MithrilError(RuntimeError): ...

def check_parameters(text: str, origin: str, overrides: list[str] = ...) -> str: ...
def write_ic(
    path: str,
    pos: npt.NDArray[np.float64],
    vel: npt.NDArray[np.float64],
    mass: npt.NDArray[np.float64],
    u: npt.NDArray[np.float64] | None = None,
    *,
    h: npt.NDArray[np.float64] | None = None,
    ids: npt.NDArray[np.uint64] | None = None,
    time: float = 0.0,
    box_min: list[float] | None = None,
    box_max: list[float] | None = None,
    periodic: list[bool] | None = None,
    bodies: bool = False,
) -> None: ...
def render_snapshot(
    path: str,
    mode: str,
    field: str = "density",
    axis: int = 2,
    extent: tuple[float, float, float, float] | None = None,
    pixels: int = 800,
    at: float | None = None,
) -> dict[str, Any]: ...
def render_particles(
    mode: str,
    pos: npt.NDArray[np.float64],
    mass: npt.NDArray[np.float64],
    rho: npt.NDArray[np.float64],
    h: npt.NDArray[np.float64],
    values: npt.NDArray[np.float64] | None = None,
    *,
    kernel: str = "m4",
    box_min: list[float] | None = None,
    box_max: list[float] | None = None,
    periodic: list[bool] | None = None,
    axis: int = 2,
    extent: tuple[float, float, float, float] | None = None,
    pixels: int = 800,
    at: float | None = None,
) -> dict[str, Any]: ...
def sedov(
    r: npt.NDArray[np.float64],
    t: float,
    *,
    gamma: float,
    dimensions: int = 3,
    energy: float = 1.0,
    rho0: float = 1.0,
) -> dict[str, Any]: ...

class Simulation:
    def __init__(self, text: str, origin: str, overrides: list[str] = ...) -> None: ...
    def run(self, t_end: float | None = None, quiet: bool = True) -> dict[str, Any]: ...
    def step(self) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def dimensions(self) -> int: ...
    @property
    def output_dir(self) -> str: ...
    @property
    def parameters(self) -> str: ...
    @property
    def particles(self) -> dict[str, npt.NDArray[Any]]: ...
    def conserved(self) -> dict[str, Any]: ...
    def write_snapshot(self, path: str) -> None: ...
