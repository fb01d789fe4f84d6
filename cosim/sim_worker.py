"""The Exudyn worker thread of ``cosim.simulation.Simulation``.

Exudyn's ``SolveSteps`` recomputes the Newton Jacobian at every call (~1.4 ms here),
i.e. once per 5 ms tick if called per tick. Instead, one ``SolveSteps`` call runs in a
worker thread for the whole simulation, and the PreStep function hands control back to
the caller at the end of each ``advance()``: the threads never run at the same time
(strict hand-over through two events), so there is no shared-state race. The worker
holds no reference to the Simulation (only a weak one), so a dropped Simulation is
collected and its worker stopped.

``WorkerThread`` is the Simulation's share of it (a base class): ``_start_worker``,
``_run_until``, ``close``; it reads ``solver``, ``mbs``, ``ss``, ``_t_offset``,
``stats`` and calls ``_pre_step`` of the Simulation.
"""

from __future__ import annotations

import time

__all__ = ["WorkerThread"]


class _Handover:
    """State shared by the caller and the Exudyn worker thread (see Simulation)."""

    def __init__(self, solver):
        import threading

        self.solver = solver
        self.go = threading.Event()
        self.done = threading.Event()
        self.stop = False
        self.finished = False
        self.error = None
        self.until = 0.0  # Exudyn time at which to hand control back
        self.t_exu = 0.0  # Exudyn time of the state when control was handed back


def _make_pre_step(ho: _Handover, sim_ref):
    def pre_step(mbs, t):
        ts = t - ho.solver.it.currentStepSize  # Exudyn passes the step's END time
        if ts >= ho.until - 1e-9:
            ho.t_exu = ts
            ho.done.set()
            ho.go.wait()
            ho.go.clear()
        if ho.stop:
            return False
        sim = sim_ref()
        if sim is None:
            return False
        return sim._pre_step(mbs, t)

    return pre_step


def _work(ho: _Handover, mbs, ss) -> None:
    try:
        ho.solver.SolveSteps(mbs, ss)
        if not ho.stop:
            ho.error = RuntimeError("the Exudyn solver stopped (Newton failed to converge even with reduced steps)")
    except BaseException as exc:  # handed over to the caller
        ho.error = exc
    finally:
        ho.finished = True
        ho.done.set()


class WorkerThread:
    """The worker-thread methods of ``cosim.simulation.Simulation`` (module docstring)."""

    stats: dict[str, float]  # set by cosim.simulation.Simulation
    _worker = None  # the thread, once started
    _blas_limit = None  # threadpoolctl's BLAS limit while the flexible soles run

    def _start_worker(self):
        import threading
        import weakref

        ho = _Handover(self.solver)
        self._ho = ho
        self.mbs.SetPreStepUserFunction(_make_pre_step(ho, weakref.ref(self)))
        self._worker = threading.Thread(target=_work, args=(ho, self.mbs, self.ss), name="softsole-exudyn", daemon=True)
        self._worker.start()
        self._wait_done()

    def _wait_done(self):
        ho = self._ho
        ho.done.wait()
        ho.done.clear()
        self._t_exu = ho.t_exu
        self.t = self._t_exu - self._t_offset
        if ho.error is not None:
            err, ho.error = ho.error, None
            ho.stop = True
            raise RuntimeError(f"simulation failed at t = {self.t:.4f} s: {err}") from err

    def _run_until(self, t_exu_end: float) -> None:
        if self._ho.finished:
            raise RuntimeError("the simulation has stopped; call reset() again")
        c0 = time.perf_counter()
        self._ho.until = t_exu_end
        self._cache = None
        self._ho.go.set()
        self._wait_done()
        self.stats["solver_s"] += time.perf_counter() - c0

    def close(self) -> None:
        """Stop the worker thread (also done by reset() and when garbage collected)."""
        w = self._worker
        if w is not None and w.is_alive():
            self._ho.stop = True
            self._ho.go.set()
            w.join(timeout=10.0)
        self._worker = None
        lim = self._blas_limit
        if lim is not None:
            lim.restore_original_limits()
            self._blas_limit = None

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass
