"""The one timing idiom of the speed benchmarks (no chuteflow import, so that
engine_then_and_now.py's worker can use it with any commit's engine)."""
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
