"""Where the program's own files are: shipped inside the installed package, read through
`importlib.resources`.

`scenes/` and `web_assets/` sit at the top of the repository, where users look for them; packaging
(`setup.py`) maps them into the package as `floatgs/scenes` and `floatgs/web_assets`. Run from a
source checkout (the repository's `pyproject.toml` beside the package), they are read where they are.
A user's own files are always given by path.
"""

from __future__ import annotations

from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parent.parent
TOP_LEVEL_DATA = ("scenes", "web_assets")


def data_dir(name: str) -> Path:
    """The directory of shipped data `name` ("scenes" or "web_assets")."""
    if name not in TOP_LEVEL_DATA:
        raise ValueError(f"data: unknown data directory {name!r}; known: {', '.join(TOP_LEVEL_DATA)}")
    if (_CHECKOUT / "pyproject.toml").is_file() and (_CHECKOUT / name).is_dir():
        return _CHECKOUT / name
    return _on_disk(files("floatgs") / name)


def package_file(package: str, name: str) -> Path:
    """The file `name` shipped inside the package `package` (e.g. "floatgs.airframe")."""
    return _on_disk(files(package) / name)


def _on_disk(resource: Traversable) -> Path:
    """A shipped resource as a file-system path (the package is installed as files, never zipped)."""
    if not isinstance(resource, Path):
        raise RuntimeError(f"floatgs must be installed as files on disk; {resource} is inside an archive")
    return resource
