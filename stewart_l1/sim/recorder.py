"""What a closed-loop run records per controller tick, and how.

Stage of the data flow: simulation loop -> **recorder** ->
:class:`~stewart_l1.sim.result.SimulationResult`.

The per-sample records are views of one block ``(8, n, 6)`` in the order of
:data:`~stewart_l1.sim.result.ARRAY_KEYS` (after ``t``), which the steppers
fill; the controller's estimates, those it names in
:attr:`~stewart_l1.control.base.Controller.estimate_names`, are copied one row
per tick (one flat copy when the controller offers them as one buffer,
:meth:`~stewart_l1.control.base.Controller.estimate_buffer`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .result import ARRAY_KEYS, SimulationResult

__all__ = ["Recorder", "estimate_buffer", "estimate_names"]


def estimate_buffer(controller: Any, names: list[str]) -> tuple[NDArray[np.float64], dict] | None:
    """The controller's live estimates as one flat buffer, when it offers one
    (``controller.estimate_buffer()``) for exactly ``names``: the recorder then
    copies one row per tick instead of one array per estimate."""
    fn = getattr(controller, "estimate_buffer", None)
    out = fn() if callable(fn) else None
    if out is None:
        return None
    buf, fields = out
    ok = isinstance(buf, np.ndarray) and buf.ndim == 1 and buf.dtype == np.float64 and sorted(fields) == sorted(names)
    return (buf, fields) if ok else None


def estimate_names(controller: Any) -> list[str]:
    """The estimates the controller names (``controller.estimate_names``) that are small arrays now."""
    names = []
    for name in getattr(controller, "estimate_names", ()):
        try:
            value = getattr(controller, name)
        except Exception:  # noqa: BLE001 - a property that fails before the first step
            continue
        if isinstance(value, np.ndarray) and value.size <= 144 and not callable(value):
            names.append(name)
    return names


class Recorder:
    """The records of one run of ``rows`` samples at times ``t`` (rows,).

    Args:
        t: Sample times [s].
        reference: Reference pose at each sample (rows, 6).
        reference_rate: Its rate (rows, 6).
        controller: The controller whose estimates are recorded (or ``None``).
    """

    def __init__(
        self,
        t: NDArray[np.float64],
        reference: NDArray[np.float64],
        reference_rate: NDArray[np.float64],
        controller: Any | None,
    ):
        rows = t.size
        self.t = t
        #: (8, rows, 6): pose, pose_rates, twist, reference, reference_rate, u, leg_forces, leg_lengths
        self.block = np.empty((len(ARRAY_KEYS) - 1, rows, 6))
        self.arrays = dict(zip(ARRAY_KEYS[1:], self.block, strict=True))
        self.arrays["reference"][:] = reference
        self.arrays["reference_rate"][:] = reference_rate
        self.controller = controller
        self.estimates: dict[str, NDArray[np.float64]] = {}
        self._names = estimate_names(controller) if controller is not None else []
        self._buffer = estimate_buffer(controller, self._names) if self._names else None
        self._rows: list[tuple[str, NDArray[np.float64]]] = []
        if self._buffer is not None:
            src, fields = self._buffer
            self._est_block = np.zeros((rows, src.size))
            for name, (at, shape) in fields.items():  # views of the block, one row per tick
                self.estimates[name] = self._est_block[:, at : at + int(np.prod(shape))].reshape(rows, *shape)

    def record_estimates(self, k: int) -> None:
        """Copy the controller's estimates into row ``k``."""
        if self._buffer is not None:
            self._est_block[k] = self._buffer[0]
            return
        if not self._names:
            return
        if not self._rows:
            rows = self.t.size
            for name in self._names:
                value = np.asarray(getattr(self.controller, name), dtype=float)
                self.estimates[name] = np.zeros((rows, *value.shape))
                self._rows.append((name, self.estimates[name]))
        for name, arr in self._rows:
            arr[k] = getattr(self.controller, name)

    def estimate_rows(self) -> tuple[NDArray[np.float64], NDArray[np.float64] | None] | None:
        """The estimates' record for a compiled driver that writes row ``k`` as
        :meth:`record_estimates` does: ``(rows, m)`` block and the flat buffer
        it copies per tick (``(rows, 0)`` and ``None`` when nothing is
        recorded); ``None`` when the estimates are copied attribute by attribute."""
        if self._buffer is not None:
            return self._est_block, self._buffer[0]
        if not self._names:
            return np.empty((self.t.size, 0)), None
        return None

    def result(self, metadata: dict[str, Any], n: int | None = None) -> SimulationResult:
        """The run as a :class:`SimulationResult` (its first ``n`` samples: copies)."""
        if n is None:
            est = {name: np.ascontiguousarray(v) for name, v in self.estimates.items()}
            return SimulationResult(self.t, **self.arrays, estimates=est, metadata=metadata)
        return SimulationResult(
            self.t[:n].copy(),
            *(self.arrays[key][:n].copy() for key in ARRAY_KEYS[1:]),
            estimates={key: v[:n].copy() for key, v in self.estimates.items()},
            metadata=metadata,
        )
