"""Progress on a terminal: one place that decides whether there is one (a terminal, and not CI)
and draws the bar (tqdm); a run's steps (`StepProgress`) and a campaign's runs
(`CampaignProgress`) are its two uses. In a pipe or on CI there is no bar: a run shows nothing,
a campaign one plain line per finished run."""
import os
import sys

from .campaign_worker import COMPLETED, FAILED


def on_terminal(stream) -> bool:
    """Whether a bar can be drawn on `stream`: a terminal, outside CI."""
    return stream.isatty() and not os.environ.get("CI")


class ProgressBar:
    """A tqdm bar on `stream` if it is a terminal (`enabled`), else nothing; made when first
    needed (tqdm is imported then)."""

    def __init__(self, unit: str, stream=sys.stderr, **bar_options):
        self.stream = stream
        self.enabled = on_terminal(stream)
        self.unit = unit
        self.bar_options = bar_options
        self.bar = None

    def open(self, total: int):
        """The bar, made for `total` items if it is not there yet (None when disabled)."""
        if self.enabled and self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, file=self.stream, unit=self.unit,
                            dynamic_ncols=True, **self.bar_options)
        return self.bar

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class StepProgress:
    """A run's progress: `progress(done, total, time_s)` after each step (or chunk of
    steps), with elapsed time, the time left and the simulated time."""

    def __init__(self, stream=sys.stderr):
        self._bar = ProgressBar(
            "step", stream, leave=True, mininterval=0.2,
            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} steps "
                       "[{elapsed} elapsed, {remaining} left{postfix}]")

    @property
    def enabled(self) -> bool:
        return self._bar.enabled

    def __call__(self, done: int, total: int, time_s: float | None = None) -> None:
        bar = self._bar.open(total)
        if bar is None:
            return
        bar.update(done - bar.n)
        if time_s is not None and bar.n == bar.last_print_n:   # just redrawn: cheap enough
            bar.set_postfix_str(f"t = {time_s:.2f} s", refresh=False)
        if done >= total:
            if time_s is not None:
                bar.set_postfix_str(f"t = {time_s:.2f} s", refresh=False)
            self._bar.close()


class CampaignProgress:
    """A campaign's progress: finished, failed, running and remaining runs and the time
    left on a terminal; one plain line per finished run (given to `log`) elsewhere."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total = total
        self.done = self.failed = 0
        self._running = 0
        self.bar = ProgressBar("run", stream).open(total)

    def _postfix(self) -> None:
        if self.bar is not None:
            running = min(self._running, self.total - self.done)
            self.bar.set_postfix_str(f"{self.failed} failed, {running} running, "
                                     f"{self.total - self.done - running} not started",
                                     refresh=False)

    def running(self, count: int) -> None:
        self._running = count
        self._postfix()
        if self.bar is not None:
            self.bar.refresh()

    def finished(self, label: str, row: dict, log) -> None:
        self.done += 1
        self.failed += row["status"] == FAILED
        line = f"  [{self.done:{len(str(self.total))}d}/{self.total}] {label}: {row['status']}" \
               f"{' (' + row['error'] + ')' if row.get('error') else ''}" \
               f" ({row.get('wall_time_s', 0.0):.1f} s)"
        if self.bar is None:
            log(line)
            return
        if row["status"] != COMPLETED:
            self.bar.write(line, file=self.bar.fp)
        self._postfix()
        self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
