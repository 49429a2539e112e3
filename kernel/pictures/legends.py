"""Figures a person reads: z-buffer renders composed with legends, colour bars and scale bars.

A figure is a row of :class:`Panel` (a render of :mod:`kernel.pictures.render` with the
:class:`~kernel.pictures.render.View` that made it, so millimetres and world points map
to its pixels), a legend of what the colours mean and, for a continuous
quantity, a colour bar with its unit. Composed with matplotlib's object API
(``Figure`` and the Agg canvas: no pyplot, no GUI backend, no global state);
matplotlib is imported when a figure is made, never by ``import kernel``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kernel.core.files import atomic_write
from kernel.pictures.render import View

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DOTS_PER_INCH = 100
"""Figure resolution: one figure inch is this many PNG pixels, so a panel keeps its render's pixels."""
PANEL_MARGIN = 0.12
"""Share of a panel left free around the part on each side: room for the scale bar and the pour arrow."""
SCALE_BAR_SHARE = 0.3
"""Longest share of a panel's width a scale bar spans; its length is the largest 1, 2 or 5 x 10^k mm that fits."""
PANEL_EDGE = 0.04
"""Share of a panel's width between its left edge and the scale bar and the pour arrow."""
SCALE_BAR_HEIGHT = 6
"""Thickness of the scale bar, pixels."""
TITLE_BAND = 72
"""Pixels above the panels: the figure's title and two lines of panel title."""
LEGEND_ROW_PIXELS = 24
"""Height of a legend row, pixels (one more row's worth pads the legend)."""
LEGEND_COLUMNS = 4
COLOUR_BAR_BAND = 120
"""Pixels right of the panels that hold the colour bar, its ticks and its label."""
SCALE_BAR_LABEL = "scale bar"
"""Label (matplotlib artist label) of every panel's scale bar rectangle."""
COLOUR_BAR_LABEL = "colour bar"
"""Label (matplotlib artist label) of the colour bar's axes."""


@dataclass(frozen=True)
class Swatch:
    """A legend entry: ``label`` drawn in ``colour`` (r, g, b in 0..1), as a patch or, if ``line``, a dashed line."""

    label: str
    colour: tuple
    line: bool = False


@dataclass(frozen=True)
class Trace:
    """A polyline over a panel: world points (k, 3) mm, drawn dashed in ``colour``."""

    points: np.ndarray
    colour: tuple


@dataclass(frozen=True)
class Note:
    """Text over a panel, centred just above the world point ``point`` (3,) mm."""

    point: np.ndarray
    text: str


@dataclass(frozen=True)
class Panel:
    """One render with what is drawn over it.

    Attributes
    ----------
    image : (height, width, 3) uint8
    view : View or None
        The camera of ``image``; None where millimetres mean nothing (a
        Gauss sphere of directions): no scale bar then.
    title : str
    traces, notes : tuples of Trace, Note
    up_label : str
        Written beside an arrow pointing to the image's up (e.g. "pour"); empty for none.
    """

    image: np.ndarray
    view: View | None
    title: str
    traces: tuple = ()
    notes: tuple = ()
    up_label: str = ""


@dataclass(frozen=True)
class ColourBar:
    """A continuous colour scale: ``colour_map`` (a matplotlib name) from ``low`` to ``high``, in ``label``'s unit."""

    colour_map: str
    low: float
    high: float
    label: str

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"colour bar range = ({self.low!r}, {self.high!r}): must be finite with low < high; "
                             "widen the range to show a colour scale")


def scale_length(span_mm: float) -> float:
    """The largest 1, 2 or 5 x 10^k mm not longer than ``span_mm`` (> 0)."""
    if not (np.isfinite(span_mm) and span_mm > 0):
        raise ValueError(f"span_mm = {span_mm!r}: must be a positive finite length; the view maps no millimetres")
    power = 10.0 ** np.floor(np.log10(span_mm))
    return float(max((step * power for step in (1.0, 2.0, 5.0) if step * power <= span_mm), default=power))


def colour_map_colours(colour_map: str, values: np.ndarray, low: float, high: float) -> np.ndarray:
    """(k, 3) float in 0..1: ``values`` (k,) through the matplotlib ``colour_map`` over [low, high]."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize

    normalized = Normalize(low, high, clip=True)(np.asarray(values, dtype=np.float64).reshape(-1))
    return np.asarray(colormaps[colour_map](normalized))[:, :3]


def compose(panels: Sequence[Panel], swatches: Sequence[Swatch], title: str, colour_bar: ColourBar | None = None) -> Figure:
    """The figure: ``panels`` left to right under ``title``, each at one figure pixel per render
    pixel, the legend of ``swatches`` below, ``colour_bar`` (if any) on the right.
    Not drawn yet; :func:`save_png` writes it."""
    from matplotlib.figure import Figure

    height, width = panels[0].image.shape[:2]
    legend_band = LEGEND_ROW_PIXELS * (-(-len(swatches) // LEGEND_COLUMNS) + 1)
    total_width = len(panels) * width + (COLOUR_BAR_BAND if colour_bar else 0)
    total_height = TITLE_BAND + height + legend_band
    figure = Figure(figsize=(total_width / DOTS_PER_INCH, total_height / DOTS_PER_INCH), dpi=DOTS_PER_INCH)
    for index, panel in enumerate(panels):
        ax = figure.add_axes((index * width / total_width, legend_band / total_height, width / total_width, height / total_height))
        _draw_panel(ax, panel)
    figure.suptitle(title, y=1 - 4 / total_height, va="top")
    if swatches:
        figure.legend(handles=[_handle(swatch) for swatch in swatches], loc="lower center", bbox_to_anchor=(0.5, 0.0),
                      ncols=min(len(swatches), LEGEND_COLUMNS), frameon=False)
    if colour_bar is not None:
        box = (len(panels) * width + COLOUR_BAR_BAND / 4, legend_band + 0.1 * height, COLOUR_BAR_BAND / 6, 0.8 * height)
        _add_colour_bar(figure, figure.add_axes((box[0] / total_width, box[1] / total_height, box[2] / total_width, box[3] / total_height)), colour_bar)
    return figure


def save_png(figure: Figure, path: Path) -> Path:
    """Write ``figure`` as a PNG at :data:`DOTS_PER_INCH`, atomically; returns ``path``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    return atomic_write(Path(path), lambda temporary: canvas.print_png(temporary))


def _draw_panel(ax, panel: Panel) -> None:
    height, width = panel.image.shape[:2]
    ax.imshow(panel.image, extent=(0, width, height, 0), interpolation="nearest")
    ax.set_axis_off()
    ax.set_title(panel.title, fontsize=10)
    for trace in panel.traces:
        pixels = panel.view.pixels(trace.points)
        ax.plot(pixels[:, 0], pixels[:, 1], linestyle="--", linewidth=1.5, color=trace.colour)
    for note in panel.notes:
        column, row = panel.view.pixels(note.point)[0]
        ax.text(column, row, note.text, ha="center", va="bottom", fontsize=9,
                bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.8, "linewidth": 0})
    if panel.view is not None:
        _draw_scale_bar(ax, panel.view)
    if panel.up_label:
        ax.annotate(panel.up_label, xy=(PANEL_EDGE * width, PANEL_MARGIN * height), xytext=(PANEL_EDGE * width, 0.32 * height), ha="center", va="top",
                    fontsize=9, rotation=90, arrowprops={"arrowstyle": "-|>", "color": "black"})
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)


def _draw_scale_bar(ax, view: View) -> None:
    """A black bar of a round length in mm at the panel's bottom left, its length written above it."""
    from matplotlib.patches import Rectangle

    length = scale_length(SCALE_BAR_SHARE * view.width / view.pixels_per_mm)
    left, bottom = PANEL_EDGE * view.width, view.height * (1 - PANEL_MARGIN / 3)
    ax.add_patch(Rectangle((left, bottom - SCALE_BAR_HEIGHT), length * view.pixels_per_mm, SCALE_BAR_HEIGHT,
                           facecolor="black", edgecolor="none", label=SCALE_BAR_LABEL))
    ax.text(left, bottom - SCALE_BAR_HEIGHT - 3, f"{length:g} mm", ha="left", va="bottom", fontsize=9)


def _handle(swatch: Swatch):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if swatch.line:
        return Line2D([], [], color=swatch.colour, linestyle="--", linewidth=1.5, label=swatch.label)
    return Patch(facecolor=swatch.colour, edgecolor="black", linewidth=0.5, label=swatch.label)


def _add_colour_bar(figure: Figure, axes, colour_bar: ColourBar) -> None:
    """``colour_bar`` drawn in ``axes``, which it labels :data:`COLOUR_BAR_LABEL`."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    scale = ScalarMappable(Normalize(colour_bar.low, colour_bar.high), colormaps[colour_bar.colour_map])
    bar = figure.colorbar(scale, cax=axes, label=colour_bar.label)
    bar.ax.set_label(COLOUR_BAR_LABEL)
