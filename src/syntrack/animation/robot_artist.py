"""The moving artists of one robot on a plane: its body, wheels, caster and heading tick
drawn to scale (or magnified, `robot_outline`'s half track and wheel radius as given), a fading
trail, the reference point it is chasing with the error segment to it, and its slips (a dotted
jump from where it was to where it landed, with a cross).
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.animation.sources import Track, sample_index

WHEEL_COLOR = "#262626"
CASTER_COLOR = "#808080"
ERROR_COLOR = "#ff7f0e"
SLIP_COLOR = "#d62728"
TRAIL_POINTS = 160  # a trail is drawn through at most this many samples
TRAIL_CHUNKS = 8  # in this many lines, each fainter than the next
BODY_LENGTH = 2.6  # the body's length in half tracks (its width: 1.6)


def robot_outline(half_track_m: float, wheel_radius_m: float) -> dict[str, np.ndarray]:
    """The robot's parts in its own frame (x forward, y left) [m]: body, wheels (4 corners
    each), caster (centre and radius), heading tick (2 points)."""
    b, r = half_track_m, wheel_radius_m
    half_l, half_w = BODY_LENGTH / 2 * b, 0.8 * b
    w = 0.35 * r  # wheel width
    box = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    return {
        "body": box * [half_l, half_w],
        "right_wheel": box * [r, w / 2] + [0.0, -b],
        "left_wheel": box * [r, w / 2] + [0.0, b],
        "caster": np.array([[half_l - 0.4 * r, 0.0], [0.25 * r, 0.0]]),
        "heading": np.array([[half_l, 0.0], [half_l + b, 0.0]]),
    }


def _posed(points: np.ndarray, x: float, y: float, theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return points @ np.array([[c, s], [-s, c]]) + [x, y]


class Robot:
    """The moving artists of one track on one plane axis."""

    def __init__(self, ax, track: Track, color: str, outline: dict, trail_s: float):
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle, Polygon

        self.track, self.outline, self.trail_s = track, outline, trail_s
        dt = float(np.median(np.diff(track.t_s))) if len(track.t_s) > 1 else 1.0
        self.stride = max(1, round(trail_s / dt / TRAIL_POINTS))
        # the first sample after each slip (the jump lies between it and the one before)
        self.slip_index = np.searchsorted(track.t_s, track.slip_times_s - dt / 2)
        self.trail = [Line2D([], [], color=color, lw=1.6, alpha=(k + 1) / TRAIL_CHUNKS,
                             animated=True, zorder=3, solid_capstyle="butt")
                      for k in range(TRAIL_CHUNKS)]
        self.error = Line2D([], [], color=ERROR_COLOR, lw=1.2, animated=True, zorder=4)
        self.ref_point = Line2D([], [], marker="o", ms=6, mfc="none", mec="black", mew=1.3,
                                ls="none", animated=True, zorder=6)
        self.body = Polygon(outline["body"], closed=True, fc=color, ec="none", animated=True,
                            zorder=5)
        self.wheels = [Polygon(outline[k], closed=True, fc=WHEEL_COLOR, ec="none",
                               animated=True, zorder=5) for k in ("right_wheel", "left_wheel")]
        caster_xy, caster_r = outline["caster"]
        self.caster = Circle(caster_xy, caster_r[0], fc=CASTER_COLOR, ec="none", animated=True,
                             zorder=5)
        self.heading = Line2D([], [], color="black", lw=1.2, animated=True, zorder=5)
        self.slips = []
        n = len(track.t_s)
        for k in self.slip_index:
            if not 1 <= k < n:
                continue
            jump = Line2D([track.x_m[k - 1], track.x_m[k]], [track.y_m[k - 1], track.y_m[k]],
                          color=SLIP_COLOR, lw=1.0, ls=":", animated=True, zorder=4)
            cross = Line2D([track.x_m[k]], [track.y_m[k]], color=SLIP_COLOR, marker="x", ms=7,
                           mew=1.6, ls="none", animated=True, zorder=4)
            self.slips.append((float(track.t_s[k]), jump, cross))
        for artist in (*self.trail, self.error, self.ref_point,
                       *[a for _, j, c in self.slips for a in (j, c)], self.heading):
            ax.add_line(artist)
        for patch in (self.body, *self.wheels, self.caster):
            ax.add_patch(patch)

    @property
    def artists(self) -> list:
        slips = [a for _, jump, cross in self.slips for a in (jump, cross)]
        return [*slips, *self.trail, self.error, self.ref_point, self.body, *self.wheels,
                self.caster, self.heading]

    def update(self, i: int) -> None:
        tr = self.track
        x, y, th = float(tr.x_m[i]), float(tr.y_m[i]), float(tr.theta_rad[i])
        xr, yr = float(tr.x_ref_m[i]), float(tr.y_ref_m[i])
        self.body.set_xy(_posed(self.outline["body"], x, y, th))
        for wheel, key in zip(self.wheels, ("right_wheel", "left_wheel"), strict=True):
            wheel.set_xy(_posed(self.outline[key], x, y, th))
        self.caster.set_center(_posed(self.outline["caster"][:1], x, y, th)[0])
        self.heading.set_data(*_posed(self.outline["heading"], x, y, th).T)
        self.ref_point.set_data([xr], [yr])
        self.error.set_data([x, xr], [y, yr])
        t = tr.t_s[i]
        for t_slip, jump, cross in self.slips:
            jump.set_visible(t >= t_slip)
            cross.set_visible(t >= t_slip)
        self._update_trail(i)

    def _update_trail(self, i: int) -> None:
        """The last trail_s seconds as TRAIL_CHUNKS lines, older ones fainter; broken at each
        slip (a line across it would draw the jump as motion)."""
        tr = self.track
        first = int(sample_index(tr.t_s, tr.t_s[i] - self.trail_s))
        idx = np.arange(i, first - 1, -self.stride)[::-1]
        bounds = np.linspace(0, idx.size - 1, TRAIL_CHUNKS + 1).round().astype(int)
        for k, line in enumerate(self.trail):
            part = idx[bounds[k]:bounds[k + 1] + 1]
            x, y = tr.x_m[part], tr.y_m[part]
            crossed = (np.searchsorted(self.slip_index, part[1:], side="right")
                       - np.searchsorted(self.slip_index, part[:-1], side="right")) > 0
            if crossed.any():  # NaN between the samples either side of a slip
                at = np.flatnonzero(crossed) + 1
                x, y = np.insert(x, at, np.nan), np.insert(y, at, np.nan)
            line.set_data(x, y)
