"""Drawing helpers shared by the figure modules (:mod:`analysis.figures`,
:mod:`analysis.figures_vibrated`): axes, insets and legends that do not cover the data,
and saving as PNG + PDF.

Placement: matplotlib's ``loc="best"`` looks at the data of its own axes only (not at an
inset, not at error bars as drawn), so :func:`place_legend` and :func:`add_inset` measure in
pixels: every line is sampled along its path, every marker and error bar counts, and a
candidate box is scored by the drawn points it covers (an inset or legend already placed
counts as covered).  When every place inside the axes covers data, room is made above the
data (:data:`HEADROOM`); failing that, the legend goes below the axes, and
:func:`save_figure` enlarges the saved image to hold it.
"""
from __future__ import annotations

import math
import weakref
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from .io import make_directory, write_atomic

__all__ = ["DPI", "new_axes", "save_figure", "add_inset", "place_legend", "drawn_points"]

DPI = 150  # of the PNGs
FIGSIZE = (6.0, 4.5)
AXES_RECT = (0.13, 0.12, 0.83, 0.8)
#: legend positions tried inside the axes, in order of preference
LEGEND_LOCS = ("upper right", "upper left", "lower left", "lower right", "upper center",
               "lower center", "center right", "center left")
#: inset corners tried, as the (x, y) of their lower-left corner in axes fractions given
#: the inset's size (w, h) and a margin
_CORNERS = {
    "upper right": lambda w, h, m: (1 - m - w, 1 - m - h),
    "upper left": lambda w, h, m: (m, 1 - m - h),
    "lower right": lambda w, h, m: (1 - m - w, m),
    "lower left": lambda w, h, m: (m, m),
}
#: fractions of the y span added above the data to make room for a legend, tried in turn
HEADROOM = (0.15, 0.3, 0.45)
_STEP_PX = 2.0     # spacing of the samples along a drawn line, pixels
_PAD_PX = 4.0      # a box covers a point within this distance of it
#: figures holding a legend outside their axes (saved with the area enlarged to hold it)
_OUTSIDE: "weakref.WeakSet[Figure]" = weakref.WeakSet()


def new_axes(title: str, figsize=FIGSIZE):
    """A figure (Agg canvas, no pyplot state) with one axes and its title; returns (fig, ax)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = fig.add_axes(AXES_RECT)
    ax.set_title(title, fontsize=11)
    return fig, ax


def save_figure(fig: Figure, out_dir: Path, name: str) -> tuple[Path, Path]:
    """Write ``out_dir/name.png`` (dpi :data:`DPI`) and ``name.pdf``; returns both paths.

    The saved area is the figure's, enlarged to hold a legend placed outside the axes
    (:func:`place_legend`)."""
    out_dir = make_directory(Path(out_dir))
    png, pdf = out_dir / f"{name}.png", out_dir / f"{name}.pdf"
    extra = {"bbox_inches": "tight", "pad_inches": 0.08} if fig in _OUTSIDE else {}
    write_atomic(png, lambda fh: fig.savefig(fh, format="png", dpi=DPI, **extra))
    write_atomic(pdf, lambda fh: fig.savefig(fh, format="pdf", **extra))
    return png, pdf


def _sample_path(xy: np.ndarray) -> np.ndarray:
    """Points every :data:`_STEP_PX` pixels along the polyline ``xy`` (display coordinates;
    an empty one, which matplotlib may give as shape (0,), has no point)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy
    out = [xy[:1]]
    for a, b in zip(xy[:-1], xy[1:]):
        n = int(np.hypot(*(b - a)) // _STEP_PX) + 1
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def drawn_points(ax) -> np.ndarray:
    """Display coordinates (pixels) of what ``ax`` draws: line paths sampled densely,
    markers, error bars and caps; points outside the axes are dropped (but not the
    markers drawn with ``clip_on=False`` at its edge)."""
    pts = []
    for line in ax.get_lines():
        if not line.get_visible():
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
        if line.get_linestyle() not in ("None", "none", "", " "):
            pts.append(_sample_path(xy))
        if line.get_marker() not in (None, "None", "none", "", " "):
            r = 0.5 * line.get_markersize() * ax.figure.dpi / 72.0
            ring = np.array([(0, 0), (r, 0), (-r, 0), (0, r), (0, -r)])
            pts.append((xy[:, None, :] + ring[None]).reshape(-1, 2))
    for coll in ax.collections:
        if isinstance(coll, LineCollection) and coll.get_visible():
            tr = coll.get_transform()
            for seg in coll.get_segments():
                pts.append(_sample_path(tr.transform(np.asarray(seg, dtype=float))))
        elif isinstance(coll, PolyCollection) and coll.get_visible():
            for path in coll.get_paths():
                pts.append(_sample_path(coll.get_transform().transform(path.vertices)))
    if not pts:
        return np.zeros((0, 2))
    pts = np.concatenate([p for p in pts if len(p)])
    box = ax.get_window_extent().padded(8.0)
    keep = ((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0)
            & (pts[:, 1] <= box.y1))
    return pts[keep]


def _covered(box: Bbox, pts: np.ndarray, avoid) -> float:
    """How much of the drawing ``box`` hides: points inside it, plus a large count for
    every box of ``avoid`` (insets, legends) it overlaps."""
    b = box.padded(_PAD_PX)
    n = int(np.count_nonzero((pts[:, 0] >= b.x0) & (pts[:, 0] <= b.x1) & (pts[:, 1] >= b.y0)
                             & (pts[:, 1] <= b.y1))) if len(pts) else 0
    return n + sum(1000 for a in avoid if box.overlaps(a))


def _renderer(ax):
    """The figure's renderer, with the view limits of ``ax`` settled (autoscaling done),
    so that its data transform is final; nothing is drawn."""
    ax.get_xlim(), ax.get_ylim()
    return ax.figure.canvas.get_renderer()


def add_inset(ax, draw, size=(0.3, 0.3), corners=tuple(_CORNERS), margin=0.02,
              shrink=(1.0, 0.85, 0.7)):
    """An inset of ``ax`` in the corner where it hides the fewest drawn points; returns it.

    ``draw(inset)`` draws the inset's content (once).  ``size`` is the inset's extent with
    its tick and axis labels, as fractions of ``ax``; the corners are tried at full size,
    then shrunk by the factors of ``shrink``, until one covers nothing (else the least
    covered is kept).  Draw the main data and set its limits first: the inset is placed
    against what ``ax`` shows at the call.
    """
    fig = ax.figure
    renderer = _renderer(ax)
    pts = drawn_points(ax)
    box = ax.get_position()  # figure fractions
    inv = fig.transFigure.inverted()
    ins = fig.add_axes((box.x0 + 0.5 * box.width, box.y0 + 0.5 * box.height,
                        size[0] * box.width, size[1] * box.height))
    draw(ins)
    best = (math.inf, ins.get_position().bounds)
    for f in shrink:
        w, h = size[0] * f * box.width, size[1] * f * box.height  # with labels
        # the labels' margins around the frame, measured at this size
        ins.set_position((box.x0, box.y0, w, h))
        frame = ins.get_position()
        tight = Bbox(inv.transform(ins.get_tightbbox(renderer)))
        left, bottom = frame.x0 - tight.x0, frame.y0 - tight.y0
        right, top = tight.x1 - frame.x1, tight.y1 - frame.y1
        fw, fh = w - left - right, h - bottom - top
        if fw <= 0 or fh <= 0:
            continue
        for corner in corners:
            x, y = _CORNERS[corner](w / box.width, h / box.height, margin)
            rect = (box.x0 + x * box.width + left, box.y0 + y * box.height + bottom, fw, fh)
            ins.set_position(rect)
            score = _covered(ins.get_tightbbox(renderer), pts, ())
            if score < best[0]:
                best = (score, rect)
        if best[0] == 0:
            break
    ins.set_position(best[1])
    return ins


def _with_headroom(ax, fraction: float) -> None:
    """Raise the top of the y axis by ``fraction`` of its span (of its decades on a log axis)."""
    lo, hi = ax.get_ylim()
    if ax.get_yscale() == "log":
        a, b = np.log10(lo), np.log10(hi)
        ax.set_ylim(lo, 10 ** (b + fraction * (b - a)))
    else:
        ax.set_ylim(lo, hi + fraction * (hi - lo))


def place_legend(ax, avoid_axes=(), locs=LEGEND_LOCS, headroom=HEADROOM, outside="below",
                 **kwargs):
    """The legend of ``ax`` where it covers no drawn point and no axes of ``avoid_axes``
    (insets); returns the legend.  Call it last: it places the legend against what is drawn.

    Tried in turn, until a place covers nothing: each of ``locs`` inside the axes; the same
    with the top of the y axis raised by each fraction of ``headroom`` (empty space above
    the data; not with insets, which stay where they were placed); outside the axes, below
    them (``outside="below"``) or to their right (``"right"``); the saved image is enlarged
    to hold it (:func:`save_figure`).  ``outside=None``: the least covered place inside.
    ``kwargs`` go to ``ax.legend`` (default ``fontsize=8, frameon=False``).
    """
    kwargs = {"fontsize": 8, "frameon": False, **kwargs}
    fig = ax.figure
    renderer = _renderer(ax)
    avoid = [a.get_tightbbox(renderer) for a in avoid_axes]
    ylim = ax.get_ylim()
    leg = ax.legend(loc=locs[0], **kwargs)
    best = None
    for extra in (0.0,) + (tuple(headroom) if not avoid_axes else ()):
        ax.set_ylim(*ylim)
        if extra:
            _with_headroom(ax, extra)
        pts = drawn_points(ax)
        for loc in locs:
            leg.set_loc(loc)
            score = _covered(leg.get_window_extent(renderer), pts, avoid)
            if best is None or score < best[0]:
                best = (score, loc, extra)
            if score == 0:
                return leg
    ax.set_ylim(*ylim)
    if outside is None:
        if best[2]:
            _with_headroom(ax, best[2])
        leg.set_loc(best[1])
        return leg
    leg.remove()
    if outside == "below":
        tight = ax.get_tightbbox(renderer)  # with the tick labels and the axis label
        y = ax.transAxes.inverted().transform((0.0, tight.y0))[1]
        n = len(leg.texts)
        leg = ax.legend(loc="upper center", bbox_to_anchor=(0.5, y - 0.02), borderaxespad=0.0,
                        ncol=2 if n > 3 else 1, **kwargs)
    else:
        leg = ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                        **kwargs)
    _OUTSIDE.add(fig)
    return leg
