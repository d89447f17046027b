#!/usr/bin/env python3
"""Draws datasets/laser/office.png, the occupancy grid of the simulated laser world.

A 36 m x 24 m office floor at 5 cm per pixel (720 x 480): a corridor ring
3 m wide around an inner block of rooms, rooms along the outer walls with
doors onto the corridor at irregular places, pillars and furniture, so that no
two places of the corridor look alike to a 2-D laser. As in a grid built from
scans, walls and the outlines of pillars and furniture are one cell thick and
occupied (black), their insides and the outside unknown (grey), rooms and
corridors free (white). (Solid thick obstacles would give the likelihood field
a plateau: scan points anywhere inside an obstacle are at distance 0 from an
occupied cell, which biases a forward-looking scanner's pose forward.) Pixel (0, 0) of the bottom row is the map origin
(ini/laser_world.ini: image_resolution_m = 0.05, image_origin_px = 0 0).

Plain Python (zlib, struct): no image library needed.

    scripts/make_laser_office.py [OUT.png]
"""
import struct
import sys
import zlib

RES = 0.05  # m per pixel
W_M, H_M = 36.0, 24.0
W, H = int(W_M / RES), int(H_M / RES)
FREE, OCC, UNKNOWN = 255, 0, 128
WALL = RES  # m: one cell, as a grid built from scans has them

img = [[UNKNOWN] * W for _ in range(H)]  # img[row from the bottom][column]


def rect(x0, y0, x1, y1, v):
    for py in range(max(0, int(round(y0 / RES))), min(H, int(round(y1 / RES)))):
        row = img[py]
        for px in range(max(0, int(round(x0 / RES))), min(W, int(round(x1 / RES)))):
            row[px] = v


def outline(x0, y0, x1, y1):
    """An obstacle: a one-cell occupied outline around an unknown inside."""
    rect(x0, y0, x1, y1, OCC)
    rect(x0 + WALL, y0 + WALL, x1 - WALL, y1 - WALL, UNKNOWN)


def hwall(x0, x1, y, doors=()):
    """A wall along x at height y, with 1 m doors centred at `doors`."""
    rect(x0, y, x1, y + WALL, OCC)
    for d in doors:
        rect(d - 0.5, y - 2 * WALL, d + 0.5, y + 2 * WALL, FREE)


def vwall(y0, y1, x, doors=()):
    rect(x, y0, x + WALL, y1, OCC)
    for d in doors:
        rect(x - 2 * WALL, d - 0.5, x + 2 * WALL, d + 0.5, FREE)


# The building: free inside the outer walls.
rect(0.5, 0.5, 35.5, 23.5, FREE)
hwall(0.5, 35.5, 0.5)
hwall(0.5, 35.5, 23.5)
vwall(0.5, 23.5, 0.5)
vwall(0.5, 23.5, 35.5)

# Corridor ring between the outer rooms (boundary [6, 30] x [5, 19]) and the
# inner block ([9, 27] x [8, 16]); doors at irregular places.
hwall(6, 30, 5, doors=(9.8, 15.1, 21.6, 27.3))
hwall(6, 30, 19, doors=(8.2, 13.9, 20.5, 25.0, 29.0))
vwall(5, 19, 6, doors=(8.7, 15.6))
vwall(5, 19, 30, doors=(7.4, 12.2, 17.0))
hwall(9, 27, 8, doors=(12.5, 23.8))
hwall(9, 27, 16, doors=(10.4, 18.0, 25.2))
vwall(8, 16, 9, doors=(13.0,))
vwall(8, 16, 27, doors=(10.1,))

# Room dividers (each strip cut at different places).
for x in (12.0, 18.5, 24.0):
    vwall(0.5, 5, x)
for x in (11.0, 17.0, 22.5, 27.0):
    vwall(19, 23.5, x)
vwall(8, 16, 15.0, doors=(9.2,))
vwall(8, 16, 21.0, doors=(14.6,))
hwall(0.5, 6, 12.0, doors=(3.1,))
hwall(30, 35.5, 9.0, doors=(33.0,))
hwall(30, 35.5, 15.5, doors=(31.6,))
# The corners of the outer strips are closed off from the side rooms.
hwall(0.5, 6, 5, doors=(2.0,))
hwall(30, 35.5, 5, doors=(34.0,))
hwall(0.5, 6, 19, doors=(4.5,))
hwall(30, 35.5, 19, doors=(32.0,))

# Pillars in the corridor ring (0.4 m square), irregularly spaced.
for x, y in ((11.3, 5.6), (16.8, 7.4), (23.1, 5.6), (27.6, 10.8), (29.4, 14.1),
             (25.7, 18.4), (19.2, 16.6), (12.6, 18.4), (6.6, 13.3), (8.4, 9.6)):
    outline(x - 0.2, y - 0.2, x + 0.2, y + 0.2)

# Furniture in the rooms: tables, cabinets.
for x0, y0, x1, y1 in ((2, 2, 4, 3), (13.5, 1.5, 15, 3.8), (19.5, 2.5, 22.5, 3.2), (25, 1, 26, 4),
                       (2, 20, 3.5, 22.5), (12, 21, 15.5, 22), (23.5, 20, 24.5, 21), (31, 20.5, 34, 21.5),
                       (1.5, 14, 2.5, 17.5), (32, 6, 34.5, 7), (31.5, 11, 33.5, 13), (10.5, 9.5, 13, 11),
                       (16.5, 12.5, 19.5, 14.5), (23, 9.5, 25.5, 10.5)):
    outline(x0, y0, x1, y1)


def png(path):
    raw = b"".join(b"\x00" + bytes(img[H - 1 - r]) for r in range(H))  # PNG rows top down
    def chunk(tag, data):
        c = tag + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


if __name__ == "__main__":
    png(sys.argv[1] if len(sys.argv) > 1 else "datasets/laser/office.png")
