"""The progress bar that ``Robot.simulate(progress=True)`` shows."""

import sys


class ProgressBar:
    """Called with the fraction done; uses tqdm when installed, else a text bar on stderr."""

    def __init__(self, total: int = 100):
        self.total = total
        self.done = 0
        try:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="simulate", unit="%")
        except ImportError:
            self._bar = None

    def __call__(self, fraction: float) -> None:
        step = int(round(fraction * self.total))
        if step <= self.done:
            return
        if self._bar is not None:
            self._bar.update(step - self.done)
            if step >= self.total:
                self._bar.close()
        else:
            width = 40
            filled = int(width * fraction)
            sys.stderr.write(f"\rsimulate [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}%")
            if step >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        self.done = step
