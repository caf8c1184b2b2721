"""The sweep, ``ste-bench sweep --spec FILE``: every cell of a spec (``sweep/spec.py``), trained where missing,
evaluated where stale, skipped where its checkpoint and results already match the code and config.

A sweep is made of the resumable pieces the CLI already has, so an interrupted sweep resumes when rerun:
trainings go through ``training.train`` (the planner's ``learn``, as ``ste-bench train``: a rerun
continues from the last checkpoint) and evaluations through ``evaluate.evaluate`` (as ``ste-bench run``:
a rerun runs only the missing scenarios, and a truncated last row is repaired, the original backed up).

**The plan** (printed first; ``--dry-run`` prints it and stops).  For each cell:

* *train* (learned planners, per seed): the training folder ``TRAIN_OUT/train/<env>/<agent>[__<variant>]/
  <profile>-seed<S>`` is *skipped* when its manifest says ``status == "complete"`` and is bound to the
  config ``train`` would bind now (agent config, variant, profile, seed, env spec and fingerprint);
  otherwise it is trained, or resumed from its last checkpoint.  A folder bound to another config is
  *stale*: never overwritten; ``--rerun-stale`` moves it aside (``<folder>.stale-<time>``) and retrains.
* *evaluate*: the results folder is *skipped* when its manifest's config equals the one the cell binds
  (``records.resolved_config``: env spec and fingerprint, planner class and resolved config, for a
  checkpoint its sha256, variant, scenario source) and it holds every scenario id; otherwise the missing
  ids are run.  A folder bound to another config is *stale* (kept unless ``--rerun-stale``, as above).
* *unavailable*: a registered planner whose pip extra is not installed here (a name that is not
  registered is refused with the spec, before anything runs: ``spec.load_spec``).
* *failed*: a deterministic error found while planning that only the planner can tell (a config value
  it refuses, a ``module:Class`` path that does not import, two cells of one results folder): reported
  once, the other cells go on, and the sweep exits 1 at the end.  A field of the spec that breaks the
  format (an unknown planner, variant, env, ``env_set`` field or profile, bad seeds) is refused by
  ``spec.load_spec`` before anything runs.

**Estimated core-hours** come from measured rates: training, env steps per second from the training
manifests already on disk (``env_steps_per_s``; the same agent, variant and profile first, then the
same agent and profile, the same agent, any), else ``DEFAULT_TRAIN_STEPS_PER_S``; evaluation, the mean
``wall_time_s`` per episode of the results rows already on disk for the same planner and env, else
``DEFAULT_EVAL_S_PER_EPISODE``.  A budget given in episodes (the ``paper`` profile) is converted with the
mean episode length of the existing trainings on that env (else the profile's ``max_steps``).

**Running**: the trainings first, in parallel on the backend (one core each: ``run_each``), then each
evaluation in turn, its scenario chunks in parallel on the same backend; one progress bar over the cells
(tqdm on stderr, only on a terminal).  A cell that fails (a planner raising, a training error, a folder
held by another run) is reported once and the others go on; Ctrl-C / SIGTERM stop the sweep (rerun to
resume).
"""

from .plan import Unit, plan
from .plan_text import format_plan
from .rates import DEFAULT_EVAL_S_PER_EPISODE, DEFAULT_TRAIN_STEPS_PER_S, Rates, measure_rates
from .report import exit_code
from .run import SweepResult, run_sweep
from .spec import Cell, Spec, load_spec

__all__ = ["DEFAULT_EVAL_S_PER_EPISODE", "DEFAULT_TRAIN_STEPS_PER_S", "Cell", "Rates", "Spec", "SweepResult", "Unit",
           "exit_code", "format_plan", "load_spec", "measure_rates", "plan", "run_sweep"]

# Layout: spec (the cells as data), rates (measured rates), plan (what each cell needs), plan_text (the
# printed plan), run (running it), report (the summary and the exit code).
