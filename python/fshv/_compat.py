"""The module paths of fshv 0.1 (one flat folder) as aliases of their new homes.

Pickles name a class by its module (``fshv.params.Gains``, ``fshv.mc_result.
MonteCarloResult``), and user code and older docs import ``fshv.study_fair`` or
``fshv.comparison``. An import of an old path is served, lazily, by the very module
object of its new home (so ``isinstance`` and pickling agree), with a
:class:`DeprecationWarning` naming the new path. No file stands at the old paths, so
the import graph (and ``lint-imports``) sees only the new layout. Two old names stay
public and silent, since ``fshv.__all__`` names them: ``fshv.paper`` (the paper's study,
:mod:`fshv.studies.paper`) and ``fshv.scenarios`` (:mod:`fshv.model.presets`).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from typing import Any, Optional, Sequence

#: old module → its new home; a prefix maps its submodules too (``fshv.paper.report``).
MOVED = {
    "fshv.params": "fshv.model.params",
    "fshv.sea": "fshv.model.sea",
    "fshv.distributions": "fshv.model.distributions",
    "fshv.scenarios": "fshv.model.presets",
    "fshv.montecarlo": "fshv.batch.montecarlo",
    "fshv.mc_result": "fshv.batch.result",
    "fshv.store": "fshv.batch.store",
    "fshv._store_schema": "fshv.batch._schema",
    "fshv.paired": "fshv.stats.paired",
    "fshv.comparison": "fshv.stats.comparison",
    "fshv.operability": "fshv.stats.operability",
    "fshv.tune": "fshv.tuning.tune",
    "fshv._tune_result": "fshv.tuning.result",
    "fshv._objectives": "fshv.tuning.objectives",
    "fshv.study_fair": "fshv.studies.fair",
    "fshv.paper": "fshv.studies.paper",
    "fshv.fmu": "fshv.hil.fmu",
    "fshv._fmu_slave": "fshv.hil._fmu_slave",
    "fshv._cli_stats": "fshv.cli.stats",
    "fshv._cli_study": "fshv.cli.study",
    "fshv._interrupt": "fshv._util.interrupt",
    "fshv.progress": "fshv._util.progress",
    "fshv.plotting": "fshv._util.plotting",
}

#: Old paths whose last part is also a function of the package (``fshv.tune``,
#: ``fshv.operability``): registered as modules at import so that a later
#: ``import fshv.tune`` does not rebind the attribute ``fshv.tune`` to the module.
SHADOWED = ("fshv.tune", "fshv.operability")

#: Old paths that are public names of ``fshv.__all__``: served without a warning.
PUBLIC = ("fshv.paper", "fshv.scenarios")

#: Longest first, so that a submodule's own entry wins over its package's.
_OLD = tuple(sorted(MOVED, key=len, reverse=True))


def new_home(name: str) -> Optional[str]:
    """The new module path of an old one, or None when ``name`` did not move."""
    if not name.startswith("fshv."):
        return None  # the finder is asked for every import of the process
    for old in _OLD:
        if name == old or name.startswith(old + "."):
            return MOVED[old] + name[len(old) :]
    return None


def _public(name: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in PUBLIC)


class _AliasLoader(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self.target = target
        self.spec: Any = None

    def create_module(self, spec: Any) -> Any:
        module = importlib.import_module(self.target)
        self.spec = module.__spec__
        return module

    def exec_module(self, module: Any) -> None:
        # the import system stamped the alias's spec on the module: give it back its own
        module.__spec__ = self.spec


class _AliasFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: Optional[Sequence[str]] = None, target: Any = None):
        new = new_home(fullname)
        if new is None:
            return None
        if not _public(fullname):
            warnings.warn(
                f"{fullname} is a deprecated alias of {new} (the 0.1 layout): import {new}",
                DeprecationWarning,
                stacklevel=2,
            )
        return importlib.util.spec_from_loader(fullname, _AliasLoader(new))


def install() -> None:
    """Serves the old paths (once per interpreter) and registers :data:`SHADOWED`."""
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())
    for old in SHADOWED:
        sys.modules.setdefault(old, importlib.import_module(MOVED[old]))
