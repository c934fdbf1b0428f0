"""All numba options in one place (stumpy keeps them in config.py)."""

import numba

#: Options for the generated stage drivers and the numerics core.
PARALLEL = dict(parallel=True, cache=True, nogil=True, fastmath=False, error_model="numpy")
#: Options for small pair/particle bodies: always inlined into the stage driver.
BODY = dict(inline="always", cache=False, error_model="numpy")


def body(func):
    """Decorator for a term's pair/particle function: ``@hydrosph.engine.jit.body``."""
    return numba.njit(**BODY)(func)


def set_threads(n: int | None) -> int:
    """Use ``n`` numba threads (``None``: all of them, numba's NUMBA_NUM_THREADS)."""
    numba.set_num_threads(min(int(n), numba.config.NUMBA_NUM_THREADS) if n
                          else numba.config.NUMBA_NUM_THREADS)
    return numba.get_num_threads()
