"""Parse command-line style settings (``NAME=VALUE``, ``NAME=START:STOP:STEP``) into parameters."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from gustfmu_physics.parameters import (
    GUST_PARAMETER_INFO,
    PARAMETER_INFO,
    GustParameters,
    SectionParameters,
    check_limit,
)

__all__ = ["ALL_PARAMETER_NAMES", "parse_number", "parse_settings", "apply_settings", "parse_sweep"]

#: Every name ``--set`` accepts: the section/flow parameters, then the gust's.
ALL_PARAMETER_NAMES: tuple[str, ...] = tuple(PARAMETER_INFO) + tuple(GUST_PARAMETER_INFO)


def _check_name(name: str) -> None:
    if name not in ALL_PARAMETER_NAMES:
        raise ValueError(f"unknown parameter {name!r}; valid names: {', '.join(ALL_PARAMETER_NAMES)}")


def parse_number(name: str, text: str) -> float:
    """``text`` as a number; Python's digit separators (``1_0``) are not numbers here."""
    try:
        if "_" in text:
            raise ValueError
        return float(text)
    except ValueError:
        raise ValueError(f"`{name}`: {text!r} is not a number") from None


def parse_settings(items: Iterable[str], known_names: bool = True) -> dict[str, float]:
    """``["U=30", "omega_beta=50"]`` -> ``{"U": 30.0, "omega_beta": 50.0}``.

    ``known_names=False`` accepts any name (the parameters of an FMU the project does not
    know; the FMU session checks them).

    Raises
    ------
    ValueError
        For an item without ``=``, an unknown name (the message lists the valid ones)
        or a value that is not a number.

    Examples
    --------
    >>> parse_settings(["U=30", "L=500"])
    {'U': 30.0, 'L': 500.0}
    """
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise ValueError(f"setting {item!r} is not of the form NAME=VALUE")
        if known_names:
            _check_name(name)
        out[name] = parse_number(name, value.strip())
    return out


def apply_settings(
    settings: dict[str, float],
    params: SectionParameters | None = None,
    gust: GustParameters | None = None,
) -> tuple[SectionParameters, GustParameters]:
    """Apply parsed settings to the section and gust parameters (validated)."""
    params = SectionParameters() if params is None else params
    gust = GustParameters() if gust is None else gust
    section = {k: v for k, v in settings.items() if k in PARAMETER_INFO}
    gust_changes = {k: v for k, v in settings.items() if k in GUST_PARAMETER_INFO}
    return params.replace(**section), gust.replace(**gust_changes)


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``"omega_beta=5:120:5"`` -> ``("omega_beta", array([5, 10, ..., 120]))`` (STOP included).

    Examples
    --------
    >>> name, values = parse_sweep("omega_beta=5:20:5")
    >>> name, values.tolist()
    ('omega_beta', [5.0, 10.0, 15.0, 20.0])
    """
    name, sep, spec = text.partition("=")
    name = name.strip()
    parts = spec.split(":")
    if not sep or len(parts) != 3:
        raise ValueError(f"sweep {text!r} is not of the form NAME=START:STOP:STEP")
    _check_name(name)
    start, stop, step = (parse_number(name, part) for part in parts)
    for label, value in (("START", start), ("STOP", stop)):
        if not np.isfinite(value):
            raise ValueError(f"sweep of `{name}`: {label} = {value!r} must be finite")
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"sweep of `{name}`: STEP = {step!r} must be finite and > 0")
    if not stop >= start:
        raise ValueError(f"sweep of `{name}`: STOP = {stop!r} must be >= START = {start!r}")
    points = float(np.floor((stop - start) / step + 1e-9) + 1)
    count = int(check_limit("flutter_sweep_points", points, "--sweep points"))
    return name, start + step * np.arange(count)
