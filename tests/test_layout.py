"""The package's shape (docs/layout.md): subpackages by domain that import only downward,
no cycles, no private names across subpackages, a light ``import fshv``, and the 0.1
module paths and pickles still loading."""

from __future__ import annotations

import ast
import importlib
import pathlib
import pickle
import subprocess
import sys
import warnings

import grimp
import numpy as np
import pytest

import fshv
from fshv import _compat

PACKAGE = pathlib.Path(fshv.__file__).resolve().parent
SUBPACKAGES = (
    "model",
    "manoeuvres",
    "batch",
    "scenario",
    "stats",
    "tuning",
    "analysis",
    "studies",
    "hil",
    "cli",
)
OPTIONAL = ("optuna", "control", "pyarrow", "pandas", "dask", "pythonfmu", "fmpy", "matplotlib")
#: fshv.__all__ of release 0.1.0: user code written against it keeps working.
ALL_0_1 = [
    "analysis",
    "paper",
    "scenarios",
    "Vessel",
    "Servo",
    "WaveGeometry",
    "Gains",
    "FlapLimits",
    "Sensors",
    "Sea",
    "Simulator",
    "Trajectory",
    "FastLog",
    "Measured",
    "METRIC_NAMES",
    "monte_carlo",
    "MonteCarloResult",
    "SeaDistribution",
    "SwellDistribution",
    "Uncertainty",
    "DEFAULTS",
    "__version__",
    "compare",
    "Comparison",
    "tune",
    "TuneResult",
    "operability",
    "Operability",
]


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("fshv", cache_dir=None)


def _core_only(graph, importer: str) -> bool:
    """A submodule imports the root package only as ``from .. import _core``: grimp
    records the package, since the extension module is no Python file."""
    details = graph.get_import_details(importer=importer, imported="fshv")
    return all(d["line_contents"].endswith("import _core") for d in details)


def _edges(graph, collapse=None):
    """Import edges without the root's (the namespace above every layer) and without
    the ``_core`` imports that grimp sees as imports of the root."""
    edges = set()
    for m in graph.modules:
        if m == "fshv":
            continue
        for t in graph.find_modules_directly_imported_by(m):
            if t == "fshv":
                assert _core_only(graph, m), f"{m} imports the root package for more than _core"
                continue
            a, b = (collapse(m), collapse(t)) if collapse else (m, t)
            if a != b:
                edges.add((a, b))
    return edges


def _cycle(edges):
    """One cycle of the directed graph, or None."""
    succ = {}
    for a, b in edges:
        succ.setdefault(a, set()).add(b)
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for s in sorted(succ.get(n, ())):
            if state.get(s) == 1:
                return stack[stack.index(s) :] + [s]
            if s not in state:
                found = visit(s)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(succ):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_cycles():
    assert _cycle({("a", "b"), ("b", "c"), ("c", "a")}) == ["a", "b", "c", "a"]
    assert _cycle({("a", "b"), ("b", "c"), ("a", "c")}) is None


def test_no_import_cycle_between_modules(graph):
    assert len(graph.modules) > 50
    assert _cycle(_edges(graph)) is None


def test_no_import_cycle_between_subpackages(graph):
    def subpackage(m):
        return ".".join(m.split(".")[:2])

    assert _cycle(_edges(graph, subpackage)) is None


def _unit(module: str) -> str:
    """The subpackage (or top-level module) a module belongs to."""
    return ".".join(module.split(".")[:2])


def _imports(path: pathlib.Path):
    """(imported module, names) of every ``from`` import in a file, relative ones
    resolved."""
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    package = parts[:-1]  # a module's package, and a package's own __init__'s too
    if parts[-1] == "__init__":
        parts = parts[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield ".".join(parts), target, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield ".".join(parts), a.name, []


def test_no_private_name_is_imported_from_another_subpackage():
    """Only ``fshv._core`` and the private ``fshv._util`` are shared privately."""
    bad = []
    for path in PACKAGE.rglob("*.py"):
        for module, target, names in _imports(path):
            if target == "fshv" and module != "fshv":
                # ``from .. import _x``: the root's private modules (but the core)
                bad += [
                    f"{module} imports fshv.{n}"
                    for n in names
                    if n.startswith("_") and n != "_core"
                ]
                continue
            if not target.startswith("fshv.") or _unit(target) == _unit(module):
                continue
            if _unit(target) in ("fshv._core", "fshv._util"):
                continue
            private = [n for n in names if n.startswith("_")]
            private += [p for p in target.split(".")[1:] if p.startswith("_")]
            if private:
                bad.append(f"{module} imports {private} from {target}")
    assert bad == []


def test_the_private_name_check_sees_a_violation(tmp_path, monkeypatch):
    fake = tmp_path / "fshv" / "stats"
    fake.mkdir(parents=True)
    (fake / "x.py").write_text("from ..model.params import _Params\nfrom .._core import y\n")
    (fake / "y.py").write_text("from .. import _compat, _core\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", tmp_path / "fshv")
    found = list(_imports(fake / "x.py"))
    assert found[0] == ("fshv.stats.x", "fshv.model.params", ["_Params"])
    assert _unit(found[1][1]) == "fshv._core"
    assert list(_imports(fake / "y.py")) == [("fshv.stats.y", "fshv", ["_compat", "_core"])]


def test_no_module_imports_an_old_path():
    """The package itself imports only the new layout: an old path would reach the
    root (grimp sees an unknown submodule as the package), where the layer contracts
    cannot see which layer it meant."""
    old = [(m, t) for p in PACKAGE.rglob("*.py") for m, t, _ in _imports(p) if _compat.new_home(t)]
    assert old == []


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_each_subpackage_names_its_public_api(name):
    module = importlib.import_module(f"fshv.{name}")
    assert module.__doc__ and module.__all__
    for attr in module.__all__:
        assert not attr.startswith("_") and hasattr(module, attr), attr


def test_the_top_level_keeps_every_0_1_name():
    assert set(ALL_0_1) <= set(fshv.__all__)
    for name in fshv.__all__:
        assert getattr(fshv, name) is not None, name


def test_import_fshv_loads_no_optional_library():
    """``python -X importtime -c "import fshv"`` lists every module it loaded."""
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import fshv"],
        capture_output=True,
        text=True,
        check=True,
    ).stderr
    loaded = {line.rsplit("|", 1)[-1].strip() for line in out.splitlines() if "|" in line}
    assert "fshv" in loaded and "numpy" in loaded  # the listing is what it seems
    assert sorted(m for m in loaded if m.split(".")[0] in OPTIONAL) == []


@pytest.mark.parametrize("old", sorted(_compat.MOVED))
def test_an_old_module_path_is_its_new_home(old):
    new = _compat.MOVED[old]
    fresh = old not in sys.modules
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    assert module is importlib.import_module(new)
    assert module.__name__ == new and module.__spec__.name == new
    if fresh and old not in _compat.SHADOWED and not old.startswith(_compat.PUBLIC):
        assert any(
            issubclass(w.category, DeprecationWarning) and new in str(w.message) for w in seen
        )


def test_the_public_old_names_are_silent():
    """fshv.paper and fshv.scenarios are names of fshv.__all__: no warning."""
    code = (
        "import warnings; warnings.simplefilter('error'); import fshv; "
        "fshv.paper.reproduce; import fshv.paper.sampling; import fshv.scenarios; "
        "from fshv.paper.realistic import realistic_settings"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_importing_an_old_module_keeps_the_function_of_the_same_name():
    import fshv.operability
    import fshv.tune
    from fshv.tune import DEFAULT_GAINS

    assert callable(fshv.tune) and callable(fshv.operability)
    assert DEFAULT_GAINS is fshv.tuning.DEFAULT_GAINS


def test_old_submodule_paths_resolve():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from fshv.paper.realistic import realistic_settings
        from fshv.study_fair import fair_study, paper_claims

    assert realistic_settings is fshv.studies.paper.realistic.realistic_settings
    assert fair_study is fshv.studies.fair_study
    assert paper_claims is fshv.studies.paper.paper_claims
    assert fshv.paper is fshv.studies.paper and fshv.scenarios is fshv.model.presets


def test_pickles_of_release_0_1_load():
    """tests/data/pickles_0.1.0.pkl was written by fshv 0.1.0 (commit eb767e6, the flat
    layout: ``fshv.params.Gains``, ``fshv.mc_result.MonteCarloResult``...) with

        sim = Simulator(controller="state_feedback", sensors=Sensors.typical(),
                        plant_limits=FlapLimits.typical())
        r = monte_carlo(4, 30, 5, simulator=Simulator(), seed=3,
                        sea=SeaDistribution(hs=(0.5, 1.5)))
        r2 = the same with Simulator(controller="state_feedback")
        {"vessel": Vessel().replace(k_p=-1.2e6), "servo": Servo(), "gains": Gains.paper(),
         "geometry": WaveGeometry(), "flap_limits": FlapLimits.typical(),
         "sensors": Sensors.typical(), "sea": Sea(1.5, 30, 20, seed=1, spreading="cos2"),
         "sea_distribution": SeaDistribution(hs=(0.5, 2.5)), "uncertainty": Uncertainty(),
         "simulator": sim, "trajectory": sim.run(30, 2, sea=Sea(1.0, 0, 10, seed=2), seed=4),
         "mc_result": r, "comparison": compare_results(r, r2)}

    pickled with protocol 4."""
    path = pathlib.Path(__file__).parent / "data" / "pickles_0.1.0.pkl"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        objs = pickle.loads(path.read_bytes())
    assert objs["vessel"] == fshv.Vessel().replace(k_p=-1.2e6)
    assert objs["servo"] == fshv.Servo() and objs["gains"] == fshv.Gains.paper()
    assert objs["geometry"] == fshv.WaveGeometry()
    assert objs["flap_limits"] == fshv.FlapLimits.typical()
    assert objs["sensors"] == fshv.Sensors.typical()
    sea = fshv.Sea(1.5, 30, 20, seed=1, spreading="cos2")
    for a, b in zip(objs["sea"].components(), sea.components()):
        np.testing.assert_array_equal(a, b)
    assert objs["sea_distribution"] == fshv.SeaDistribution(hs=(0.5, 2.5))
    assert objs["uncertainty"] == fshv.Uncertainty()
    sim = fshv.Simulator(
        controller="state_feedback",
        sensors=fshv.Sensors.typical(),
        plant_limits=fshv.FlapLimits.typical(),
    )
    assert objs["simulator"] == sim
    fresh = sim.run(30, 2, sea=fshv.Sea(1.0, 0, 10, seed=2), seed=4)
    # the run has sensors, whose noise 0.3.0 draws from other generators (CHANGELOG.md):
    # the pickled trajectory is 0.1.0's run, on the same time grid and close to this one
    old = objs["trajectory"]
    np.testing.assert_array_equal(old.t, fresh.t)
    np.testing.assert_allclose(old.yaw, fresh.yaw, rtol=0, atol=2e-3)
    assert np.abs(old.yaw - fresh.yaw).max() > 0  # … but not the same noise
    r = objs["mc_result"]
    assert isinstance(r, fshv.MonteCarloResult) and isinstance(objs["comparison"], fshv.Comparison)
    again = fshv.monte_carlo(
        4, 30, 5, simulator=fshv.Simulator(), seed=3, sea=fshv.SeaDistribution(hs=(0.5, 1.5))
    )
    for k in ("rms_heading_error_deg", "max_roll_deg"):
        np.testing.assert_array_equal(r.metrics[k], again.metrics[k])
    assert objs["comparison"].paired["rms_heading_error_deg"].n == 4
