"""Every shipped class is registered by ``import hybrid_impedance`` alone: a run of every shipped
controller on every task it runs on, saved in one interpreter, is rebuilt from its file's
metadata in a fresh one (which imports nothing but the package) and runs again bit for bit."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

WRITE = textwrap.dedent("""
    import sys
    from pathlib import Path

    import numpy as np

    import hybrid_impedance as hi
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments import compare

    out = Path(sys.argv[1])
    # the thesis arm on its Cartesian task, and on its joints
    cartesian = scenarios.thesis(blend=0.2, duration=0.3, seed=3)
    posture = np.array([0.0, 0.4, -0.8])
    joints = cartesian.replace(
        task=hi.JointPositions(), obstacles=(), blend_duration=0.0, q0=tuple(posture - 0.05),
        reference=hi.CosineTrajectory(tuple(posture), (0.1, 0.1, 0.1), space="joints"))
    joint_laws = compare.joint_space_controllers("cool_arm_3dof", posture=posture)
    joint_impedance = hi.Impedance(0.2, 2.0, 10.0)
    # a 6-DoF arm for the pose task
    pose = scenarios.wall("ur5", pose=True, duration=0.3, seed=3)
    pose_impedance = hi.Impedance(0.2, (10.0, 16.0, 8.0, 4.0, 4.0, 4.0),
                                  (120.0, 320.0, 80.0, 20.0, 20.0, 20.0))
    runs = {
        "absmc-pid/ee-position": cartesian,
        "cartesian-impedance/ee-position": cartesian.replace(
            controller=hi.CartesianImpedanceParams(scenarios.THESIS_IMPEDANCE)),
        "operational-space/ee-position": cartesian.replace(
            controller=hi.OperationalSpaceParams(scenarios.THESIS_IMPEDANCE)),
        **{f"{tag}/joints": joints.replace(controller=params)
           for tag, params in joint_laws.items()},
        "cartesian-impedance/joints": joints.replace(
            controller=hi.CartesianImpedanceParams(joint_impedance)),
        "operational-space/joints": joints.replace(
            controller=hi.OperationalSpaceParams(joint_impedance)),
        "absmc-pid/ee-pose": pose,
        "cartesian-impedance/ee-pose": pose.replace(
            controller=hi.CartesianImpedanceParams(pose_impedance)),
        "operational-space/ee-pose": pose.replace(
            controller=hi.OperationalSpaceParams(pose_impedance)),
    }
    for key, scenario in runs.items():
        assert f"{scenario.controller.tag}/{scenario.task.tag}" == key, key
        scenario.run().save(out / (key.replace("/", "--") + ".npz"))
    print(len(runs))
""")

REBUILD = textwrap.dedent("""
    import sys
    from pathlib import Path

    import numpy as np

    import hybrid_impedance as hi

    for path in sorted(Path(sys.argv[1]).glob("*.npz")):
        saved = hi.SimulationResult.load(path)
        scenario = hi.Scenario.from_dict(saved.metadata["scenario"])
        again = scenario.run()
        same = [name for name in ("t", "q", "v", "q_measured", "v_measured", "x", "force",
                                  "tau", "tau_applied", "task_position", "task_reference",
                                  "task_error", "force_command", "contact_face")
                if np.array_equal(getattr(saved, name), getattr(again, name))]
        same += [f"diagnostics.{n}" for n, a in saved.diagnostics.items()
                 if np.array_equal(a, again.diagnostics.get(n))]
        print(path.stem, len(saved), len(same), len(saved.diagnostics), sep=",")
""")


def _python(script: str, *args: str) -> str:
    done = subprocess.run([sys.executable, "-c", script, *args], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr.strip().splitlines()[-1:]
    return done.stdout


def test_every_shipped_controller_and_task_rebuilds_bit_for_bit_in_a_fresh_interpreter(
        tmp_path: Path) -> None:
    count = int(_python(WRITE, str(tmp_path)))
    rows = [line.split(",") for line in _python(REBUILD, str(tmp_path)).split()]
    assert count == 12 and len(rows) == count
    tags = {stem.split("--")[0] for stem, *_ in rows}
    assert tags == {"absmc-pid", "cartesian-impedance", "operational-space", "yang", "iadsc",
                    "computed-torque"}
    for stem, samples, equal, diagnostics in rows:
        assert int(samples) == 300, stem                          # 0.3 s at 1 kHz
        assert int(equal) == 14 + int(diagnostics), stem          # every series, bit for bit


def test_one_version_and_one_public_surface_loaded_on_first_use() -> None:
    """The root's names are its type-checking imports, each written once: a fresh ``import
    hybrid_impedance`` loads none of them (nor NumPy), each resolves to the class its line
    imports, and the alias modules of before the layers are gone (one way to each name)."""
    try:
        import tomllib
    except ModuleNotFoundError:                         # Python 3.10
        import tomli as tomllib

    import hybrid_impedance as hi

    project = tomllib.loads((Path(hi.__file__).parents[2] / "pyproject.toml").read_text())
    assert project["project"]["version"] == hi.__version__ == "0.2.0"
    out = _python("import importlib.util, json, sys\n"
                  "import hybrid_impedance as hi\n"
                  "light = not any(m in sys.modules for m in ('numpy', 'pinocchio'))\n"
                  "homes = {n: getattr(hi, n).__module__ for n in hi.__all__}\n"
                  "gone = [m for m in ('controllers', 'metrics', 'plots', 'scenarios', "
                  "'simulation', 'sweep', 'trajectory', 'tune', 'viz') "
                  "if importlib.util.find_spec('hybrid_impedance.' + m) is not None]\n"
                  "print(json.dumps([light, homes, gone, sorted(set(hi.__all__) - set(dir(hi)))]))")
    light, homes, gone, hidden = json.loads(out.splitlines()[-1])
    assert light and gone == [] and hidden == []
    assert len(homes) == 62
    assert homes["Robot"] == "hybrid_impedance.model.robot"
    assert homes["Scenario"] == "hybrid_impedance.experiments.scenario"
    assert homes["YangDOB"].startswith("hybrid_impedance.control.baselines")
    assert all(module.split(".")[1] in {"model", "control", "plant", "experiments", "present"}
               for module in homes.values())
    with pytest.raises(AttributeError, match="has no attribute 'scenarios'"):
        hi.scenarios  # noqa: B018


def test_the_method_document_has_the_nine_sections_the_code_cites() -> None:
    import hybrid_impedance as hi

    text = (Path(hi.__file__).parents[2] / "docs" / "method.md").read_text()
    sections = [line.split()[1] for line in text.splitlines() if line.startswith("## §")]
    assert sections == [f"§{k}" for k in range(1, 10)]
    assert "### Redundant arms (n > p)" in text.split("## §2")[0]
