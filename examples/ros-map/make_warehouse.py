"""Draw ``warehouse.pgm``: a 20 m x 15 m warehouse as a ROS occupancy grid (400 x 300 cells at
0.05 m), the way ``map_saver`` writes one: 254 free, 0 occupied, 205 unknown.

Outer walls, three racks in the west hall, a wall with a 2.5 m gap, two racks and an unmapped
office (unknown cells) in the east hall. Run ``python make_warehouse.py`` to rewrite the image;
``warehouse.yaml`` gives its resolution and origin.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

RESOLUTION = 0.05  # m per cell
WIDTH, HEIGHT = 400, 300  # cells: 20 m x 15 m
FREE, OCCUPIED, UNKNOWN = 254, 0, 205


def box(image: np.ndarray, x0: float, y0: float, x1: float, y1: float, value: int) -> None:
    """Paint the world rectangle [x0, x1] x [y0, y1] (m, origin at the map's lower-left)."""
    c0, c1 = round(x0 / RESOLUTION), round(x1 / RESOLUTION)
    r0, r1 = round(y0 / RESOLUTION), round(y1 / RESOLUTION)
    # Image row 0 is the top of the map: world y grows upwards, image rows downwards.
    image[HEIGHT - r1 : HEIGHT - r0, c0:c1] = value


def warehouse() -> np.ndarray:
    image = np.full((HEIGHT, WIDTH), FREE, dtype=np.uint8)
    for x0, y0, x1, y1 in ((0, 0, 20, 0.2), (0, 14.8, 20, 15), (0, 0, 0.2, 15), (19.8, 0, 20, 15)):
        box(image, x0, y0, x1, y1, OCCUPIED)  # outer walls
    for y in (3.0, 7.0, 11.0):  # west racks, 5 m x 1 m, aisles of 3 m between them
        box(image, 2.0, y - 0.5, 7.0, y + 0.5, OCCUPIED)
    box(image, 9.5, 0.2, 9.8, 6.25, OCCUPIED)  # the dividing wall, gap from 6.25 to 8.75 m
    box(image, 9.5, 8.75, 9.8, 14.8, OCCUPIED)
    for x in (13.0, 16.5):  # east racks, 1 m x 4 m
        box(image, x - 0.5, 2.5, x + 0.5, 6.5, OCCUPIED)
    box(image, 16.0, 11.0, 19.8, 14.8, UNKNOWN)  # an office nobody mapped
    return image


def write_pgm(path: Path, image: np.ndarray) -> None:
    header = f"P5\n# fleetplan example warehouse\n{image.shape[1]} {image.shape[0]}\n255\n"
    path.write_bytes(header.encode("ascii") + image.tobytes())


if __name__ == "__main__":
    write_pgm(Path(__file__).with_name("warehouse.pgm"), warehouse())
