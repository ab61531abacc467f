"""The resource tracker's start-up flags (stewart_l1.robustness.tracker)."""

from __future__ import annotations

import subprocess
import sys

from stewart_l1.robustness.tracker import TRACKER_QUIET, start_resource_tracker


def test_the_tracker_starts_with_only_its_leak_warning_filtered():
    """The tracker gets the filter through the interpreter flags of the processes
    multiprocessing starts; with it, the tracker's leaked-semaphore warning is not
    printed and any other warning still is."""
    from multiprocessing import util

    start_resource_tracker()
    assert "-W" + TRACKER_QUIET in util._args_from_interpreter_flags()
    code = (
        "import warnings; warnings.warn('resource_tracker: There appear to be 6 leaked semaphore objects', "
        "UserWarning); warnings.warn('another warning', UserWarning)"
    )
    out = subprocess.run([sys.executable, "-W" + TRACKER_QUIET, "-c", code], capture_output=True, text=True, timeout=60)
    assert "leaked semaphore" not in out.stderr
    assert "another warning" in out.stderr
