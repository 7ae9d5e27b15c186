"""Occupancy maps: ROS map_server files (YAML + PGM/PNG) and the built-in maps."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from PIL import Image

from nonholo import _core
from nonholo._args import short
from nonholo.errors import InvalidInputError

BUILTIN = ("office", "maze", "parking")
"""Names of the maps shipped with the package."""

_REQUIRED = ("image", "resolution", "origin")


_KNOWN = ("image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
"""The fields of a map_server YAML file."""

_MAX_YAML_BYTES = 1 << 16
"""A map's YAML is a few lines; a larger file is refused before it is parsed."""


class _MapYamlLoader(yaml.SafeLoader):
    """PyYAML reads YAML 1.1, where 1e-3 and 5.0e2 are strings; map_server's YAML 1.2 reader
    takes them as numbers, and so does this loader. Aliases (``*name``) are refused: nested,
    a few hundred bytes of them expand to gigabytes."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.YAMLError(f"aliases (*name) are not allowed in a map file (line {mark.line + 1})")
        return super().compose_node(parent, index)


_MapYamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+$"), list("-+.0123456789")
)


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


_REQUIRED_FIELD = object()


def _field(meta: dict[str, Any], name: str, source: str, kind: type | tuple[type, ...], allowed: str,
           default: Any = _REQUIRED_FIELD) -> Any:
    if name not in meta:
        if default is not _REQUIRED_FIELD:
            return default
        raise InvalidInputError(f"{source}: missing field '{name}' ({allowed})")
    value = meta[name]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or isinstance(value, bool) and bool not in kinds:
        raise InvalidInputError(f"{source}: {name}={short(value)} must be {allowed}")
    return value


def _finite(value: Any, name: str, source: str, allowed: str) -> float:
    """A number read from a map file as a float; an integer too large for one is refused."""
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise InvalidInputError(f"{source}: {name}={short(value)} must be {allowed}")
    return number


def _pixels(image: Image.Image) -> NDArray[np.uint8]:
    """The image as 8-bit grey or RGB. A 16-bit image (PGM with maxval > 255, PNG ``I;16``),
    which Pillow reads scaled to 0..65535, is brought to 0..255 by the same scale, as
    map_server scales by maxval."""
    if image.mode.startswith("I"):
        wide = np.asarray(image, dtype=np.float64)
        return np.rint(np.clip(wide, 0, 65535) * (255 / 65535)).astype(np.uint8)
    return np.asarray(image.convert("RGB") if image.mode not in ("L", "RGB") else image, dtype=np.uint8)


def load_map(path: str | Path) -> Map:
    """Reads a map_server YAML file and its image (PGM or PNG; RGB averaged; alpha ignored)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"map file '{path}' does not exist")
    if path.stat().st_size > _MAX_YAML_BYTES:
        raise InvalidInputError(f"{path}: {path.stat().st_size} bytes is too large for a map file (at most {_MAX_YAML_BYTES})")
    try:
        meta = yaml.load(path.read_bytes().decode("utf-8"), Loader=_MapYamlLoader)
    except UnicodeDecodeError as error:
        raise InvalidInputError(f"{path}: not UTF-8 text (byte {error.start})") from None
    except yaml.YAMLError as error:
        raise InvalidInputError(f"{path}: not valid YAML ({str(error)[:200]})") from None
    if not isinstance(meta, dict):
        raise InvalidInputError(f"{path}: expected a mapping with {', '.join(_REQUIRED)}")
    unknown = [str(key) for key in meta if key not in _KNOWN]
    if unknown:
        raise InvalidInputError(f"{path}: unknown field '{short(unknown[0])[1:-1]}'; allowed: {', '.join(_KNOWN)}")
    image_name = _field(meta, "image", str(path), str, "an image file name")
    resolution = _finite(_field(meta, "resolution", str(path), (int, float), "a number of metres per cell"),
                         "resolution", str(path), "a finite number of metres per cell")
    origin = _field(meta, "origin", str(path), list, "[x, y, yaw]")
    if len(origin) != 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin):
        raise InvalidInputError(f"{path}: origin={short(origin)} must be [x, y, yaw]")
    origin = [_finite(v, "origin", str(path), "[x, y, yaw] of finite numbers") for v in origin]
    mode = meta.get("mode", "trinary")
    if mode != "trinary":
        raise InvalidInputError(f"{path}: mode={short(mode)} is not supported; allowed: 'trinary'")
    image_path = path.parent / str(image_name)
    if not image_path.is_file():
        raise InvalidInputError(f"{path}: image '{image_name}' does not exist next to it")
    thresholds = {name: _finite(_field(meta, name, str(path), (int, float), "a number in [0, 1]", default), name,
                                str(path), "a number in [0, 1]")
                  for name, default in (("occupied_thresh", 0.65), ("free_thresh", 0.196))}
    negate = _field(meta, "negate", str(path), (int, bool), "0 or 1", 0)
    if negate not in (0, 1):
        raise InvalidInputError(f"{path}: negate={short(negate)} must be 0 or 1")
    try:
        with Image.open(image_path) as image:
            pixels = _pixels(image)
    except (OSError, ValueError, Image.DecompressionBombError, SyntaxError) as error:
        raise InvalidInputError(f"{path}: image '{image_name}' cannot be read ({str(error)[:200]})") from None
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    try:
        grid = _core.OccupancyGrid.from_image(
            np.ascontiguousarray(pixels),
            resolution=resolution,
            origin=origin,
            negate=bool(negate),
            **thresholds,
        )
    except InvalidInputError as error:
        raise InvalidInputError(f"{path}: {error}") from None
    return Map(grid=grid, source=str(path))


def builtin_map(name: str) -> Map:
    """One of the maps shipped with nonholo: 'office', 'maze' or 'parking'."""
    if name not in BUILTIN:
        raise InvalidInputError(f"map='{name}' is not a built-in map; allowed: {', '.join(map(repr, BUILTIN))}")
    with resources.as_file(resources.files("nonholo") / "maps" / f"{name}.yaml") as path:
        return load_map(path)
