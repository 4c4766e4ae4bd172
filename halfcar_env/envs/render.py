"""``rgb_array`` frames of the half car on its road, drawn with numpy only (~1 ms).

The car is drawn side-on, driving to the right: the rear wheel a wheelbase behind
the front one, the body as a bar between the two suspension attachment points, the
seat on its spring above the body. Vertical motion (road and car) is exaggerated
by ``exaggeration`` (default 10x) so millimetre responses are visible; horizontal
distances are to scale.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from ..params import VehicleParams
from ..road import Road

WIDTH: Final[int] = 480
HEIGHT: Final[int] = 240
_SKY = np.array([235, 242, 250], dtype=np.uint8)
_GROUND = np.array([150, 140, 125], dtype=np.uint8)
_ROAD = np.array([60, 60, 60], dtype=np.uint8)
_TIRE = np.array([30, 30, 30], dtype=np.uint8)
_BODY = np.array([40, 90, 170], dtype=np.uint8)
_SPRING = np.array([200, 80, 40], dtype=np.uint8)
_SEAT = np.array([230, 170, 30], dtype=np.uint8)

# Nominal geometry [m] (drawing only; the model has no wheel radius or body height).
_WHEEL_R = 0.32
_BODY_Y = 0.75  # attachment height above the wheel centre
_BODY_H = 0.22
_SEAT_Y = 0.45  # seat above the body's centre line


def _disk(img: NDArray[np.uint8], cx: float, cy: float, r: float, color: NDArray[np.uint8]) -> None:
    h, w = img.shape[:2]
    x0, x1 = max(int(cx - r), 0), min(int(cx + r) + 2, w)
    y0, y1 = max(int(cy - r), 0), min(int(cy + r) + 2, h)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.ogrid[y0:y1, x0:x1]
    mask = (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
    img[y0:y1, x0:x1][mask] = color


def _line(img: NDArray[np.uint8], p0: tuple[float, float], p1: tuple[float, float], thick: int,
          color: NDArray[np.uint8]) -> None:  # fmt: skip
    h, w = img.shape[:2]
    n = int(max(abs(p1[0] - p0[0]), abs(p1[1] - p0[1]))) + 1
    s = np.linspace(0.0, 1.0, n)
    xs = np.rint(p0[0] + s * (p1[0] - p0[0])).astype(np.int64)
    ys = np.rint(p0[1] + s * (p1[1] - p0[1])).astype(np.int64)
    half = thick // 2
    for dy in range(-half, thick - half):
        for dx in range(-half, thick - half):
            x, y = xs + dx, ys + dy
            ok = (x >= 0) & (x < w) & (y >= 0) & (y < h)
            img[y[ok], x[ok]] = color


def _quad(img: NDArray[np.uint8], pts: NDArray[np.float64], color: NDArray[np.uint8]) -> None:
    """Fill a convex quadrilateral (4 points, either winding) by half-plane tests."""
    h, w = img.shape[:2]
    x0, x1 = max(int(pts[:, 0].min()), 0), min(int(pts[:, 0].max()) + 2, w)
    y0, y1 = max(int(pts[:, 1].min()), 0), min(int(pts[:, 1].max()) + 2, h)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    inside_pos = np.ones(xx.shape, dtype=bool)
    inside_neg = np.ones(xx.shape, dtype=bool)
    for k in range(4):
        (ax, ay), (bx, by) = pts[k], pts[(k + 1) % 4]
        cross = (bx - ax) * (yy - ay) - (by - ay) * (xx - ax)
        inside_pos &= cross >= 0
        inside_neg &= cross <= 0
    img[y0:y1, x0:x1][inside_pos | inside_neg] = color


def render_frame(
    state: NDArray[np.float64],
    road: Road,
    x_front: float,
    params: VehicleParams,
    *,
    width: int = WIDTH,
    height: int = HEIGHT,
    exaggeration: float = 10.0,
) -> NDArray[np.uint8]:
    """One (height, width, 3) uint8 frame.

    ``state`` holds at least z = [z_c, z_s, theta_s, z_tf, z_tr] (metres/radians
    from static equilibrium); ``x_front`` [m] is the front wheel's road distance.
    """
    z_c, z_s, th, z_f, z_r = (float(v) for v in np.asarray(state)[:5])
    a, b, r, wb = params.a, params.b, params.r, params.wheelbase
    span = wb + 2.6  # [m] shown: 1.3 m behind the rear wheel to 1.3 m ahead of the front
    x_left = x_front - wb - 1.3
    ppm = width / span  # pixels per metre (both axes, before exaggeration)
    ground = 0.18 * height  # pixel height of road level 0 above the bottom edge
    ex = exaggeration

    def px(x: float) -> float:
        return (x - x_left) * ppm

    def py(y: float) -> float:  # y [m, already exaggerated] above road level 0
        return height - ground - y * ppm

    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = _SKY
    # road: exaggerated heights under every pixel column, ground below
    xs = x_left + (np.arange(width) + 0.5) / ppm
    yr = np.rint(height - ground - ex * np.asarray(road.height(xs)) * ppm).astype(np.int64)
    rows = np.arange(height)[:, None]
    img[rows >= yr[None, :]] = _GROUND
    cols = np.arange(width)
    for d in (0, 1, 2):
        ok = (yr + d >= 0) & (yr + d < height)
        img[yr[ok] + d, cols[ok]] = _ROAD

    x_rear, x_cg = x_front - wb, x_front - a
    wheel_f = (px(x_front), py(_WHEEL_R + ex * z_f))
    wheel_r = (px(x_rear), py(_WHEEL_R + ex * z_r))
    top_f = (px(x_front), py(_WHEEL_R + _BODY_Y + ex * (z_s - a * th)))
    top_r = (px(x_rear), py(_WHEEL_R + _BODY_Y + ex * (z_s + b * th)))
    # springs (suspension struts) first, so the body and wheels cover their ends
    _line(img, wheel_f, top_f, 3, _SPRING)
    _line(img, wheel_r, top_r, 3, _SPRING)
    for wheel in (wheel_f, wheel_r):
        _disk(img, wheel[0], wheel[1], _WHEEL_R * ppm, _TIRE)
        _disk(img, wheel[0], wheel[1], 0.45 * _WHEEL_R * ppm, np.array([170, 170, 170], dtype=np.uint8))
    # body: a bar through the attachment points, extended 0.6 m beyond each axle
    dx, dy = top_f[0] - top_r[0], top_f[1] - top_r[1]
    length = float(np.hypot(dx, dy))
    ux, uy = dx / length, dy / length
    ext = 0.6 * ppm
    thick = _BODY_H * ppm
    p_r = (top_r[0] - ux * ext, top_r[1] - uy * ext)
    p_f = (top_f[0] + ux * ext, top_f[1] + uy * ext)
    nx, ny = uy, -ux  # normal pointing up on screen
    body = np.array([
        [p_r[0], p_r[1]], [p_f[0], p_f[1]],
        [p_f[0] + nx * thick, p_f[1] + ny * thick], [p_r[0] + nx * thick, p_r[1] + ny * thick],
    ])  # fmt: skip
    _quad(img, body, _BODY)
    # seat: the seat attachment (z_s - r theta) and the seat mass z_c above it
    seat_x = px(x_cg + r)
    base_y = py(_WHEEL_R + _BODY_Y + _BODY_H + ex * (z_s - r * th))
    seat_y = py(_WHEEL_R + _BODY_Y + _BODY_H + _SEAT_Y + ex * z_c)
    _line(img, (seat_x, base_y), (seat_x, seat_y), 3, _SPRING)
    s = 0.16 * ppm
    _quad(img, np.array([[seat_x - s, seat_y - s], [seat_x + s, seat_y - s],
                         [seat_x + s, seat_y + s], [seat_x - s, seat_y + s]]), _SEAT)  # fmt: skip
    return img
