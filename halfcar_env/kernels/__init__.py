"""Compiled code only: the lane layout and the Numba kernels every user of the model calls.

* :mod:`.layout` -- the one owner of lanes, block rows, constants and named outputs
* :mod:`.newmark` -- the Newmark update and the population driver (designs x road)
* :mod:`.interval` -- the control-interval step (actuate, integrate, sense, accumulate)
* :mod:`.actuators`, :mod:`.sensors` -- its actuator models and observation writers
* :mod:`.spectral_kernel` -- the frequency-response quadrature of the spectral oracle
* :mod:`.backend` -- :class:`~.backend.LaneBatch`, the lane state both envs step
* :mod:`.roads` -- batched ISO 8608 synthesis of many seeds straight into lane tables
* :mod:`.prefetch`, :mod:`.bank` -- opt-in road prefetching and road banks

Nothing here imports gymnasium or the env layer; a change to any module here
recompiles every cached kernel (:mod:`halfcar_env.util.numba_cache`).
"""
