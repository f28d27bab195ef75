"""Which FMU a job uses: the one answer for the command line, ``paper``, ``sweep`` and ``gla``.

A job names its section FMU once, as an :class:`FmuChoice` (``--fmu PATH|native``, parsed
at the command line's edge by :meth:`FmuChoice.parse`):

* :attr:`FmuKind.BUILD` (no ``--fmu``): the project's pythonfmu build
  (:mod:`gustfmu.fmu_build`) at the job's default place; a job with freeplay
  (``section_fmus(..., freeplay=True)``: ``lco``, ``loads --direct --set beta_freeplay=RAD``)
  gets the native freeplay FMU of each configuration instead, exported once (the same answer to
  1e-9, some 25 times cheaper a step);
* :attr:`FmuKind.NATIVE` (``native``): the native (C) FMU of each configuration
  (:func:`gustfmu.native_export.native_fmu_for`), exported once per configuration;
* :attr:`FmuKind.FILE` (a path): a user's file.

:func:`section_fmus` turns the choice into :class:`SectionFmus`, which hands out the FMU of a
configuration, and :func:`linear_reference` the linear section (no freeplay) of a section FMU
with freeplay (the reference a nonlinear worst case is designed on). One staleness rule: a project build (missing, or stamped with other sources)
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

__all__ = ["SECTION_MODELS", "FmuKind", "FmuChoice", "SectionFmus", "user_cache", "section_fmus", "check_section_fmu",
           "linear_reference", "controller_fmu"]

#: ``--fmu``'s word for the native FMU of the configuration.
NATIVE_WORD = "native"

#: The model identifiers of the section's FMUs (pythonfmu and native).
SECTION_MODELS = ("GustSection", "GustSectionNative")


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

    def section(self, params: SectionParameters | None = None, options: ModelOptions | None = None,
                beta_freeplay: float = 0.0) -> Path:
        """The FMU of the configuration ``params``, ``options`` (default the paper's) and the freeplay
        half-width ``beta_freeplay`` [rad]: the one FMU (which takes ``beta_freeplay`` as a start
        value, if it has it), or the native FMU with that freeplay frozen in."""
        if self.fmu is not None:
            return self.fmu
        from gustfmu_physics.parameters import ModelOptions, SectionParameters

        from .native_export import native_fmu_for

        return native_fmu_for(SectionParameters() if params is None else params,
                              ModelOptions() if options is None else options, Path(self.native_folder),  # type: ignore[arg-type]
                              beta_freeplay)


def section_fmus(choice: FmuChoice, build: Path | None = None, native_folder: Path | None = None,
                 freeplay: bool = False) -> SectionFmus:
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
    freeplay : bool
        The job runs the section with freeplay: without ``--fmu`` (:attr:`FmuKind.BUILD`) it gets
        the native freeplay FMUs (:meth:`SectionFmus.section` with ``beta_freeplay``), not the
        pythonfmu build.

    Raises
    ------
    ValueError
        If the FMU's path holds a file that is not an FMU (it is left alone), or nothing (a user's
        path is never built into: only the project's own places are).
    """
    if choice.kind is FmuKind.NATIVE or (choice.kind is FmuKind.BUILD and freeplay):
        from .native_export import native_binary

        native_binary()  # compiled here once, not by every worker of a sweep at the same time
        return SectionFmus(native_folder=user_cache() / "native-fmus" if native_folder is None else Path(native_folder))
    from .fmu_build import ensure_fmu

    if choice.kind is FmuKind.FILE:
        if not os.path.lexists(choice.path):  # type: ignore[arg-type]  # a user's path: never built into
            raise ValueError(f"--fmu {choice.path}: no such file; give an FMU, {NATIVE_WORD!r}, or no --fmu (the "
                             "project's build)")
        return SectionFmus(ensure_fmu(choice.path))  # type: ignore[arg-type]
    if build is None:
        build = Path(os.environ["GUSTFMU_FMU"]) if os.environ.get("GUSTFMU_FMU") else user_cache() / "GustSection.fmu"
    return SectionFmus(ensure_fmu(build))


def check_section_fmu(fmu: str | Path, command: str) -> Path:
    """``fmu`` if it is one of the section's FMUs (:data:`SECTION_MODELS`), checked by :mod:`gustfmu.fmu_file`.

    For a job that sets the section's parameters in the FMU (``sweep``) on workers: any other
    FMU, or one that cannot be loaded, is one line naming ``--fmu`` and the file, before any work
    (each of its cases failed before, and the job ended with exit status 0). The FMU is loaded and
    instantiated once here (:class:`gustfmu.fmu_run.FmuSession`: every check of :mod:`gustfmu.fmu_file`).
    """
    from .fmu_file import read_fmu_description
    from .fmu_run import FmuSession

    FmuSession(fmu, outputs=()).close()
    identifier = read_fmu_description(fmu, "--fmu").coSimulation.modelIdentifier
    if identifier not in SECTION_MODELS:
        raise ValueError(f"{fmu}: --fmu is an FMU of the model {identifier!r}, not of the section "
                         f"({' or '.join(SECTION_MODELS)}), whose parameters {command} sets")
    return Path(fmu)


def linear_reference(fmu: str | Path, start_values: dict[str, float]) -> tuple[Path, dict[str, float]] | None:
    """The linear section of a section FMU with freeplay: the same configuration, ``beta_freeplay`` = 0.

    Parameters
    ----------
    fmu : path
    start_values : dict
        The parameters the job sets in ``fmu`` (they win over the FMU's own start values).

    Returns
    -------
    tuple of (Path, dict) or None
        The FMU and start values of the linear section: for the pythonfmu FMU the same FMU with
        ``beta_freeplay`` = 0; for the native freeplay FMU (its configuration constants) the native
        FMU of the same configuration without freeplay, exported once into the user cache. None
        for any other FMU, and for a section FMU without freeplay.
    """
    from gustfmu_contract.section import model_options
    from gustfmu_physics.parameters import SectionParameters

    from .configuration import FREEPLAY_NAME
    from .fmu_file import read_fmu_description

    md = read_fmu_description(fmu, "--fmu")
    variables = {v.name: v for v in md.modelVariables}
    freeplay = variables.get(FREEPLAY_NAME)
    if md.coSimulation is None or md.coSimulation.modelIdentifier not in SECTION_MODELS or freeplay is None:
        return None
    if float(start_values.get(FREEPLAY_NAME, freeplay.start or 0.0)) == 0.0:
        return None
    if freeplay.variability != "constant":
        return Path(fmu), {**start_values, FREEPLAY_NAME: 0.0}
    from .native_export import native_fmu_for

    values = {name: (v.start == "true") if v.type == "Boolean" else float(v.start)
              for name, v in variables.items() if v.variability == "constant" and v.start is not None}
    params = SectionParameters(**{name: values[name] for name in SectionParameters().as_dict()})
    options = model_options(values["hinge_gust_moment"], values["printed_gust_moment_sign"])
    return native_fmu_for(params, options, user_cache() / "native-fmus"), {}


@contextmanager
def controller_fmu(controller: StateSpace, folder: Path | None = None, summary: str = "") -> Iterator[Path]:
    """The native FMI 2.0 FMU (Linux binary) of ``controller``, exported into ``folder`` (default a
    temporary folder, removed on exit) as ``GustController.fmu``."""
    from .native_export import CONTROLLER_IDENTIFIER, export_controller

    scratch = tempfile.TemporaryDirectory(prefix="gustfmu_controller_") if folder is None else nullcontext(str(folder))
    with scratch as where:
        yield export_controller(controller, Path(where) / f"{CONTROLLER_IDENTIFIER}.fmu", platforms=("linux",),
                                summary=summary)
