"""A table as data, written as Markdown and as booktabs LaTeX, each with its provenance comment.

The model is small: a ``Table`` has column groups (one per env, each with its column titles), sections
of ``Row``s (a section may carry a title, e.g. the explanatory rows), and notes.  A cell is one of

* ``Ours``: our estimate with its 95 % interval and its count, a significance mark, and a short
  provenance tag (the training profile and seeds of a learned planner); ``None`` is a missing cell,
  drawn as ``MISSING`` (an em dash) and explained by the table's notes;
* ``Paper``: the paper's number, or blank where the paper has no such row;
* ``Text``: anything else (a rank).

Text in labels and notes is a restricted Markdown (``code`` spans, plain text, a few Unicode symbols),
translated to ASCII LaTeX by ``tex_inline``.  The writers are pure: the same table gives the same bytes.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .metrics import Estimate

MISSING = "—"
DAGGER = "†"
DOUBLE_DAGGER = "‡"
#: LaTeX for each mark a cell may carry.
_TEX_MARKS = {DAGGER: r"\dag", DOUBLE_DAGGER: r"\ddag"}


@dataclass(frozen=True)
class Ours:
    est: Estimate | None
    scale: float = 1.0
    digits: int = 1
    mark: str = ""        # DAGGER when significant against the reference, DOUBLE_DAGGER a prediction; or ""
    tag: str = ""         # e.g. "short, 2 seeds" for a learned planner
    count: str = "n"      # what n counts ("n" episodes; "succ." for MTD/SN)


@dataclass(frozen=True)
class Paper:
    value: float | int | None


@dataclass(frozen=True)
class Text:
    text: str


Cell = Ours | Paper | Text


@dataclass
class Row:
    label: str            # restricted Markdown
    cells: list
    sub: bool = False     # a seed row under a pooled row


@dataclass
class Section:
    title: str | None
    rows: list[Row] = field(default_factory=list)


@dataclass
class Table:
    stem: str             # file name without extension
    title: str
    caption: str
    groups: list[tuple[str, list[str]]]   # (group title, its column titles)
    sections: list[Section]
    notes: list[str]
    extra_md: str = ""    # Markdown appended after the notes (e.g. the paired comparisons)

    @property
    def n_cols(self) -> int:
        return sum(len(c) for _, c in self.groups)


# ----------------------------------------------------------------------------- numbers

def _num(v: float, digits: int) -> str:
    return f"{v:.{digits}f}"


def paper_text(v) -> str:
    if v is None:
        return ""
    if isinstance(v, int):
        return str(v)
    return f"{float(v):.1f}"


def ours_parts(c: Ours) -> tuple[str, str] | None:
    """(value, detail) texts of a cell, e.g. ("97.7", "[96.6, 98.5] n=1000"); None when missing."""
    e = c.est
    if e is None:
        return None
    tag = f"; {c.tag}" if c.tag else ""
    count = f"{c.count}={e.n}{tag}"
    if math.isnan(e.value):
        return "n/a", count
    if math.isnan(e.lo):
        return _num(e.value * c.scale, c.digits), count
    return (_num(e.value * c.scale, c.digits),
            f"[{_num(e.lo * c.scale, c.digits)}, {_num(e.hi * c.scale, c.digits)}] {count}")


# ----------------------------------------------------------------------------- Markdown

def _md_escape(s: str) -> str:
    return s.replace("|", "\\|")


def md_cell(c) -> str:
    if isinstance(c, Paper):
        return paper_text(c.value)
    if isinstance(c, Text):
        return _md_escape(c.text)
    parts = ours_parts(c)
    if parts is None:
        return MISSING
    value, detail = parts
    return _md_escape(f"{value}{c.mark} {detail}")


def md_comment(lines: list[str]) -> str:
    body = "\n".join(lines).replace("--", "- -")  # "--" may not appear inside an HTML comment
    return f"<!--\n{body}\n-->\n"


def render_md(t: Table, provenance: list[str]) -> str:
    out = [md_comment(provenance), f"# {t.title}\n", f"{t.caption}\n"]
    header = ["Method"] + [f"{g} {c}" for g, cols in t.groups for c in cols]
    out.append("| " + " | ".join(header) + " |")
    out.append("|" + "---|" * len(header))
    for sec in t.sections:
        if sec.title:
            out.append(f"| **{_md_escape(sec.title)}** |" + " |" * t.n_cols)
        for r in sec.rows:
            label = ("↳ " if r.sub else "") + _md_escape(r.label)
            out.append("| " + " | ".join([label] + [md_cell(c) for c in r.cells]) + " |")
    out.append("")
    if t.notes:
        out.append("Notes:\n")
        out.extend(f"* {n}" for n in t.notes)
        out.append("")
    if t.extra_md:
        out.append(t.extra_md.rstrip("\n") + "\n")
    return "\n".join(out).rstrip("\n") + "\n"


# ----------------------------------------------------------------------------- LaTeX

_TEX_SPECIAL = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
    "<": r"$<$", ">": r"$>$",
    "†": r"\dag{}", "‡": r"\ddag{}", "—": "---", "–": "--", "η": r"$\eta$", "σ": r"$\sigma$", "±": r"$\pm$",
    "×": r"$\times$", "≤": r"$\le$", "≥": r"$\ge$", "·": r"$\cdot$", "−": "-", "“": "``", "”": "''",
    "’": "'", "↳": "",
}


def _tex_escape(s: str) -> str:
    out = "".join(_TEX_SPECIAL.get(ch, ch) for ch in s)
    bad = sorted({ch for ch in out if ord(ch) > 127})
    if bad:
        raise ValueError(f"no LaTeX spelling for {bad!r} in {s!r}: add it to table_render._TEX_SPECIAL")
    return out


def tex_inline(s: str) -> str:
    """Restricted Markdown -> LaTeX: ``code`` spans become \\texttt, **bold** \\textbf, *it* \\textit."""
    parts = re.split(r"(`[^`]*`|\*\*[^*]+\*\*|\*[^*]+\*)", s)
    out = []
    for p in parts:
        if p.startswith("`") and p.endswith("`") and len(p) >= 2:
            out.append(r"\texttt{" + _tex_escape(p[1:-1]) + "}")
        elif p.startswith("**") and p.endswith("**") and len(p) >= 4:
            out.append(r"\textbf{" + _tex_escape(p[2:-2]) + "}")
        elif p.startswith("*") and p.endswith("*") and len(p) >= 2:
            out.append(r"\textit{" + _tex_escape(p[1:-1]) + "}")
        else:
            out.append(_tex_escape(p))
    return "".join(out)


def tex_cell(c) -> str:
    if isinstance(c, Paper):
        return paper_text(c.value)
    if isinstance(c, Text):
        return tex_inline(c.text)
    parts = ours_parts(c)
    if parts is None:
        return "---"
    value, detail = parts
    mark = r"\textsuperscript{" + "".join(_TEX_MARKS[m] for m in c.mark) + "}" if c.mark else ""
    return (r"\begin{tabular}[t]{@{}c@{}}" + _tex_escape(value) + mark + r"\\"
            + r"{\scriptsize " + _tex_escape(detail) + r"}\end{tabular}")


def render_tex(t: Table, provenance: list[str]) -> str:
    ncol = t.n_cols
    out = [f"% {line}" if line else "%" for line in provenance]
    out.append("% Needs \\usepackage{booktabs} and \\usepackage{multirow}.")
    out += [r"\begin{table*}[t]", r"\centering", r"\caption{" + tex_inline(t.title) + "}",
            r"\label{tab:ste-bench-" + t.stem.replace("_", "-") + "}", r"\footnotesize",
            r"\begin{tabular}{l" + "c" * ncol + "}", r"\toprule"]
    head = [r"\multirow{2}{*}{Method}"]
    rules, col = [], 2
    for g, cols in t.groups:
        head.append(r"\multicolumn{" + str(len(cols)) + "}{c}{" + tex_inline(g) + "}")
        rules.append(r"\cmidrule(lr){" + f"{col}-{col + len(cols) - 1}" + "}")
        col += len(cols)
    out.append(" & ".join(head) + r" \\")
    out.append(" ".join(rules))
    out.append(" & ".join([""] + [tex_inline(c) for _, cols in t.groups for c in cols]) + r" \\")
    out.append(r"\midrule")
    for i, sec in enumerate(t.sections):
        if i > 0:
            out.append(r"\midrule")
        if sec.title:
            out.append(r"\multicolumn{" + str(ncol + 1) + "}{l}{" + r"\textit{" + tex_inline(sec.title) + r"}} \\")
        for r in sec.rows:
            label = (r"\quad " if r.sub else "") + tex_inline(r.label)
            out.append(" & ".join([label] + [tex_cell(c) for c in r.cells]) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}"]
    if t.notes:
        out.append(r"\par\smallskip")
        out.append(r"\parbox{\textwidth}{\scriptsize")
        out.append((r" \\" + "\n").join(tex_inline(n) for n in t.notes))
        out.append("}")
    out.append(r"\end{table*}")
    return "\n".join(out) + "\n"
