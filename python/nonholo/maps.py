"""Occupancy maps: ROS map_server files (YAML + PGM/PNG) and the built-in maps."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nonholo import _core
from nonholo.errors import InvalidInputError

BUILTIN = ("office", "maze", "parking")
"""Names of the maps shipped with the package."""

@dataclass(frozen=True)
class Map:
    """An occupancy grid with where it came from. Cells: row 0 is the lowest y."""

    grid: _core.OccupancyGrid
    source: str

    @property
    def resolution(self) -> float:
        """Metres per cell."""
        return self.grid.resolution

    @property
    def origin(self) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) of the corner of cell (0, 0)."""
        x, y, yaw = self.grid.origin
        return x, y, yaw

    def cells(self) -> NDArray[np.uint8]:
        """(height, width): 0 free, 1 occupied, 2 unknown; row 0 the lowest y."""
        return self.grid.cells()

    def occupancy(self) -> NDArray[np.int8]:
        """map_server's OccupancyGrid data (height, width): 0 free, 100 occupied, −1 unknown."""
        return np.array([0, 100, -1], dtype=np.int8)[self.cells()]

    def with_obstacles(self, discs: Sequence[Any]) -> Map:
        """The map with ``discs`` occupied (anything with x, y and radius [m], such as a
        scenario's obstacles)."""
        grid = self.grid
        for disc in discs:
            grid = grid.with_disc(disc.x, disc.y, disc.radius)
        return Map(grid=grid, source=self.source)

    def extent(self) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) [m] of the map for an axis-aligned origin (for plotting)."""
        h, w = self.cells().shape
        x, y, _ = self.origin
        return x, x + w * self.resolution, y, y + h * self.resolution

    def is_free(self, x: float, y: float) -> bool:
        """Whether the world point is on the map in a free cell."""
        cell = self.grid.cell_of(float(x), float(y))
        return cell is not None and self.cells()[cell[1], cell[0]] == 0


def load_map(path: str | Path) -> Map:
    """Reads a map_server YAML file and its image (PGM or PNG; RGB averaged; alpha ignored),
    by the core's loader (``nonholo::plan::load_map``, the same for a Rust program)."""
    return Map(grid=_core.load_map(Path(path)), source=str(path))


def builtin_map(name: str) -> Map:
    """One of the maps shipped with nonholo: 'office', 'maze' or 'parking'."""
    if name not in BUILTIN:
        raise InvalidInputError(f"map='{name}' is not a built-in map; allowed: {', '.join(map(repr, BUILTIN))}")
    with resources.as_file(resources.files("nonholo") / "maps" / f"{name}.yaml") as path:
        return load_map(path)
