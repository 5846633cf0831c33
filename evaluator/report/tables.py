"""Plain tables rendered as Markdown and as LaTeX ``tabular``, and number formatting."""

from __future__ import annotations

import math
from dataclasses import dataclass

LATEX_SPECIAL = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "|": r"\textbar{}",
    "<": r"\textless{}", ">": r"\textgreater{}", "±": r"$\pm$", "×": r"$\times$", "≥": r"$\geq$",
    "≤": r"$\leq$", "–": "--", "—": "---", "†": r"\dag{}",
}
"""Characters with a meaning in LaTeX text mode (or outside ASCII) and what stands for them."""


def latex_escape(text: str) -> str:
    """``text`` safe for LaTeX text mode: specials escaped, the few non-ASCII symbols the report
    uses (±, ×, ≥, ≤, dashes) as math or dashes."""
    return "".join(LATEX_SPECIAL.get(char, char) for char in text)


def format_number(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` significant digits; ``n/a`` for NaN, ``inf``/``-inf``."""
    if math.isnan(value):
        return "n/a"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.{digits}g}"


def format_stat(mean: float, ci95: float, finite: int, runs_ok: int) -> str:
    """A summary cell: ``mean ± ci95`` (the half-width only when defined), followed by
    ``(n=k)`` when only ``finite`` of the ``runs_ok`` values entered the mean."""
    text = format_number(mean)
    if not math.isnan(ci95):
        text += f" ± {format_number(ci95, 2)}"
    if 0 < runs_ok and finite < runs_ok:
        text += f" (n={finite})"
    return text


@dataclass(frozen=True)
class Table:
    """A table of text cells; ``numeric`` marks the right-aligned columns."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    numeric: tuple[bool, ...]

    def markdown(self) -> str:
        """GitHub-flavoured Markdown (``|`` in cells escaped)."""
        def line(cells: tuple[str, ...]) -> str:
            return "| " + " | ".join(cell.replace("|", r"\|") for cell in cells) + " |"
        rule = "| " + " | ".join("---:" if numeric else "---" for numeric in self.numeric) + " |"
        return "\n".join([line(self.header), rule, *(line(row) for row in self.rows)]) + "\n"

    def latex(self) -> str:
        """A LaTeX ``tabular`` with ``\\hline`` rules (no packages needed), cells escaped."""
        spec = "".join("r" if numeric else "l" for numeric in self.numeric)
        lines = [rf"\begin{{tabular}}{{{spec}}}", r"\hline",
                 " & ".join(latex_escape(cell) for cell in self.header) + r" \\", r"\hline"]
        lines += [" & ".join(latex_escape(cell) for cell in row) + r" \\" for row in self.rows]
        lines += [r"\hline", r"\end{tabular}"]
        return "\n".join(lines) + "\n"
