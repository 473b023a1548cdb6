"""The figures show the recorded curves, and the study's tables follow from the runs' reports."""
import math

import numpy as np
import pytest

from arm_analysis.flex2.analysis import Flex2Recording, analyse
from arm_analysis.flex2.report import draw_plots, markdown
from arm_analysis.flex2.study import reduction_pct, study_tables


def synthetic_recording(offset=0.0):
    t = np.linspace(0, 20, 2001)
    x_ref = np.tile([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0], (len(t), 1))
    x = x_ref + np.outer(np.exp(-t), np.arange(1, 9)) * 1e-2
    x[:, 0] += offset
    torque = np.column_stack([np.full(len(t), 800.0), np.full(len(t), 400.0)])
    info = {"scenario": "flex2-point", "settings": {"controller": "pd", "reference": "point", "variant": "published",
                                                   "m2": 1.0, "L2": 0.8, "gains": "published", "k_t": 0.8},
            "window": [15.0, 20.0]}
    return Flex2Recording(t, x, x_ref, torque, info, [], None, False, "", 0)


def test_every_plot_shows_the_recorded_curves(tmp_path):
    rec = synthetic_recording()
    report = analyse(rec)
    data = draw_plots(rec, report, tmp_path)
    assert set(data) == {"errors_position.png", "errors_velocity.png", "errors_steady.png", "angles_currents.png"}
    for name in data:
        assert (tmp_path / name).stat().st_size > 1000
    x, y = data["errors_position.png"]["e3"]
    assert np.array_equal(x, rec.t) and np.array_equal(y, rec.errors[:, 2])
    x, y = data["errors_velocity.png"]["e8"]
    assert np.array_equal(y, rec.errors[:, 7])
    x, y = data["errors_steady.png"]["e1"]
    assert x.min() >= 15.0 and np.array_equal(y, rec.errors[rec.t >= 15.0, 0])
    x, y = data["angles_currents.png"]["U1"]
    assert np.allclose(y, 1000.0)          # 800 N·m / k_t
    assert "| e1 |" in markdown(report)


def test_reduction_and_sweep_tables_follow_the_reports():
    base = analyse(synthetic_recording(offset=0.02))
    better = analyse(synthetic_recording(offset=0.01))
    better["settings"] = {**better["settings"], "controller": "pd_ff"}
    tables = study_tables({"a": base, "b": better})
    cell = tables["published"]["point"]
    assert cell["errors"]["pd"]["e1"] == pytest.approx(base["errors"]["e1"]["signed"])
    assert cell["reduction"]["pd_ff"]["e1"] == pytest.approx(
        reduction_pct(better["errors"]["e1"]["signed"], base["errors"]["e1"]["signed"]))
    assert cell["reduction"]["pd_ff"]["e1"] > 0
