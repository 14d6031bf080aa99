"""One benchmark figure against a baseline measured in the same run, and the tables that show them.

Every ``bench/bench_*.py`` ``main()`` returns a ``list[Figure]``; ``bench/run_all.py`` prints them
as one table (:func:`print_table`) and writes the README's table (:func:`markdown_table`).
Rates (units ending in ``/s`` or ``/min``) and counts are shown with thousands separators, times and
everything else with 3 significant digits.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

#: Column headings of both tables.
COLUMNS = ("bench", "figure", "value", "baseline", "baseline value", "ratio", "goal", "note")
#: Units shown as whole numbers with thousands separators (besides rates).
COUNT_UNITS = frozenset({"messages", "samples", "overruns", "switches", "trials"})


@dataclass(frozen=True)
class Figure:
    """``value`` (in ``unit``) of one measurement next to ``baseline_value`` (same unit) of its baseline.

    ``bench`` is the benchmark's module name (``bench_graph``); ``goal`` what the value or the
    ratio should stay below or above (``"< 0.5"``, ``"< 1 s"``), ``note`` anything else worth a word.
    """

    bench: str
    name: str
    value: float
    unit: str
    baseline: str
    baseline_value: float
    goal: str = ""
    note: str = ""

    @property
    def ratio(self) -> float:
        """``value / baseline_value`` (NaN when the baseline is 0 or not finite)."""
        if not math.isfinite(self.baseline_value) or self.baseline_value == 0:
            return math.nan
        return self.value / self.baseline_value


def significant(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits, without an exponent (1234.5 -> "1,234" at 3 digits)."""
    if not math.isfinite(x):
        return "-" if math.isnan(x) else str(x)
    if x == 0:
        return "0"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
    return f"{x:,.{decimals}f}"


def is_rate(unit: str) -> bool:
    """Units per time (``steps/s``, ``trials/min``): shown as whole numbers with thousands separators."""
    return unit.endswith(("/s", "/min", "/h"))


def format_number(value: float, unit: str) -> str:
    """``value`` as a table shows it for ``unit`` (without the unit)."""
    if not math.isfinite(value):
        return "-" if math.isnan(value) else str(value)
    if (is_rate(unit) and abs(value) >= 100) or (unit in COUNT_UNITS and value == int(value)):
        return f"{value:,.0f}"
    return significant(value)


def format_value(value: float, unit: str) -> str:
    """``value`` with its unit: ``"9,412 steps/s"``, ``"0.412 s"`` (``"-"`` when it is NaN)."""
    if math.isnan(value):
        return "-"
    return f"{format_number(value, unit)} {unit}".rstrip()


def format_ratio(ratio: float) -> str:
    """A ratio to 3 significant digits: ``"0.123"``, ``"21.7"``, ``"1.00"``."""
    return significant(ratio)


def rows(figures: Iterable[Figure]) -> list[tuple[str, ...]]:
    """The cells of each figure, in the order of :data:`COLUMNS`."""
    return [
        (
            f.bench,
            f.name,
            format_value(f.value, f.unit),
            f.baseline,
            format_value(f.baseline_value, f.unit),
            format_ratio(f.ratio),
            f.goal,
            f.note,
        )
        for f in figures
    ]


def text_table(figures: Sequence[Figure]) -> str:
    """Aligned plain text: numbers right-aligned, words left-aligned, the note last and unpadded."""
    cells = [COLUMNS, *rows(figures)]
    widths = [max(len(r[i]) for r in cells) for i in range(len(COLUMNS))]
    right = {2, 4, 5}  # value, baseline value, ratio

    def line(r: tuple[str, ...]) -> str:
        parts = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))]
        return "  ".join(parts).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(cells[0]), rule, *(line(r) for r in cells[1:])])


def print_table(figures: Sequence[Figure]) -> None:
    """Print :func:`text_table` of ``figures`` (a line saying so when there are none)."""
    print(text_table(figures) if figures else "(no figures)", flush=True)


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(figures: Sequence[Figure]) -> str:
    """A GitHub table with the columns of :func:`print_table` (numbers right-aligned), newline-terminated."""
    align = ["---:" if i in (2, 4, 5) else "---" for i in range(len(COLUMNS))]
    lines = [
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "|".join(align) + "|",
        *("| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows(figures)),
    ]
    return "\n".join(lines) + "\n"
