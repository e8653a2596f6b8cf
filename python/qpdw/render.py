"""A small NumPy rasteriser of the walker's pose (``render_mode="rgb_array"``).

Draws, in slope coordinates (the ground is the horizontal line y = 0): both legs as
ankle → knee → hip polylines, the round soles as arcs about their centres, and the hip
mass. One frame per walking step, of the state the observation was read from.
"""

from __future__ import annotations

import numpy as np

#: Frame size (rows, columns) and metres per frame height.
HEIGHT, WIDTH, SPAN = 240, 320, 1.0
_STANCE, _SWING, _GROUND, _HIP = (30, 90, 200), (220, 80, 40), (60, 60, 60), (0, 0, 0)


def _stamp(img: np.ndarray, rows: np.ndarray, cols: np.ndarray, colour, radius: int) -> None:
    """Paints a disk of ``radius`` pixels at every (row, col)."""
    d = np.arange(-radius, radius + 1)
    dr, dc = np.meshgrid(d, d, indexing="ij")
    disk = dr * dr + dc * dc <= radius * radius
    r = (rows[:, None] + dr[disk][None, :]).ravel()
    c = (cols[:, None] + dc[disk][None, :]).ravel()
    ok = (r >= 0) & (r < img.shape[0]) & (c >= 0) & (c < img.shape[1])
    img[r[ok], c[ok]] = colour


def _polyline(img, to_px, points, colour, radius=2) -> None:
    for p, q in zip(points[:-1], points[1:]):
        (r0, c0), (r1, c1) = to_px(p), to_px(q)
        n = int(max(abs(r1 - r0), abs(c1 - c0))) + 1
        t = np.linspace(0.0, 1.0, n + 1)
        _stamp(img, np.rint(r0 + t * (r1 - r0)).astype(int), np.rint(c0 + t * (c1 - c0)).astype(int), colour, radius)


def _sole(centre, ankle, contact, half_angle=0.7, n=24):
    """Points of the sole arc: the circle about ``centre`` through the contact point,
    around the direction from the centre to the ankle."""
    centre, ankle, contact = (np.asarray(x, dtype=float) for x in (centre, ankle, contact))
    radius = np.linalg.norm(contact - centre)
    d = ankle - centre
    a0 = np.arctan2(d[1], d[0]) if np.linalg.norm(d) > 0 else -np.pi / 2
    a = np.linspace(a0 - half_angle, a0 + half_angle, n)
    return list(zip(centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)))


def draw(pose: dict) -> np.ndarray:
    """An (HEIGHT, WIDTH, 3) uint8 image of ``pose`` (the dict of ``WalkerCore.pose``)."""
    img = np.full((HEIGHT, WIDTH, 3), 255, dtype=np.uint8)
    scale = HEIGHT / SPAN
    x_mid = pose["hip"][0]

    def to_px(p):
        return HEIGHT - (p[1] + 0.1) * scale, (p[0] - x_mid) * scale + WIDTH / 2

    _polyline(img, to_px, [(x_mid - 2, 0.0), (x_mid + 2, 0.0)], _GROUND, radius=1)
    swing_contact = np.asarray(pose["swing_centre"]) + (np.asarray(pose["contact"]) - np.asarray(pose["stance_centre"]))
    for leg, colour, contact in (("swing", _SWING, swing_contact), ("stance", _STANCE, pose["contact"])):
        _polyline(img, to_px, [pose[f"{leg}_ankle"], pose[f"{leg}_knee"], pose["hip"]], colour)
        _polyline(img, to_px, _sole(pose[f"{leg}_centre"], pose[f"{leg}_ankle"], contact), colour)
    r, c = to_px(pose["hip"])
    _stamp(img, np.array([int(round(r))]), np.array([int(round(c))]), _HIP, 6)
    return img
