"""An FMU file checked before a host loads it: every defect is one line naming the file.

:func:`read_fmu_description` is the one way the harness reads an FMU's model description:
a regular file (:mod:`gustfmu.input_files`), a zip archive that is whole, that unpacks to
no more than ``ANALYSIS_LIMITS["fmu_expansion"]`` times its size (a zip bomb is refused
before anything is unpacked), with a ``modelDescription.xml`` that is XML, of FMI 2.0 or 3.0,
for co-simulation. :func:`extract_fmu` unpacks it under the same cap and checks that the
binary of this platform is there under the model identifier's name (and, for a pythonfmu
FMU, the resources its binary cannot start without: it crashes the process otherwise).
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path
from typing import Any

import fmpy
from fmpy import read_model_description
from lxml import etree

from gustfmu_physics.parameters import ANALYSIS_LIMITS

from .input_files import open_input

__all__ = ["FmuFileError", "MIN_UNPACKED_ALLOWED", "read_fmu_description", "extract_fmu"]

#: Every FMU may unpack to this much, whatever its compression ratio [bytes].
MIN_UNPACKED_ALLOWED = 100 * 2**20


class FmuFileError(ValueError):
    """A file that cannot be used as an FMU; the message names the file and the defect."""


def _members(path: Path, what: str) -> list[zipfile.ZipInfo]:
    """The archive's members, if it is a whole zip within the unpacking cap."""
    with open_input(path, what) as handle:
        size = os.fstat(handle.fileno()).st_size
        try:
            with zipfile.ZipFile(handle) as archive:
                members = archive.infolist()
        except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError, EOFError) as exc:
            raise FmuFileError(f"{path}: {what} is not an FMU: not a zip archive, or a truncated one ({exc})") from None
    if "modelDescription.xml" not in {m.filename for m in members}:
        raise FmuFileError(f"{path}: {what} is not an FMU: the archive has no modelDescription.xml")
    unpacked = sum(m.file_size for m in members)
    ratio = ANALYSIS_LIMITS["fmu_expansion"][1]
    if unpacked > max(ratio * size, MIN_UNPACKED_ALLOWED):
        raise FmuFileError(f"{path}: {what} would unpack to {unpacked / 2**20:.0f} MiB, {unpacked / max(size, 1):.0f} "
                           f"times its size; at most {ratio:g} times (or {MIN_UNPACKED_ALLOWED // 2**20} MiB) is allowed")
    return members


def read_fmu_description(path: str | Path, what: str = "the FMU") -> Any:
    """The model description (fmpy's) of the FMU ``path``, checked (module notes).

    Parameters
    ----------
    path : path
    what : str
        What the file is, for the messages (for example ``"--fmu"``).

    Raises
    ------
    FmuFileError
        One line naming the file and the defect.
    """
    path = Path(path)
    _members(path, what)
    with zipfile.ZipFile(path) as archive:
        xml = archive.read("modelDescription.xml")
    try:
        root = etree.fromstring(xml, etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as exc:
        raise FmuFileError(f"{path}: {what} has a modelDescription.xml that is not XML ({exc})") from None
    version = root.get("fmiVersion") or ""
    if version != "2.0" and not version.startswith("3."):
        raise FmuFileError(f"{path}: {what} is of FMI version {version or '(none given)'}; "
                           "FMI 2.0 and 3.0 co-simulation FMUs are supported")
    try:
        description = read_model_description(str(path))
    except Exception as exc:  # fmpy's schema validation and parsing: its messages, its exception types
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise FmuFileError(f"{path}: {what} has an invalid model description ({first})") from None
    if description.coSimulation is None:
        raise FmuFileError(f"{path}: {what} is not a co-simulation FMU (model exchange only)")
    return description


def extract_fmu(path: str | Path, folder: str | Path, description: Any, what: str = "the FMU") -> Path:
    """Unpack the FMU ``path`` (of model description ``description``) into ``folder``; check its binary.

    Raises
    ------
    FmuFileError
        An archive beyond the unpacking cap, no binary of this platform under the model
        identifier's name, or a pythonfmu FMU without its resources.
    """
    path, folder = Path(path), Path(folder)
    _members(path, what)
    with zipfile.ZipFile(path) as archive:  # extractall keeps every member inside the folder
        archive.extractall(folder)
    platform = fmpy.platform if description.fmiVersion == "2.0" else fmpy.platform_tuple
    identifier = description.coSimulation.modelIdentifier
    binary = folder / "binaries" / platform / f"{identifier}{fmpy.sharedLibraryExtension}"
    if not binary.is_file():
        present = sorted(str(p.relative_to(folder)) for p in (folder / "binaries").glob("*/*") if p.is_file())
        raise FmuFileError(f"{path}: {what} has no binary binaries/{platform}/{binary.name} (its model identifier is "
                           f"{identifier!r}); it has {', '.join(present) or 'no binaries'}")
    if (description.generationTool or "").startswith("PythonFMU") and not (folder / "resources" / "slavemodule.txt").is_file():
        raise FmuFileError(f"{path}: {what} is a pythonfmu FMU without resources/slavemodule.txt: its binary cannot "
                           "start without its resources")
    return folder
