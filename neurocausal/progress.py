"""Progress of long runs: a tqdm bar on a terminal, periodic one-line reports in logs.

On a terminal the bar redraws in place. When stderr is not a terminal (batch jobs, CI,
``nohup``, a pipe) a line such as ``touch events (seed 0): 50/200 (25 %), 312 attempts,
1.3 per s, ETA 1 min 55 s`` is printed at most every ``every`` seconds and once at the end,
so that a log shows that the run is alive and how far it is. ``enabled=False`` (the
commands' ``-q``) prints nothing.
"""
from __future__ import annotations

import sys
import time


def _duration(s: float) -> str:
    s = max(0.0, float(s))
    if s < 60:
        return f"{s:.0f} s"
    m, s = divmod(int(round(s)), 60)
    return f"{m} min {s:02d} s" if m < 60 else f"{m // 60} h {m % 60:02d} min"


class LogProgress:
    """The tqdm calls the loops make (``update``, ``set_postfix_str``, ``close``), as lines.

    Parameters
    ----------
    total : int
    desc : str
    every : float
        s between two lines (the first after ``every / 3`` s, so a short run prints one line
        at its end only).
    stream : file, default sys.stderr
    """

    def __init__(self, total, desc: str, every: float = 30.0, stream=None):
        self.total, self.desc, self.every = int(total), desc, float(every)
        self.stream = stream or sys.stderr
        self.n, self.postfix = 0, ""
        self.t0 = time.perf_counter()
        self.next = self.t0 + self.every / 3
        self.closed = False

    def line(self) -> str:
        dt = time.perf_counter() - self.t0
        rate = self.n / dt if dt > 0 else 0.0
        pct = f" ({100 * self.n / self.total:.0f} %)" if self.total else ""
        eta = f", ETA {_duration((self.total - self.n) / rate)}" if rate > 0 and self.n < self.total else ""
        extra = f", {self.postfix}" if self.postfix else ""
        speed = f"{rate:.0f}" if rate >= 10 else f"{rate:.2g}"
        return f"{self.desc}: {self.n}/{self.total}{pct}{extra}, {speed} per s{eta}"

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.perf_counter()
        if now >= self.next:
            print(self.line(), file=self.stream, flush=True)
            self.next = now + self.every

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        self.postfix = s

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            print(f"{self.line()}; done in {_duration(time.perf_counter() - self.t0)}", file=self.stream, flush=True)


class _Silent:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total, desc: str, enabled: bool = True, every: float = 30.0):
    """A progress display for a loop of ``total`` steps.

    Parameters
    ----------
    total : int
        Steps to completion (touch events, attempts, trials).
    desc : str
        Label, e.g. ``"touch events (seed 0)"``.
    enabled : bool
        False: nothing is shown (``-q``).
    every : float
        s between the lines of a log (stderr not a terminal).

    Returns
    -------
    tqdm.tqdm, LogProgress or a silent stand-in
        All take ``update(n)``, ``set_postfix_str(s)`` and ``close()``.
    """
    if not enabled:
        return _Silent()
    if sys.stderr.isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, leave=False, file=sys.stderr)
    return LogProgress(total, desc, every=every)


def spiking_notice(codegen: str) -> str:
    """What the first spiking run of this process will cost, said before it starts: the
    Cython target compiles each network once (about a minute each on a loaded core; cached
    per machine), the numpy target compiles nothing."""
    if codegen != "cython":
        return "spiking networks on brian2's numpy target (nothing to compile)"
    try:
        from brian2.codegen.runtime.cython_rt.extension_manager import get_cython_cache_dir

        cache = get_cython_cache_dir()
    except Exception:   # brian2 internals moved: say what we know
        cache = "brian2's Cython cache"
    return (f"compiling the spiking networks once if they are not cached yet (about a minute each; "
            f"cached in {cache}; `neurocausal compile` does it ahead)")
