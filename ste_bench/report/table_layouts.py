"""The layouts of `make tables`: ``Builder`` lays out each table (Tables III-VI, the stop-rule and the
robustness table) from one results catalogue, with its cells, sections, notes and paired tests, and
``_Built`` holds a laid-out table with the folders its cells rest on.  Which folders make which rows
is ``table_rows``'s (its docstring states the rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import robustness_table
from . import table_notes as N
from .learning_curves import CURVE_CSV
from .metrics import Estimate, stratified_bootstrap_ratio
from .move_stats import REVERSAL_DEG, MoveStats, read_move_stats
from .results_catalog import RULES, Catalog, Folder
from .row_stats import StatsCache
from .table_render import DAGGER, DOUBLE_DAGGER, MISSING, Ours, Paper, Row, Section, Table, Text
from .table_rows import (
    ABLATIONS,
    ALPHA,
    BEST_ON_VALIDATION,
    BEYOND,
    BEYOND_HEADINGS,
    BEYOND_TITLE,
    CT,
    DEFAULT_ETA,
    ENV_TITLES,
    ETAS,
    EXPLAINED_ROWS,
    FLOORS,
    FORMER_DEFAULTS,
    FORMER_DEFAULTS_TITLE,
    FORMER_LEAVES,
    INFO_HEADINGS,
    INFO_STATE,
    INFO_STATE_TITLE,
    INFO_VARIANT,
    LEGACY_GRID,
    LEGACY_GRID_LEAF,
    MCNEMAR,
    MORE_HEADINGS,
    MTD,
    PAPER_PLANNERS,
    PROFILE_ORDER,
    REAL_ENVS,
    REV,
    SEED_AWARE,
    SIM_ENVS,
    SN,
    SOURCE_RULES,
    SOURCE_RULES_TITLE,
    SR,
    SR_END,
    _beyond_leaf,
    _eta_of,
    _fmt_g,
    _infotaxis_leaf,
    _Metric,
    _Test,
)


def _seeds_text(seeds: list[int]) -> str:
    if len(seeds) == 1:
        return f"seed {seeds[0]}"
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"seeds {seeds[0]}-{seeds[-1]}"
    return "seeds " + ",".join(str(s) for s in seeds)


@dataclass
class _Built:
    """A table and the folders its cells rest on (its provenance)."""

    table: Table
    used: dict[str, Folder] = field(default_factory=dict)


class Builder:
    """Builds every table from one catalogue, sharing the statistics between tables."""

    def __init__(self, cat: Catalog, paper: dict):
        self.cat = cat
        self.paper = paper
        self.stats = StatsCache()
        self._moves: dict[str, MoveStats] | None = None

    def reversal(self, folders: tuple[Folder, ...]) -> Estimate | None:
        """The pooled fraction of reversing moves of ``folders`` (one per seed) with its two-level
        bootstrap interval, n = replayed episodes; None when a folder has no current line in
        ``move_stats.csv`` (none, or one measured on other rows)."""
        if self._moves is None:
            self._moves = read_move_stats(self.cat.root)
        lines = [self._moves.get(f.rel) for f in folders]
        if any(line is None or line.csv_sha256 != f.csv_sha256 for line, f in zip(lines, folders, strict=True)):
            return None
        return stratified_bootstrap_ratio([np.asarray(x.reversals, float) for x in lines],
                                          [np.asarray(x.pairs, float) for x in lines])

    # ------------------------------------------------------------------ groups of folders

    def main_group(self, rule: str, env: str, planner: str, variant_ok=None,
                   profiles: tuple[str, ...] = PROFILE_ORDER, leaf_ok=None) -> tuple[Folder, ...]:
        """The folders of a planner's main row (``table_rows`` docstring), lowest seed first; () if none.
        ``profiles``: the profiles to look at, most trained first (one of them: that profile's row);
        ``leaf_ok``: a test of the folder name (e.g. one evaluation mode of a labelled row)."""
        plain = self.cat.get(rule, env, planner)
        if variant_ok is None and plain is not None and not plain.learned:
            return (plain,)
        ok = variant_ok or (lambda v: v == "default")
        cands = [f for f in self.cat.in_env(rule, env)
                 if f.learned and f.planner == planner and ok(f.trained_variant) and f.trained_env == env
                 and (leaf_ok is None or leaf_ok(f.leaf))]
        for profile in profiles:
            chosen: dict[int, Folder] = {}
            here = [f for f in cands if f.profile == profile]
            if any(not f.pre_protocol for f in here):  # never pool seeds trained under two protocols
                here = [f for f in here if not f.pre_protocol]
            for f in sorted(here, key=lambda f: (f.seed, f.leaf)):
                chosen.setdefault(f.seed, f)  # one folder per seed (another label of a seed stays explanatory)
            if chosen:
                return tuple(chosen[s] for s in sorted(chosen))
        return ()

    def variant_groups(self, rule: str, envs: tuple[str, ...], planner: str,
                       variant: str) -> dict[str, tuple[Folder, ...]]:
        """Per env, the folders of ``planner`` trained as ``variant``, pooled like a main row
        (``main_group``): the rows of ``SOURCE_RULES`` and ``FORMER_DEFAULTS``."""
        return {env: self.main_group(rule, env, planner, variant_ok=lambda v: v == variant) for env in envs}

    def best_on_validation(self, rule: str, group: tuple[Folder, ...]) -> tuple[Folder, ...]:
        """Per training seed of ``group`` (final models), the folder of its best point on validation
        (``curve.csv``'s ``best``: the snapshot's ``<leaf>-step<S>`` folder, or the final model itself);
        () unless every seed's curve is scored and its best point has a frozen-set folder."""
        out = []
        for f in group:
            curve_csv = (self.cat.root / "train" / f.trained_env / f"{f.planner}__{f.trained_variant}"
                         / f"{f.profile}-seed{f.seed}" / CURVE_CSV)
            try:
                curve = pd.read_csv(curve_csv)
                row = curve[curve["best"]].iloc[0]
            except (OSError, ValueError, KeyError, IndexError, pd.errors.ParserError):
                return ()
            chosen = f if bool(row["final"]) else self.cat.get(rule, f.env, f"{f.leaf}-step{int(row['env_steps'])}")
            if chosen is None:
                return ()
            out.append(chosen)
        return tuple(out)

    def reference(self, rule: str, env: str) -> Folder | None:
        g = self.main_group(rule, env, "cig_rl")
        return g[0] if g else None

    # ------------------------------------------------------------------ cells

    def sr_test(self, rule: str, folders: tuple[Folder, ...]) -> _Test | None:
        """The paired SR test of a row against the reference (``table_rows`` docstring), or None when there is no
        reference or the row is the reference: McNemar for one folder, the seed-aware test for 2+ seeds."""
        ref_group = self.main_group(rule, folders[0].env, "cig_rl")
        if not ref_group:
            return None
        if len(folders) == 1:
            ref = ref_group[0]
            if ref.rel == folders[0].rel:
                return None
            c = self.stats.paired(folders[0], ref)
            return _Test(folders, (ref,), MCNEMAR, c.n_shared, c.sr_diff, c.n_shared > 0 and c.mcnemar_p < ALPHA,
                         (c.a_only, c.b_only), c.mcnemar_p)
        if {f.rel for f in folders} == {f.rel for f in ref_group}:
            return None
        c = self.stats.paired_pooled(folders, ref_group, conf=1.0 - ALPHA)
        return _Test(folders, ref_group, SEED_AWARE, c.n_shared, c.sr_diff, c.n_shared > 0 and c.excludes_zero)

    def _ours(self, b: _Built, rule: str, folders: tuple[Folder, ...], m: _Metric, tag: bool,
              tests: list) -> Ours:
        if not folders:
            return Ours(None)
        if m is REV:
            est = self.reversal(folders)
            return Ours(None) if est is None else Ours(est, m.scale, m.digits, "", "")
        for f in folders:
            b.used[f.rel] = f
        est = getattr(self.stats.row(folders), m.key)
        mark = ""
        if m is SR:
            t = self.sr_test(rule, folders)
            if t is not None:
                for f in t.ref:
                    b.used[f.rel] = f
                mark = DAGGER if t.marked else ""
                tests.append(t)
        label = ""
        if tag and folders[0].learned:
            label = f"{folders[0].profile}, {_seeds_text([f.seed for f in folders])}"
        return Ours(est, m.scale, m.digits, mark, label)

    def group_rows(self, b: _Built, rule: str, label: str, groups: dict[str, tuple[Folder, ...]],
                   envs: tuple[str, ...], metrics: tuple[_Metric, ...], paper: dict[str, dict] | None,
                   tests: list) -> list[Row]:
        """The row of ``groups`` (env -> folders), and a seed row per seed when any env pools seeds."""
        cells = []
        for env in envs:
            for m in metrics:
                cells.append(self._ours(b, rule, groups.get(env, ()), m, m is metrics[0], tests))
                if paper is not None and m.paper_key is not None:
                    p = (paper.get(env) or {}).get(m.paper_key)
                    cells.append(Paper(p))
        rows = [Row(label, cells)]
        if any(len(g) > 1 for g in groups.values()):
            seeds = sorted({f.seed for g in groups.values() for f in g})
            for s in seeds:
                sub = {env: tuple(f for f in g if f.seed == s) for env, g in groups.items()}
                leaf = next(f.leaf for g in sub.values() for f in g)
                ref_here = any(self.reference(rule, env) is not None and sub.get(env)
                               and self.reference(rule, env).rel == sub[env][0].rel for env in envs)
                sl = f"seed {s} (`{leaf}`{', the reference' if ref_here else ''})"
                sub_cells = []
                for env in envs:
                    for m in metrics:
                        sub_cells.append(self._ours(b, rule, sub.get(env, ()), m, False, tests))
                        if paper is not None and m.paper_key is not None:
                            sub_cells.append(Paper(None))
                rows.append(Row(sl, sub_cells, sub=True))
        return rows

    def single_rows(self, b: _Built, rule: str, label: str, leaf: str, envs: tuple[str, ...],
                    metrics: tuple[_Metric, ...], with_paper: bool, tests: list, expect: dict | None = None
                    ) -> list[Row]:
        groups = {}
        for env in envs:
            f = self.cat.get(rule, env, leaf)
            if f is not None and expect and any(f.planner_config.get(k) != v for k, v in expect.items()):
                got = {k: f.planner_config.get(k) for k in expect}
                self.cat.skip(f.rel, f"its name promises {expect} but its manifest's planner config has {got}")
                f = None
            groups[env] = (f,) if f is not None else ()
        return self.group_rows(b, rule, label, groups, envs, metrics, {} if with_paper else None, tests)

    # ------------------------------------------------------------------ notes

    def _cell_notes(self, rule: str, envs: tuple[str, ...], paper_table: str | None, tests: list,
                    sections: list[Section]) -> list[str]:
        notes = [N.CELLS]
        if paper_table:
            notes.append(N.PAPER.format(paper_table=paper_table))
        notes.append(self._significance_note(rule, envs))
        notes.append(N.MAIN_ROW.format(profiles=" > ".join(PROFILE_ORDER)))
        if any(isinstance(c, Ours) and c.est is None for s in sections for r in s.rows for c in r.cells):
            notes.append(N.NO_RESULTS_YET.format(missing=MISSING))
        return notes

    def _significance_note(self, rule: str, envs: tuple[str, ...]) -> str:
        """The † note: which test marks which rows, and the reference of each env (all its seeds)."""
        refs = []
        for env in envs:
            g = self.main_group(rule, env, "cig_rl")
            if not g:
                refs.append(f"{env}: none (no CIG-RL results yet, so nothing is tested)")
            elif len(g) == 1:
                refs.append(f"{env}: `{g[0].rel}`")
            else:
                refs.append(f"{env}: `{g[0].rel}` (lowest seed), with " + ", ".join(f"`{f.rel}`" for f in g[1:])
                            + " for the seed-aware test")
        return N.SIGNIFICANCE.format(dagger=DAGGER, alpha=ALPHA, level=100 * (1 - ALPHA), refs="; ".join(refs))

    @staticmethod
    def _paired_md(tests: list[_Test]) -> str:
        if not tests:
            return ""
        lines = ["## Paired tests against the reference\n",
                 "| row folder(s) | reference | test | n shared | SR row - reference, pp [95 % paired bootstrap] "
                 "| row only / reference only | exact McNemar p | marked |",
                 "|---|---|---|---|---|---|---|---|"]
        for t in _unique(tests):
            d = t.sr_diff
            diff = "n/a" if math.isnan(d.value) else \
                f"{100 * d.value:+.1f} [{100 * d.lo:+.1f}, {100 * d.hi:+.1f}]"
            rows = ", ".join(f"`{f.rel}`" for f in t.row)
            refs = ", ".join(f"`{f.rel}`" for f in t.ref)
            disc = "n/a" if t.discordant is None else f"{t.discordant[0]} / {t.discordant[1]}"
            p = "n/a" if t.p is None else f"{t.p:.2g}"
            lines.append(f"| {rows} | {refs} | {t.kind} | {t.n_shared} | {diff} | {disc} | {p} "
                         f"| {DAGGER if t.marked else ''} |")
        return "\n".join(lines) + "\n"

    # ------------------------------------------------------------------ Table III

    def table3(self) -> _Built:
        rule, envs, metrics = "default", SIM_ENVS, (SR, SR_END, MTD, REV)
        b = _Built(None)
        tests: list = []
        paper3 = self.paper.get("table3", {})
        main = Section(None)
        mains: set[str] = set()
        for key, name in PAPER_PLANNERS:
            groups = {env: self.main_group(rule, env, key) for env in envs}
            mains |= {f.rel for g in groups.values() for f in g}
            paper = {env: (paper3.get(env) or {}).get(key) or {} for env in envs}
            main.rows += self.group_rows(b, rule, name, groups, envs, metrics, paper, tests)
        sections = [main]
        x = "Explanatory rows, not in the paper: "
        # A learned planner whose main row comes from a larger profile keeps its `short` row here.
        shorts = Section(x + "the `short` rows (150,000 env steps) of the planners whose main row is from a "
                             "larger profile")
        for key, name in PAPER_PLANNERS:
            groups = {env: self.main_group(rule, env, key) for env in envs}
            if all(not g or not g[0].learned or g[0].profile == "short" for g in groups.values()):
                continue
            short = {env: self.main_group(rule, env, key, profiles=("short",)) for env in envs}
            if any(short.values()):
                mains |= {f.rel for g in short.values() for f in g}
                shorts.rows += self.group_rows(b, rule, f"{name}, `short`", short, envs, metrics, {}, tests)
        floors = Section(x + "reference floors")
        for leaf, name in FLOORS:
            floors.rows += self.single_rows(b, rule, f"{name} (`{leaf}`)", leaf, envs, metrics, True, tests)
        heads = Section(x + "more candidate headings (the paper's Infotaxis and Entrotaxis score 4)")
        for key, name in PAPER_PLANNERS[:2]:
            for n in MORE_HEADINGS:
                leaf = f"{key}__h{n}"
                heads.rows += self.single_rows(b, rule, f"{name}, {n} headings (`{leaf}`)", leaf, envs, metrics,
                                               True, tests, expect={"n_headings": n})
        grid = Section(x + LEGACY_GRID)
        for key, name in PAPER_PLANNERS[:2]:
            leaf = f"{key}__{LEGACY_GRID_LEAF}"
            grid.rows += self.single_rows(b, rule, f"{name}, public code's reading grid (`{leaf}`)", leaf, envs,
                                          metrics, True, tests, expect={"reading_grid": "legacy"})
        source = Section(x + SOURCE_RULES_TITLE)
        for key, variant, name in SOURCE_RULES:
            groups = self.variant_groups(rule, envs, key, variant)
            mains |= {f.rel for g in groups.values() for f in g}
            source.rows += self.group_rows(b, rule, f"{name} (`{key}__{variant}`)", groups, envs, metrics, {},
                                           tests)
        former, former_shown = Section(x + FORMER_DEFAULTS_TITLE), set()
        for key, variant, name in FORMER_DEFAULTS:
            groups = self.variant_groups(rule, envs, key, variant)
            mains |= {f.rel for g in groups.values() for f in g}
            if any(groups.values()):  # a suite without such folders has no such rows (nor notes)
                former_shown.add(f"{key}__{variant}")
                former.rows += self.group_rows(b, rule, f"{name} (`{key}__{variant}`)", groups, envs, metrics, {},
                                               tests)
        beyond, beyond_pairs = self._beyond_section(b, rule, envs, metrics, tests, x)
        info, info_pairs = self._info_state_section(b, rule, envs, metrics, tests, x, mains)
        sections += [s for s in (shorts,) if s.rows] + [floors, heads, grid, source] + ([former] if former.rows else [])
        sections += [s for s in (beyond, info) if s.rows]
        fixed = {leaf for leaf, _ in FLOORS} | {f"{k}__h{n}" for k, _ in PAPER_PLANNERS[:2] for n in MORE_HEADINGS} \
            | {f"{k}__{LEGACY_GRID_LEAF}" for k, _ in PAPER_PLANNERS[:2]} \
            | {_beyond_leaf(k, n) for k, _ in BEYOND for n in BEYOND_HEADINGS}
        paper_keys = [k for k, _ in PAPER_PLANNERS]
        trained, other = Section(x + "other trained folders of the learned planners (not a main row)"), \
            Section(x + "other results folders")
        leaves = sorted({f.leaf for env in envs for f in self.cat.in_env(rule, env)
                         if f.rel not in mains and f.leaf not in fixed},
                        key=lambda s: (paper_keys.index(s.split("__")[0]) if s.split("__")[0] in paper_keys
                                       else len(paper_keys), s))
        explained: list[str] = []
        for leaf in leaves:
            fs = [self.cat.get(rule, env, leaf) for env in envs]
            learned = any(f is not None and f.learned for f in fs)
            # A leaf that is a main-row folder on one env only (e.g. another profile won there) is shown
            # here for the envs where it is not the main row.
            groups = {env: ((f,) if f is not None and f.rel not in mains else ()) for env, f in zip(envs, fs,
                                                                                                    strict=True)}
            if not any(groups.values()):
                continue
            rows = self.group_rows(b, rule, f"`{leaf}`", groups, envs, metrics, {}, tests)
            (trained if learned else other).rows += rows
            explained.append(self._what_folder_is(rule, envs, leaf, fs))
        sections += [s for s in (trained, other) if s.rows]
        notes = self._cell_notes(rule, envs, "Table III", tests, sections)
        notes += [note.format(reversal_deg=REVERSAL_DEG, missing=MISSING) for note in N.TABLE3]
        beyond_leaves = {_beyond_leaf(k, n) for k, _ in BEYOND for n in BEYOND_HEADINGS}
        notes += [f"`{leaf}`: {line}." for leaf, line in EXPLAINED_ROWS.items()
                  if (leaf not in FORMER_LEAVES or leaf in former_shown)
                  and (leaf not in beyond_leaves or beyond.rows)]
        if info.rows:
            notes.append(N.INFO_STATE.format(variant=INFO_VARIANT, headings=INFO_HEADINGS))
            if any(BEST_ON_VALIDATION in r.label for r in info.rows):
                notes.append(N.BEST_ON_VALIDATION.format(variant=INFO_VARIANT, best=BEST_ON_VALIDATION))
        notes += [f"{line} (read from its manifest)." for line in explained]
        old = sorted({f.rel for key, _ in PAPER_PLANNERS for env in envs for f in self.main_group(rule, env, key)
                      if f.pre_protocol})
        if old:
            notes.append(N.PRE_PROTOCOL_MAIN.format(folders=", ".join(f"`{r}`" for r in old)))
        b.table = Table("table3", "Table III: comparison with existing methods (ours beside the paper's)",
                        "SR (%) and MTD (m) per environment; our value with its 95 % interval and count, the "
                        "paper's beside it.", self._groups(envs, metrics, True), sections, notes,
                        self._paired_md(tests) + beyond_pairs + info_pairs)
        return b

    def _info_state_section(self, b: _Built, rule: str, envs: tuple[str, ...], metrics: tuple[_Metric, ...],
                            tests: list, prefix: str, mains: set[str]) -> tuple[Section, str]:
        """The section of ``INFO_STATE`` (only where such folders exist; their folders join ``mains``) and
        the Markdown of its seed-aware paired SR comparisons against the agent's default row,
        head_to_estimate and Infotaxis at ``INFO_HEADINGS`` headings, with each seed's paired MTD
        difference against that Infotaxis (over the scenarios both solved)."""
        sec = Section(prefix + INFO_STATE_TITLE)
        lines = []
        ref_leaf = f"infotaxis__h{INFO_HEADINGS}"
        for key, name in INFO_STATE:
            groups = self.variant_groups(rule, envs, key, INFO_VARIANT)
            if not any(groups.values()):
                continue
            mains |= {f.rel for g in groups.values() for f in g}
            sec.rows += self.group_rows(b, rule, f"{name}, information state (`{key}__{INFO_VARIANT}`)", groups,
                                        envs, metrics, {}, tests)
            best = {env: self.best_on_validation(rule, g) for env, g in groups.items()}
            shown = [(f"{name} (`{key}__{INFO_VARIANT}`)", groups)]
            if any(best.values()):
                mains |= {f.rel for g in best.values() for f in g}
                sec.rows += self.group_rows(b, rule, f"{name}, information state, {BEST_ON_VALIDATION}", best,
                                            envs, metrics, {}, tests)
                shown.append((f"{name} (`{key}__{INFO_VARIANT}`), {BEST_ON_VALIDATION}", best))
            lines += [self._info_state_line(b, rule, env, key, label, by_env[env], ref_leaf)
                      for label, by_env in shown for env in envs if by_env[env]]
        if not lines:
            return sec, ""
        head = ["## Learned planners with the information state, paired\n",
                "SR differences (percentage points) with their 95 % seed-aware paired interval (two-level "
                "bootstrap over training seeds and the shared frozen scenarios) against the agent's own default "
                "row, `head_to_estimate` and Infotaxis with the information state's 8 headings "
                f"(`{ref_leaf}`); then, per training seed, the paired MTD difference against that Infotaxis over "
                "the scenarios both solved (95 % paired bootstrap; negative: the row's path is shorter).\n",
                "| row | env | seeds | SR (%) | SR - default row, pp | SR - head_to_estimate, pp "
                f"| SR - Infotaxis {INFO_HEADINGS} headings, pp | MTD - Infotaxis {INFO_HEADINGS} headings, m |",
                "|---|---|---|---|---|---|---|---|"]
        return sec, "\n" + "\n".join(head + lines) + "\n"

    def _info_state_line(self, b: _Built, rule: str, env: str, key: str, label: str, g: tuple[Folder, ...],
                         ref_leaf: str) -> str:
        """One line of the information state's paired table: the folders ``g`` of ``key`` on ``env``
        against the agent's default row, head_to_estimate and Infotaxis at ``ref_leaf``, then each seed's
        paired MTD difference against that Infotaxis."""
        cells = [label, ENV_TITLES[env], _seeds_text([f.seed for f in g]), f"{100 * self.stats.row(g).sr.value:.1f}"]
        for ref_group in (self.main_group(rule, env, key),
                          tuple(f for f in (self.cat.get(rule, env, "head_to_estimate"),) if f),
                          tuple(f for f in (self.cat.get(rule, env, ref_leaf),) if f)):
            if not ref_group:
                cells.append(MISSING)
                continue
            for f in ref_group:
                b.used[f.rel] = f
            cells.append(_pp(self.stats.paired_pooled(g, ref_group, conf=1.0 - ALPHA).sr_diff))
        ref = self.cat.get(rule, env, ref_leaf)
        cells.append(MISSING if ref is None else
                     "; ".join(f"seed {f.seed}: {_metres(self.stats.paired(f, ref).mtd_diff)}" for f in g))
        return "| " + " | ".join(cells) + " |"

    def _beyond_section(self, b: _Built, rule: str, envs: tuple[str, ...], metrics: tuple[_Metric, ...],
                        tests: list, prefix: str) -> tuple[Section, str]:
        """The section of ``BEYOND`` (only where such folders exist) and the Markdown of its paired
        comparisons against Infotaxis at the same heading count (SR: paired bootstrap and exact McNemar;
        MTD over the scenarios both solved: paired bootstrap)."""
        sec = Section(prefix + BEYOND_TITLE)
        lines = []
        for key, name in BEYOND:
            for n in BEYOND_HEADINGS:
                leaf = _beyond_leaf(key, n)
                if not any(self.cat.get(rule, env, leaf) is not None for env in envs):
                    continue
                sec.rows += self.single_rows(b, rule, f"{name}, {n} headings (`{leaf}`)", leaf, envs, metrics, True,
                                             tests, expect={"n_headings": n})
                for env in envs:
                    f, ref = self.cat.get(rule, env, leaf), self.cat.get(rule, env, _infotaxis_leaf(n))
                    if f is None or ref is None:
                        continue
                    b.used[ref.rel] = ref
                    c = self.stats.paired(f, ref)
                    lines.append(f"| `{f.rel}` | `{ref.rel}` | {c.n_shared} | {_pp(c.sr_diff)} | {c.a_only} / "
                                 f"{c.b_only} | {c.mcnemar_p:.2g} | {_metres(c.mtd_diff)} |")
        if not lines:
            return sec, ""
        head = ["## Training-free planners beyond the paper, paired against Infotaxis at the same heading count\n",
                "SR difference with its 95 % paired bootstrap interval and the exact McNemar p on the shared "
                "frozen scenarios; MTD difference over the scenarios both solved (95 % paired bootstrap; negative: "
                "the row's path is shorter).\n",
                "| row folder | Infotaxis folder | n shared | SR row - Infotaxis, pp [95 %] "
                "| row only / Infotaxis only | exact McNemar p | MTD row - Infotaxis, m [95 %] |",
                "|---|---|---|---|---|---|---|"]
        return sec, "\n" + "\n".join(head + lines) + "\n"

    def _what_folder_is(self, rule: str, envs: tuple[str, ...], leaf: str, fs: list) -> str:
        """One line on an explanatory folder, from its manifest: a learned folder's training variant,
        profile, seed and evaluation options; a training-free folder's config where it differs from the
        planner's own folder (``<env>/<planner>``) on the same env."""
        f = next(x for x in fs if x is not None)
        if f.learned:
            opts = {k: v for k, v in f.planner_config.items() if k not in ("agent_config", "checkpoint", "variant")}
            how = ", ".join(f"{k} = {v}" for k, v in sorted(opts.items())) or "its default evaluation mode"
            present = [x for x in fs if x is not None]
            where = ("on the env it is scored on" if all(x.trained_env == x.env for x in present)
                     else "on " + ", ".join(sorted({str(x.trained_env) for x in present})))
            what = _what_variant_is(f.trained_variant)
            ckpt = f.planner_config.get("checkpoint") or {}
            model = (f", the snapshot at {ckpt.get('env_steps'):,} env steps (best on validation: the training "
                     "folder's curve.csv)" if ckpt.get("snapshot") else "")
            return (f"`{leaf}`: {f.planner} trained as variant `{f.trained_variant}`{what} "
                    f"({f.profile}, seed {f.seed}, {where}){model}, evaluated with {how}")
        base = next((m for env in envs if (m := self.cat.get(rule, env, f.planner)) is not None), None)
        diff = {k: v for k, v in f.planner_config.items() if base is None or base.planner_config.get(k) != v}
        return f"`{leaf}`: {f.planner} with " + (", ".join(f"{k} = {v}" for k, v in sorted(diff.items()))
                                                 or "the config of its own folder")

    def _groups(self, envs, metrics, with_paper: bool) -> list[tuple[str, list[str]]]:
        cols = []
        for m in metrics:
            cols.append(m.title)
            if with_paper and m.paper_key is not None:
                cols.append(f"{m.title.split(' ')[0]}, paper")
        return [(ENV_TITLES.get(env, env), list(cols)) for env in envs]

    # ------------------------------------------------------------------ Tables IV and V

    def _variant_table(self, stem: str, title: str, caption: str, paper_name: str,
                       rows: list[tuple[str, object, dict]]) -> _Built:
        rule, envs, metrics = "default", SIM_ENVS, (SR, MTD)
        b = _Built(None)
        tests: list = []
        sec = Section(None)
        old: set[str] = set()
        for label, ok, paper in rows:
            groups = {env: self.main_group(rule, env, "cig_rl", ok) for env in envs}
            old |= {f.rel for fs in groups.values() for f in fs if f.pre_protocol}
            sec.rows += self.group_rows(b, rule, label, groups, envs, metrics, paper, tests)
        notes = self._cell_notes(rule, envs, paper_name, tests, [sec])
        notes.append(N.VARIANT_ROW.format(profiles=" > ".join(PROFILE_ORDER)))
        if old:  # a paired test of such a row against a reference trained under the protocol mixes two protocols
            notes.append(N.PRE_PROTOCOL_VARIANT.format(folders=", ".join(f"`{r}`" for r in sorted(old))))
        return _Built(Table(stem, title, caption, self._groups(envs, metrics, True), [sec], notes,
                            self._paired_md(tests)), b.used)

    def table4(self) -> _Built:
        p4 = self.paper.get("table4", {})
        rows = []
        for variant, name in ABLATIONS:
            paper = {env: (p4.get(env) or {}).get("cig_rl" if variant == "default" else variant) or {}
                     for env in SIM_ENVS}
            rows.append((name if variant == "default" else f"{name} (`{variant}`)",
                         (lambda v, want=variant: v == want), paper))
        return self._variant_table("table4", "Table IV: ablation study of CIG-RL (ours beside the paper's)",
                                   "CIG-RL's training variants, SR (%) and MTD (m) per environment.",
                                   "Table IV", rows)

    def table5(self) -> _Built:
        p5 = self.paper.get("table5", {})
        rows = []
        for eta in ETAS:
            key = f"eta_{_fmt_g(eta)}"
            paper = {env: (p5.get(env) or {}).get(key) or {} for env in SIM_ENVS}
            if eta == DEFAULT_ETA:
                rows.append((f"η = {_fmt_g(eta)} (CIG-RL's default)", (lambda v: v == "default"), paper))
            else:
                rows.append((f"η = {_fmt_g(eta)} (`{key}`)", (lambda v, e=eta: _eta_of(v) == e), paper))
        return self._variant_table("table5", "Table V: sensitivity to the auxiliary reward weight η "
                                   "(ours beside the paper's)",
                                   "CIG-RL trained with each η of the paper's grid, SR (%) and MTD (m) per "
                                   "environment.", "Table V", rows)

    # ------------------------------------------------------------------ Table VI

    def table6(self) -> _Built:
        rule, envs, metrics = "default", REAL_ENVS, (SR, SN, CT)
        b = _Built(None)
        tests: list = []
        p6 = self.paper.get("table6", {})
        main = Section(None)
        mains = set()
        keys = ("infotaxis", "mvg_rddpg", "cig_rl")
        names = dict(PAPER_PLANNERS)
        for key in keys:
            groups = {env: self.main_group(rule, env, key) for env in envs}
            mains |= {f.rel for g in groups.values() for f in g}
            main.rows += self.group_rows(b, rule, names[key], groups, envs, metrics, p6.get(key) or {}, tests)
        extra = Section("Explanatory rows, not in the paper's Table VI")
        order = [k for k, _ in PAPER_PLANNERS] + [k for k, _ in FLOORS]
        leaves = sorted({f.leaf for env in envs for f in self.cat.in_env(rule, env) if f.rel not in mains},
                        key=lambda s: (order.index(s.split("__")[0]) if s.split("__")[0] in order else len(order), s))
        for leaf in leaves:
            groups = {env: tuple(f for f in [self.cat.get(rule, env, leaf)] if f is not None and f.rel not in mains)
                      for env in envs}
            extra.rows += self.group_rows(b, rule, f"`{leaf}`", groups, envs, metrics, {}, tests)
        sections = [main] + ([extra] if extra.rows else [])
        predicted = self._mark_predictions(sections, envs, metrics, fitted=main.rows[0])
        notes = self._cell_notes(rule, envs, "Table VI", tests, sections)
        notes += [N.TWINS, N.STEP_NUMBER, *([N.PREDICTION.format(double_dagger=DOUBLE_DAGGER)] if predicted else []),
                  N.DECISION_TIME]
        b.table = Table("table6", "Table VI: real-world layouts (simulated twins; ours beside the paper's)",
                        "SR (%), SN (steps) and CT (ms) per layout.", self._groups(envs, metrics, True),
                        sections, notes, self._paired_md(tests))
        return b

    @staticmethod
    def _mark_predictions(sections: list[Section], envs: tuple[str, ...], metrics: tuple[_Metric, ...],
                          fitted: Row) -> bool:
        """Mark ``DOUBLE_DAGGER`` on every SR cell of an env with a model mismatch (its preset's own) except
        the fitted one (the first row's first env: Infotaxis on real_a, the cell the scale was chosen on).
        Each env's block is (ours, paper) per metric.  True when any cell was marked."""
        from ..envs import load_env

        width = 2 * len(metrics)
        marked = False
        for i, env in enumerate(envs):
            if not load_env(env).has_mismatch:
                continue
            for sec in sections:
                for row in sec.rows:
                    k = i * width + list(metrics).index(SR) * 2
                    c = row.cells[k]
                    if not isinstance(c, Ours) or c.est is None or (row is fitted and i == 0):
                        continue
                    row.cells[k] = Ours(c.est, c.scale, c.digits, c.mark + DOUBLE_DAGGER, c.tag, c.count)
                    marked = True
        return marked

    # ------------------------------------------------------------------ stop rule

    def stop_rule(self) -> _Built:
        envs = SIM_ENVS
        b = _Built(None)
        tests: list = []
        d_rule = self._rule_text("default")
        l_rule = self._rule_text("stop_1m")
        leaves_by_env = {env: sorted({f.leaf for f in self.cat.in_env("default", env)}
                                     & {f.leaf for f in self.cat.in_env("stop_1m", env)}) for env in envs}
        order = [k for k, _ in PAPER_PLANNERS] + [k for k, _ in FLOORS]
        leaves = sorted({leaf for ls in leaves_by_env.values() for leaf in ls},
                        key=lambda s: (order.index(s.split("__")[0]) if s.split("__")[0] in order else len(order), s))
        ranks = {}
        for env in envs:
            for rule in ("default", "stop_1m"):
                srs = {leaf: self.stats.row((self.cat.get(rule, env, leaf),)).sr.value for leaf in leaves_by_env[env]}
                for leaf, v in srs.items():
                    better = sum(1 for w in srs.values() if w > v)
                    tie = sum(1 for w in srs.values() if w == v) > 1
                    ranks[(env, rule, leaf)] = f"{better + 1}{'=' if tie else ''}"
        sec = Section(None)
        for leaf in leaves:
            cells = []
            for env in envs:
                present = leaf in leaves_by_env[env]
                for m in (SR, MTD):
                    for rule in ("default", "stop_1m"):
                        f = self.cat.get(rule, env, leaf) if present else None
                        cells.append(self._ours(b, rule, (f,) if f else (), m, False, tests))
                for rule in ("default", "stop_1m"):
                    cells.append(Text(ranks.get((env, rule, leaf), MISSING)))
            sec.rows.append(Row(f"`{leaf}`", cells))
        cols = [f"SR (%), {d_rule}", f"SR (%), {l_rule}", f"MTD (m), {d_rule}", f"MTD (m), {l_rule}",
                f"rank, {d_rule}", f"rank, {l_rule}"]
        groups = [(ENV_TITLES[env], list(cols)) for env in envs]
        notes = [N.STOP_RULES.format(strict=d_rule, loose=l_rule), N.RANKS,
                 *self._cell_notes("default", envs, None, tests, [sec])[0:1]]
        refs = []
        for env in envs:
            for rule, txt in (("default", d_rule), ("stop_1m", l_rule)):
                r = self.reference(rule, env)
                refs.append(f"{env} {txt}: `{r.rel}`" if r else f"{env} {txt}: none")
        notes.append(N.STOP_RULE_SIGNIFICANCE.format(dagger=DAGGER, alpha=ALPHA, refs="; ".join(refs)))
        if any(isinstance(c, Ours) and c.est is None for r in sec.rows for c in r.cells):
            notes.append(N.STOP_RULE_MISSING.format(missing=MISSING))
        skipped = [n for n in self.cat.notes if "stop rule" in n]
        notes += [f"Skipped: {n}" for n in skipped]
        if not sec.rows:
            notes.append(N.STOP_RULE_EMPTY)
        b.table = Table("stop_rule", "Stop-rule sensitivity: SR, MTD and rank under two convergence thresholds",
                        "How SR, MTD and the ranking of planners move with the one convention the paper leaves "
                        "open.", groups, [sec], notes, self._paired_md(tests))
        return b

    # ------------------------------------------------------------------ robustness

    def robustness(self) -> _Built:
        order = [k for k, _ in PAPER_PLANNERS] + [k for k, _ in FLOORS]
        table, used = robustness_table.build(self.cat, self.stats, SIM_ENVS, order, ENV_TITLES)
        return _Built(table, used)

    def _rule_text(self, rule: str) -> str:
        from .results_catalog import _preset_rule

        want = RULES[rule]
        metric, thr = (_preset_rule("env1") or ("position_std_m", float("nan"))) if want["threshold"] is None \
            else (want["metric"], want["threshold"])
        name = "std" if metric == "position_std_m" else metric
        return f"{name} < {_fmt_g(thr)} m" if metric == "position_std_m" else f"{name} < {_fmt_g(thr)}"


# ----------------------------------------------------------------------------- formatting helpers

def _pp(d) -> str:
    """A difference of shares as percentage points with its interval."""
    return "n/a" if math.isnan(d.value) else f"{100 * d.value:+.1f} [{100 * d.lo:+.1f}, {100 * d.hi:+.1f}]"


def _metres(d) -> str:
    """A difference in metres with its interval."""
    return "n/a" if math.isnan(d.value) else f"{d.value:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}]"


def _what_variant_is(variant: str | None) -> str:
    """What a training variant is when its name does not say it (the CIG-RL study's supervised arms):
    " (...)" or ""."""
    parts = str(variant or "").split("+")
    if "dagger" in parts:
        return (" (behaviour cloning of Infotaxis, no critic: the DAgger control of the supervised arm; not the "
                "paper's method)")
    if any(p.startswith("imitate") for p in parts):
        return " (supervised by Infotaxis: not the paper's method)"
    return ""


def _unique(tests: list[_Test]) -> list[_Test]:
    """``tests`` without repeats (a row and reference tested in two tables' cells), first seen first."""
    seen, out = set(), []
    for t in tests:
        key = (tuple(f.rel for f in t.row), tuple(f.rel for f in t.ref))
        if key not in seen:
            seen.add(key)
            out.append(t)
    return out
