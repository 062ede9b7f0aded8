"""Scenes described in TOML: body + material + cracks + loading + solver + output.

Every value is SI or a string ``"<number> <unit>"`` (see :mod:`pdnet.units`).
An unknown table or key is an error that names it, so a typo never goes unseen.
See ``pdnet/data/fibre.toml`` for a complete, commented example.
"""
from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .errors import UserError
from .units import parse_quantity

__all__ = ["Scene", "SceneError", "load_scene", "parse_scene", "builtin_scene_path"]


class SceneError(UserError):
    """A scene file that cannot be used; the message names the file and the key."""


_SCHEMA = {
    "body": {"kind", "length", "spacing", "points_across", "width", "height", "thickness", "size",
             "path", "units", "lattice_constant", "seed", "fibres_per_pair", "cross_section",
             "merge_tolerance", "n_points", "fibres"},
    "material": {"c", "K", "G0", "horizon", "s00", "alpha", "density"},
    "crack": {"kind", "p0", "p1", "center", "half_length", "axis"},
    "loading": {"axis", "strip", "speed", "profile"},
    "solver": {"compat", "dt", "safety", "t_end", "steps", "contact", "volume_correction", "setup_bonds",
               "seed", "threads"},
    "output": {"every", "fields_every", "fields", "checkpoint_every", "checkpoint_minutes"},
}
_AXES = {"x": 0, "y": 1, "z": 2}

#: the dimension of every dimensional key (a unit string of another dimension is refused)
_DIMENSION = {
    "body": {"length": "length", "spacing": "length", "width": "length", "height": "length",
             "thickness": "length", "size": "length", "lattice_constant": "length", "merge_tolerance": "length",
             "cross_section": "area"},
    "material": {"c": "micromodulus", "K": "pressure", "G0": "energy per area", "horizon": "length",
                 "s00": "dimensionless", "alpha": "dimensionless", "density": "density"},
    "crack": {"p0": "length", "p1": "length", "center": "length", "half_length": "length"},
    "loading": {"strip": "length", "speed": "speed"},
    "solver": {"dt": "time", "t_end": "time", "safety": "dimensionless"},
}


@dataclass
class Scene:
    """A parsed scene: what :meth:`simulation` needs, plus the run options."""

    body: object
    material: object
    boundary: list
    initial_velocity: np.ndarray | None
    solver: dict = field(default_factory=dict)
    output: dict = field(default_factory=dict)
    source: str = "<dict>"
    text: str | None = None
    base: str = "."
    loading: dict = field(default_factory=dict)

    def simulation(self):
        """A :class:`pdnet.Simulation` of this scene."""
        from .solver import Simulation
        kw = {k: self.solver[k] for k in ("dt", "safety", "compat", "contact", "volume_correction",
                                          "setup_bonds", "seed") if k in self.solver}
        return Simulation(self.body, self.material, self.boundary, initial_velocity=self.initial_velocity, **kw)

    def run(self, output: str | None = None, progress: bool | None = None, overwrite: bool = False):
        """Build the simulation and run it as the scene's solver and output tables say.

        An existing ``output`` is refused unless ``overwrite`` (then replaced when the run ends)."""
        if output is not None:
            from .io.hdf5 import check_output_path
            check_output_path(os.fspath(output), overwrite=overwrite,
                              inputs=[self.source] if os.path.exists(self.source) else [])
        sim = self.simulation()
        sim.scene_base = self.base
        kw = {}
        if "steps" in self.solver:
            kw["steps"] = self.solver["steps"]
        else:
            kw["t_end"] = self.solver["t_end"]
        res = sim.run(output=output, every=self.output.get("every", 100),
                      fields_every=self.output.get("fields_every", 0),
                      fields=tuple(self.output.get("fields", ("displacement", "velocity", "damage"))),
                      progress=progress, checkpoint_every=self.output.get("checkpoint_every", 0),
                      checkpoint_minutes=self.output.get("checkpoint_minutes"), scene_text=self.text,
                      overwrite=overwrite, **kw)
        return sim, res


def builtin_scene_path(name: str) -> str | None:
    """The path of a scene shipped with pdnet (``fibre``, ``plate``), or None."""
    here = os.path.join(os.path.dirname(__file__), "data", f"{name}.toml")
    return here if os.path.isfile(here) else None


def load_scene(path) -> Scene:
    """Read and validate a scene file (or the name of a shipped scene)."""
    path = os.fspath(path)
    if not os.path.exists(path) and builtin_scene_path(path):
        path = builtin_scene_path(path)
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode()
        data = tomllib.loads(text)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file (shipped scenes: fibre, plate)") from None
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text (UTF-8) file") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML: {e}") from None
    scene = parse_scene(data, source=path, base=os.path.dirname(os.path.abspath(path)))
    scene.text = text
    return scene


def parse_scene(data: dict, source: str = "<dict>", base: str = ".") -> Scene:
    """Validate a scene given as a dict (the parsed TOML)."""
    from . import scenes
    from .body import BandCrack, SegmentCrack
    from .material import PMB
    from .solver import Velocity

    def err(msg):
        return SceneError(f"{source}: {msg}")

    for key in data:
        if key not in _SCHEMA:
            raise err(f"unknown table [{key}]; known tables: {', '.join(sorted(_SCHEMA))}")
    tables = {}
    for name, keys in _SCHEMA.items():
        t = data.get(name, [] if name == "crack" else {})
        for entry in (t if name == "crack" else [t]):
            if not isinstance(entry, dict):
                raise err(f"[{name}] must be a table")
            for k in entry:
                if k not in keys:
                    raise err(f"unknown key {k!r} in [{name}]; known keys: {', '.join(sorted(keys))}")
        tables[name] = t

    def q(table, key, default=None, required=True):
        t = tables[table]
        if key not in t:
            if required and default is None:
                raise err(f"[{table}] needs {key!r}")
            return default
        try:
            return parse_quantity(t[key], name=f"[{table}] {key}", dimension=_DIMENSION[table][key])
        except ValueError as e:
            raise err(str(e)) from None

    # ---- body
    b = tables["body"]
    kind = b.get("kind")
    try:
        if kind == "fibre":
            n = b.get("points_across", 1)
            body = scenes.fibre(q("body", "length"), q("body", "spacing"), n=n)
            load_axis_default = "x"
        elif kind in ("plate", "block"):
            sp = q("body", "spacing")
            if kind == "plate":
                body = scenes.plate(q("body", "width"), q("body", "height"), q("body", "thickness", default=sp), sp)
            else:
                size = b.get("size")
                if not isinstance(size, list) or len(size) != 3:
                    raise err("[body] size must be a list of 3 lengths for kind = 'block'")
                body = scenes.block([parse_quantity(s, f"[body] size[{i}]", "length") for i, s in enumerate(size)], sp)
            load_axis_default = "y"
        elif kind in ("random_network", "aligned_network"):
            from .scenes import networks
            size = b.get("size", None)
            if size is None:
                size = networks.PAPER_NETWORK["size"]
            elif not isinstance(size, list) or len(size) != 3:
                raise err("[body] size must be a list of 3 lengths (2W, 2L, t)")
            else:
                size = [parse_quantity(v, f"[body] size[{i}]", "length") for i, v in enumerate(size)]
            sp = q("body", "spacing", default=networks.PAPER_NETWORK["spacing"])
            area = q("body", "cross_section", required=False)
            if kind == "random_network":
                seed = b.get("seed", 0)
                if not isinstance(seed, int) or isinstance(seed, bool):
                    raise err(f"[body] seed must be an integer, got {seed!r}")
                m = b.get("fibres_per_pair", networks.PAPER_NETWORK["fibres_per_pair"])
                body, _info = networks.random_network(size, m, sp, rng=seed, cross_section=area,
                                                      merge_tolerance=q("body", "merge_tolerance", required=False))
            else:
                fib = b.get("fibres")
                body, _info = networks.aligned_network(size, b.get("n_points"), sp, cross_section=area,
                                                       fibres=tuple(fib) if fib is not None else None)
            load_axis_default = "y"
        elif kind == "lammps_data":
            from .io.lammps_data import read_lammps_data
            p = b.get("path")
            if not isinstance(p, str):
                raise err("[body] path (the LAMMPS data file) is required for kind = 'lammps_data'")
            body, _info = read_lammps_data(os.path.join(base, p), units=b.get("units", "micro"),
                                           lattice_constant=q("body", "lattice_constant", required=False))
            load_axis_default = "y"
        else:
            raise err(f"[body] kind must be 'fibre', 'plate', 'block', 'random_network', 'aligned_network' "
                      f"or 'lammps_data', got {kind!r}")
    except SceneError:
        raise
    except ValueError as e:
        raise err(f"[body] {e}") from None

    # ---- material
    m = tables["material"]
    try:
        if "c" in m and ("K" in m or "G0" in m):
            raise err("[material] give either c and s00, or K and G0 (not both)")
        if "c" in m:
            material = PMB(q("material", "c"), q("material", "horizon"), q("material", "s00"),
                           alpha=q("material", "alpha", default=0.25), density=q("material", "density"))
        else:
            if "K" not in m or "G0" not in m:
                raise err("[material] needs c and s00, or K and G0")
            material = PMB.from_bulk(K=q("material", "K"), G0=q("material", "G0"),
                                     horizon=q("material", "horizon"), density=q("material", "density"),
                                     alpha=q("material", "alpha", default=0.25))
    except SceneError:
        raise
    except ValueError as e:
        raise err(f"[material] {e}") from None

    # ---- cracks
    for k, c in enumerate(tables["crack"]):
        ck = c.get("kind", "segment")
        try:
            if ck == "segment":
                crack = SegmentCrack([parse_quantity(v, f"[[crack]] {k} p0", "length") for v in c["p0"]],
                                     [parse_quantity(v, f"[[crack]] {k} p1", "length") for v in c["p1"]])
            elif ck == "band":
                crack = BandCrack([parse_quantity(v, f"[[crack]] {k} center", "length") for v in c["center"]],
                                  parse_quantity(c["half_length"], f"[[crack]] {k} half_length", "length"),
                                  axis=_AXES.get(c.get("axis", "x"), -1))
            else:
                raise err(f"[[crack]] {k}: kind must be 'segment' or 'band', got {ck!r}")
        except KeyError as e:
            raise err(f"[[crack]] {k}: missing {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise err(f"[[crack]] {k}: {e}") from None
        body.cracks.append(crack)

    # ---- loading: two strips driven apart along an axis
    boundary, v0, loading = [], None, {}
    lo = tables["loading"]
    if lo:
        axis_name = lo.get("axis", load_axis_default)
        if axis_name not in _AXES:
            raise err(f"[loading] axis must be 'x', 'y' or 'z', got {axis_name!r}")
        axis = _AXES[axis_name]
        strip = q("loading", "strip")
        speed = q("loading", "speed")
        try:
            scenes.add_strips(body, axis, strip)
        except ValueError as e:
            raise err(f"[loading] {e}") from None
        vel = [0.0, 0.0, 0.0]
        vel[axis] = speed
        boundary = [Velocity("bottom", tuple(-v for v in vel)), Velocity("top", tuple(vel))]
        x = body.positions
        pad = body.lattice_constant or 0.0
        extent = x.max(axis=0) - x.min(axis=0) + pad
        others = [d for d in range(3) if d != axis]
        loading = {"axis": axis, "strip": strip, "speed": speed,
                   "gauge_length": float(extent[axis] - 2 * strip),
                   "cross_section": float(extent[others[0]] * extent[others[1]])}
        profile = lo.get("profile", "linear")
        if profile == "linear":
            v0 = scenes.linear_profile(body, axis, speed, strip)
        elif profile != "none":
            raise err(f"[loading] profile must be 'linear' or 'none', got {profile!r}")

    # ---- solver
    s = tables["solver"]
    solver = {}
    if "compat" in s:
        solver["compat"] = s["compat"]
    for k in ("dt", "t_end"):
        if k in s:
            solver[k] = q("solver", k)
    for k in ("safety",):
        if k in s:
            solver[k] = q("solver", k)
    for k in ("steps", "seed", "threads"):
        if k in s:
            if not isinstance(s[k], int) or isinstance(s[k], bool) or s[k] < 0:
                raise err(f"[solver] {k} must be a non-negative integer, got {s[k]!r}")
            solver[k] = s[k]
    for k in ("contact", "volume_correction", "setup_bonds"):
        if k in s:
            if not isinstance(s[k], bool):
                raise err(f"[solver] {k} must be true or false, got {s[k]!r}")
            solver[k] = s[k]
    if ("steps" in solver) == ("t_end" in solver):
        raise err("[solver] give exactly one of t_end and steps")

    out = dict(tables["output"])
    for k in ("every", "fields_every", "checkpoint_every"):
        if k in out and (not isinstance(out[k], int) or isinstance(out[k], bool) or out[k] < 0):
            raise err(f"[output] {k} must be a non-negative integer, got {out[k]!r}")
    if "checkpoint_minutes" in out:
        cm = out["checkpoint_minutes"]
        if isinstance(cm, bool) or not isinstance(cm, (int, float)) or not cm > 0:
            raise err(f"[output] checkpoint_minutes must be > 0, got {cm!r}")
    return Scene(body, material, boundary, v0, solver, out, source, base=base, loading=loading)
