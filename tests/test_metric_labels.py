"""A metric's unit and names are declared once (:data:`analysis.metrics.METRIC_LABELS`):
the report's metrics table and the full robot's three columns read them there."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from analysis.full_robot import COLUMN_METRICS
from analysis.metrics import METRIC_LABELS, OrbitMetrics
from reports.tables import metric_rows

FIELDS = [f.name for f in dataclasses.fields(OrbitMetrics)]


def test_every_orbit_metric_and_column_has_its_label():
    assert set(FIELDS) | set(COLUMN_METRICS) == set(METRIC_LABELS)
    for name, label in METRIC_LABELS.items():
        assert label.unit and label.description and label.label, name


def test_the_metrics_table_reads_the_labels_with_and_without_an_orbit():
    values = {name: float(i) for i, name in enumerate(FIELDS)}
    orbit = SimpleNamespace(is_orbit=True, metrics=SimpleNamespace(to_dict=lambda: values))
    rows = metric_rows(orbit)
    assert [r[0] for r in rows] == FIELDS
    for name, value, unit, description in rows:
        assert (value, unit, description) == (values[name], METRIC_LABELS[name].unit,
                                               METRIC_LABELS[name].description)
    # Without an orbit the table keeps its rows, values None.
    empty = metric_rows(SimpleNamespace(is_orbit=False, metrics=None))
    assert [(r[0], r[1], r[2]) for r in empty] == [(n, None, METRIC_LABELS[n].unit)
                                                   for n in FIELDS]
    assert ("apex_height", None, "m", "highest ball-centre height z_B") in empty


def test_the_report_page_finds_the_columns_it_names():
    # reports.html looks the three columns' rows up by these labels.
    labels = {METRIC_LABELS[k].label for k in COLUMN_METRICS}
    assert {"apex height", "peak finger force", "finger contact time",
            "hand work per cycle"} <= labels
