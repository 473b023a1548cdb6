"""The arms this package knows by name, beside any URDF file a user gives: our own three (urdf/flex1.urdf,
flex2.urdf, rrr.urdf in this package) and the Franka Panda of the example-robot-data wheel (an optional install)
with motors of our choosing, rigid (`panda`) or series-elastic (`panda-elastic`)."""
from __future__ import annotations

from pathlib import Path

from arm_common.paths import package_data_dirs
from arm_urdf import panda
from arm_urdf.description import Description, load
from arm_urdf.errors import UrdfError
from arm_urdf.meshes import package_candidates

OWN = ("flex1", "flex2", "rrr")
PANDAS = {"panda": False, "panda-elastic": True}
NAMES = OWN + tuple(PANDAS)
ALLOWED = f"a URDF file, package://PACKAGE/PATH, or one of {', '.join(NAMES)}"


def own_file(name: str) -> Path:
    """urdf/NAME.urdf of this package (source tree or install)."""
    for folder in package_data_dirs("arm_urdf", "urdf"):
        if (folder / f"{name}.urdf").is_file():
            return folder / f"{name}.urdf"
    raise FileNotFoundError(f"arm_urdf's urdf/{name}.urdf is not installed")


def file_of(spec: str) -> Path:
    """The file a `urdf` setting names (a path, or package://PACKAGE/PATH); UrdfError when there is none."""
    if spec.startswith("package://"):
        package, _, rest = spec[len("package://"):].partition("/")
        places = package_candidates(package, rest, None, ())
        found = next((p for p in places if p.is_file()), None)
        if found is None:
            raise UrdfError(spec, "urdf", f"no file found for it (looked at {len(places)} places)", ALLOWED)
        return found
    path = Path(spec).expanduser()
    if not path.is_file():
        raise UrdfError(spec, "urdf", "no such file", ALLOWED)
    return path


def description(spec: str, check_meshes: bool = True) -> Description:
    """The description a `urdf` setting names: a built-in arm, or a file."""
    if not spec:
        raise UrdfError(None, "urdf", "empty", ALLOWED)
    if spec in OWN:
        return load(own_file(spec), check_meshes=check_meshes)
    if spec in PANDAS:
        try:
            return panda.panda_description(PANDAS[spec], check_meshes=check_meshes)
        except FileNotFoundError as err:
            raise UrdfError(spec, "urdf", str(err), "the extra installed: ./arm install panda") from None
    return load(file_of(spec), check_meshes=check_meshes)


def text(spec: str) -> str:
    """The URDF text of a `urdf` setting, as the arm is modelled (a Panda with its transmissions added): what
    /robot_description carries."""
    if spec in PANDAS:
        return panda.panda_text(PANDAS[spec])
    return (own_file(spec) if spec in OWN else file_of(spec)).read_text(encoding="utf-8")



