"""The one writer of every system's report: report.json, report.md and the figures, into a folder it is given.

report.json is strict JSON (RFC 8259 has no NaN or Infinity; `json.loads` of other languages refuses them).
A non-finite number is written as null, and the report's "non_finite" entry maps the JSON Pointer (RFC 6901)
of each such field to what it was ("nan", "inf", "-inf"): a time the response never reached, an unlimited
current, a wall time a truncated run never reported. `loads`/`read` put the numbers back.

Figures are matplotlib `Figure`s made without pyplot, so writing a report changes no backend or global state
(a notebook keeps its own). `save_figure` keeps the data behind every curve, for the tests.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

NON_FINITE = "non_finite"
_WORDS = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def _word(x: float) -> str:
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _escape(key) -> str:
    return str(key).replace("~", "~0").replace("/", "~1")


def _unescape(token: str) -> str:
    return token.replace("~1", "/").replace("~0", "~")


def strict(report: dict) -> dict:
    """A copy that strict JSON can hold: non-finite floats → None, listed under "non_finite"; numpy
    scalars and arrays → Python numbers and lists; tuples → lists."""
    found: dict[str, str] = {}

    def clean(value, pointer: str):
        if isinstance(value, dict):
            return {str(k): clean(v, f"{pointer}/{_escape(k)}") for k, v in value.items()}
        if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):   # numpy array or scalar
            value = value.tolist()
        if isinstance(value, (list, tuple)):
            return [clean(v, f"{pointer}/{i}") for i, v in enumerate(value)]
        if isinstance(value, float) and not math.isfinite(value):
            found[pointer] = _word(value)
            return None
        return value

    out = clean({k: v for k, v in report.items() if k != NON_FINITE}, "")
    if found:
        out[NON_FINITE] = found
    return out


def null_non_finite(value):
    """A copy that strict JSON can hold, the plain way: non-finite floats → None (no record of what they were:
    for tables whose readers take null as "not measured"); keys → str, tuples → lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): null_non_finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [null_non_finite(v) for v in value]
    return value


def dumps(report: dict) -> str:
    """report.json's text."""
    return json.dumps(strict(report), indent=2, allow_nan=False)


def restore(data: dict) -> dict:
    """The report a strict copy was made from: the "non_finite" fields get their numbers back."""
    data = dict(data)
    for pointer, word in data.pop(NON_FINITE, {}).items():
        *parents, last = [_unescape(t) for t in pointer.split("/")[1:]]
        node = data
        for token in parents:
            node = node[int(token)] if isinstance(node, list) else node[token]
        if isinstance(node, list):
            node[int(last)] = _WORDS[word]
        else:
            node[last] = _WORDS[word]
    return data


def loads(text: str) -> dict:
    return restore(json.loads(text))


def read(path) -> dict:
    """A report.json (the file, or the folder that holds it), with its non-finite numbers restored."""
    path = Path(path)
    return loads((path / "report.json" if path.is_dir() else path).read_text())


def default_out(source_path) -> Path:
    """Where a run's own report goes: its bag directory (beside a bare .mcap: the file's folder)."""
    path = Path(source_path)
    return path if path.is_dir() else path.parent


def _replace(path: Path, text: str) -> None:
    """Write whole or not at all: a reader (or a kill) never sees half a report."""
    part = path.with_name(path.name + ".part")
    part.write_text(text, encoding="utf-8")
    os.replace(part, path)


def write(report: dict, markdown: str, out, plots=None) -> list[Path]:
    """report.json, report.md and, when `plots` (out_dir -> the files it wrote) is given, the figures, into
    `out` (created). Returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _replace(out / "report.json", dumps(report) + "\n")
    _replace(out / "report.md", markdown)
    files = [out / "report.json", out / "report.md"]
    if plots is not None:
        files += [out / Path(f).name for f in plots(out)]   # the files, or their names
    return files


# -- figures --------------------------------------------------------------------------------------------
def figure(**kwargs):
    """A matplotlib Figure on the Agg canvas, without pyplot."""
    from matplotlib.figure import Figure
    return Figure(**kwargs)


def colormap(name: str):
    import matplotlib
    return matplotlib.colormaps[name]


def legend_beside(ax):
    """The legend to the right of the axes: it covers no curve, and no placement search runs (matplotlib's
    default, "best", tests every curve's points against each candidate box: a sixth of a flex2 report's
    drawing)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def power_of_ten(value: float, _position=None) -> str:
    """A symlog tick in plain text: 10ⁿ, −10ⁿ or 0 (blank between powers)."""
    if value == 0:
        return "0"
    exponent = round(math.log10(abs(value)))
    if not math.isclose(abs(value), 10.0 ** exponent):
        return ""
    return ("−" if value < 0 else "") + "10" + str(exponent).translate(_SUPERSCRIPT)


def symlog(ax, which: str, linthresh: float) -> None:
    """A symmetric log scale on `ax`'s "x" or "y" axis, its ticks labelled 10ⁿ in plain text: matplotlib's
    own labels are mathtext, whose parser took a fifth of a flex2 report's figures."""
    from matplotlib.ticker import FuncFormatter
    getattr(ax, f"set_{which}scale")("symlog", linthresh=linthresh)
    getattr(ax, f"{which}axis").set_major_formatter(FuncFormatter(power_of_ten))


def save_figure(fig, path: Path, data: dict | None = None) -> Path:
    """Save the figure; into `data[file name]`, the data behind every curve ({label: (x, y)})."""
    if data is not None:
        data[path.name] = {line.get_label(): (line.get_xdata(), line.get_ydata())
                           for ax in fig.axes for line in ax.get_lines()}
    fig.tight_layout()
    # tight_layout leaves a placeholder layout engine, for which savefig draws the figure once more before
    # drawing it: the layout is final here.
    fig.set_layout_engine(None)
    fig.savefig(path, dpi=90)
    return path
