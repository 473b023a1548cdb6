"""The one report writer: report.json is strict JSON whatever the numbers, says which were not finite, reads back
to the same numbers, and everything goes into the folder it is given."""
import json
import math

import numpy as np
import pytest

from arm_analysis import report_writer


def refuse_constants(text):
    """json.loads as a strict parser (RFC 8259): NaN, Infinity and -Infinity are errors."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


REPORT = {
    "wall_s": float("nan"),
    "settings": {"current_limit": math.inf, "Ts": 0.001, "a/b~c": -math.inf},
    "step": {"joint1": {"rise_s": np.float64("nan"), "peak": np.float64(2.5), "count": np.int64(3)}},
    "peaks": [1.0, float("inf"), np.array([0.5, np.nan])],
    "pair": (1, 2),
    "ok": True, "none": None, "text": "x",
}


def test_non_finite_numbers_become_null_and_are_listed():
    text = report_writer.dumps(REPORT)
    json.dumps(report_writer.strict(REPORT), allow_nan=False)     # raises on any NaN/inf left
    data = refuse_constants(text)
    assert data["wall_s"] is None and data["settings"]["current_limit"] is None
    assert data["step"]["joint1"] == {"rise_s": None, "peak": 2.5, "count": 3}
    assert data["peaks"] == [1.0, None, [0.5, None]] and data["pair"] == [1, 2] and data["none"] is None
    assert data["non_finite"] == {"/wall_s": "nan", "/settings/current_limit": "inf", "/settings/a~1b~0c": "-inf",
                                  "/step/joint1/rise_s": "nan", "/peaks/1": "inf", "/peaks/2/1": "nan"}


def test_a_finite_report_has_no_note():
    assert "non_finite" not in refuse_constants(report_writer.dumps({"a": 1.0, "b": [2, 3]}))


def test_reading_back_restores_the_numbers():
    back = report_writer.loads(report_writer.dumps(REPORT))
    assert "non_finite" not in back
    assert math.isnan(back["wall_s"]) and back["settings"]["current_limit"] == math.inf
    assert back["settings"]["a/b~c"] == -math.inf and math.isnan(back["step"]["joint1"]["rise_s"])
    assert back["peaks"][1] == math.inf and math.isnan(back["peaks"][2][1]) and back["peaks"][2][0] == 0.5
    # Writing what was read writes the same file.
    assert report_writer.dumps(back) == report_writer.dumps(REPORT)


def test_write_puts_everything_into_the_folder_it_is_given(tmp_path):
    out = tmp_path / "analysis_1" / "nested"
    seen = []

    def plots(folder):
        seen.append(folder)
        fig = report_writer.figure(figsize=(3, 2))
        ax = fig.subplots()
        ax.plot([0, 1], [2, 3], label="curve")
        data = {}
        report_writer.save_figure(fig, folder / "f.png", data)
        assert np.array_equal(data["f.png"]["curve"][1], [2, 3])
        return data                       # names of the files written (a dict's keys) are accepted

    files = report_writer.write(REPORT, "# md\n", out, plots)
    assert seen == [out] and sorted(p.name for p in out.iterdir()) == ["f.png", "report.json", "report.md"]
    assert files == [out / "report.json", out / "report.md", out / "f.png"]
    assert (out / "report.md").read_text() == "# md\n"
    assert math.isnan(report_writer.read(out)["wall_s"]) and report_writer.read(out / "report.json")["pair"] == [1, 2]


def test_without_plots_only_the_report_is_written(tmp_path):
    report_writer.write({"a": 1}, "", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json", "report.md"]


def test_default_folder_is_the_bag_directory(tmp_path):
    (tmp_path / "run").mkdir()
    assert report_writer.default_out(tmp_path / "run") == tmp_path / "run"
    assert report_writer.default_out(tmp_path / "run" / "run_0.mcap") == tmp_path / "run"


@pytest.mark.parametrize("system", ["flex2", "rrr", "rpp"])
def test_every_system_report_module_writes_through_it(system):
    """No report module writes report.json itself (the drift this writer replaced: NaN in two of three)."""
    from arm_common.system import get
    module = get(system).load("report")
    source = open(module.__file__, encoding="utf-8").read()
    assert "report_writer.write(" in source and "report.json\").write_text" not in source
    for name in ("analyse_recording", "report_of", "markdown"):
        assert callable(getattr(module, name))


def test_the_plain_strict_copy_nulls_non_finite_numbers_at_any_depth():
    """What the sweep's summary.json, the robustness table and docs/figures.json are written through."""
    data = report_writer.null_non_finite({"a": math.nan, "b": [math.inf, 1.5], "c": {"d": -math.inf}})
    assert json.dumps(data, allow_nan=False) == '{"a": null, "b": [null, 1.5], "c": {"d": null}}'
    table = {"a": [1.0, math.nan, (2, math.inf)], 3: {"b": -math.inf, "c": "text"}}
    assert report_writer.null_non_finite(table) == {"a": [1.0, None, [2, None]], "3": {"b": None, "c": "text"}}


def test_a_report_is_replaced_whole_and_nothing_is_left_beside_it(tmp_path):
    report_writer.write({"a": 1}, "first", tmp_path)
    report_writer.write({"a": 2}, "second", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json", "report.md"]
    assert report_writer.read(tmp_path) == {"a": 2} and (tmp_path / "report.md").read_text() == "second"
    assert (tmp_path / "report.json").read_text() == '{\n  "a": 2\n}\n'      # indented, one newline at the end


def test_restoring_reaches_into_lists_and_escaped_keys():
    data = {"x": [[0, None]], "a/b": {"~": None}, "non_finite": {"/x/0/1": "-inf", "/a~1b/~0": "nan"}}
    back = report_writer.restore(data)
    assert back["x"][0][1] == -math.inf and math.isnan(back["a/b"]["~"]) and "non_finite" not in back
    assert data["non_finite"] == {"/x/0/1": "-inf", "/a~1b/~0": "nan"}       # the input stays as it was
    assert report_writer.restore({"k": 1}) == {"k": 1}


@pytest.mark.parametrize("value, text", [(0, "0"), (1, "10⁰"), (10, "10¹"), (100, "10²"), (1e-3, "10⁻³"),
                                         (-1e4, "−10⁴"), (1e12, "10¹²"), (20, ""), (-3, ""), (0.5, "")])
def test_a_symlog_tick_is_a_power_of_ten_in_plain_text(value, text):
    assert report_writer.power_of_ten(value) == text


def test_figures_are_made_without_pyplot_and_saved_with_their_data(tmp_path):
    from PIL import Image
    fig = report_writer.figure(figsize=(4, 3))
    ax = fig.subplots()
    ax.plot([0, 1, 2], [1, 10, 100], label="up")
    ax.plot([0, 2], [5, 5], label="flat")
    report_writer.symlog(ax, "y", 1.0)
    legend = report_writer.legend_beside(ax)
    assert ax.get_yscale() == "symlog" and ax.yaxis.get_major_formatter()(100, 0) == "10²"
    data = {}
    path = report_writer.save_figure(fig, tmp_path / "f.png", data)
    assert path == tmp_path / "f.png" and fig.get_layout_engine() is None
    assert set(data["f.png"]) == {"up", "flat"} and list(data["f.png"]["up"][1]) == [1, 10, 100]
    with Image.open(path) as image:
        assert image.size == (360, 270)                     # 4 × 3 in at 90 dpi
    # The legend beside the axes, its top at theirs (less the legend's border pad): it covers no curve.
    box, axes = legend.get_window_extent(), ax.get_window_extent()
    assert axes.x1 < box.x0 < axes.x1 + 0.05 * axes.width and axes.y1 - 15 < box.y1 <= axes.y1
    report_writer.save_figure(fig, tmp_path / "g.png")      # without data: the figure only
    assert (tmp_path / "g.png").is_file()


def test_a_colormap_is_matplotlibs_by_name():
    import matplotlib
    assert report_writer.colormap("viridis")(0.3) == matplotlib.colormaps["viridis"](0.3)
    assert report_writer.colormap("plasma").name == "plasma"
    with pytest.raises(KeyError):
        report_writer.colormap("no such map")
