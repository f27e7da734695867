"""Lines of monospace text whose numbers alone are redrawn each frame."""

from __future__ import annotations


class Fields:
    """A line of monospace text whose words are drawn once (into the background) and whose
    numbers, the `{...}` fields of `template`, are animated Text artists of their own: glyphs
    are what costs most to draw."""

    def __init__(self, fig, x: float, y: float, size: float, color: str, template: str):
        import string

        words, specs, columns, column = [], [], [], 0
        for literal, _, spec, _ in string.Formatter().parse(template):
            words.append(literal)
            column += len(literal)
            if spec is None:
                continue
            width = len(format(0.0, spec))
            specs.append(spec)
            columns.append(column)
            words.append(" " * width)
            column += width
        line = "".join(words)
        static = fig.text(x, y, line.replace(" ", "\N{NO-BREAK SPACE}"), fontsize=size,
                          family="monospace", va="top", color=color)
        # the advance of one character as drawn (hinting rounds it), as a figure fraction
        extent = static.get_window_extent(fig.canvas.get_renderer())
        char = extent.width / len(line) / (fig.get_figwidth() * fig.dpi)
        self.formats = ["{:" + spec + "}" for spec in specs]
        self.artists = [fig.text(x + c * char, y, "", fontsize=size, family="monospace",
                                 va="top", color=color, animated=True) for c in columns]

    def set(self, *values: float) -> None:
        for artist, fmt, value in zip(self.artists, self.formats, values, strict=True):
            artist.set_text(fmt.format(float(value)))
