"""implementability.png (arm_flex2.studies.implementability.plot) from a result of known numbers: what each panel
draws, and the data it returns are the drawn lines."""
import numpy as np
import pytest

from arm_analysis import report_writer
from arm_flex2.studies.implementability import plot as ip


@pytest.fixture
def drawn(result, tmp_path, monkeypatch):
    figures = []
    save = report_writer.save_figure
    monkeypatch.setattr(ip.report_writer, "save_figure", lambda fig, path: figures.append(fig) or save(fig, path))
    data = ip.plot(result, tmp_path / "implementability.png")
    assert (tmp_path / "implementability.png").stat().st_size > 1000
    (fig,) = figures
    return data, fig


def test_a_panels_quantity_is_the_rows_largest_error_or_larger_peak_current(result):
    row = result["cases"][1]["variants"]["physical"]["dlqr"][0]
    assert ip.quantity(row, "max_abs_position_error") == 0.0857 and ip.quantity(row, "peak_current") == 96.5
    assert [q for q, _ in ip.QUANTITIES] == ["max_abs_position_error", "peak_current"]


def test_the_data_are_each_cases_stable_rows_physical_first(drawn):
    data, _ = drawn
    assert list(data) == ["max_abs_position_error/physical", "peak_current/physical",
                          "max_abs_position_error/published", "peak_current/published"]
    assert data["max_abs_position_error/physical"] == {"point": {"Ts": [1e-3, 5e-3], "y": [0.04, 0.04]},
                                                       "rotating m2=1 L2=0.10": {"Ts": [1e-3], "y": [0.0857]}}
    assert data["peak_current/published"] == {"point": {"Ts": [1e-3, 5e-3], "y": [140.0, 140.0]},
                                              "rotating m2=1 L2=0.10": {"Ts": [], "y": []}}


def test_the_panels_are_log_log_with_their_labels_and_the_failed_runs_crosses(drawn):
    _, fig = drawn
    assert tuple(fig.get_size_inches()) == (12.0, 7.5)
    axes = np.array(fig.axes).reshape(2, 2)
    for (i, j), ax in np.ndenumerate(axes):
        variant = ("physical", "published")[j]
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert ax.get_title() == f"dlqr, zoh, pd_ff + physical ff — {variant} variant"
        assert ax.get_ylabel() == ip.QUANTITIES[i][1]
        assert ax.get_xlabel() == ("Ts [s]" if i == 1 else "")
        minor = ax.yaxis.get_minor_ticks()
        assert ax.xaxis.get_gridlines()[0].get_visible() and minor and minor[0].gridline.get_visible()
        assert ax.xaxis.get_gridlines()[0].get_alpha() == 0.3
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["point", "rotating m2=1 L2=0.10"]
        assert ax.get_legend().get_texts()[0].get_fontsize() == 7
    lines = axes[0][1].get_lines()        # published: the rotating case's two failed runs are crosses at the top
    crosses = [line for line in lines if line.get_marker() == "x"]
    (cross,) = crosses
    assert list(cross.get_xdata()) == [1e-3, 5e-3] and list(cross.get_ydata()) == [0.97, 0.97]
    assert cross.get_color() == lines[1].get_color() and lines[0].get_marker() == "o"
    assert [t.get_text() for t in fig.texts] == ["x = diverged or no design exists (drawn at the top of the panel)"]
    assert fig.texts[0].get_fontsize() == 7 and fig.texts[0].get_position() == (0.01, 0.005)
