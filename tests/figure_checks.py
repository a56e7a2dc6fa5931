"""Checks of a figure as its reader sees it, read from the matplotlib objects:
axis labels with units, legends inside the figure and over no data, tick
labels apart (used by the figure tests)."""

from __future__ import annotations

import re

import numpy as np
from matplotlib.figure import Figure

#: A unit in square brackets, as every axis label carries one.
UNIT = re.compile(r"\[[^\]]+\]")


def data_axes(fig: Figure) -> list:
    """The axes that show data (not the legend holders with their axis off)."""
    return [ax for ax in fig.axes if ax.axison and ax.has_data()]


def label_of(ax, which: str) -> str:
    """The axis label a reader finds for the axes: its own, or that of an
    axes it shares the axis with (the bottom panel of a shared column)."""
    shared = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    for other in [ax, *shared.get_siblings(ax)]:
        text = other.get_xlabel() if which == "x" else other.get_ylabel()
        if text:
            return text
    return ""


def legends(fig: Figure) -> list:
    return list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]


def inside(inner, outer, tol: float = 1.0) -> bool:
    return (inner.x0 >= outer.x0 - tol and inner.y0 >= outer.y0 - tol
            and inner.x1 <= outer.x1 + tol and inner.y1 <= outer.y1 + tol)


def overlap(a, b, tol: float = 0.5) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tol) and (min(a.y1, b.y1) - max(a.y0, b.y0) > tol)


def points_in(line, box) -> np.ndarray:
    """Which of a line's points are drawn inside a display box."""
    xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    return ((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1))


def check_readable(fig: Figure, what: str):
    """Labels with units, legends inside the figure and over no line's
    points, tick labels apart."""
    renderer = fig.canvas.get_renderer()
    axes = data_axes(fig)
    assert axes, what
    for ax in axes:
        for which in "xy":
            label = label_of(ax, which)
            assert UNIT.search(label), f"{what}: axes {ax.get_title()!r} {which} label {label!r}"
    for legend in legends(fig):
        box = legend.get_window_extent(renderer)
        assert inside(box, fig.bbox), f"{what}: a legend lies outside the figure: {box}"
        for ax in axes:
            if overlap(box, ax.bbox):
                hidden = [line.get_label() for line in ax.get_lines()
                          if points_in(line, box).any()]
                assert not hidden, f"{what}: a legend covers {hidden} in {ax.get_title()!r}"
    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            boxes = [t.get_window_extent(renderer) for t in axis.get_ticklabels()
                     if t.get_visible() and t.get_text()]
            for a, b in zip(boxes, boxes[1:]):
                assert not overlap(a, b), f"{what}: tick labels collide on {ax.get_title()!r}"


