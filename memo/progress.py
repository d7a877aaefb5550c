"""A rich progress bar showing return and steps/s (off in tests and non-interactive runs)."""

from __future__ import annotations

import math
import sys

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
from rich.progress import Progress as _RichProgress


class Progress:
    def __init__(self, label: str, total: int, done: int = 0, enabled: bool = True):
        self.enabled = enabled
        self.label, self.total, self.done = label, total, done

    def __enter__(self) -> Progress:
        if self.enabled:
            self._p = _RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(bar_width=24),
                MofNCompleteColumn(),
                TextColumn("{task.fields[info]}"),
                TimeRemainingColumn(),
                # piped output (a log, a notebook) gets 120 columns, not rich's 80: the steps and
                # the return stay whole, as in morphogen's tables
                console=Console(width=None if sys.stdout.isatty() else 120),
            )
            self._p.__enter__()
            self._task = self._p.add_task(self.label, total=self.total, completed=self.done, info="")
        return self

    def update(self, done: int, row: dict) -> None:
        if not self.enabled:
            return
        parts = []
        for key, fmt in (
            ("return", "ret {:.2f}"),
            ("eval_return", "eval {:.2f}"),
            ("val_nll", "val nll {:.3f}"),
            ("steps_per_s", "{:.0f} steps/s"),
        ):
            v = row.get(key)
            if isinstance(v, float) and not math.isnan(v):
                parts.append(fmt.format(v))
        self._p.update(self._task, completed=done, info="  ".join(parts))

    def __exit__(self, *exc) -> None:
        if self.enabled:
            self._p.__exit__(*exc)
