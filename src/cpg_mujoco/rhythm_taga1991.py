"""Taga's (1991) neural rhythm generator, the variant of the rhythm block for model.variant =
"taga1991": six oscillators, 12 neurons (G. Taga, Biol. Cybern. 65 (1991) 147-159, eq. 2-6 and
Appendix D).

His neuron equations are eq. 2 of the paper reproduced here (Matsuoka neurons, the same forward
Euler step, cpg_mujoco.rhythm.euler_step_into); what differs is the network. His 12 neurons (right
hip F, E, left hip F, E, right knee F, E, left knee F, E, right ankle F, E, left ankle F, E) take
the engine's slots 3..14, which have that pair order; the trunk slots 1, 2 are absent: zero
weights to and from them, zero initial state (scenario.py refuses anything else) and, set here,
zero tonic input, so that u = v = 0 there at every step (du = 0) and they act on nothing. The
scenario's u0 drives the 12 neurons.
"""

import numpy as np


def tonic(sc) -> np.ndarray:
    """u0 per slot: the scenario's u0 for Taga's 12 neurons, 0 in the absent trunk slots."""
    u0 = np.full(14, sc["neurons.u0"])
    u0[:2] = 0.0
    return u0
