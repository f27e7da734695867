"""Animations of runs, comparisons and Monte Carlo fans (`syntrack animate`).

One concept a module, imported one way: `sources` reads what to animate (Tracks), `frames`
turns --speed/--fps/--from/--to into frame times, `scene` draws one frame at a time from a fixed
set of artists (blitting over a background drawn once), `writer` streams frames to ffmpeg (MP4)
or to a GIF, `fan` computes and draws a Monte Carlo fan. matplotlib is needed (a core
dependency); imageio-ffmpeg only for MP4 (the `video` extra).
"""

FORMATS = ("mp4", "gif")  # here, so that the command line names them without importing numpy
