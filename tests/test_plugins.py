"""Plug-in allocators: the shipped examples run through `run` and `experiment` beside the
built-ins without changing a bit of theirs, a city gives every RSU its own instance and stream,
entry points are found, and every bad plug-in is refused in one line, exit 2, nothing written."""

from __future__ import annotations

import pickle
import re
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from racooper_sumo.cli import BUNDLED_NET, main
from racooper_sumo.config import SimConfig
from racooper_sumo.rl.allocators import NO_RB, Allocation
from racooper_sumo.rl.plugins import (
    PLUGIN_GROUP,
    PROBE_SEED,
    MethodSpec,
    PluginError,
    check_allocation,
    parse_method_items,
    parse_methods,
    plugin_factories,
    probe_context,
    resolve,
)

ROOT = Path(__file__).resolve().parents[1]
PF = ROOT / "examples" / "allocators" / "proportional_fair.py"
GRID_NET = ROOT / "sumo_scenarios" / "grid" / "grid.net.xml"
# Connected vehicles in range within a short warm-up (the seed, density and speed of test_cli).
LIVE = ["--density", "900", "--speed", "20", "--seed", "4"]


@pytest.fixture
def quick(tmp_path) -> str:
    config = tmp_path / "quick.toml"
    config.write_text("[traffic]\nwarmup_s = 45.0\n")
    return str(config)


@pytest.fixture
def examples_importable(monkeypatch):
    """The repository root on sys.path: ``examples.allocators.value_per_bit`` a module
    (spawned workers inherit the parent's sys.path)."""
    monkeypatch.syspath_prepend(str(ROOT))


def _plugin(tmp_path: Path, body: str, name: str = "plug") -> Path:
    path = tmp_path / f"{name}.py"
    header = "import numpy as np\nfrom racooper_sumo.rl.allocators import NO_RB, Allocation\n"
    path.write_text(header + textwrap.dedent(body))
    return path


# -- the examples, end to end ---------------------------------------------------------------


@pytest.mark.slow
def test_examples_run_beside_the_builtins_whose_rows_stay_the_same_to_the_bit(
    tmp_path, quick, examples_importable, capsys
):
    alone, mixed = tmp_path / "alone", tmp_path / "mixed"
    common = ["run", "--config", quick, "--episodes", "2", *LIVE]
    assert main([*common, "--methods", "random,max_rate,max_features", "--out", str(alone)]) == 0
    methods = (
        f"random,{PF}:ProportionalFair,max_rate,"
        "greedy=examples.allocators.value_per_bit:ValuePerBit,max_features"
    )
    assert main([*common, "--methods", methods, "--out", str(mixed)]) == 0
    out = capsys.readouterr().out
    summary = pd.read_csv(mixed / "summary.csv")
    assert summary["method"].tolist() == [
        "random", "proportional_fair", "max_rate", "greedy", "max_features",
    ]  # fmt: skip
    assert "proportional_fair" in out and "greedy" in out
    for name in ("episodes.csv", "summary.csv"):
        before = pd.read_csv(alone / name)
        after = pd.read_csv(mixed / name)
        after = after[after["method"].isin(before["method"])].reset_index(drop=True)
        pd.testing.assert_frame_equal(before, after, check_exact=True)
    # Both examples send: full power on every RB they give, so cells are delivered.
    episodes = pd.read_csv(mixed / "episodes.csv").set_index(["method", "episode"])
    for name in ("proportional_fair", "greedy"):
        assert (episodes.loc[name, "sum_rate_mbps"] > 0).all(), name


@pytest.mark.slow
def test_experiment_pairs_plugins_with_the_builtins_on_worker_processes(
    tmp_path, monkeypatch, examples_importable
):
    out = tmp_path / "exp"
    methods = (
        f"max_rate,{PF.relative_to(ROOT)}:ProportionalFair,"
        "vpb=examples.allocators.value_per_bit:ValuePerBit"
    )
    argv = ["experiment", "ap", "--quick", "--episodes", "1", "--workers", "1"]
    argv += ["--methods", methods, "--reference", "vpb", "--out", str(out)]
    monkeypatch.chdir(ROOT)  # the file spec is relative: the worker gets it absolute
    assert main(argv) == 0
    rows = pd.read_csv(out / "ap.csv")
    assert rows["method"].tolist() == ["max_rate", "proportional_fair", "vpb"]
    paired = pd.read_csv(out / "ap_paired.csv")
    assert set(paired["reference"]) == {"vpb"}
    assert sorted(paired["method"]) == ["max_rate", "proportional_fair"]


@pytest.mark.slow
def test_a_plugin_runs_on_ray_workers_as_on_local_processes(tmp_path):
    pytest.importorskip("ray")
    from racooper_sumo import experiments as ex

    experiment = ex.Experiment(
        "toy", "bandwidth [MHz]", [ex.Point(3.0, {"channel": {"bandwidth_hz": 3e6}})],
        ("ap50",), "toy",
    )  # fmt: skip
    kwargs = dict(
        seeds=[1], episodes=1, methods=["max_rate", f"{PF}:ProportionalFair"], net=BUNDLED_NET,
        workers=1, quick_warmup=True, on_point=lambda _: None,
    )  # fmt: skip
    local = pd.read_csv(ex.run_sweep(experiment, tmp_path / "local", **kwargs))
    ray_rows = pd.read_csv(ex.run_sweep(experiment, tmp_path / "ray", backend="ray", **kwargs))
    assert local["method"].tolist() == ["max_rate", "proportional_fair"]
    pd.testing.assert_frame_equal(local, ray_rows)


def test_a_plugin_runs_on_recorded_frames_leaving_the_builtins_rows_as_they_were(
    tmp_path, untrained_detector_path, capsys
):
    fixture = ROOT / "tests" / "fixtures" / "v2xsim_mini"  # 3 frames of 2, 1 and 2 CAVs
    common = ["run", "--data", str(fixture), "--split", "all", "--seed", "3"]
    common += ["--weights", str(untrained_detector_path)]
    alone, mixed = tmp_path / "alone", tmp_path / "mixed"
    assert main([*common, "--methods", "random,max_rate", "--out", str(alone)]) == 0
    methods = f"random,{PF}:ProportionalFair,max_rate"
    assert main([*common, "--methods", methods, "--out", str(mixed)]) == 0
    episodes = pd.read_csv(mixed / "episodes.csv")
    pf = episodes[episodes["method"] == "proportional_fair"]
    assert pf["token"].tolist() == ["sample_0", "sample_1", "sample_2"]
    before = pd.read_csv(alone / "episodes.csv")
    after = episodes[episodes["method"] != "proportional_fair"].reset_index(drop=True)
    pd.testing.assert_frame_equal(before, after, check_exact=True)


RECORDING = """
RUNS = []  # one dict per instance: resets (first draw of the stream) and allocations


class Recording:
    name = "recording"

    def __init__(self):
        self.log = {"id": id(self), "draws": [], "allocations": 0}
        RUNS.append(self.log)

    def reset(self, rng):
        self.log["draws"].append(float(rng.random()))

    def allocate(self, context):
        self.log["allocations"] += 1
        num_links, num_rbs = context.gain_lin.shape
        rb = np.full(num_links, NO_RB, dtype=np.int64)
        rb[: min(num_rbs, num_links)] = np.arange(min(num_rbs, num_links))
        return Allocation(rb, np.zeros(num_links, dtype=np.int64))


SHARED = Recording()


def shared():
    return SHARED
"""


@pytest.mark.slow
def test_a_city_runs_its_own_instance_and_stream_of_a_plugin_at_every_rsu(
    tmp_path, monkeypatch, capsys
):
    import importlib

    from racooper_sumo.rl.city_evaluate import rsu_stream
    from racooper_sumo.rl.evaluate import _streams, method_rng

    _plugin(tmp_path, RECORDING, name="city_recording")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("city_recording")
    config = tmp_path / "fast.toml"
    config.write_text("[traffic]\nwarmup_s = 60.0\n[timing]\nperiod_ms = 50\n")
    out = tmp_path / "out"
    argv = ["run", "--net", str(GRID_NET), "--rsu-junction", "N,NE", "--episodes", "1"]
    argv += ["--config", str(config), "--seed", "3", "--out", str(out)]
    assert main([*argv, "--methods", "max_rate,city_recording:Recording"]) == 0
    # The run's instances: reset by the run (not the argument check's, with its own seed).
    probe_draw = np.random.default_rng(PROBE_SEED).random()
    ran = [log for log in module.RUNS if log["draws"] and log["draws"][0] != probe_draw]
    assert len(ran) == 2 and ran[0]["id"] != ran[1]["id"]
    # Each RSU's instance drew from the plug-in's own stream at that RSU, keyed by its name.
    method_seq = _streams(3).method
    expected = [method_rng(rsu_stream(method_seq, r), 0, "recording").random() for r in (0, 1)]
    assert sorted(d for log in ran for d in log["draws"]) == sorted(expected)
    summary = pd.read_csv(out / "summary.csv")
    assert {("N", "recording"), ("NE", "recording"), ("city", "recording")} <= set(
        zip(summary["rsu"], summary["method"], strict=True)
    )
    # A factory handing one object to every RSU is refused before SUMO starts.
    capsys.readouterr()
    shared_out = tmp_path / "shared"
    argv[-1] = str(shared_out)
    assert main([*argv, "--methods", "city_recording:shared"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "its factory gave RSUs N and NE the same object" in err[0]
    assert not shared_out.exists()


@pytest.mark.slow
def test_an_installed_packages_entry_point_is_a_method(tmp_path, monkeypatch, quick, capsys):
    package = tmp_path / "rr_plugin"
    package.mkdir()
    (package / "__init__.py").write_text(
        textwrap.dedent(
            """
            import numpy as np
            from racooper_sumo.rl.allocators import NO_RB, Allocation

            class RoundRobin:
                name = "ignored_the_entry_point_names_it"

                def reset(self, rng):
                    self.turn = 0

                def allocate(self, context):
                    num_links, num_rbs = context.gain_lin.shape
                    rb = np.full(num_links, NO_RB, dtype=np.int64)
                    for k in range(min(num_rbs, num_links)):
                        rb[(self.turn + k) % num_links] = k
                    self.turn += 1
                    return Allocation(rb, np.zeros(num_links, dtype=np.int64))
            """
        )
    )
    info = tmp_path / "rr_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: rr-plugin\nVersion: 0.1\n")
    entry = f"[{PLUGIN_GROUP}]\nround_robin = rr_plugin:RoundRobin\n"
    (info / "entry_points.txt").write_text(entry)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert parse_methods("max_rate,round_robin") == [
        MethodSpec("max_rate", "max_rate"),
        MethodSpec("round_robin", "round_robin", plugin=True),
    ]
    out = tmp_path / "out"
    argv = ["run", "--config", quick, "--episodes", "1", *LIVE, "--out", str(out)]
    assert main([*argv, "--methods", "max_rate,rr=round_robin"]) == 0
    assert pd.read_csv(out / "summary.csv")["method"].tolist() == ["max_rate", "rr"]


# -- refusals: one line naming the plug-in, exit 2, nothing written ------------------------

GOOD = """
class Good:
    name = "good"

    def reset(self, rng):
        pass

    def allocate(self, context):
        num_links = context.gain_lin.shape[0]
        return Allocation(np.zeros(num_links, dtype=np.int64), np.zeros(num_links, dtype=np.int64))
"""


def _allocating(body: str) -> str:
    """A plug-in class ``Bad`` whose allocate runs ``body`` (``num_links``, ``num_rbs``,
    ``num_powers`` and ``context`` at hand)."""
    return (
        "class Bad:\n    name = 'bad'\n\n    def reset(self, rng):\n        pass\n\n"
        "    def allocate(self, context):\n"
        "        num_links, num_rbs = context.gain_lin.shape\n"
        "        num_powers = len(context.power_levels_w)\n"
        "        zeros = np.zeros(num_links, dtype=np.int64)\n"
        + textwrap.indent(textwrap.dedent(body), "        ")
    )


REFUSED = {
    "not importable": ("import not_a_module_anywhere\n", "Bad", "No module named 'not_a_module"),
    "no such attribute": (GOOD, "Missing", "no attribute 'Missing'"),
    "no allocate": (
        "class Bad:\n    name = 'bad'\n    def reset(self, rng): pass\n",
        "Bad",
        "Bad lacks allocate",
    ),  # fmt: skip
    "no name": (
        "class Bad:\n    def reset(self, rng): pass\n    def allocate(self, c): pass\n",
        "Bad",
        "Bad lacks name",
    ),
    "name not a str": (GOOD.replace('name = "good"', "name = 7"), "Good", "its name is 7 (int)"),
    "name of a built-in": (
        GOOD.replace('"good"', '"max_rate"'),
        "Good",
        "the name max_rate is a built-in method's",
    ),  # fmt: skip
    "not a class": ("Bad = 3\n", "Bad", "Bad is not callable (int)"),
    "allocate raising": (
        _allocating("return 1 / 0"),
        "Bad",
        "allocate raised ZeroDivisionError: division by zero (at plug.py:",
    ),
    "not an Allocation": (
        _allocating("return (zeros, zeros)"),
        "Bad",
        "allocate returned a tuple, not an Allocation",
    ),  # fmt: skip
    "a list": (
        _allocating("return Allocation(list(zeros), zeros)"),
        "Bad",
        "rb_index is a list, not a numpy array",
    ),  # fmt: skip
    "wrong shape": (
        _allocating("return Allocation(np.zeros(num_links + 1, dtype=np.int64), zeros)"),
        "Bad",
        "rb_index has shape (5,); expected (4,)",
    ),
    "float dtype": (
        _allocating("return Allocation(zeros, zeros.astype(float))"),
        "Bad",
        "power_index has dtype float64; expected an integer dtype",
    ),  # fmt: skip
    "RB out of range": (
        _allocating("return Allocation(zeros + num_rbs, zeros)"),
        "Bad",
        "rb_index[0] = 2 is out of range: [0, 2) (K = 2 RBs) or NO_RB (-1)",
    ),
    "power out of range": (
        _allocating("return Allocation(zeros, zeros - 1)"),
        "Bad",
        "power_index[0] = -1 is out of range: [0, 3) (P = 3 power levels)",
    ),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_a_bad_plugin_is_refused_before_the_run_in_one_line(case, tmp_path, capsys):
    source, attr, words = REFUSED[case]
    spec = f"{_plugin(tmp_path, source)}:{attr}"
    out = tmp_path / "out"
    assert main(["run", "--methods", f"max_rate,{spec}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"racooper-sumo: error: --methods {spec}: "), err[0]
    assert words in err[0], err[0]
    assert not out.exists()


def test_methods_refused_by_name_in_one_line(tmp_path, capsys):
    good = f"{_plugin(tmp_path, GOOD)}:Good"
    for methods, words in (
        (f"{good},{good}", "the name good is another method's of this run"),
        (f"mr=max_rate,{good}", "max_rate is a built-in method and runs under its own name"),
        ("max_rate,nope_module:Thing", "cannot import nope_module: ModuleNotFoundError"),
        (f"{tmp_path / 'none.py'}:X", "none.py: no such file"),
        ("psychic", "unknown method; built-in: random, max_rate"),
    ):
        assert main(["run", "--methods", methods, "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], (methods, err)
        assert not (tmp_path / "out").exists()


LATE = {
    # Fine on the made-up context of the argument check, wrong at the run's second step.
    "raising": (
        "if context.step_index == 1:\n    raise RuntimeError('late')\nreturn Allocation("
        "zeros, zeros)",
        "allocate raised RuntimeError: late (at plug.py:",
    ),  # fmt: skip
    "RB out of range": (
        "return Allocation(zeros + (7 if context.step_index == 1 else 0), zeros)",
        "rb_index[0] = 7 is out of range",
    ),
}


@pytest.mark.parametrize("case", list(LATE))
def test_a_plugin_failing_during_the_run_stops_it_in_one_line_leaving_nothing(
    case, tmp_path, quick, capsys
):
    body, words = LATE[case]
    spec = f"{_plugin(tmp_path, _allocating(body))}:Bad"
    out = tmp_path / "out"
    argv = ["run", "--config", quick, "--episodes", "1", *LIVE, "--out", str(out)]
    assert main([*argv, "--methods", f"max_rate,{spec}"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1, err
    assert f"plug-in bad ({spec}): " in err[0] and words in err[0], err[0]
    assert "at step 2 of" in err[0] or case != "raising"
    assert not out.exists()


@pytest.mark.slow
def test_a_plugin_failing_in_a_sweep_leaves_none_of_its_files(tmp_path, capsys):
    spec = f"{_plugin(tmp_path, _allocating(LATE['raising'][0]))}:Bad"
    out = tmp_path / "exp"
    argv = ["experiment", "ap", "--quick", "--episodes", "1", "--workers", "1"]
    assert main([*argv, "--methods", f"max_rate,{spec}", "--out", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "allocate raised RuntimeError: late" in err[0], err
    assert not out.exists()


# -- the checks themselves -------------------------------------------------------------------


def test_check_allocation_takes_a_valid_decision_and_names_what_is_wrong():
    context = probe_context(SimConfig())  # M = 4 links, K = 2 RBs, P = 3 powers
    rb = np.array([0, NO_RB, 1, NO_RB])
    power = np.array([2, 0, 0, 1])
    assert check_allocation(Allocation(rb, power), context) == Allocation(rb, power)
    for bad, words in (
        (Allocation(rb.astype(np.int32), power.astype(np.uint8)), None),
        (Allocation(rb.astype(bool), power), "dtype bool"),
        (Allocation(rb[None], power), "shape (1, 4)"),
        (Allocation(np.array([0, -2, 1, 0]), power), "rb_index[1] = -2 is out of range"),
        (Allocation(rb, np.array([0, 0, 3, 0])), "power_index[2] = 3 is out of range"),
    ):
        if words is None:
            check_allocation(bad, context)  # any integer dtype will do
            continue
        with pytest.raises(ValueError, match=re.escape(words)):
            check_allocation(bad, context)


def test_a_plugin_sees_the_context_read_only_and_its_padded_slots_stay_silent(tmp_path):
    spec = f"{_plugin(tmp_path, GOOD)}:Good"
    (factory,) = plugin_factories(parse_methods(spec)).values()
    context = probe_context(SimConfig())
    context = context._replace(link_mask=np.array([True, False, True, False]))
    allocation = factory().allocate(context)
    assert allocation.rb_index.tolist() == [0, NO_RB, 0, NO_RB]  # Good gives RB 0 to every slot
    writer = _plugin(tmp_path, _allocating("context.gain_lin[:] = 0\nreturn zeros"), "writer")
    with pytest.raises(PluginError, match="the context's arrays are read-only"):
        resolve(f"{writer}:Bad")().allocate(context)
    assert (context.gain_lin > 0).all()


def test_specs_travel_as_text_and_come_back_the_same(monkeypatch, examples_importable):
    monkeypatch.chdir(ROOT)  # a relative file spec travels absolute
    specs = parse_methods(
        "random, examples/allocators/proportional_fair.py:ProportionalFair,"
        "g=examples.allocators.value_per_bit:ValuePerBit,random"
    )
    assert specs == [
        MethodSpec("random", "random"),
        MethodSpec("proportional_fair", f"{PF}:ProportionalFair", plugin=True),
        MethodSpec("g", "g=examples.allocators.value_per_bit:ValuePerBit", plugin=True),
    ]
    assert pickle.loads(pickle.dumps(specs)) == specs
    assert parse_method_items([s.spec for s in specs]) == specs
    error = PluginError("plug-in x", "what is wrong")
    assert str(pickle.loads(pickle.dumps(error))) == "plug-in x: what is wrong"


# -- the examples' rules by hand -------------------------------------------------------------


def _two_links_one_rb(gain_lin):
    context = probe_context(SimConfig())
    return context._replace(
        gain_lin=np.asarray(gain_lin, dtype=float),
        remaining_value=np.ones(len(gain_lin)),
        link_mask=np.ones(len(gain_lin), dtype=bool),
        large_scale_gain_db=np.zeros(len(gain_lin)),
    )


def test_proportional_fair_takes_turns_on_equal_channels_and_favours_the_starved(
    examples_importable,
):
    from examples.allocators.proportional_fair import ProportionalFair

    pf = ProportionalFair()
    pf.reset(np.random.default_rng(0))
    context = _two_links_one_rb([[1e-10], [1e-10]])
    served = [int(np.flatnonzero(pf.allocate(context).rb_index == 0)[0]) for _ in range(4)]
    assert served == [0, 1, 0, 1]  # equal rates: whoever has had less goes next
    # A link 3 dB weaker still gets the RB once the stronger one's average has grown past
    # twice its rate ratio: PF's metric rate / average, by hand with beta = 0.98.
    pf.reset(np.random.default_rng(0))
    context = _two_links_one_rb([[2e-10], [1e-10]])
    snr = context.power_levels_w.max() * context.gain_lin[:, 0] / context.noise_w
    rate = context.rb_bandwidth_hz * np.log2(1 + snr)
    average, expected = np.ones(2), []
    for _ in range(6):
        link = int(np.argmax(rate / average))
        expected.append(link)
        average = 0.98 * average + 0.02 * np.where(np.arange(2) == link, rate, 0.0)
    served = [int(np.flatnonzero(pf.allocate(context).rb_index == 0)[0]) for _ in range(6)]
    assert served == expected and set(served) == {0, 1}


def test_value_per_bit_gives_each_rb_to_the_best_value_times_rate(examples_importable):
    from examples.allocators.value_per_bit import ValuePerBit

    context = probe_context(SimConfig())._replace(
        gain_lin=np.array([[1e-10, 1e-12], [1e-11, 1e-11], [1e-12, 1e-10], [1e-9, 1e-9]]),
        remaining_value=np.array([1.0, 30.0, 2.0, 0.0]),
        link_mask=np.ones(4, dtype=bool),
    )
    allocation = ValuePerBit().allocate(context)
    # By hand, at 23 dBm over -114 dBm of noise (SNR = 0.2 W x gain / 3.98e-15 W): link 1,
    # value 30 x log2(1 + 502) = 269 on either RB, beats link 2 on RB 1 (2 x log2(1 + 5024) =
    # 24.6) and link 0 on RB 0 (12.3); it takes RB 0 (the first of equals). Of RB 1 then:
    # link 2 (24.6) over link 0 (1 x log2(1 + 50) = 5.7); link 3 has nothing left.
    assert allocation.rb_index.tolist() == [NO_RB, 0, 1, NO_RB]
    assert (allocation.power_index == int(np.argmax(context.power_levels_w))).all()
