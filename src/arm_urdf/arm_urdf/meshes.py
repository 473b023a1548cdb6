"""Where a URDF's mesh file is: ``package://PKG/REST``, ``file://PATH``, or a path relative to the URDF.

``package://PKG/REST`` is looked up, in this order, as ROOT/PKG/REST for every ROOT of the caller's
`package_roots` (a folder that holds packages), then PREFIX/share/PKG/REST for every PREFIX of
``AMENT_PREFIX_PATH`` (an installed ROS package), then ANCESTOR/REST for the nearest folder above the URDF
that is named PKG (a URDF read from inside its own package's source tree).
"""
from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import unquote, urlparse

from arm_urdf.errors import UrdfError

ALLOWED = "package://PKG/PATH found under a package root or AMENT_PREFIX_PATH, file://PATH, or a path " \
          "relative to the URDF"


def package_candidates(package: str, rest: str, urdf_dir: Path | None, package_roots) -> list[Path]:
    """Every place ``package://package/rest`` may be, in the order of the module docstring."""
    places = [Path(root) / package / rest for root in package_roots]
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    places += [Path(prefix) / "share" / package / rest for prefix in prefixes]
    if urdf_dir is not None:
        places += [folder / rest for folder in (urdf_dir, *urdf_dir.parents) if folder.name == package][:1]
    return places


def resolve(uri: str, urdf_dir: Path | None, package_roots, path, field: str) -> Path:
    """The existing file that `uri` names; UrdfError (naming `field` of the URDF `path`) when there is none."""
    parsed = urlparse(uri)
    if parsed.scheme == "package":
        places = package_candidates(parsed.netloc, parsed.path.lstrip("/"), urdf_dir, package_roots)
    elif parsed.scheme == "file":
        places = [Path(unquote(parsed.netloc + parsed.path))]
    elif parsed.scheme == "":
        places = [(urdf_dir or Path.cwd()) / uri]
    else:
        raise UrdfError(path, field, f"{uri!r} has the scheme {parsed.scheme!r}", ALLOWED)
    for place in places:
        if place.is_file():
            return place
    raise UrdfError(path, field, f"mesh {uri!r} not found (looked at {len(places)} places)", ALLOWED)
