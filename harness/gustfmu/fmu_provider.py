"""Which FMU a job uses: the one answer for the command line, ``paper``, ``sweep`` and ``gla``.

A job names its section FMU once, as an :class:`FmuChoice` (``--fmu PATH|native``, parsed
at the command line's edge by :meth:`FmuChoice.parse`):

* :attr:`FmuKind.BUILD` (no ``--fmu``): the project's pythonfmu build
  (:mod:`gustfmu.fmu_build`) at the job's default place;
* :attr:`FmuKind.NATIVE` (``native``): the native (C) FMU of each configuration
  (:func:`gustfmu.native_export.native_fmu_for`), exported once per configuration;
* :attr:`FmuKind.FILE` (a path): a user's file.

:func:`section_fmus` turns the choice into :class:`SectionFmus`, which hands out the FMU of a
configuration. One staleness rule: a project build (missing, or stamped with other sources)
is built again, any other FMU is used as it is (:func:`gustfmu.fmu_build.ensure_fmu`); a
native export is keyed by its configuration and the native sources. One cache: the user
cache (:func:`user_cache`), or a job's own folder (``paper --out``). The controller FMU of
``gla`` comes from :func:`controller_fmu`. Analyses are handed the FMU paths; besides the
commands whose product is an FMU (``build-fmu``, ``export-native``, ``export-controller``,
``cross-check``) nothing else builds or exports one.
"""

from __future__ import annotations

import enum
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gustfmu_physics.lti import StateSpace
    from gustfmu_physics.parameters import ModelOptions, SectionParameters

__all__ = ["FmuKind", "FmuChoice", "SectionFmus", "user_cache", "section_fmus", "controller_fmu"]

#: ``--fmu``'s word for the native FMU of the configuration.
NATIVE_WORD = "native"


class FmuKind(enum.Enum):
    """Where a job's section FMU comes from."""

    BUILD = "build"
    NATIVE = "native"
    FILE = "file"


@dataclass(frozen=True)
class FmuChoice:
    """A job's section FMU, as the user chose it.

    Attributes
    ----------
    kind : FmuKind
    path : Path or None
        The user's file (:attr:`FmuKind.FILE` only).
    """

    kind: FmuKind = FmuKind.BUILD
    path: Path | None = None

    def __post_init__(self) -> None:
        if (self.kind is FmuKind.FILE) != (self.path is not None):
            raise ValueError(f"an FMU choice of kind {self.kind.value!r} {'needs' if self.path is None else 'takes no'} path")

    @classmethod
    def parse(cls, text: str | Path | None) -> FmuChoice:
        """``--fmu``'s value: None (the project's build), ``native``, or the path of an FMU."""
        if text is None:
            return cls()
        if str(text) == NATIVE_WORD:
            return cls(FmuKind.NATIVE)
        return cls(FmuKind.FILE, Path(text))

    @property
    def user_file(self) -> Path | None:
        """The user's file, if it exists (the project's FMUs are made here when missing)."""
        return self.path if self.kind is FmuKind.FILE and self.path.is_file() else None  # type: ignore[union-attr]


def user_cache() -> Path:
    """The user cache: ``$XDG_CACHE_HOME/gustfmu``, default ``~/.cache/gustfmu``."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gustfmu"


@dataclass(frozen=True)
class SectionFmus:
    """The section FMU of any configuration, resolved from an :class:`FmuChoice` (picklable: Dask
    workers get it). ``fmu``: the one FMU of every configuration; ``native_folder``: else, where the
    native FMU of each configuration is exported unless it is there."""

    fmu: Path | None = None
    native_folder: Path | None = None

    def __post_init__(self) -> None:
        if (self.fmu is None) == (self.native_folder is None):
            raise ValueError("section FMUs are one FMU or a folder of native FMUs: give exactly one of them")

    @property
    def per_configuration(self) -> bool:
        """True for native FMUs, one per configuration."""
        return self.fmu is None

    def section(self, params: SectionParameters | None = None, options: ModelOptions | None = None) -> Path:
        """The FMU of the configuration ``params``, ``options`` (default the paper's)."""
        if self.fmu is not None:
            return self.fmu
        from gustfmu_physics.parameters import ModelOptions, SectionParameters

        from .native_export import native_fmu_for

        return native_fmu_for(SectionParameters() if params is None else params,
                              ModelOptions() if options is None else options, Path(self.native_folder))  # type: ignore[arg-type]


def section_fmus(choice: FmuChoice, build: Path | None = None, native_folder: Path | None = None) -> SectionFmus:
    """Resolve ``choice``: the build made (if missing or stale), or the native binary compiled, once.

    Parameters
    ----------
    choice : FmuChoice
    build : path, optional
        Where the project's build lives (default ``$GUSTFMU_FMU``, else the user cache's
        ``GustSection.fmu``).
    native_folder : path, optional
        Where the native FMUs of the configurations are exported (default the user cache's
        ``native-fmus``).

    Raises
    ------
    ValueError
        If the FMU's path holds a file that is not an FMU (it is left alone).
    """
    if choice.kind is FmuKind.NATIVE:
        from .native_export import native_binary

        native_binary()  # compiled here once, not by every worker of a sweep at the same time
        return SectionFmus(native_folder=user_cache() / "native-fmus" if native_folder is None else Path(native_folder))
    from .fmu_build import ensure_fmu

    if choice.kind is FmuKind.FILE:
        return SectionFmus(ensure_fmu(choice.path))  # type: ignore[arg-type]
    if build is None:
        build = Path(os.environ["GUSTFMU_FMU"]) if os.environ.get("GUSTFMU_FMU") else user_cache() / "GustSection.fmu"
    return SectionFmus(ensure_fmu(build))


@contextmanager
def controller_fmu(controller: StateSpace, folder: Path | None = None, summary: str = "") -> Iterator[Path]:
    """The native FMI 2.0 FMU (Linux binary) of ``controller``, exported into ``folder`` (default a
    temporary folder, removed on exit) as ``GustController.fmu``."""
    from .native_export import CONTROLLER_IDENTIFIER, export_controller

    scratch = tempfile.TemporaryDirectory(prefix="gustfmu_controller_") if folder is None else nullcontext(str(folder))
    with scratch as where:
        yield export_controller(controller, Path(where) / f"{CONTROLLER_IDENTIFIER}.fmu", platforms=("linux",),
                                summary=summary)
