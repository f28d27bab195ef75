"""The documentation page of an FMU (``documentation/index.html``), written from its interface.

One frame (``documentation.html``) serves every FMU: the variable table generated from
the interface, the stepping and feedthrough rules, the platforms. The model's own text
(what it is, its inputs and sign conventions) and its reference-result paragraph come
from the model: the section's are in ``section.html`` (:data:`SECTION_TEXT`). A back-end
adds its own summary, sections (how to load it, what is frozen) and platforms.
"""

from __future__ import annotations

import html
from pathlib import Path

from .interface import FmuInterface, Variable

__all__ = ["SECTION_TEXT", "documentation_page"]

_TEMPLATE = Path(__file__).with_name("documentation.html")
#: The section's model text and reference-result paragraph (HTML), from ``section.html``.
SECTION_TEXT: tuple[str, str] = tuple(  # type: ignore[assignment]
    part.strip() for part in Path(__file__).with_name("section.html").read_text().split("<!-- reference -->")
)


def _start(v: Variable) -> str:
    if v.start is None:
        return ""
    if v.type == "Boolean":
        return "true" if v.start else "false"
    return f"{v.start:.10g}"


def _row(v: Variable) -> str:
    depends = "" if v.depends_on is None else (", ".join(v.depends_on) or "none")
    cells = [f"<code>{html.escape(v.name)}</code>", v.causality, v.variability, html.escape(v.unit or v.type),
             _start(v), html.escape(depends), html.escape(v.description)]
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def documentation_page(
    interface: FmuInterface, summary: str, sections: dict[str, str], platforms: str, model_identifier: str,
    model_text: tuple[str, str] = SECTION_TEXT,
) -> str:
    """The HTML page.

    Parameters
    ----------
    interface : FmuInterface
    summary : str
        The back-end's opening paragraph (HTML).
    sections : dict
        Title -> HTML body of the back-end's own sections.
    platforms : str
        The platforms the FMU has binaries for, and what they need (HTML).
    model_identifier : str
        Names the reference files.
    model_text : (str, str)
        The model's description and its reference-result paragraph (HTML; default the
        section's, :data:`SECTION_TEXT`).
    """
    extra = "\n".join(f"<h2>{html.escape(title)}</h2>\n{body}" for title, body in sections.items())
    page = _TEMPLATE.read_text()
    for key, value in {
        "{{MODEL_TEXT}}": model_text[0],
        "{{REFERENCE_TEXT}}": model_text[1],
        "{{VARIABLES}}": "\n".join(_row(v) for v in interface.variables),
        "{{BACKEND_SUMMARY}}": summary,
        "{{BACKEND_SECTIONS}}": extra,
        "{{PLATFORMS}}": platforms,
        "{{MODEL}}": html.escape(model_identifier),
    }.items():
        page = page.replace(key, value)
    return page
