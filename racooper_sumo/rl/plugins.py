"""Plug-in allocators: methods named by a spec on the command line, resolved where they run.

A plug-in is any object with ``name`` (a str), ``reset(rng)`` and ``allocate(context) ->
Allocation`` (`rl.allocators.Allocator`), reached by a *spec*, a string:

- ``module:attr`` (``attr`` may be dotted: ``pkg.mod:Outer.factory``), imported from
  ``sys.path``;
- ``path/to/file.py:attr``, the file executed as a module of its own;
- ``NAME``, an entry point of the group `PLUGIN_GROUP` registered by an installed package
  (its name is the method's name).

``attr`` is a class or a zero-argument factory; every call of it gives a new instance (an RSU
of a city each its own). ``ALIAS=SPEC`` runs the plug-in under the method name ``ALIAS``;
otherwise its name is the object's ``name`` (or the entry point's).

Specs are strings so that they travel to any worker process (a spawned pool's or Ray's) and
are resolved there (`parse_method_items`, `plugin_factories`); a file's path travels absolute.
Every instance comes wrapped in `CheckedAllocator`: its allocations are checked
(`check_allocation`), its context's arrays read-only, and anything that goes wrong raises
`PluginError`, one line naming the plug-in and what is wrong.

Stable API (docs/allocators.md): `MethodSpec`, `parse_methods`, `parse_method_items`,
`resolve`, `plugin_factories`, `check_allocation`, `PluginError`, `PLUGIN_GROUP`.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import re
import sys
import sysconfig
import traceback
from collections.abc import Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from racooper_sumo.config import SimConfig
from racooper_sumo.phy.units import db_to_lin, dbm_to_w
from racooper_sumo.rl.allocators import (
    BASELINES,
    NO_RB,
    Allocation,
    AllocationContext,
    Allocator,
)

PLUGIN_GROUP = "racooper_sumo.allocators"
"""Entry-point group under which installed packages register allocators."""

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
"""A method name: letters, digits and ``_ . + -`` (so it can be passed back to --methods,
--reference and the CSVs' ``method`` column unquoted)."""


class PluginError(ValueError):
    """A plug-in that cannot run: ``where`` names it (its spec, or the --methods item), ``what``
    says what is wrong; the message, one line, is ``where: what``."""

    def __init__(self, where: str, what: str) -> None:
        super().__init__(f"{where}: {what}")
        self.where, self.what = where, what

    def __reduce__(self):  # pickled by worker processes: rebuilt from both parts
        return type(self), (self.where, self.what)


class MethodSpec(NamedTuple):
    """One method of ``--methods``, as it travels to the process that runs it."""

    name: str
    """The method's name in every table (the ``method`` column) and its stream's key."""
    spec: str
    """The method as text: a built-in's name, or the plug-in's spec as `resolve` takes it
    (``ALIAS=`` kept, a file's path absolute); `parse_method_items` of it gives this
    `MethodSpec` back, in any process."""
    plugin: bool = False
    """True for a plug-in, False for a built-in (baseline, bound or learned method)."""


def builtin_methods() -> tuple[str, ...]:
    """The names ``--methods`` knows without a spec: baselines, learned methods, bounds."""
    from racooper_sumo.rl.evaluate import BOUNDS
    from racooper_sumo.rl.policies import FlatPPOAllocator, RACooperAllocator

    return (*BASELINES, RACooperAllocator.name, FlatPPOAllocator.name, *BOUNDS)


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _raised(exc: BaseException) -> str:
    """``Type: message (at file.py:line)``, the line the deepest frame outside Python's and
    the installed packages' own files (the plug-in's, as a rule)."""
    where = ""
    library = tuple(
        str(Path(p).resolve()) for p in {sysconfig.get_paths()[k] for k in ("stdlib", "purelib")}
    )
    frames = [
        f for f in traceback.extract_tb(exc.__traceback__)
        if not f.filename.startswith("<")
        and not str(Path(f.filename).resolve()).startswith(library)
        and "racooper_sumo" not in Path(f.filename).parts
    ]  # fmt: skip
    if frames:
        where = f" (at {Path(frames[-1].filename).name}:{frames[-1].lineno})"
    message = _one_line(exc)
    return f"{type(exc).__name__}{': ' + message if message else ''}{where}"


# -- resolving a spec -----------------------------------------------------------------------


def _file_module(path: Path, spec: str):
    """The module of a plug-in file, executed once per process (kept in ``sys.modules``
    under a name derived from its absolute path, so its classes are real module members)."""
    if path.suffix != ".py":
        raise PluginError(f"plug-in {spec}", f"{path} is not a .py file; pass path/to/file.py:attr")
    if not path.is_file():
        raise PluginError(f"plug-in {spec}", f"{path}: no such file; pass path/to/file.py:attr")
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    stem = re.sub(r"\W", "_", path.stem)
    module_name = f"racooper_sumo_plugin_{stem}_{digest}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    loaded = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(loaded)
    sys.modules[module_name] = module
    try:
        loaded.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[module_name]
        raise PluginError(f"plug-in {spec}", f"cannot import {path}: {_raised(exc)}") from exc
    return module


def _module(name: str, spec: str):
    try:
        return importlib.import_module(name)
    except Exception as exc:
        hint = ""
        if isinstance(exc, ModuleNotFoundError) and exc.name == name.split(".")[0]:
            hint = "; install it, add its folder to PYTHONPATH, or pass path/to/file.py:attr"
        raise PluginError(f"plug-in {spec}", f"cannot import {name}: {_raised(exc)}{hint}") from exc


def _attribute(module, attr: str, spec: str) -> Any:
    target = module
    for part in attr.split("."):
        if not hasattr(target, part):
            offered = sorted(
                n for n, v in vars(module).items() if callable(v) and not n.startswith("_")
                and getattr(v, "__module__", None) == module.__name__
            )  # fmt: skip
            raise PluginError(
                f"plug-in {spec}",
                f"no attribute {attr!r} in {getattr(module, '__file__', module)}"
                + (f"; it defines {', '.join(offered[:8])}" if offered else ""),
            )
        target = getattr(target, part)
    return target


def _entry_point(name: str, spec: str):
    found = [ep for ep in importlib.metadata.entry_points(group=PLUGIN_GROUP) if ep.name == name]
    if not found:
        return None
    try:
        return found[0].load()
    except Exception as exc:
        raise PluginError(
            f"plug-in {spec}",
            f"entry point {found[0].value} ({PLUGIN_GROUP}) cannot be loaded: {_raised(exc)}",
        ) from exc


def _is_file_spec(left: str) -> bool:
    return left.endswith(".py") or "/" in left or "\\" in left


def _split_alias(spec: str) -> tuple[str | None, str]:
    """``(alias, rest)`` of ``ALIAS=REST`` (the alias a method name), else ``(None, spec)``."""
    alias, sep, rest = spec.partition("=")
    if sep and NAME_PATTERN.match(alias.strip()):
        return alias.strip(), rest.strip()
    return None, spec.strip()


def canonical(spec: str) -> str:
    """``spec`` as it travels: a file spec's path made absolute (a worker started in another
    folder finds it), the rest unchanged."""
    alias, rest = _split_alias(spec)
    left, sep, attr = rest.rpartition(":")
    if sep and left and _is_file_spec(left):
        rest = f"{Path(left).expanduser().resolve()}:{attr}"
    return rest if alias is None else f"{alias}={rest}"


class PluginFactory:
    """What `resolve` gives: each call constructs a new instance of the plug-in, checks it
    has the allocator interface and wraps it in `CheckedAllocator` under method ``name``
    (None: the instance's own ``name``)."""

    def __init__(self, spec: str, target: Any, name: str | None = None) -> None:
        self.spec, self.target, self.name = spec, target, name

    def renamed(self, name: str) -> PluginFactory:
        """The same plug-in under method name ``name``."""
        return PluginFactory(self.spec, self.target, name)

    def __call__(self) -> CheckedAllocator:
        where = f"plug-in {self.spec}"
        try:
            instance = self.target()
        except Exception as exc:
            raise PluginError(
                where,
                f"constructing it raised {_raised(exc)}; `attr` must be a class or a "
                "factory callable without arguments",
            ) from exc
        missing = [a for a in ("reset", "allocate") if not callable(getattr(instance, a, None))]
        if not hasattr(instance, "name"):
            missing.insert(0, "name")
        if missing:
            raise PluginError(
                where,
                f"{type(instance).__name__} lacks {', '.join(missing)}; an allocator has "
                "`name` (str), `reset(rng)` and `allocate(context) -> Allocation` "
                "(docs/allocators.md)",
            )
        if not isinstance(instance.name, str):
            raise PluginError(
                where,
                f"its name is {instance.name!r} ({type(instance.name).__name__}), not a str; "
                'set `name = "my_method"`',
            )
        name = self.name if self.name is not None else instance.name
        return CheckedAllocator(instance, name, self.spec)


def resolve(spec: str) -> PluginFactory:
    """The factory of plug-in ``spec``: ``module:attr``, ``path/to/file.py:attr`` or an entry
    point's name, each optionally as ``ALIAS=...`` (`MethodSpec.spec` is such a text).
    `PluginError` when it cannot be imported or found, or is not a class or a callable.
    Imports only: nothing is constructed until the factory is called."""
    spec = canonical(spec)
    alias, rest = _split_alias(spec)
    left, sep, attr = rest.rpartition(":")
    if sep:
        if not left or not attr:
            raise PluginError(f"plug-in {spec}", "expected module:attr or path/to/file.py:attr")
        if _is_file_spec(left):
            module = _file_module(Path(left), spec)
        else:
            module = _module(left, spec)
        target, name = _attribute(module, attr, spec), None
    else:
        target, name = _entry_point(rest, spec), rest
        if target is None:
            raise PluginError(
                f"plug-in {spec}",
                f"no entry point {rest!r} in group {PLUGIN_GROUP}; pass "
                "module:attr or path/to/file.py:attr",
            )
    if not callable(target):
        raise PluginError(
            f"plug-in {spec}",
            f"{attr or rest} is not callable ({type(target).__name__}); point the spec at "
            "the allocator's class or a factory",
        )
    return PluginFactory(spec, target, alias if alias is not None else name)


def plugin_factories(specs: Iterable[MethodSpec]) -> dict[str, PluginFactory]:
    """Factories of the plug-ins among ``specs``, by method name: what the process that runs
    the methods builds from the specs it was sent."""
    return {s.name: resolve(s.spec).renamed(s.name) for s in specs if s.plugin}


# -- parsing --methods ----------------------------------------------------------------------


def parse_methods(
    text: str,
    config: SimConfig | None = None,
    reserved: Iterable[str] = (),
    option: str = "--methods",
) -> list[MethodSpec]:
    """The methods of a comma-separated ``--methods`` value, in order (`parse_method_items`
    on its items)."""
    specs = parse_method_items(text.split(","), config, reserved, option)
    if not specs:
        builtins = ", ".join(builtin_methods())
        raise PluginError(f"{option} {text!r}", f"no method given; built-in: {builtins}")
    return specs


def _check_builtin_links(where: str, name: str, config: SimConfig | None) -> None:
    """Refuse, at argument time, a built-in whose class refuses ``config``'s link slots
    (its ``links_refusal``: ``oracle_lookahead`` beyond its ``max_links``), rather than at its
    first decision."""
    refusal = getattr(BASELINES.get(name), "links_refusal", None)
    why = None if config is None or refusal is None else refusal(config.channel.num_links)
    if why is not None:
        raise PluginError(where, why)


def parse_method_items(
    items: Iterable[str],
    config: SimConfig | None = None,
    reserved: Iterable[str] = (),
    option: str = "--methods",
) -> list[MethodSpec]:
    """Methods from their texts: built-in names, plug-in specs (``module:attr``,
    ``path/to/file.py:attr``, an entry point's name) and ``ALIAS=SPEC``; empty items skipped.

    Every plug-in is resolved and constructed once here, in this process, so a bad one is
    refused before any simulation (`PluginError`, naming ``option`` and the item); with
    ``config`` it also allocates once on a made-up context of that configuration (`probe`).
    ``reserved`` (``--policy`` names) count as built-ins. A plug-in name taken by a built-in
    or by another method of the list is refused; a built-in named twice runs once. A
    `MethodSpec.spec` given back parses to the same `MethodSpec`."""
    builtins = builtin_methods()
    reserved = tuple(reserved)
    known = (*builtins, *reserved)
    specs: list[MethodSpec] = []
    for item in (str(part).strip() for part in items):
        if not item:
            continue
        where = f"{option} {item}"
        alias, spec = _split_alias(item)
        if alias is None and "=" in item.partition(":")[0]:
            raise PluginError(
                where, "the name before = must be letters, digits and _ . + - (ALIAS=SPEC)"
            )
        if spec in known:
            _check_builtin_links(where, spec, config)
            if alias is not None:
                raise PluginError(
                    where, f"{spec} is a built-in method and runs under its own name; aliases "
                    "name plug-ins",
                )  # fmt: skip
            if spec not in [s.name for s in specs]:
                specs.append(MethodSpec(spec, spec))
            continue
        if ":" not in spec and not _has_entry_point(spec):
            raise PluginError(
                where,
                f"unknown method; built-in: {', '.join(builtins)}; a plug-in is module:attr, "
                f"path/to/file.py:attr or an entry point of {PLUGIN_GROUP} (docs/allocators.md)",
            )
        try:
            factory = resolve(item)
            allocator = factory()
            if config is not None:
                probe(allocator, config)
        except PluginError as exc:
            raise PluginError(where, exc.what) from None
        name = allocator.name
        if not NAME_PATTERN.match(name):
            raise PluginError(
                where,
                f"its name {name!r} must be letters, digits and _ . + -; change `name` or run "
                "it as ALIAS=SPEC",
            )
        clash = (
            "a built-in method's" if name in builtins
            else "a --policy's" if name in reserved
            else "another method's of this run" if name in [s.name for s in specs]
            else None
        )  # fmt: skip
        if clash is not None:
            raise PluginError(
                where,
                f"the name {name} is {clash}; run it under another name with ALIAS=SPEC "
                f"(e.g. my_{name}={spec})",
            )
        specs.append(MethodSpec(name, factory.spec, plugin=True))
    return specs


def _has_entry_point(name: str) -> bool:
    return any(ep.name == name for ep in importlib.metadata.entry_points(group=PLUGIN_GROUP))


# -- checking what a plug-in does -----------------------------------------------------------


def check_allocation(allocation: Any, context: AllocationContext) -> Allocation:
    """``allocation`` if it is a valid decision for ``context``, else ValueError saying what
    is wrong: an `Allocation` (or an object with ``rb_index`` and ``power_index``) of integer
    numpy arrays of shape [M], each RB index in [0, K) or ``NO_RB``, each power index in
    [0, P) (silent links included: the city's interference reads every link's power)."""
    num_links, num_rbs = context.gain_lin.shape
    num_powers = len(context.power_levels_w)
    if not (hasattr(allocation, "rb_index") and hasattr(allocation, "power_index")):
        raise ValueError(
            f"allocate returned a {type(allocation).__name__}, not an Allocation; return "
            "Allocation(rb_index=..., power_index=...)"
        )
    for field, upper in (("rb_index", num_rbs), ("power_index", num_powers)):
        value = getattr(allocation, field)
        if not isinstance(value, np.ndarray):
            raise ValueError(
                f"{field} is a {type(value).__name__}, not a numpy array; expected an int "
                f"array of shape ({num_links},)"
            )
        if not np.issubdtype(value.dtype, np.integer):
            raise ValueError(f"{field} has dtype {value.dtype}; expected an integer dtype (int64)")
        if value.shape != (num_links,):
            raise ValueError(
                f"{field} has shape {value.shape}; expected ({num_links},), one entry per link "
                f"(M = {num_links})"
            )
        bad = (value < 0) | (value >= upper)
        if field == "rb_index":
            bad &= value != NO_RB
        if bad.any():
            link = int(np.flatnonzero(bad)[0])
            allowed = (
                f"[0, {num_rbs}) (K = {num_rbs} RBs) or NO_RB ({NO_RB})"
                if field == "rb_index"
                else f"[0, {num_powers}) (P = {num_powers} power levels)"
            )
            raise ValueError(f"{field}[{link}] = {int(value[link])} is out of range: {allowed}")
    return Allocation(allocation.rb_index, allocation.power_index)


def _read_only(context: AllocationContext) -> AllocationContext:
    """``context`` with every array a read-only view: the evaluation shares them between
    methods (one channel for all), so a plug-in writing into one would change the others'
    numbers."""
    views = {}
    for field, value in context._asdict().items():
        if isinstance(value, np.ndarray):
            views[field] = value.view()
            views[field].flags.writeable = False
    return context._replace(**views)


class CheckedAllocator:
    """A plug-in instance as the evaluation runs it, under method ``name``: ``allocate`` sees
    the context's arrays read-only, its allocation is checked (`check_allocation`) and its
    padded slots silenced; every failure is a `PluginError` naming the plug-in."""

    def __init__(self, plugin: Allocator, name: str, spec: str) -> None:
        self.plugin, self.name, self.spec = plugin, name, spec

    def _where(self) -> str:
        return f"plug-in {self.name} ({_split_alias(self.spec)[1]})"

    def reset(self, rng: np.random.Generator) -> None:
        try:
            self.plugin.reset(rng)
        except Exception as exc:
            raise PluginError(self._where(), f"reset raised {_raised(exc)}") from exc

    def allocate(self, context: AllocationContext) -> Allocation:
        try:
            allocation = self.plugin.allocate(_read_only(context))
        except Exception as exc:
            hint = (
                "; the context's arrays are read-only: copy one before changing it"
                if "read-only" in str(exc)
                else ""
            )
            raise PluginError(
                self._where(),
                f"allocate raised {_raised(exc)} at step "
                f"{context.step_index + 1} of {context.num_steps}{hint}",
            ) from exc
        try:
            allocation = check_allocation(allocation, context)
        except ValueError as exc:
            raise PluginError(self._where(), str(exc)) from None
        rb_index = np.where(context.link_mask, allocation.rb_index, NO_RB)
        return Allocation(rb_index.astype(np.int64), allocation.power_index.astype(np.int64))

    def __repr__(self) -> str:
        return f"CheckedAllocator({self.name!r}, {self.spec!r})"


def unwrap(allocator: Any) -> Any:
    """The plug-in instance behind a `CheckedAllocator`, any other allocator itself."""
    return allocator.plugin if isinstance(allocator, CheckedAllocator) else allocator


PROBE_SEED = 20240601
"""Seed of `probe`'s made-up context and stream (apart from every run's streams)."""


def probe_context(config: SimConfig) -> AllocationContext:
    """A made-up decision context of ``config``'s M links, K RBs and P power levels: every
    slot a CAV, path gains of -130 to -90 dB with Rayleigh fading, some value left per link."""
    channel = config.channel
    rng = np.random.default_rng(PROBE_SEED)
    num_links, num_rbs = channel.num_links, channel.num_rbs
    large_scale_db = rng.uniform(-130.0, -90.0, size=num_links)
    gain_lin = db_to_lin(large_scale_db)[:, None] * rng.exponential(size=(num_links, num_rbs))

    def det_loss_after(rb_index: np.ndarray, power_index: np.ndarray) -> np.ndarray:
        del power_index
        return np.zeros(len(rb_index))

    fields = dict(
        gain_lin=gain_lin,
        large_scale_gain_db=large_scale_db,
        remaining_value=rng.uniform(1.0, 50.0, size=num_links),
        link_mask=np.ones(num_links, dtype=bool),
        power_levels_w=dbm_to_w(np.asarray(channel.power_levels_dbm, dtype=np.float64)),
        noise_w=float(dbm_to_w(channel.noise_dbm)),
        rb_bandwidth_hz=channel.rb_bandwidth_hz,
        step_index=0,
        num_steps=config.timing.steps_per_period,
        det_loss_after=det_loss_after,
        link=channel.link_model,
        own_untransmitted_cells=rng.integers(1, 200, size=num_links),
    )
    return AllocationContext(**{k: v for k, v in fields.items() if k in AllocationContext._fields})


def probe(allocator: CheckedAllocator, config: SimConfig) -> None:
    """Reset ``allocator`` and allocate once on `probe_context`: a plug-in that raises or
    returns a bad allocation is refused (`PluginError`) before any simulation starts."""
    allocator.reset(np.random.default_rng(PROBE_SEED))
    context = probe_context(config)
    try:
        allocator.allocate(context)
    except PluginError as exc:
        raise PluginError(
            exc.where,
            f"{exc.what} (on a made-up context of M = {context.gain_lin.shape[0]} links, K = "
            f"{context.gain_lin.shape[1]} RBs, P = {len(context.power_levels_w)} powers, "
            "before the run)",
        ) from None
