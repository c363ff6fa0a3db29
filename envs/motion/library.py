"""Many clips in flat arrays, sampled for N worlds at once, with failure-weighted bins.

Time-indexed lookups interpolate between frames: positions and joints linearly,
orientations by slerp. Adaptive sampling splits every clip into bins of ``bin_s``
seconds; a bin's weight is a moving average of the failure rate of episodes that
started in it, mixed with a uniform share so every bin keeps being visited.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ceer_envs import math_np
from ceer_envs.motion.clip import MotionClip, load_motion

_POS_KEYS = ("joint_pos", "joint_vel", "body_pos_w", "body_lin_vel_w", "body_ang_vel_w")


@dataclass
class MotionFrame:
    """Reference state of N worlds. Shapes: (N, 29), (N, B, 3), (N, B, 4)."""

    joint_pos: np.ndarray
    joint_vel: np.ndarray
    body_pos_w: np.ndarray
    body_quat_w: np.ndarray
    body_lin_vel_w: np.ndarray
    body_ang_vel_w: np.ndarray


DEFAULT_UNIFORM_RATIO = 0.1
"""Share of episodes that start in a uniformly drawn bin unless a task sets its own."""


def bin_probabilities(failure_rate: np.ndarray, uniform_ratio: float) -> np.ndarray:
    """Probability that an episode starts in each bin: ``uniform_ratio`` spread evenly, the
    rest in proportion to the bins' failure rates (evenly too while none has failed)."""
    nb = len(failure_rate)
    total = failure_rate.sum()
    weighted = failure_rate / total if total > 0 else np.full(nb, 1.0 / nb)
    return (1.0 - uniform_ratio) * weighted + uniform_ratio / nb


def bin_group_index(clip_groups: list[str], bin_clip: np.ndarray) -> tuple[list[str], np.ndarray]:
    """The distinct groups in order of first appearance, and each bin's index into them."""
    names = list(dict.fromkeys(clip_groups))
    return names, np.array([names.index(g) for g in clip_groups], dtype=int)[bin_clip]


def start_probabilities(failure_rate: np.ndarray, uniform_ratio: float, bin_group: np.ndarray,
                        group_shares: dict[int, float]) -> np.ndarray:
    """Probability that an episode starts in each bin when the clip groups of ``group_shares``
    (group index -> share) take fixed shares of the episodes: each share is drawn over the
    group's own bins by :func:`bin_probabilities`, and what is left over over all the bins."""
    p = (1.0 - sum(group_shares.values())) * bin_probabilities(failure_rate, uniform_ratio)
    for g, share in group_shares.items():
        own = bin_group == g
        p[own] += share * bin_probabilities(failure_rate[own], uniform_ratio)
    return p


def group_share_indices(group_shares: dict[str, float] | None, group_names: list[str],
                        field: str = "group_shares") -> dict[int, float]:
    """``group_shares`` by group index, checked: known groups, shares >= 0 that sum to at most 1."""
    shares = dict(group_shares or {})
    unknown = [g for g in shares if g not in group_names]
    if unknown:
        raise ValueError(f"{field}: {unknown} are not clip groups of this library; expected some of "
                         f"{group_names} (a clip's group is the folder it is in)")
    bad = {g: s for g, s in shares.items() if not (isinstance(s, int | float) and s >= 0)}
    if bad or sum(shares.values()) > 1.0 + 1e-9:
        raise ValueError(f"{field}: {shares}: expected shares >= 0 of the episode starts that sum to at most 1")
    return {group_names.index(g): float(s) for g, s in shares.items()}


class MotionLibrary:
    def __init__(self, clips: list[MotionClip], bin_s: float = 1.0, uniform_ratio: float = DEFAULT_UNIFORM_RATIO,
                 failure_ema: float = 0.1, groups: list[str] | None = None,
                 group_shares: dict[str, float] | None = None) -> None:
        """``groups``: a label per clip (``from_paths``: its folder, e.g. the source) for
        :meth:`failure_rate_by_group`. ``group_shares``: fixed shares of the episode starts
        for some groups (e.g. ``{"omomo": 0.05}``; :func:`start_probabilities`), so that a
        group of a few short clips is not lost among thousands of bins of long ones."""
        if not clips:
            raise ValueError("MotionLibrary needs at least one clip")
        if not 0.0 <= uniform_ratio <= 1.0:
            raise ValueError(f"uniform_ratio={uniform_ratio}: expected a share in [0, 1] of the episodes "
                             "started in bins drawn uniformly")
        self.fps = clips[0].fps
        self.body_names = clips[0].body_names
        for c in clips:
            if c.fps != self.fps or c.body_names != self.body_names:
                raise ValueError(f"clip {c.name!r}: fps {c.fps} and bodies must match the first clip "
                                 f"({self.fps} fps); resample it with G1Kinematics.resample")
        clips = [c.in_joint_order() for c in clips]
        self.names = [c.name for c in clips]
        self.groups = list(groups) if groups is not None else [""] * len(clips)
        if len(self.groups) != len(clips):
            raise ValueError(f"groups: {len(self.groups)} labels for {len(clips)} clips")
        self.lengths = np.array([c.num_frames for c in clips])
        self.starts = np.concatenate(([0], np.cumsum(self.lengths)[:-1]))
        self.durations_s = (self.lengths - 1) / self.fps
        self.arrays = {k: np.concatenate([getattr(c, k) for c in clips]) for k in (*_POS_KEYS, "body_quat_w")}
        # bins
        nbins = np.maximum(1, np.ceil(self.durations_s / bin_s - 1e-9).astype(int))
        self.bin_clip = np.repeat(np.arange(len(clips)), nbins)
        self.bin_t0 = np.concatenate([np.arange(n) * bin_s for n in nbins])
        self.bin_t1 = np.minimum(self.bin_t0 + bin_s, self.durations_s[self.bin_clip])
        self.uniform_ratio = uniform_ratio
        self.failure_ema = failure_ema
        self.bin_failure_rate = np.zeros(len(self.bin_clip))
        """Moving average of the failure rate of episodes started in each bin."""
        self._group_names, self._bin_group = bin_group_index(self.groups, self.bin_clip)
        self._bins_per_group = np.bincount(self._bin_group, minlength=len(self._group_names))
        self.group_shares = group_share_indices(group_shares, self._group_names)
        """Fixed shares of the episode starts by group index."""

    @classmethod
    def from_paths(cls, paths: list[Path], mirrored: bool = False, **kwargs) -> MotionLibrary:
        """Clips from files and folders of ``.npz``; ``mirrored`` adds each clip's left-right
        mirror image (``<name>_mirrored``, same group)."""
        files: list[Path] = []
        for p in map(Path, paths):
            files.extend(sorted(p.rglob("*.npz")) if p.is_dir() else [p])
        if not files:
            raise FileNotFoundError(f"no .npz clips in {[str(p) for p in paths]}")
        clips, groups = [load_motion(f) for f in files], [f.parent.name for f in files]
        if mirrored:
            from ceer_envs.motion.mirror import mirror_clip

            clips += [mirror_clip(c) for c in clips]
            groups += groups
        return cls(clips, groups=groups, **kwargs)

    def state_dict(self) -> dict:
        """The bins' failure rates with the clip names and bin counts they belong to."""
        return {"clip_names": list(self.names), "clip_bins": np.bincount(self.bin_clip).tolist(),
                "clip_groups": list(self.groups), "bin_failure_rate": self.bin_failure_rate.tolist()}

    def load_state_dict(self, state: dict) -> int:
        """Restore the failure rates of the clips that ``state`` and this library share (same
        name, same number of bins). The other clips' bins, which the saved run never tried,
        start at the restored bins' mean rate: at 0 only the uniform share would ever start
        an episode in a clip added on a resume (0.2 % of the episodes per 60 s clip in a library
        of 2,900 bins). Returns the number of clips restored."""
        names, counts, rates = state["clip_names"], state["clip_bins"], np.asarray(state["bin_failure_rate"], float)
        if len(names) != len(counts) or int(np.sum(counts)) != len(rates):
            raise ValueError(f"motion library state: {len(names)} clip names, {len(counts)} bin counts "
                             f"and {len(rates)} rates do not match")
        saved_start = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(int)
        own_counts = np.bincount(self.bin_clip, minlength=self.num_clips)
        own_start = np.searchsorted(self.bin_clip, np.arange(self.num_clips))
        index = {n: i for i, n in enumerate(self.names)}
        restored = 0
        seen = np.zeros(len(self.bin_failure_rate), dtype=bool)
        for i, name in enumerate(names):
            j = index.get(name)
            if j is not None and own_counts[j] == counts[i]:
                self.bin_failure_rate[own_start[j]:own_start[j] + counts[i]] = \
                    rates[saved_start[i]:saved_start[i] + counts[i]]
                restored += 1
                seen[own_start[j]:own_start[j] + counts[i]] = True
        if restored and not seen.all():
            self.bin_failure_rate[~seen] = self.bin_failure_rate[seen].mean()
        return restored

    def failure_rate_by_group(self) -> dict[str, float]:
        """Mean of the bins' failure-rate averages per clip group (every bin of 1 s counts once)."""
        sums = np.bincount(self._bin_group, weights=self.bin_failure_rate, minlength=len(self._group_names))
        return {g: float(sums[k] / self._bins_per_group[k]) for k, g in enumerate(self._group_names)}

    @property
    def num_clips(self) -> int:
        return len(self.names)

    def bin_probabilities(self) -> np.ndarray:
        return start_probabilities(self.bin_failure_rate, self.uniform_ratio, self._bin_group, self.group_shares)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Start points of n episodes: (clip ids (n,), times in s (n,))."""
        b = rng.choice(len(self.bin_clip), size=n, p=self.bin_probabilities())
        t = rng.uniform(self.bin_t0[b], self.bin_t1[b])
        return self.bin_clip[b], t

    def bin_of(self, clip_ids: np.ndarray, times_s: np.ndarray) -> np.ndarray:
        first = np.searchsorted(self.bin_clip, clip_ids, side="left")
        last = np.searchsorted(self.bin_clip, clip_ids, side="right") - 1
        k = np.floor(times_s / np.maximum(self.bin_t1[first] - self.bin_t0[first], 1e-9)).astype(int)
        return np.clip(first + k, first, last)

    def update_failures(self, clip_ids: np.ndarray, start_times_s: np.ndarray, failed: np.ndarray) -> None:
        """Feed back finished episodes: where they started and whether they failed."""
        if len(clip_ids) == 0:
            return
        bins = self.bin_of(np.asarray(clip_ids), np.asarray(start_times_s))
        count = np.bincount(bins, minlength=len(self.bin_clip))
        fails = np.bincount(bins, weights=np.asarray(failed, dtype=float), minlength=len(self.bin_clip))
        seen = count > 0
        a = self.failure_ema
        self.bin_failure_rate[seen] = (1 - a) * self.bin_failure_rate[seen] + a * fails[seen] / count[seen]

    def _frame_index(self, clip_ids, times_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The frames (global indices) around ``times_s`` in each clip and the weight of the later one."""
        clip_ids = np.asarray(clip_ids)
        f = np.clip(np.asarray(times_s, dtype=float), 0.0, self.durations_s[clip_ids]) * self.fps
        i0 = np.minimum(np.floor(f).astype(int), self.lengths[clip_ids] - 1)
        i1 = np.minimum(i0 + 1, self.lengths[clip_ids] - 1)
        return self.starts[clip_ids] + i0, self.starts[clip_ids] + i1, f - i0

    def frame(self, clip_ids: np.ndarray, times_s: np.ndarray) -> MotionFrame:
        """Interpolated reference at ``times_s`` (clamped to each clip's end)."""
        g0, g1, a = self._frame_index(clip_ids, times_s)
        out = {}
        for key in _POS_KEYS:
            arr = self.arrays[key]
            w = a.reshape((-1,) + (1,) * (arr.ndim - 1))
            out[key] = (1.0 - w) * arr[g0] + w * arr[g1]
        q = self.arrays["body_quat_w"]
        out["body_quat_w"] = math_np.quat_slerp(q[g0], q[g1], np.broadcast_to(a[:, None], q[g0].shape[:-1]))
        return MotionFrame(**out)

    def root_at(self, clip_ids: np.ndarray, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pelvis (body 0) of :meth:`frame` alone: position (n, 3) and quaternion (n, 4)."""
        g0, g1, a = self._frame_index(clip_ids, times_s)
        pos = self.arrays["body_pos_w"]
        q = self.arrays["body_quat_w"]
        return ((1.0 - a[:, None]) * pos[g0, 0] + a[:, None] * pos[g1, 0],
                math_np.quat_slerp(q[g0, 0], q[g1, 0], a))

    def ended(self, clip_ids: np.ndarray, times_s: np.ndarray) -> np.ndarray:
        return np.asarray(times_s) >= self.durations_s[np.asarray(clip_ids)]
