"""The package installed from a built wheel (not editable) runs from an empty folder: `run`,
`task list` and every task's gymnasium id, with the bundled nets and weights read from the
installed copy."""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

TOP_LEVEL_LEFT_OUT = {".git", ".venv", "build", "dist", "results", "runs", "data", "logs",
                      "recordings", "docs", "notebooks", "tests"}  # fmt: skip
"""What a wheel is not built from (outputs, the venv, the docs and tests)."""

ANYWHERE_LEFT_OUT = {"__pycache__", ".pytest_cache", ".ruff_cache", ".ipynb_checkpoints"}


def _source_copy(dest: Path) -> Path:
    """The checkout without its outputs: a build in place would leave build/ in it, and an
    old build/lib would carry removed files into the wheel."""

    def ignore(folder: str, names: list[str]) -> set[str]:
        left_out = {n for n in names if n in ANYWHERE_LEFT_OUT or n.endswith(".egg-info")}
        if Path(folder) == ROOT:
            left_out |= TOP_LEVEL_LEFT_OUT & set(names)
        return left_out

    shutil.copytree(ROOT, dest, ignore=ignore)
    return dest


def _build_isolation() -> list[str]:
    """``--no-build-isolation --no-index`` where this interpreter's setuptools meets
    pyproject.toml's build requirement (no download), else pip's isolated build (from PyPI)."""
    import tomllib
    from importlib.metadata import PackageNotFoundError, version

    from packaging.requirements import Requirement

    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    for text in requires:
        requirement = Requirement(text)
        try:
            if version(requirement.name) not in requirement.specifier:
                return []
        except PackageNotFoundError:
            return []
    return ["--no-build-isolation", "--no-index"]


def _run(command: list, cwd: Path, env: dict | None = None, timeout: float = 300):
    result = subprocess.run(
        [str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip
    assert result.returncode == 0, (
        f"{' '.join(map(str, command))} exited {result.returncode}\n{result.stdout[-3000:]}\n"
        f"{result.stderr[-3000:]}"
    )
    return result


CHECK_INSTALLED = """
import sys
from pathlib import Path

import gymnasium

import racooper_sumo
from racooper_sumo import scenario, tasks
from racooper_sumo.perception import detector
from racooper_sumo.rl import policies

install = Path(sys.argv[1]).resolve()
checkout = Path(sys.argv[2]).resolve()
assert Path(racooper_sumo.__file__).resolve().is_relative_to(install), racooper_sumo.__file__
for name, path in (
    ("BUNDLED_NET", scenario.BUNDLED_NET),
    ("grid", scenario.bundled_net("grid")),
    ("WEIGHTS_DIR", detector.WEIGHTS_DIR),
    ("DEFAULT_POLICY", policies.DEFAULT_POLICY),
):
    assert Path(path).resolve().is_relative_to(install), (name, path)
    assert Path(path).exists(), (name, path)
ids = ["racooper_sumo/RACooper-v0", *[tasks.env_id_of(name) for name in tasks.task_names()]]
assert {"racooper_sumo/RACooper-Default-v0", "racooper_sumo/RACooper-Paper-v0",
        "racooper_sumo/RACooper-City-v0"} <= set(ids), ids
# Two live envs at once: the second runs its SUMO in a worker process (`rl.env.spawn_worker`),
# which must import the installed copy too.
first, second = gymnasium.make(ids[0]), gymnasium.make("racooper_sumo/RACooper-Paper-v0")
for env_id, env in ((ids[0], first), ("racooper_sumo/RACooper-Paper-v0", second)):
    env.reset(seed=0)
    print("made", env_id)
second.close()
first.close()
for env_id in ids[1:]:
    if env_id != "racooper_sumo/RACooper-Paper-v0":
        env = gymnasium.make(env_id)
        env.reset(seed=0)
        env.close()
        print("made", env_id)
for module in list(sys.modules.values()):
    file = getattr(module, "__file__", None)
    if module.__name__.startswith("racooper_sumo") and file:
        assert not Path(file).resolve().is_relative_to(checkout), (module.__name__, file)
"""


@pytest.mark.slow
def test_the_built_wheel_runs_from_an_empty_folder(tmp_path):
    source = _source_copy(tmp_path / "source")
    wheels = tmp_path / "wheels"
    _run(
        [sys.executable, "-m", "pip", "wheel", source, "--no-deps", "-q",
         *_build_isolation(), "-w", wheels],
        tmp_path,
    )  # fmt: skip
    (wheel,) = wheels.glob("racooper_sumo-*.whl")

    # A fresh venv that sees this interpreter's dependencies through a .pth of plain paths:
    # .pth files inside those folders are not run, so the checkout's editable finder is not.
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp_path)
    python = venv / "bin" / "python"
    purelib = _run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path
    ).stdout.strip()
    Path(purelib, "_dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    _run([python, "-m", "pip", "install", "--no-deps", "--no-index", "-q", wheel], tmp_path)

    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    run = _run(
        [venv / "bin" / "racooper-sumo", "run", "--episodes", "1", "--methods",
         "random,rsu_alone", "--out", "out"],
        empty, env,
    )  # fmt: skip
    assert "on intersection.net.xml" in run.stdout, run.stdout
    assert (empty / "out" / "summary.csv").is_file()
    listed = _run([venv / "bin" / "racooper-sumo", "task", "list"], empty, env)
    assert "paper" in listed.stdout and "city" in listed.stdout, listed.stdout
    made = _run([python, "-c", CHECK_INSTALLED, purelib, ROOT], empty, env)
    from racooper_sumo.tasks import task_names

    assert made.stdout.count("made ") == 1 + len(task_names()), made.stdout  # + RACooper-v0


def test_the_wheel_lists_every_package_and_ships_every_scenario_file():
    """pyproject.toml lists the packages (the nets' folder is mapped, so not found): a new
    subpackage, or a scenario file its package-data patterns miss, would be left out."""
    import tomllib

    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "racooper_sumo").rglob("__init__.py")
    }
    assert packages | {"racooper_sumo.sumo_scenarios"} == set(setuptools["packages"])
    assert setuptools["package-dir"] == {"racooper_sumo.sumo_scenarios": "sumo_scenarios"}
    scenarios = ROOT / "sumo_scenarios"
    shipped = {
        path
        for pattern in setuptools["package-data"]["racooper_sumo.sumo_scenarios"]
        for path in scenarios.glob(pattern)
    }
    for path in scenarios.rglob("*"):
        if path.is_file() and path.suffix not in (".py", ".pyc"):
            assert path in shipped, path.relative_to(ROOT)
