"""The paper's single PD fibre (section 3.2) pulled to failure: its peak force, strength and strain."""
from __future__ import annotations

import time

import numpy as np

from ..scenes.basic import add_strips, fibre, linear_profile
from ..solver import Simulation, Velocity
from .pull import ForceDrop, check_output, close_output, open_output, pull

__all__ = ["fibre_test"]


def fibre_test(material, *, length, spacing, strip, speed, dt=None, every=10, t_end=None, output=None,
               overwrite: bool = False) -> dict:
    """Pull a single PD fibre (a line of points, SI: length, spacing, strip [m], speed [m/s]) to failure.

    The paper's fibre is ``pdnet.paper.data.FIBRE``. The fibre runs along x; its
    strips move at -/+speed with the linear initial profile. dt defaults to min(0.8 x the Silling-Askari bound, 1e-4 us): the
    fibre fails after ~0.25 us, and the peak force is converged to 1e-5 at
    dt = 1e-4 us (PERI_SEMANTICS.md: 1e-5 reproduces 1e-6 to six digits). The run stops once
    bonds have broken and the force on the top strip has fallen to 2 % of its peak.

    Returns ``peak_force`` [N], ``strength`` = peak force / dx^2 [Pa],
    ``strain_at_peak`` (grip separation / gauge length), ``elongation`` [m] and
    ``force`` [N] curves, ``steps``, ``dt`` [s], ``wall_time`` [s], ``path`` (the run file).
    ``output``: a run file, as ``Simulation.run(output=...)`` (series, a snapshot of displacement and
    damage after each chunk, the force-elongation curve in ``/curve``).
    """
    check_output(output, overwrite)
    body = fibre(length, spacing)
    add_strips(body, 0, strip)
    v0 = linear_profile(body, 0, speed, strip)
    bcs = [Velocity("bottom", (-speed, 0.0, 0.0)), Velocity("top", (speed, 0.0, 0.0))]
    probe = Simulation(body, material, bcs, initial_velocity=v0)
    if dt is None:
        dt = min(probe.dt, 1e-10)
    sim = Simulation(body, material, bcs, initial_velocity=v0, dt=dt)
    gauge = length - 2 * strip
    if t_end is None:
        # well past failure: 3 x the time to reach the uniform-tension failure strain s00/(1+alpha)
        t_end = 3.0 * material.s00 / (1 + material.alpha) * gauge / (2 * speed)
    total = int(round(t_end / dt))
    chunk = max(every, (total // 20) // every * every)
    t0 = time.perf_counter()
    writer = open_output(output, sim, overwrite, "fibre_test")
    try:
        series, _ = pull(sim, end_step=total, chunk=chunk, every=every, writer=writer,
                         stop=ForceDrop(group=1, axis=0, fraction=0.02),
                         on_chunk=None if writer is None else lambda sim, s, n: writer.append_fields(sim))
    except BaseException as e:
        close_output(writer, sim, None, "", e)
        raise
    f = series["reaction"][:, 1, 0].copy()
    elong = 2 * speed * series["time"]
    k = int(np.argmax(f))
    path = close_output(writer, sim, {"elongation": (elong, "m"), "force": (f, "N"), "strain": (elong / gauge, "1")},
                        "fibre test")
    return {"peak_force": float(f[k]), "strength": float(f[k]) / spacing**2,
            "strain_at_peak": float(elong[k] / gauge), "elongation": elong, "force": f,
            "strain": elong / gauge, "steps": sim.step, "dt": dt, "wall_time": time.perf_counter() - t0,
            "horizon": material.horizon, "c": material.c, "s00": material.s00, "path": path}
