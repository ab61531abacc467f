"""multiprocessing's resource tracker for the local dask cluster (private helper of :mod:`.study`).

Stage of the data flow: robustness studies (the local cluster's processes).
"""

from __future__ import annotations

import sys

__all__ = ["start_resource_tracker"]

#: The ``-W`` filter the tracker process starts with (its interpreter flags come from ``sys.warnoptions``).
TRACKER_QUIET = "ignore:resource_tracker:UserWarning"


def start_resource_tracker() -> None:
    """Start this process's multiprocessing resource tracker now, told not to print
    its warning about semaphores left at shutdown: a Ctrl-C that ends the local
    cluster under its workers leaves their locks, which the tracker unlinks
    itself, and that warning, printed after the one-line interrupt message,
    broke the CLI's one-line report (seen in CI: ``omct`` interrupted). Only
    that warning of the tracker is filtered; the cleanup is the tracker's as
    before. A tracker already running keeps its flags."""
    from multiprocessing import resource_tracker

    if TRACKER_QUIET not in sys.warnoptions:
        sys.warnoptions.append(TRACKER_QUIET)
    resource_tracker.ensure_running()
