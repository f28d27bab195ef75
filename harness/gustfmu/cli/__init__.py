"""The ``gustfmu`` command line: worst-case gust loads of a typical section with a control surface, through FMUs.

Every subcommand prints plain text by default and, with ``--json``, one JSON object
whose keys are stable (regression scripts parse them). Bad arguments exit with
status 2 and a one-line message on stderr; a failed self-check exits with status 1.

One module per command group (:mod:`.stability`, :mod:`.study`, :mod:`.fmus`,
:mod:`.loads`, :mod:`.gla`, :mod:`.worst_case`, :mod:`.jobs`), imported when one of its
commands runs; the parser (:mod:`.parser`) is built from constants alone, so that
``gustfmu --help`` loads neither scipy, the model nor fmpy. The commands parse, call an
analysis and print its result.
"""

from __future__ import annotations

from .common import UsageError
from .main import main
from .parser import build_parser

__all__ = ["main", "build_parser", "UsageError"]
