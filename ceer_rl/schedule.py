"""Settings that change along a training run, keyed by iteration.

``schedule`` in a run's config is a list of phases, each ``{start: ITERATION, set: {...}}``
with the settings in which the iterations from ``start`` (to the next phase's start) differ
from the config's own values; iterations before the first phase use the config as it is. The
config's values are therefore the recipe's last ones, and the schedule tells how it got there.
A phase may set ``task.*`` (the env is rebuilt at the phase's start, keeping its state) and
``algo.algorithm.{learning_rate, schedule, entropy_coef, imitation}`` (``imitation``: the
student's stage, ``ceer_rl.student.StudentPPO``) and ``algo.algorithm.{class_name, gradient_length,
loss_type}``: another rsl-rl algorithm for the phase (``Distillation`` before PPO: the runner is
rebuilt at the phase's start, its policy carried over). ``average_saves: {first: IT, every:
N}`` starts a phase from the mean of the run's saves ``first, first + N, ..., start - 1``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

from ceer_rl.config import task_of, to_dict

ALGORITHM_KEYS = ("learning_rate", "schedule", "entropy_coef", "imitation", "class_name", "gradient_length",
                  "loss_type")
"""The keys of ``algo.algorithm`` a phase may set."""


@dataclass(frozen=True)
class Phase:
    index: int
    start: int
    overrides: dict[str, Any]
    average_first: int | None = None
    average_every: int = 50

    def average_iterations(self) -> list[int]:
        """The saves whose mean this phase starts from (empty: none)."""
        if self.average_first is None:
            return []
        return list(range(self.average_first, self.start, self.average_every))


def read_schedule(cfg: DictConfig) -> list[Phase]:
    """The phases of ``cfg.schedule``, checked: increasing starts, settable keys only, and each
    phase's settings valid for the task (an unknown field or a wrong type names the phase)."""
    raw = to_dict(cfg).get("schedule") or []
    if not isinstance(raw, list):
        raise ValueError(f"schedule: expected a list of phases {{start: ITERATION, set: {{...}}}}, got {raw!r}")
    phases: list[Phase] = []
    for i, entry in enumerate(raw):
        where = f"schedule[{i}]"
        if not isinstance(entry, dict) or not isinstance(entry.get("start"), int) or entry["start"] < 0:
            raise ValueError(f"{where}: expected {{start: ITERATION >= 0, set: {{...}}}}, got {entry!r}")
        unknown = sorted(set(entry) - {"start", "set", "average_saves"})
        if unknown:
            raise ValueError(f"{where}.{unknown[0]}: not a phase key; expected start, set, average_saves")
        if phases and entry["start"] <= phases[-1].start:
            raise ValueError(f"{where}.start: {entry['start']}; phases must start at increasing iterations "
                             f"(the one before starts at {phases[-1].start})")
        overrides = entry.get("set") or {}
        _check_keys(overrides, f"{where}.set")
        avg = entry.get("average_saves")
        first, every = None, 50
        if avg is not None:
            if not (isinstance(avg, dict) and set(avg) <= {"first", "every"} and isinstance(avg.get("first"), int)
                    and isinstance(avg.get("every", 50), int) and avg.get("every", 50) > 0
                    and avg["first"] < entry["start"]):
                raise ValueError(f"{where}.average_saves: {avg!r}; expected {{first: IT < start, every: N > 0}}")
            first, every = avg["first"], avg.get("every", 50)
        phase = Phase(i, entry["start"], overrides, first, every)
        try:
            task_of(config_at(cfg, phase))
        except (TypeError, ValueError, KeyError) as exc:
            raise ValueError(f"{where}.set: {exc}") from None
        phases.append(phase)
    return phases


def _check_keys(overrides: dict, where: str) -> None:
    unknown = sorted(set(overrides) - {"task", "algo"})
    if unknown:
        raise ValueError(f"{where}.{unknown[0]}: a phase may set task.* and algo.algorithm."
                         f"{{{','.join(ALGORITHM_KEYS)}}}")
    algo = overrides.get("algo") or {}
    bad = [f"algo.{k}" for k in algo if k != "algorithm"]
    bad += [f"algo.algorithm.{k}" for k in (algo.get("algorithm") or {}) if k not in ALGORITHM_KEYS]
    if bad:
        raise ValueError(f"{where}.{bad[0]}: cannot change during a run; a phase may set algo.algorithm."
                         f"{{{','.join(ALGORITHM_KEYS)}}}")


def phase_at(phases: list[Phase], iteration: int) -> Phase | None:
    """The phase that iteration ``iteration`` belongs to (None: before the first, or no schedule)."""
    current = None
    for phase in phases:
        if phase.start <= iteration:
            current = phase
    return current


def phase_end(phases: list[Phase], iteration: int, last: int) -> int:
    """The first iteration after ``iteration`` that starts a phase, or ``last``."""
    return min([p.start for p in phases if p.start > iteration] + [last])


def config_at(cfg: DictConfig, phase: Phase | None) -> DictConfig:
    """``cfg`` with ``phase``'s settings merged in (typed keys stay typed: a wrong type is an error)."""
    out = OmegaConf.merge(cfg, {})
    if phase is not None and phase.overrides:
        if "algo" in out:  # rsl-rl's untyped dict: a phase may add another algorithm's keys
            OmegaConf.set_struct(out.algo, False)
        out = OmegaConf.merge(out, phase.overrides)
    return out


def describe(phase: Phase | None) -> str:
    """One line: the phase and the settings it changes."""
    if phase is None:
        return "the config's settings"
    flat = _flatten(phase.overrides)
    text = ", ".join(f"{k}={v}" for k, v in flat.items()) or "the config's settings"
    avg = phase.average_iterations()
    if avg:
        text += f"; from the mean of the saves {avg[0]}-{avg[-1]}"
    return f"phase {phase.index} (from iteration {phase.start}): {text}"


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out
