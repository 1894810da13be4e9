"""The replay buffer of `lerobot-awac train`: flat tensors, offline data kept at the front, online data in a ring.

One buffer serves both phases (the paper's design): offline pretraining samples the dataset's transitions; online
fine-tuning appends the new ones. Observations are stored raw (unnormalised) as the concatenation of the policy's
low-dim inputs, in `AWACConfig.state_feature_keys` order.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import Tensor


@dataclass
class Transitions:
    """A batch of transitions. `critic_mask` is False where s' is unknown (a dataset episode cut by its horizon)."""

    state: Tensor  # (N, S)
    action: Tensor  # (N, A)
    reward: Tensor  # (N,)
    next_state: Tensor  # (N, S)
    terminal: Tensor  # (N,) bool: a true termination, never a time limit
    truncated: Tensor  # (N,) bool: the episode was cut here by its horizon (or an unstable sim)
    critic_mask: Tensor  # (N,) bool

    def __len__(self) -> int:
        return self.state.shape[0]

    def as_dict(self) -> dict[str, Tensor]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def index(self, idx: Tensor) -> Transitions:
        return Transitions(**{k: v[idx] for k, v in self.as_dict().items()})

    @staticmethod
    def cat(parts: list[Transitions]) -> Transitions:
        return Transitions(**{f.name: torch.cat([getattr(p, f.name) for p in parts]) for f in fields(Transitions)})


class ReplayBuffer:
    """Fixed capacity, rows always stored at [0, len).

    With `keep_offline=True` (default) the offline rows [0, num_offline) are never overwritten and online rows cycle
    through the rest. With `keep_offline=False` offline and online rows share one ring, so online data gradually
    replaces the dataset (oldest first).
    """

    def __init__(self, capacity: int, state_dim: int, action_dim: int, keep_offline: bool = True):
        if capacity < 1:
            raise ValueError(f"buffer capacity must be >= 1, got {capacity}")
        self.capacity, self.keep_offline = capacity, keep_offline
        self.storage = Transitions(
            state=torch.empty(capacity, state_dim),
            action=torch.empty(capacity, action_dim),
            reward=torch.empty(capacity),
            next_state=torch.empty(capacity, state_dim),
            terminal=torch.empty(capacity, dtype=torch.bool),
            truncated=torch.empty(capacity, dtype=torch.bool),
            critic_mask=torch.empty(capacity, dtype=torch.bool),
        )
        self.num_offline_added = 0  # dataset transitions loaded
        self.online_added = 0  # online transitions ever added
        self._ring_added = 0  # rows ever written to the ring region

    @property
    def _protected(self) -> int:
        return self.num_offline_added if self.keep_offline else 0

    @property
    def _ring_length(self) -> int:
        return self.capacity - self._protected

    def __len__(self) -> int:
        return self._protected + min(self._ring_added, self._ring_length)

    @property
    def num_online(self) -> int:
        return min(self.online_added, self._ring_length)

    # ---- filling ------------------------------------------------------------------------------------------------

    def add_offline(self, data: Transitions) -> None:
        """Load dataset transitions; must come before any online data."""
        if self.online_added:
            raise RuntimeError("offline data must be added before any online transition")
        if self.num_offline_added + len(data) > self.capacity:
            raise ValueError(
                f"the dataset has {self.num_offline_added + len(data)} transitions but the buffer holds "
                f"{self.capacity}: raise --buffer_capacity."
            )
        start = self.num_offline_added
        self._write(torch.arange(start, start + len(data)), data)
        self.num_offline_added += len(data)
        if not self.keep_offline:
            self._ring_added = self.num_offline_added

    def add(self, data: Transitions) -> None:
        """Append online transitions, overwriting the oldest ring rows once full."""
        if self._ring_length <= 0:
            raise ValueError("no room for online data: the offline data fills the buffer; raise --buffer_capacity.")
        positions = torch.arange(self._ring_added, self._ring_added + len(data)) % self._ring_length
        self._write(self._protected + positions, data)
        self._ring_added += len(data)
        self.online_added += len(data)

    def _write(self, idx: Tensor, data: Transitions) -> None:
        for name, value in data.as_dict().items():
            target = getattr(self.storage, name)
            target[idx] = value.to(target.dtype)

    # ---- sampling -----------------------------------------------------------------------------------------------

    def sample(
        self, batch_size: int, online_ratio: float | None = None, generator: torch.Generator | None = None
    ) -> Transitions:
        """Uniform over all stored rows, or (keep_offline only) a fixed fraction of each batch from online rows."""
        if len(self) == 0:
            raise RuntimeError("the replay buffer is empty: load a dataset or collect online data first")
        if online_ratio is None or self.num_online == 0 or self.num_offline_added == 0:
            return self.storage.index(torch.randint(0, len(self), (batch_size,), generator=generator))
        if not self.keep_offline:
            raise ValueError("online_ratio needs keep_offline=True (offline and online rows must stay apart)")
        n_online = min(batch_size, max(1, round(online_ratio * batch_size)))
        offline = torch.randint(0, self.num_offline_added, (batch_size - n_online,), generator=generator)
        online = self._protected + torch.randint(0, self.num_online, (n_online,), generator=generator)
        return self.storage.index(torch.cat([offline, online]))

    # ---- resume ---------------------------------------------------------------------------------------------------

    def _online_rows(self) -> Tensor:
        """Physical rows of the stored online transitions, oldest first."""
        positions = torch.arange(self._ring_added - self.num_online, self._ring_added) % self._ring_length
        return self._protected + positions

    def online_state_dict(self) -> dict[str, Tensor]:
        """The online transitions (oldest first) and counters; offline rows are reloaded from the dataset."""
        return {**self.storage.index(self._online_rows()).as_dict(), "online_added": torch.tensor(self.online_added)}

    def load_online_state_dict(self, state: dict[str, Tensor]) -> None:
        """Restore online rows at the positions they had (call after `add_offline`, as at the original start)."""
        if self.online_added:
            raise RuntimeError("load_online_state_dict expects a buffer without online data")
        data = Transitions(**{f.name: state[f.name] for f in fields(Transitions)})
        skipped = int(state["online_added"]) - len(data)  # overwritten rows that were not saved
        self._ring_added += skipped
        self.online_added = skipped
        self.add(data)
