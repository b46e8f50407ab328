"""`kernel`: the decorator of the step loop's per-step functions (a block's kernels, loop.step).

Compiled like the rest (numba, cached) and inlined into their caller at numba's IR level: a
kernel takes whole records (the batch's parameters and state, structs of arrays), and a call
per kernel per step would copy and reference-count them each time. The loop that inlines them
(loop.step._steps) is compiled without reference counting, so a kernel must not allocate:
scratch arrays come in the step's Signals (loop.sensing)."""

from numba import njit

from ._numba_cache import announce

announce()  # one line on stderr while the loop compiles (a cold cache), none when it loads
kernel = njit(cache=True, inline="always")
