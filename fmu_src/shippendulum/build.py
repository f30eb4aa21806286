"""Build the project's FMUs into ``build/`` (``shippendulum build``)."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
FMU_SOURCES = PACKAGE_DIR / "fmus"
#: FMU name -> wrapper script (one folder per FMU)
FMUS = {name: FMU_SOURCES / name / f"{name}.py"
        for name in ("ShipPendulum", "ShipMotion", "PDController", "StateFeedback")}


def build_fmu(name: str, dest: Path | str = "build") -> Path:
    """Build one FMU, carrying its own copy of the package in ``resources/``.

    Parameters
    ----------
    name : key of :data:`FMUS`
    dest : output folder (created if missing)

    Returns
    -------
    Path of the written ``.fmu``.
    """
    from pythonfmu import FmuBuilder

    if name not in FMUS:
        raise KeyError(f"unknown FMU {name!r}; known: {sorted(FMUS)}")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="shippendulum_build_") as tmp:
        # a clean copy of the package: no caches, no FMU wrapper or C sources, no
        # comparison models (the validation runs outside the FMU)
        pkg = Path(tmp) / "shippendulum"
        shutil.copytree(PACKAGE_DIR, pkg, ignore=shutil.ignore_patterns(
            "__pycache__", "fmus", "ccore", "validation", "*.egg-info"))
        return Path(
            FmuBuilder.build_FMU(
                FMUS[name],
                dest=dest / f"{name}.fmu",
                project_files=[pkg],
                canGetAndSetFMUstate=True,
                canSerializeFMUstate=True,
            )
        )


def build_all(dest: Path | str = "build") -> list[Path]:
    """Build every FMU of :data:`FMUS` into ``dest``."""
    return [build_fmu(name, dest) for name in FMUS]
