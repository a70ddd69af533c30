"""Where the shipped data live: the MJCF hull and the charts, in every kind of install.

The data sit in the repository's top-level ``models/`` folder (``models/th_b050r/``: the
MJCF hull and the README of its parameters; ``models/charts/luxi/``: the GeoJSON layers,
their README and licences). ``auvsim/models`` is a symbolic link to that folder, and
``pyproject.toml`` declares ``models/**/*`` as package data of ``auvsim``, so a wheel
(``pip install .``, ``pip wheel .``) carries real copies under ``auvsim/models/``. One
lookup therefore serves the source checkout, the editable install and the wheel install:
the ``models`` folder next to this file. Only when that is not a directory (a checkout made
with ``core.symlinks=false`` turns the link into a small text file) does the lookup fall
back to the top-level ``models/`` of the checkout.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["data_file", "models_dir"]


def models_dir() -> Path:
    """The folder that holds ``th_b050r/`` and ``charts/`` (a real directory on disk).

    Raises:
        FileNotFoundError: neither the packaged ``auvsim/models`` nor a checkout's
            ``models/`` exists (a broken install); the message names both places looked at.
    """
    packaged = Path(str(resources.files("auvsim") / "models"))
    if packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parents[1] / "models"
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(
        f"auvsim's model files are missing: looked in {packaged} (installed package data) "
        f"and {checkout} (source checkout); reinstall auvsim"
    )


def data_file(name: str) -> Path:
    """A data file a config names (``scenario.current.gridded.file``,
    ``scenario.long_range.file``), in every kind of install.

    An absolute path, or a relative one that exists from the working directory, is used as
    given; otherwise a path under ``models/`` (how the shipped scenarios name their files) is
    looked up in :func:`models_dir`, so it is found in a wheel install run from any
    directory. Anything else is returned as given, for the caller's "does not exist" error.
    """
    p = Path(name).expanduser()
    if p.is_absolute() or p.exists():
        return p
    parts = p.parts
    if parts and parts[0] == "models":
        return models_dir().joinpath(*parts[1:])
    return p
