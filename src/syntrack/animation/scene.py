"""One frame of an animation, drawn from a fixed set of artists.

The figure is built once: the static parts (reference path, axes, the strip chart's curves, a
Monte Carlo fan's paths) are drawn into a background, and each frame restores that background
and redraws only the moving artists, updated in place (blitting on matplotlib's Agg canvas):

- the plane, its axes x [m] and y [m], filling its part of the frame (its limits widened to
  the frame's aspect, so no band is left empty);
- per robot (robot_artist.py), drawn to scale from the scenario's half track b and wheel
  radius r: a body (2.6 b long, 1.6 b wide, centred on the axle midpoint (x, y)), two wheels
  (2r long) at +-b on the axle, a caster ahead, a heading tick, a fading trail (the last
  `trail_s` seconds), the reference point it is chasing with the error segment to it, and each
  slip that has happened as a dotted jump from where it was to where it landed, with a cross.
  A robot too small to show its heading (body shorter than MIN_BODY_FRACTION of the plane) is
  drawn magnified, and the plane says by how much;
- text: the time, and per robot its position error and wheel torques;
- torque bars, one per wheel and robot, red where that wheel's actuator is at a limit
  (torque, voltage or wheel speed: the run's saturation flags), with the torque limit marked;
  a bar whose torque goes beyond the bars' scale ends in a black triangle at the edge;
- a strip chart of the position error over the animated span, with a cursor at the time.

A compare source puts every controller on one plane in its own colour, or with `grid` each in
its own panel; a montecarlo source draws its sampled runs as a fan of faint paths with a dot
per sampled robot, the worst run as the robot. Frame size is exactly `size_px`; the layout
scales with the height (the dpi is height / 7.2), so a small GIF looks like a large MP4.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator

import numpy as np

from syntrack.animation.robot_artist import (
    BODY_LENGTH,
    CASTER_COLOR,
    ERROR_COLOR,
    SLIP_COLOR,
    WHEEL_COLOR,
    Robot,
    robot_outline,
)
from syntrack.animation.sources import Source, Track, sample_index
from syntrack.animation.text_fields import Fields

INCHES_HIGH = 7.2
TRACK_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
                "#17becf", "#bcbd22", "#7f7f7f")
REFERENCE_COLOR = "#595959"
LIMIT_COLOR = "#ff0000"
FAN_COLOR = "#a0a0a0"
CLIP_COLOR = "#000000"
MIN_BODY_FRACTION = 0.045  # a robot's body is drawn at least this fraction of the plane long


def _rgb(color) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)


class Scene:
    """The figure of one animation; `render(t)` is frame t as (height, width, 4) uint8 RGBA."""

    def __init__(self, source: Source, size_px: tuple[int, int] = (1280, 720), grid: bool = False,
                 trail_s: float = 4.0, span_s: tuple[float, float] | None = None,
                 speed: float | None = None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        width, height = size_px
        dpi = height / INCHES_HIGH
        self.size_px = (width, height)
        self.source, self.speed = source, speed
        self.fig = Figure(figsize=((width + 0.01) / dpi, (height + 0.01) / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        start, stop = span_s if span_s is not None else (0.0, source.end_s)
        tracks = source.tracks
        self.colors = [TRACK_COLORS[k % len(TRACK_COLORS)] for k in range(len(tracks))]
        self.magnified = self._magnification(tracks)
        outline = robot_outline(source.half_track_m * self.magnified,
                                source.wheel_radius_m * self.magnified)
        self.planes = self._planes(grid and len(tracks) > 1, len(tracks))
        self.robots: list[Robot] = []
        for k, track in enumerate(tracks):
            ax = self.planes[k if len(self.planes) > 1 else 0]
            self.robots.append(Robot(ax, track, self.colors[k], outline, trail_s))
        for k, ax in enumerate(self.planes):
            shown = [tracks[k]] if len(self.planes) > 1 else tracks
            self._plane_background(ax, shown, outline)
            if len(self.planes) > 1:
                ax.set_title(tracks[k].label, fontsize=8, color=self.colors[k], pad=2)
        self.fan_dots = self._fan(self.planes[0]) if source.fan is not None else None
        self.fig.text(0.015, 0.975, source.title, fontsize=11, va="top", ha="left")
        self.texts = self._texts()
        self.bars = self._torque_bars(start, stop)
        self.cursor = self._strip_chart(start, stop)
        self.animated = [a for robot in self.robots for a in robot.artists]
        if self.fan_dots is not None:
            self.animated.insert(0, self.fan_dots)
        self.animated += [a for f in self.texts for a in f.artists]
        self.animated += [*[b for pair in self.bars for b in pair], *self.clip_marks,
                          self.cursor]
        self.canvas.draw()
        if self.canvas.get_width_height() != (width, height):
            raise ValueError(f"the canvas is {self.canvas.get_width_height()}, not {size_px}")
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    @property
    def palette_colors(self) -> list:
        """The colours of the moving artists (RGB 0..1), for a GIF's palette."""
        names = [*self.colors, REFERENCE_COLOR, WHEEL_COLOR, CASTER_COLOR, ERROR_COLOR,
                 SLIP_COLOR, LIMIT_COLOR, FAN_COLOR, "#000000"]
        return [_rgb(c) for c in names]

    # --- layout -----------------------------------------------------------------------------

    def _extent(self, tracks: list[Track]) -> tuple[float, float, float, float]:
        """(low x, high x, low y, high y) [m] of the reference, the tracks and the fan."""
        ref = tracks[0]
        xs = [ref.x_ref_m, *[t.x_m for t in tracks]]
        ys = [ref.y_ref_m, *[t.y_m for t in tracks]]
        if self.source.fan is not None:
            xs.append(self.source.fan.x_m.ravel())
            ys.append(self.source.fan.y_m.ravel())
        x, y = np.concatenate(xs), np.concatenate(ys)
        return float(np.nanmin(x)), float(np.nanmax(x)), float(np.nanmin(y)), float(np.nanmax(y))

    def _magnification(self, tracks: list[Track]) -> float:
        """How many times its size a robot is drawn: 1, or more where its body would be
        shorter than MIN_BODY_FRACTION of the plane's larger side (its heading unreadable)."""
        lo_x, hi_x, lo_y, hi_y = self._extent(tracks)
        body_m = BODY_LENGTH * self.source.half_track_m
        wanted_m = MIN_BODY_FRACTION * max(hi_x - lo_x, hi_y - lo_y)
        if not body_m < wanted_m:
            return 1.0
        return float(np.ceil(wanted_m / body_m * 2) / 2)  # in halves: x1.5, x2, x2.5, ...

    def _planes(self, grid: bool, n: int) -> list:
        left, right, bottom, top = 0.05, 0.63, 0.07, 0.93
        if not grid:
            return [self._plane_axis([left, bottom, right - left, top - bottom])]
        cols = math.ceil(math.sqrt(n))
        rows = math.ceil(n / cols)
        w, h = (right - left) / cols, (top - bottom) / rows
        planes = [self._plane_axis([left + (k % cols) * w + 0.005, top - (k // cols + 1) * h
                                    + 0.005, w - 0.01, h - 0.035]) for k in range(n)]
        for k, ax in enumerate(planes):  # the axes' names on the outer panels only
            if k + cols < n:
                ax.set_xlabel("")
            if k % cols:
                ax.set_ylabel("")
        return planes

    def _plane_axis(self, rect):
        ax = self.fig.add_axes(rect)
        ax.set_aspect("equal", adjustable="box")  # the limits fit the box (_plane_background)
        ax.tick_params(labelsize=7, length=2, pad=1)
        ax.set_xlabel("x [m]", fontsize=7, labelpad=1)
        ax.set_ylabel("y [m]", fontsize=7, labelpad=1)
        return ax

    def _plane_background(self, ax, tracks: list[Track], outline: dict) -> None:
        ref = tracks[0]
        ax.plot(ref.x_ref_m, ref.y_ref_m, color=REFERENCE_COLOR, ls="--", lw=1.0, zorder=1)
        lo_x, hi_x, lo_y, hi_y = self._extent(tracks)
        reach = float(np.abs(outline["heading"]).max()) * 1.5
        lo_x, hi_x, lo_y, hi_y = lo_x - reach, hi_x + reach, lo_y - reach, hi_y + reach
        pad = 0.03 * max(hi_x - lo_x, hi_y - lo_y)
        lo_x, hi_x, lo_y, hi_y = lo_x - pad, hi_x + pad, lo_y - pad, hi_y + pad
        # widen the shorter side to the box's aspect: the plane fills its part of the frame
        box = ax.get_position(original=True)  # not as the aspect would shrink it now
        box_aspect = (box.height * self.size_px[1]) / (box.width * self.size_px[0])
        if (hi_y - lo_y) < box_aspect * (hi_x - lo_x):
            grow = 0.5 * (box_aspect * (hi_x - lo_x) - (hi_y - lo_y))
            lo_y, hi_y = lo_y - grow, hi_y + grow
        else:
            grow = 0.5 * ((hi_y - lo_y) / box_aspect - (hi_x - lo_x))
            lo_x, hi_x = lo_x - grow, hi_x + grow
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(lo_y, hi_y)
        ax.grid(True, color="#e6e6e6", lw=0.6, zorder=0)
        if self.magnified > 1 and ax is self.planes[0]:
            ax.text(0.99, 0.01, f"robot drawn x{self.magnified:g} its size", fontsize=7,
                    ha="right", va="bottom", transform=ax.transAxes, color="#404040")

    def _fan(self, ax):
        from matplotlib.collections import LineCollection
        from matplotlib.lines import Line2D

        fan = self.source.fan
        paths = [np.column_stack([x[np.isfinite(x)], y[np.isfinite(x)]])
                 for x, y in zip(fan.x_m, fan.y_m, strict=True)]
        ax.add_collection(LineCollection(paths, colors=FAN_COLOR, linewidths=0.6, alpha=0.6,
                                         zorder=2), autolim=False)
        dots = Line2D([], [], marker="o", ms=3, color=FAN_COLOR, mec="#606060", mew=0.5,
                      ls="none", animated=True, zorder=3)
        ax.add_line(dots)
        return dots

    def _texts(self) -> list:
        """The time, then per robot its label, position error and torques: the words drawn
        once into the background, only the numbers redrawn each frame."""
        few = len(self.robots) <= 3
        size, step = (9, 0.075) if few else (7, 0.052)
        fields = [Fields(self.fig, 0.67, 0.93, 10, "black", "t = {:7.2f} s" + (
            f"   ({self.speed:g}x)" if self.speed is not None else ""))]
        for k, robot in enumerate(self.robots):
            y = 0.88 - k * step
            self.fig.text(0.67, y, robot.track.label, fontsize=size, family="monospace",
                          va="top", color=self.colors[k])
            fields.append(Fields(self.fig, 0.67, y - step * 0.42, size, self.colors[k],
                                  "  error {:6.3f} m  R {:7.2f}  L {:7.2f} N m"))
        return fields

    def _torque_bars(self, start: float, stop: float) -> list:
        from matplotlib.lines import Line2D

        n = len(self.robots)
        step = 0.075 if n <= 3 else 0.052  # as in _texts
        top = 0.88 - n * step - 0.03
        bottom = max(0.37, min(0.40, top - 0.1))  # under the text, over the strip chart
        ax = self.fig.add_axes([0.70, bottom, 0.27, max(0.06, top - bottom)])
        limit = self.source.max_wheel_torque_Nm
        if math.isfinite(limit):
            scale = 1.15 * limit
            for side in (-limit, limit):
                ax.axvline(side, color=LIMIT_COLOR, ls="--", lw=1.0)
        else:
            # no limit: the 99th percentile of |torque| over the span (the paper's start asks
            # for 160 N m for a moment, which would leave every later bar invisible)
            peak = 0.0
            for r in self.robots:
                i0, i1 = r.track.index_at([start, stop])
                span = slice(int(i0), int(i1) + 1)
                both = np.abs(np.concatenate([r.track.tau_right_Nm[span],
                                              r.track.tau_left_Nm[span]]))
                peak = max(peak, float(np.percentile(both, 99)))
            scale = 1.1 * peak if peak > 0 else 1.0
        self.bar_scale_Nm = scale
        ax.set_xlim(-scale, scale)
        ax.set_ylim(-0.6, 2 * n - 0.4)
        ax.axvline(0.0, color="black", lw=0.6)
        positions = np.arange(2 * n)[::-1]
        bars = ax.barh(positions, np.zeros(2 * n), height=0.7, animated=True)
        if n <= 3:
            ax.set_yticks(positions, ["R", "L"] * n, fontsize=7)
        else:  # labels would overlap: the robots' colours tell them apart
            ax.set_yticks([])
        ax.tick_params(axis="x", labelsize=7, length=2, pad=1)
        ax.set_xlabel("wheel torque [N m]" + ("" if math.isfinite(limit) else ", no limit")
                      + ("" if n <= 3 else "; per robot R above L"), fontsize=7, labelpad=1)
        rects = list(bars)
        # beyond the scale: a triangle pointing out at the edge, over the bar's end
        self.clip_marks = [Line2D([], [], marker=">", ms=9, color=CLIP_COLOR, ls="none",
                                  clip_on=False, animated=True, zorder=5) for _ in rects]
        for mark in self.clip_marks:
            ax.add_line(mark)
        if not math.isfinite(limit):
            ax.text(1.0, 1.01, "▶ beyond the scale", transform=ax.transAxes, ha="right",
                    va="bottom", fontsize=7)
        return [(rects[2 * k], rects[2 * k + 1]) for k in range(n)]

    def _strip_chart(self, start: float, stop: float):
        ax = self.fig.add_axes([0.70, 0.08, 0.27, 0.22])
        top = 0.0
        fan = self.source.fan
        if fan is not None:
            j0, j1 = sample_index(fan.t_s, [start, stop])
            span = slice(int(j0), int(j1) + 1)
            with np.errstate(all="ignore"):
                lo = np.nanmin(fan.position_error_m[:, span], axis=0)
                hi = np.nanmax(fan.position_error_m[:, span], axis=0)
            ax.fill_between(fan.t_s[span], lo, hi, color=FAN_COLOR, alpha=0.5, lw=0,
                            label="sampled runs")
            top = max(top, float(np.nanmax(hi)))
        for robot, color in zip(self.robots, self.colors, strict=True):
            tr = robot.track
            i0, i1 = tr.index_at([start, stop])
            span = slice(int(i0), int(i1) + 1)
            ax.plot(tr.t_s[span], tr.position_error_m[span], color=color, lw=0.9)
            top = max(top, float(tr.position_error_m[span].max()))
        ax.set_xlim(start, stop)
        ax.set_ylim(0.0, 1.05 * top if top > 0 else 1.0)
        ax.tick_params(labelsize=7, length=2, pad=1)
        ax.set_xlabel("t [s]", fontsize=7, labelpad=1)
        ax.set_ylabel("position error [m]", fontsize=7, labelpad=1)
        cursor = ax.axvline(start, color="black", lw=1.0, animated=True)
        return cursor

    # --- frames -----------------------------------------------------------------------------

    def update(self, t_s: float) -> None:
        """Move every moving artist to time t_s."""
        self.texts[0].set(t_s)
        limit = self.source.max_wheel_torque_Nm
        for k, robot in enumerate(self.robots):
            i = int(robot.track.index_at(t_s))
            robot.update(i)
            tr = robot.track
            self.texts[k + 1].set(tr.position_error_m[i], tr.tau_right_Nm[i], tr.tau_left_Nm[i])
            for bar, mark, tau, saturated in zip(
                    self.bars[k], self.clip_marks[2 * k:2 * k + 2],
                    (tr.tau_right_Nm[i], tr.tau_left_Nm[i]),
                    (tr.saturated_right[i], tr.saturated_left[i]), strict=True):
                bar.set_width(float(tau))
                clipped = abs(tau) > self.bar_scale_Nm
                mark.set_visible(clipped)
                if clipped:
                    side = math.copysign(self.bar_scale_Nm, tau)
                    mark.set_data([side], [bar.get_y() + bar.get_height() / 2])
                    mark.set_marker(">" if tau > 0 else "<")
                at_limit = bool(saturated) or abs(tau) >= limit * (1 - 1e-9)
                bar.set_facecolor(LIMIT_COLOR if at_limit else self.colors[k])
        if self.fan_dots is not None:
            fan = self.source.fan
            j = int(sample_index(fan.t_s, t_s))
            self.fan_dots.set_data(fan.x_m[:, j], fan.y_m[:, j])
        self.cursor.set_xdata([t_s, t_s])

    def render(self, t_s: float) -> np.ndarray:
        """Frame t_s: (height, width, 4) uint8 RGBA (opaque), a new array."""
        self.canvas.restore_region(self.background)
        self.update(t_s)
        renderer = self.canvas.get_renderer()
        for artist in self.animated:
            if artist.get_visible():
                artist.draw(renderer)
        return np.array(self.canvas.buffer_rgba())  # one memcpy; dropping alpha costs 5x that

    def frames(self, times_s: Iterable[float]) -> Iterator[np.ndarray]:
        """A generator of frames, one drawn each time the next is asked for."""
        for t in times_s:
            yield self.render(float(t))

    def to_pixel(self, x_m: float, y_m: float, plane: int = 0) -> tuple[float, float]:
        """(column, row) of a point of the plane in a frame, row 0 at the top."""
        col, row_up = self.planes[plane].transData.transform((x_m, y_m))
        return float(col), float(self.size_px[1] - row_up)
