"""A progress bar over a batch's tasks, counting the failed ones; silent off a terminal."""

from __future__ import annotations

from typing import Any, Self

__all__ = ["ProgressBar"]


class ProgressBar:
    """A rich progress bar over tasks, or nothing when off or stdout is not a terminal.

    rich is imported only when a bar is wanted, so a batch without one never loads it.
    """

    def __init__(self, total: int, enabled: bool) -> None:
        self.progress: Any = None
        self.failed = 0
        if not enabled:
            return
        from rich.console import Console

        console = Console()
        if not console.is_terminal:
            return
        self.progress = _progress(console)
        self.task = self.progress.add_task("batch", total=total, failed=0)

    def __enter__(self) -> Self:
        if self.progress is not None:
            self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.stop()

    def advance(self, failed: bool) -> None:
        """One more task done; ``failed`` when its row carries an error."""
        self.failed += int(failed)
        if self.progress is not None:
            self.progress.update(self.task, advance=1, failed=self.failed)


def _progress(console: Any) -> Any:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("[bold]batch"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
