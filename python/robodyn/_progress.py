"""The progress bar that ``Robot.simulate(progress=True)`` shows: simulated time out of t_final."""

import sys


class ProgressBar:
    """Called with the simulated time; uses tqdm when installed, else a text bar on stderr."""

    def __init__(self, t_final: float):
        self.t_final = float(t_final)
        self.done = 0.0
        self.closed = False
        try:
            from tqdm import tqdm

            self._bar = tqdm(total=self.t_final, desc="simulate", unit="s (simulated)",
                             bar_format="{desc}: {n:.3f}/{total:.3f} s |{bar}| {elapsed}<{remaining}")
        except ImportError:
            self._bar = None

    def __call__(self, t: float) -> None:
        if self.closed:
            return
        t = min(float(t), self.t_final)
        finished = t >= self.t_final
        if self._bar is not None:
            self._bar.update(t - self.done)
            if finished:
                self._bar.close()
        else:
            width = 40
            filled = int(width * t / self.t_final) if self.t_final > 0 else width
            sys.stderr.write(
                f"\rsimulate t = {t:.3f} / {self.t_final:.3f} s [{'#' * filled}{'.' * (width - filled)}]"
            )
            if finished:
                sys.stderr.write("\n")
            sys.stderr.flush()
        self.done = t
        self.closed = finished
