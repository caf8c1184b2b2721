"""The plan a sweep prints before it runs (and all that ``--dry-run`` prints): one line per unit, the
totals, the rates the estimates used."""

from __future__ import annotations

from .plan import Unit
from .rates import Rates
from .spec import Spec


def _hours(core_s: float) -> str:
    return f"{core_s / 3600:.2f}"


def format_plan(spec: Spec, units: list[Unit], rates: Rates, backend: str, workers: int) -> str:
    rows = []
    for i, u in enumerate(units, 1):
        if u.status == "unavailable":
            train, ev = "-", u.message
        elif u.status == "failed" and u.train_action == "-" and u.eval_action == "-":
            train, ev = "-", f"FAILS: {u.message}"
        else:
            train = u.train_action if u.train_action in ("-", "skip") else f"{u.train_action} ({u.train_detail})"
            if u.train_action == "skip":
                train = f"skip ({u.train_detail})"
            ev = f"{u.eval_action} ({u.eval_detail})" if u.eval_action != "-" else "-"
            if u.status == "failed":
                ev = f"FAILS: {u.message}"
        rows.append((str(i), u.cell.table, u.name(), train, ev, _hours(u.core_s) if u.core_s else "0"))
    head = ("#", "table", "cell", "train", "evaluate", "core-h")
    widths = [max(len(r[k]) for r in [head, *rows]) for k in range(4)]
    lines = [f"sweep {spec.path}: {len(units)} cells, backend {backend}, {workers} worker(s)"]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {:<}  {:>}"
    lines.append(fmt.format(*head))
    lines += [fmt.format(*r) for r in rows]
    n_train = sum(u.train_action in ("train", "resume") and u.status == "planned" for u in units)
    n_eval = sum(u.eval_action in ("evaluate", "after training") and u.status == "planned" for u in units)
    n_skip = sum(u.status == "planned" and u.eval_action == "skip" and u.train_action in ("-", "skip")
                 for u in units)
    n_stale = sum(u.status == "planned" and "stale" in (u.train_action, u.eval_action) for u in units)
    n_unav = sum(u.status == "unavailable" for u in units)
    n_fail = sum(u.status == "failed" for u in units)
    train_s = sum(u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                  for u in units if u.status == "planned" and u.train_action in ("train", "resume"))
    total_s = sum(u.core_s for u in units if u.status == "planned")
    lines.append(f"plan: {n_train} to train, {n_eval} to evaluate, {n_skip} up to date, {n_stale} stale, "
                 f"{n_unav} not available here, {n_fail} failing; estimated {_hours(total_s)} core-hours "
                 f"({_hours(train_s)} training, {_hours(total_s - train_s)} evaluation; about "
                 f"{_hours(_wall_s(units, rates, workers))} h on {workers} core(s))")
    used = sorted({(u.planner_name, u.cell.variant, u.profile) for u in units
                   if u.status == "planned" and u.train_action in ("train", "resume")})
    for agent, variant, prof in used:
        rate, src = rates.steps_per_s(agent, variant, prof)
        lines.append(f"  rate: training {agent} {variant} ({prof}) {rate:.1f} env steps/s [{src}]")
    evals = sorted({(u.planner_name, u.eval_args.get("env").name if u.eval_args else u.cell.env) for u in units
                    if u.status == "planned" and u.eval_action in ("evaluate", "after training")})
    for planner, env in evals:
        s, src = rates.s_per_episode(planner, env)
        lines.append(f"  rate: evaluating {planner} on {env} {s:.3f} s/episode [{src}]")
    if n_stale:
        lines.append("stale folders are kept; rerun with --rerun-stale to move them aside (<folder>.stale-<time>) "
                     "and redo them")
    return "\n".join(lines)


def _wall_s(units: list[Unit], rates: Rates, workers: int) -> float:
    """Rough wall time: trainings spread over the workers (one core each), then evaluations over all."""
    trains = sorted((u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                     for u in units if u.status == "planned" and u.train_action in ("train", "resume")),
                    reverse=True)
    lanes = [0.0] * max(1, workers)
    for t in trains:
        lanes[lanes.index(min(lanes))] += t
    train_s = sum(u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                  for u in units if u.status == "planned" and u.train_action in ("train", "resume"))
    eval_s = sum(u.core_s for u in units if u.status == "planned") - train_s
    return max(lanes) + eval_s / max(1, workers)
