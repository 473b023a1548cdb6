"""What `arm run` says of an rrr case's optimisation on stderr, and of the optimum it settled on."""
from __future__ import annotations

import math
import sys
import time

from arm_rrr.planning.case_runner import CaseResult
from arm_rrr.planning.optimiser import OptimisationProgress
from arm_rrr.planning.table4_cases import TABLE4_CASES


def describe_vertices(alphas) -> str:
    """The five vertex orientations [rad] in degrees."""
    return "alpha(vertices 1,2,3,4,1) = (" + ", ".join(f"{math.degrees(a):.3f}" for a in alphas) + ") deg"


def describe_point(case: str, x) -> str:
    """The optimiser's variables of a case in readable units (k, angles in degrees)."""
    optimise = TABLE4_CASES[case].optimise
    if "vertex_alphas" in optimise:
        return describe_vertices(x)
    names = [v for v in ("k", "alpha_1a") if v in optimise]
    return ", ".join(f"k = {v:.6f}" if n == "k" else f"alpha_1A = {math.degrees(v):.4f} deg" for n, v in zip(names, x))


def describe_result(result: CaseResult) -> str:
    """The settled inputs of a case run: its vertex orientations, or its k and α_1A."""
    if result.vertex_alphas is not None:
        return describe_vertices(result.vertex_alphas)
    return f"k = {result.k:.6f}, alpha_1A = {math.degrees(result.alpha_1a):.4f} deg"


def duration_text(seconds: float) -> str:
    """A duration rounded to the second: 42s, 3m07s, 1h05m."""
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds // 60 % 60:02d}m"
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class ProgressPrinter:
    """The optimisation's progress on stderr: a word before it starts, then a line at most every LINE_EVERY_S
    (whether on a terminal or a pipe) with the time left if DE runs all its generations."""

    LINE_EVERY_S = 3.0

    def __init__(self, stream=None):
        self.stream = stream
        self.last_line = -math.inf

    def say(self, text: str) -> None:
        print(text, file=self.stream or sys.stderr, flush=True)

    def __call__(self, update: OptimisationProgress) -> None:
        where = describe_point(update.case, update.best_x)
        if update.stage == "cached":
            self.say(f"rrr {update.case}: optimum from the cache: {where}, cost {update.best_cost:.4f} N m")
        elif update.stage == "start":
            self.say(f"rrr {update.case}: optimising {' and '.join(TABLE4_CASES[update.case].optimise)}: DE, at most "
                     f"{update.generations} generations, then SLSQP (a minute or more; Ctrl-C stops between "
                     f"generations)")
        elif update.stage == "de":
            self._generation(update, where)
        else:
            self.say(f"rrr {update.case}: {'SLSQP from' if update.stage == 'slsqp' else 'optimum'} {where}, "
                     f"cost {update.best_cost:.4f} N m ({update.elapsed_s:.1f} s)")

    def _generation(self, update: OptimisationProgress, where: str) -> None:
        """A DE generation's line, unless one was said less than LINE_EVERY_S ago (the last one always)."""
        now = time.monotonic()
        if now - self.last_line < self.LINE_EVERY_S and update.iteration < update.generations:
            return
        self.last_line = now
        left = update.elapsed_s / update.iteration * (update.generations - update.iteration)
        self.say(f"rrr {update.case}: DE generation {update.iteration}/{update.generations}: best cost "
                 f"{update.best_cost:.4f} N m at {where} ({update.elapsed_s:.1f} s, ETA at most "
                 f"{duration_text(left)} + SLSQP)")
