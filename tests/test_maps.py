"""Map files: nav2's expected grid, real map_server maps, files written here; A* on the
MovingAI benchmarks against their published optimal lengths."""

import math

import nonholo as nh
import numpy as np
import pytest
from conftest import SHARED_DATA
from nonholo.maps import builtin_map, load_map
from PIL import Image

MAPS = SHARED_DATA / "maps"
MOVINGAI = SHARED_DATA / "movingai"
needs_maps = pytest.mark.skipif(not MAPS.is_dir(), reason="../shared/data/maps is absent")
needs_movingai = pytest.mark.skipif(not MOVINGAI.is_dir(), reason="../shared/data/movingai is absent")


@needs_maps
@pytest.mark.parametrize("image", ["testmap.png", "testmap.pgm"])
def test_nav2_test_map_gives_nav2s_expected_grid(image, tmp_path):
    folder = MAPS / "nav2_map_server_testmap"
    text = (folder / "testmap.yaml").read_text().replace('"testmap.png"', f'"{folder / image}"')
    (tmp_path / "testmap.yaml").write_text(text)
    grid = load_map(tmp_path / "testmap.yaml")
    rows = [line.split() for line in (folder / "expected_occupancy.txt").read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    expected = np.array(rows, dtype=np.int8).reshape(10, 10)  # row 0 = the bottom image row
    np.testing.assert_array_equal(grid.occupancy(), expected)
    assert grid.origin == pytest.approx((2.0, 3.0, 1.0)) and grid.resolution == 0.1


@needs_maps
@pytest.mark.parametrize(("name", "shape"), [("turtlebot3_world/map.yaml", (384, 384)),
                                              ("nav2_depot/depot.yaml", (307, 604)),
                                              ("nav2_warehouse/warehouse.yaml", (1674, 1006))])
def test_real_maps_load_with_map_servers_classification(name, shape):
    grid = load_map(MAPS / name)
    cells = grid.cells()
    assert cells.shape == shape
    # Independent classification of the raw pixels.
    import yaml

    meta = yaml.safe_load((MAPS / name).read_text())
    pixels = np.asarray(Image.open((MAPS / name).parent / meta["image"]).convert("L"), dtype=float)
    p = (255.0 - pixels) / 255.0
    expected = np.where(p >= meta["occupied_thresh"], 1, np.where(p <= meta["free_thresh"], 0, 2))[::-1]
    np.testing.assert_array_equal(cells, expected)


def write_map(folder, pixels, *, suffix, negate=0, origin=(0.0, 0.0, 0.0), resolution=0.5):
    Image.fromarray(pixels).save(folder / f"m.{suffix}")
    (folder / "m.yaml").write_text(
        f"image: m.{suffix}\nresolution: {resolution}\norigin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
        f"negate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return load_map(folder / "m.yaml")


@pytest.mark.parametrize("suffix", ["pgm", "png"])
def test_written_files_negate_and_rotated_origin(tmp_path, suffix):
    pixels = np.array([[0, 255, 255], [255, 205, 255]], dtype=np.uint8)  # top row first
    grid = write_map(tmp_path, pixels, suffix=suffix)
    np.testing.assert_array_equal(grid.cells(), [[0, 2, 0], [1, 0, 0]])
    negated = write_map(tmp_path, pixels, suffix=suffix, negate=1)
    np.testing.assert_array_equal(negated.cells(), [[1, 1, 1], [0, 1, 1]])  # p = v/255: 205 is occupied
    rgb = np.stack([pixels, pixels, pixels], axis=2)
    np.testing.assert_array_equal(write_map(tmp_path, rgb, suffix="png").cells(), grid.cells())
    rotated = write_map(tmp_path, pixels, suffix=suffix, origin=(1.0, -2.0, math.pi / 2))
    # Cell (col 0, row 1) is the occupied one; its centre is origin + R(yaw)·(0.25, 0.75).
    x, y = 1.0 - 0.75, -2.0 + 0.25
    assert rotated.grid.cell_of(x, y) == (0, 1) and not rotated.is_free(x, y)


def test_numbers_in_exponent_form_are_numbers_as_in_map_server(tmp_path):
    """YAML 1.2 (map_server's reader) takes 5e-2 and 1.0e1 as numbers; YAML 1.1 as strings."""
    pixels = np.array([[0, 255, 255], [255, 205, 255]], dtype=np.uint8)
    Image.fromarray(pixels).save(tmp_path / "e.pgm")
    (tmp_path / "e.yaml").write_text("image: e.pgm\nresolution: 5e-2\norigin: [1.0e1, -2E0, 0]\nfree_thresh: 1.96e-1\n")
    grid = load_map(tmp_path / "e.yaml")
    assert grid.resolution == 0.05 and grid.origin == (10.0, -2.0, 0.0)
    np.testing.assert_array_equal(grid.cells(), write_map(tmp_path, pixels, suffix="pgm").cells())


def test_bad_map_files_say_what_is_wrong(tmp_path):
    with pytest.raises(nh.InvalidInputError, match=r"^map file '.*nope.yaml' does not exist$"):
        load_map(tmp_path / "nope.yaml")
    (tmp_path / "a.yaml").write_text("image: a.pgm\norigin: [0, 0, 0]\n")
    with pytest.raises(nh.InvalidInputError, match=r"a.yaml: missing field 'resolution' \(a number of metres per cell\)$"):
        load_map(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text("image: b.pgm\nresolution: 0.05\norigin: [0, 0]\n")
    with pytest.raises(nh.InvalidInputError, match=r"b.yaml: origin=\[0, 0\] must be \[x, y, yaw\]$"):
        load_map(tmp_path / "b.yaml")
    (tmp_path / "c.yaml").write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(nh.InvalidInputError, match=r"c.yaml: image 'missing.pgm' does not exist next to it$"):
        load_map(tmp_path / "c.yaml")
    (tmp_path / "d.yaml").write_text("image: [unclosed\n")
    with pytest.raises(nh.InvalidInputError, match=r"d.yaml: not valid YAML"):
        load_map(tmp_path / "d.yaml")
    with pytest.raises(nh.InvalidInputError, match=r"^map='mall' is not a built-in map; allowed: 'office', 'maze', 'parking'$"):
        builtin_map("mall")
    (tmp_path / "g.pgm").write_bytes(b"P5\n12 10\n255\n" + bytes(10))
    good = "image: g.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
    for extra, message in [
        ("", r"g.yaml: image 'g.pgm' cannot be read \(failed to fill whole buffer\)$"),
        ("occupied_thresh: high\n", r"g.yaml: occupied_thresh='high' must be a number in \[0, 1\]$"),
        ("negate: maybe\n", r"g.yaml: negate='maybe' must be 0 or 1$"),
    ]:
        (tmp_path / "g.yaml").write_text(good + extra)
        with pytest.raises(nh.InvalidInputError, match=message):
            load_map(tmp_path / "g.yaml")
    (tmp_path / "o.yaml").write_text("image: g.pgm\nresolution: 0.05\norigin: [true, 0, 0]\n")
    with pytest.raises(nh.InvalidInputError, match=r"o.yaml: origin=\[true, 0, 0\] must be \[x, y, yaw\]$"):
        load_map(tmp_path / "o.yaml")
    (tmp_path / "n.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes([254, 0, 254, 254]))
    (tmp_path / "n.yaml").write_text("image: n.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(nh.InvalidInputError, match=r"n.yaml: resolution=-0.05 must be > 0 \[m\]$"):
        load_map(tmp_path / "n.yaml")


def dijkstra_oracle(free, start, goal):
    """Plain-Python Dijkstra with the benchmark's move rule."""
    import heapq

    h, w = free.shape
    dist = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == goal:
            return d
        if d > dist.get((x, y), math.inf):
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx or dy) and 0 <= nx < w and 0 <= ny < h and free[ny, nx]:
                    if dx and dy and not (free[y, nx] and free[ny, x]):
                        continue
                    nd = d + (math.sqrt(2) if dx and dy else 1.0)
                    if nd < dist.get((nx, ny), math.inf):
                        dist[(nx, ny)] = nd
                        heapq.heappush(heap, (nd, (nx, ny)))
    return None


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ((3, 0), (0, 0), "start=(3, 0) must be a (column, row) inside the 3x2 grid"),
        ((0, 0), (1, 1), "goal=(1, 1) must be a free cell"),
        ((-1, 0), (0, 0), "start=(-1, 0) must be a (column, row) of integers >= 0"),
        ((0, 0), (0.5, 1), "goal=(0.5, 1) must be a (column, row) of integers >= 0"),
    ],
)
def test_astar_cells_says_which_end_is_wrong(start, goal, message):
    free = np.array([[True, True, True], [True, False, True]])
    with pytest.raises(nh.InvalidInputError) as info:
        nh._core.astar_cells(free, start, goal)
    assert str(info.value) == message


def test_astar_matches_an_independent_dijkstra_on_random_grids(rng):
    for case in range(60):
        h, w = rng.integers(5, 70, size=2)
        free = rng.random((h, w)) > [0.0, 0.15, 0.3, 0.45][case % 4]
        cells = np.argwhere(free)
        if len(cells) < 2:
            continue
        (sy, sx), (gy, gx) = cells[rng.choice(len(cells), 2, replace=False)]
        found = nh._core.astar_cells(free, (int(sx), int(sy)), (int(gx), int(gy)))
        expected = dijkstra_oracle(free, (int(sx), int(sy)), (int(gx), int(gy)))
        if expected is None:
            assert found is None
            continue
        path, cost, _, _ = found
        assert cost == pytest.approx(expected, abs=1e-9)
        assert all(free[r, c] for c, r in path)


def read_movingai(name):
    lines = (MOVINGAI / name).read_text().splitlines()
    height, width = int(lines[1].split()[1]), int(lines[2].split()[1])
    rows = lines[4:4 + height]
    free = np.array([[ch in ".GS" for ch in row[:width]] for row in rows])
    return free


MOVINGAI_MAPS = ["dao/arena2", "dao/den312d", "bg512/AR0011SR", "maze/maze512-1-0", "room/8room_000",
                 "random/random512-10-0", "street/Berlin_0_512"]


@needs_movingai
@pytest.mark.parametrize("name", MOVINGAI_MAPS)
def test_astar_cost_is_the_published_optimum_on_every_scenario(name):
    free = read_movingai(f"{name}.map")
    tolerance = {"dao/den312d": 5e-4, "bg512/AR0011SR": 5e-3}.get(name, 1e-6)
    rows = [line.split() for line in (MOVINGAI / f"{name}.map.scen").read_text().splitlines()[1:]]
    rows = [fields for fields in rows if len(fields) >= 9]
    queries = np.array([[int(v) for v in fields[4:8]] for fields in rows], dtype=np.uint64)
    optimal = np.array([float(fields[8]) for fields in rows])
    costs, expansions = nh._core.astar_cells_many(free, queries)
    worst = np.argmax(np.abs(costs - optimal))
    assert np.all(np.abs(costs - optimal) <= tolerance), f"{rows[worst]}: {costs[worst]}"
    assert len(rows) > 100 and np.all(expansions > 0)
    # The single-query path agrees with the batch.
    path, cost, _, _ = nh._core.astar_cells(free, tuple(map(int, queries[-1, :2])), tuple(map(int, queries[-1, 2:])))
    assert cost == costs[-1]
