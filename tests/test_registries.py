"""Registries and caches, each in a fresh interpreter, so that no test passes because another
test imported something first: every shipped controller, task and trajectory known by its
family's first look-up (and nothing of them imported by ``import hybrid_impedance``), a user's
class known exactly once its module is imported, the engines listed without importing them,
and the type-hint cache following a redefined class."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _fresh(code: str, tmp_path: Path) -> dict:
    """Run ``code`` in a new interpreter (``tmp_path`` on its path) and return the JSON it
    prints last."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=300, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{tmp_path}"})
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_a_familys_first_look_up_registers_every_shipped_member(tmp_path):
    found = _fresh("""
        import json, sys
        import hybrid_impedance as hi
        from hybrid_impedance.model.serialization import registered
        light = sorted(m for m in sys.modules if m.startswith("hybrid_impedance.control"))
        early = registered("controller")            # before its family's base is imported
        print(json.dumps({"light": light, "early": early,
                          "controller": sorted(registered(hi.ControllerParams.family)),
                          "task": sorted(registered(hi.TaskSpec.family)),
                          "trajectory": sorted(registered(hi.TrajectorySpec.family)),
                          "mujoco": "mujoco" in sys.modules,
                          "engine": "hybrid_impedance_engine" in sys.modules}))
        """, tmp_path)
    assert found == {"light": [], "early": {},
                     "controller": ["absmc-pid", "cartesian-impedance", "computed-torque",
                                    "iadsc", "operational-space", "yang"],
                     "task": ["ee-pose", "ee-position", "joints"],
                     "trajectory": ["blended", "cosine"],
                     "mujoco": False, "engine": False}


def test_each_familys_base_names_every_module_that_defines_a_member(tmp_path):
    """The ``shipped=`` table of each family's base is complete: importing every module of
    the package afterwards registers no member its first look-up had not."""
    found = _fresh("""
        import importlib, json, pkgutil
        import hybrid_impedance as hi
        from hybrid_impedance.model.serialization import registered
        families = [hi.ControllerParams.family, hi.TaskSpec.family, hi.TrajectorySpec.family]
        first = {f: sorted(registered(f)) for f in families}
        for module in pkgutil.walk_packages(hi.__path__, "hybrid_impedance."):
            if module.name not in ("hybrid_impedance.__main__",
                                   "hybrid_impedance.plant.mujoco.simulator",
                                   "hybrid_impedance.experiments.mujoco_engine"):
                importlib.import_module(module.name)
        print(json.dumps({"first": first,
                          "after": {f: sorted(registered(f)) for f in families}}))
        """, tmp_path)
    assert found["first"] == found["after"]
    assert len(found["first"]["controller"]) == 6


def test_a_users_controller_is_known_once_its_module_is_imported(tmp_path):
    (tmp_path / "my_law.py").write_text(textwrap.dedent("""
        from dataclasses import dataclass
        import hybrid_impedance as hi

        @dataclass(frozen=True)
        class Mine(hi.ControllerParams, tag="my-law"):
            gain: float = 1.0

            def build(self, model, control_dt, task):
                raise NotImplementedError
        """))
    found = _fresh("""
        import json
        from hybrid_impedance import ParameterError
        from hybrid_impedance.experiments import scenarios
        from hybrid_impedance.experiments.scenario import Scenario
        data = scenarios.thesis(duration=0.05).to_dict()
        data["controller"] = {"type": "my-law", "gain": 2.0}
        try:
            Scenario.from_dict(data)
            before = "built"
        except ParameterError as err:
            before = str(err)
        import my_law
        after = Scenario.from_dict(data).controller
        print(json.dumps({"before": before, "after": [type(after).__name__, after.gain]}))
        """, tmp_path)
    assert found["before"].startswith("scenario.controller: unknown controller type 'my-law'; "
                                      "known: ['absmc-pid', ")
    assert found["after"] == ["Mine", 2.0]


def test_engines_are_listed_without_importing_them(tmp_path):
    found = _fresh("""
        import json, sys
        from hybrid_impedance.experiments.engines import engine_names
        names = engine_names()
        print(json.dumps({"names": names, "imported": sorted(
            m for m in ("mujoco", "hybrid_impedance_engine",
                        "hybrid_impedance.experiments.compiled",
                        "hybrid_impedance.experiments.mujoco_engine") if m in sys.modules)}))
        """, tmp_path)
    assert found == {"names": ["compiled", "mujoco", "python"], "imported": []}


def test_the_hint_cache_follows_a_redefined_class(tmp_path):
    found = _fresh("""
        import json
        from dataclasses import dataclass
        from hybrid_impedance.model.serialization import field_hints, from_dict

        @dataclass(frozen=True)
        class Part:
            a: float = 1.0

        first = sorted(field_hints(Part))

        @dataclass(frozen=True)
        class Part:                     # a re-run notebook cell
            a: float = 1.0
            b: int = 2

        print(json.dumps({"first": first, "again": sorted(field_hints(Part)),
                          "built": from_dict(Part, {"b": 3}).b}))
        """, tmp_path)
    assert found == {"first": ["a"], "again": ["a", "b"], "built": 3}
