"""Continue a run file from its last complete checkpoint (``pdnet run --resume RUN.h5``).

The file side (the checkpoint slots, reopening a file a killed writer left open, dropping the
outputs written after the checkpoint) lives in :mod:`pdnet.io.hdf5`; this module rebuilds the
simulation and runs it on.
"""
from __future__ import annotations

import tomllib

from ..errors import UserError
from ..io.hdf5 import RunWriter, last_checkpoint, verify_run_file
from ..scene import parse_scene

__all__ = ["resume"]


def resume(path, sim=None, progress=None, refine: int | None = None):
    """Continue a run file from its last complete checkpoint, bit for bit.

    ``sim``: the same Simulation, freshly built (same body, material, boundary
    conditions, dt); None builds it from the scene TOML stored in the file
    (runs started by ``pdnet run``). The outputs written after the checkpoint
    are recomputed (identically); everything up to the checkpoint stays as it was.

    A ``failed`` run (a blow-up) is refused, unless ``refine`` (an integer >= 2) asks to
    continue it from its last checkpoint with ``dt / refine``: the step counter, the output
    and checkpoint intervals are multiplied by ``refine`` so times stay as they were, and the
    change is recorded in the file (attributes ``dt_changes``, ``provenance.dt``).
    Returns (sim, RunResult of the resumed part).
    """
    state, attrs = last_checkpoint(path)
    verify_run_file(path)          # every chunk against its checksum: a corrupted file is not continued
    status = attrs.get("status")
    if status == "complete":
        raise UserError("the run is already complete", path)
    if refine is not None and (isinstance(refine, bool) or not isinstance(refine, int) or refine < 2):
        raise UserError(f"refine must be an integer >= 2 (dt is divided by it), got {refine!r}", path)
    if status == "failed" and refine is None:
        raise UserError(f"the run failed ({attrs.get('message', '')}); continuing it would continue past the "
                        "failure. Continue it with a smaller dt (refine=K: dt / K from the last "
                        "checkpoint) or run the scene again", path, flags={"refine=K": "--refine-dt K"})
    missing = [name for name in ("provenance.dt", "run.fields", "run.fields_every", "run.end_step", "run.every",
                                 "run.checkpoint_every", "run.checkpoint_minutes") if name not in attrs]
    if missing:
        raise UserError(f"not a run file of Simulation.run / pdnet run (no attribute {missing[0]!r}); it cannot "
                        "be resumed", path)
    k = refine or 1
    old_dt = float(attrs["provenance.dt"])
    if sim is None:
        if "scene_toml" not in attrs:
            raise UserError("no scene stored in the file; pass the Simulation to resume()", path)
        scene = parse_scene(tomllib.loads(attrs["scene_toml"]), source=f"{path}:scene_toml",
                            base=attrs.get("scene_base", "."))
        if k > 1 or "dt_changes" in attrs:
            scene.solver["dt"] = old_dt / k
        sim = scene.simulation()
    if abs(sim.dt - old_dt / k) > 1e-15 * sim.dt:
        raise UserError(f"the simulation's dt {sim.dt!r} differs from the run's {old_dt / k!r}", path)
    sim.set_state(state)
    all_fields = tuple(str(v) for v in attrs["run.fields"])
    fields = all_fields if int(attrs["run.fields_every"]) else ()
    writer = RunWriter.reopen(path, sim, fields=fields)
    writer.truncate_after(sim.step)
    opts = {name: int(attrs[f"run.{name}"]) for name in ("end_step", "every", "fields_every", "checkpoint_every")}
    if k > 1:
        sim.step = k * int(state["step"])              # the same time with the finer step
        opts = {name: k * v for name, v in opts.items()}
        changes = list(attrs.get("dt_changes", [])) if isinstance(attrs.get("dt_changes"), list) else []
        changes.append(f"t = {sim.time:.9g} s (step {state['step']} -> {sim.step}): dt {old_dt!r} -> {sim.dt!r} s "
                       f"after {status}: {attrs.get('message', '')}")
        writer.record_dt_change(opts, changes, sim.dt)
    cm = float(attrs["run.checkpoint_minutes"])
    res = sim.run(steps=opts["end_step"] - sim.step, every=opts["every"], fields_every=opts["fields_every"],
                  fields=all_fields, checkpoint_every=opts["checkpoint_every"],
                  checkpoint_minutes=cm if cm > 0 else None, progress=progress, _writer=writer)
    return sim, res
