"""Minor tick marks drawn as one marker line per side instead of one matplotlib ``Tick`` per position.

matplotlib makes every minor tick a ``Tick`` of five artists (two tick lines, a grid line, two labels),
built once per position (~0.6 ms each) and updated in each of the constrained layout's two passes and
again in the draw: about a fifth of ``imm-ns plot all``'s drawing goes to the ~25 minor ticks of each
linear axis, and more to a log axis's eight per decade. Where a minor tick is only a mark (no label, no
grid line: what ``Axes.minorticks_on`` gives a linear axis with this package's style, and a log axis
showing more than a decade), :func:`mark_minor_ticks` hands the axis's minor
locator to a :class:`MinorTickMarks` artist that draws the same marks with the axis's own minor ``Tick``
lines, each given every position at once (``draw_markers`` stamps the same snapped marker at each point),
and gives the axis a ``NullLocator``, so that it builds and updates no minor ``Tick`` at all.

The positions are those ``Axis._update_ticks`` draws: the locator's, less those within 1e-5 of the view
span of a major location (``Axis.get_minorticklocs``), within the view interval to 1e-10 of its span
(``transforms._interval_contains_close``). The same pixels: ``tests/test_png_writer.py`` draws every shipped
figure both ways and compares them pixel for pixel.
"""
from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.ticker import NullFormatter, NullLocator


def minor_locations(axis, locator):
    """The minor locations ``axis`` would draw with ``locator`` (data coordinates): the locator's, less those
    near a major location, within the view interval (``Axis.get_minorticklocs``, ``Axis._update_ticks``)."""
    locs = np.asarray(locator(), dtype=float)
    tr = axis.get_transform()
    lo, hi = sorted(tr.transform(sorted(axis.get_view_interval())))
    if axis.remove_overlapping_locs and locs.size:
        major = tr.transform(np.asarray(axis.get_majorticklocs(), dtype=float))
        near = np.isclose(tr.transform(locs)[:, None], major[None, :], atol=(hi - lo) * 1e-5, rtol=0)
        locs = locs[~near.any(axis=1)]
    tol = (hi - lo) * 1e-10
    t = tr.transform(locs)
    return locs[(t >= lo - tol) & (t <= hi + tol)]


class MinorTickMarks(Artist):
    """The minor tick marks of one axis (an x or y ``Axis``), from its former minor ``locator``."""

    def __init__(self, axis, locator):
        super().__init__()
        self.axis, self.locator = axis, locator
        self.set_in_layout(False)                  # as the axis's minor ticks: marks inside the axes, no labels

    def locations(self):
        """:func:`minor_locations` of the axis with its former locator."""
        return minor_locations(self.axis, self.locator)

    def draw(self, renderer):
        if not (self.get_visible() and self.axis.get_visible() and self.axis.axes.axison):
            self.stale = False                     # as Axes.draw and Axis.draw: nothing of a hidden axis
            return
        locs = self.locations()
        if locs.size:
            tick = self.axis.get_minor_ticks(1)[0]  # the axis's own minor Tick: its style, tick_params included
            if tick.get_visible():
                x_axis = self.axis.axis_name == "x"
                for line in (tick.tick1line, tick.tick2line):
                    x, y = line.get_xdata(), line.get_ydata()
                    across = np.full(locs.size, float((y if x_axis else x)[0]))
                    line.set_data((locs, across) if x_axis else (across, locs))
                    line.draw(renderer)
                    line.set_data(x, y)
        self.stale = False


_EPS = 1e-9


def _unlabelled(axis, locator):
    """Whether the minor ticks of ``axis`` carry no label: a NullFormatter (linear axes after minorticks_on),
    or a log axis whose formatter gives every minor location '' at the current view (more than a decade
    shown: labels at the decades only)."""
    formatter = axis.get_minor_formatter()
    if isinstance(formatter, NullFormatter):
        return True
    if axis.get_scale() != "log":
        return False
    return all(label == "" for label in formatter.format_ticks(minor_locations(axis, locator)))


def _eligible(axis, locator):
    """Whether matplotlib's minor Ticks of ``axis`` may be replaced by marks without a pixel changing."""
    if axis.get_scale() not in ("linear", "log") or isinstance(locator, NullLocator):
        return False
    if not (axis.get_visible() and axis.axes.axison):
        return False
    minor, major = axis.get_minor_ticks(1)[0], axis.get_major_ticks(1)[0]
    if minor.gridline.get_visible():
        return False
    # the minor Ticks' empty labels still have (zero-size) boxes, which matplotlib takes in when it places
    # the axis label and the offset text: they change nothing while they lie within the major labels'
    # extent (the ticks point in, the minor pad is no larger, a minor label is shown only where major
    # ones are). Outside that (tick_params of the user's), matplotlib's Ticks stay.
    if minor.get_tickdir() != "in" or minor.get_pad() > major.get_pad():
        return False
    if any(m.get_visible() and not j.get_visible()
           for m, j in ((minor.label1, major.label1), (minor.label2, major.label2))):
        return False
    return _unlabelled(axis, locator)


def mark_minor_ticks(fig):
    """Replace the minor ``Tick`` objects of every eligible axis of ``fig``'s axes by a :class:`MinorTickMarks`.

    Eligible (:func:`_eligible`): a visible linear or log axis with a minor locator, no minor labels
    (:func:`_unlabelled`, decided at the view limits the figure has when this is called), no minor grid,
    and minor ticks that point in with a pad no larger than the major ones'. Axes sharing an axis share its
    locator: a shared group is replaced only if every member is eligible (a twin's hidden axis keeps the
    group's matplotlib Ticks). The figure keeps the change (its replaced axes have a NullLocator, so
    ``get_xticks(minor=True)`` is empty, and later changes to their minor ticks are not seen): call this
    just before the one drawing of a figure, as :func:`imm_ns.figures.draw._write_png` does.

    Drawing order: each axis's marks are drawn right after the axis (its major ticks, label and offset
    text), both sides' at once; matplotlib draws each minor Tick's two sides in turn, before the axis label.
    The two orders differ only where a minor tick mark would overlap the axis label, the offset text or
    another mark of the same axis, which the eligibility rules out for these figures.
    """
    candidates = {}                    # id(shared minor Ticker) -> [(ax, axis, locator, eligible)]
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            locator = axis.get_minor_locator()
            candidates.setdefault(id(axis.minor), []).append((ax, axis, locator, _eligible(axis, locator)))
    found = [(ax, axis, locator) for group in candidates.values() if all(e for *_, e in group)
             for ax, axis, locator, _ in group]
    for ax, axis, locator in found:
        # drawn right after its axis, as the axis draws its minor ticks after its major ones, and before the
        # next axis: overlapping antialiased edges blend (8-bit, rounded) in drawing order
        if ax.yaxis.get_zorder() == ax.xaxis.get_zorder():          # x first (as before), its marks, then y
            ax.yaxis.set_zorder(ax.xaxis.get_zorder() + 2 * _EPS)
        marks = MinorTickMarks(axis, locator)
        marks.set_zorder(axis.get_zorder() + _EPS)
        ax.add_artist(marks)
    for _, axis, _ in found:
        axis.set_minor_locator(NullLocator())
    return len(found)
