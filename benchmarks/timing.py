"""The one timing idiom of the speed benchmarks (no chuteflow import: it times any engine with
the ``set_state`` and ``step`` of chuteflow.engine.ContactDynamics)."""
import time


def timed_steps(engine, state, steps):
    """Set ``state`` on ``engine``, make one step to compile outside the timing, set the state
    again and time ``steps`` steps. Returns (diagnostics (steps, n_diag), wall seconds)."""
    engine.set_state(state)
    engine.step(1)
    engine.set_state(state)
    t0 = time.perf_counter()
    diag = engine.step(steps)
    return diag, time.perf_counter() - t0
