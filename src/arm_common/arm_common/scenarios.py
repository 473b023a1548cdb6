"""Scenario files: a named set of settings (`--set key=value` overrides them) and the analysis window."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
import sys
from pathlib import Path

import yaml

from arm_common.paths import package_data_dirs


def package_scenario_dirs(package: str) -> list[Path]:
    """A package's `scenarios/` folders (arm_common.paths.package_data_dirs)."""
    return package_data_dirs(package, "scenarios")


def scenario_dirs() -> list[Path]:
    """Every registered system's scenario folders (arm_common.system)."""
    from arm_common import system
    dirs = []
    warn = lambda line: print(f"warning: {line}; its scenarios are left out", file=sys.stderr)
    for package in dict.fromkeys(s.scenarios for s in system.loadable(warn).values()):
        dirs += [d for d in package_scenario_dirs(package) if d not in dirs]
    return dirs


@dataclass
class Scenario:
    name: str
    system: str
    description: str
    settings: dict
    window: tuple[float, float]
    source: Path | None = None
    overrides: dict = field(default_factory=dict)

    def with_overrides(self, overrides: dict) -> "Scenario":
        """Settings beyond the file's (any parameter of the system's nodes) are checked by its stack."""
        merged = {**self.settings, **overrides}
        return Scenario(self.name, self.system, self.description, merged, self.window, self.source,
                        {**self.overrides, **overrides})


def parse_value(text: str):
    """A `--set` value: a YAML 1.1 scalar (1.0e-3, 20, true, pd_ff, .inf). YAML 1.1 reads a number in exponent
    form only with a dot in its mantissa: 1e-3 is the string '1e-3' (arm_bringup.sweep writes 1.0e-3)."""
    return yaml.safe_load(text)


def parse_sets(pairs: list[str]) -> dict:
    """`--set key=value` pairs as settings (split at the first '='; ValueError for a pair without one)."""
    out = {}
    for pair in pairs:
        if "=" not in pair:
            raise ValueError(f"--set expects key=value, got {pair!r}")
        key, text = pair.split("=", 1)
        out[key.strip()] = parse_value(text)
    return out


def load(name_or_path: str) -> Scenario:
    path = Path(name_or_path)
    if not path.is_file():
        for d in scenario_dirs():
            if (d / f"{name_or_path}.yaml").is_file():
                path = d / f"{name_or_path}.yaml"
                break
        else:
            raise FileNotFoundError(f"no scenario {name_or_path!r}; try `arm list`")
    data = yaml.safe_load(path.read_text())
    window = tuple(float(v) for v in data.get("window", (0.0, math.inf)))
    return Scenario(data["name"], data["system"], data.get("description", ""), dict(data["settings"]),
                    window, path)


def available() -> list[Scenario]:
    seen, out = set(), []
    for d in scenario_dirs():
        for f in sorted(d.glob("*.yaml")):
            if f.stem not in seen:
                seen.add(f.stem)
                out.append(load(str(f)))
    return out
