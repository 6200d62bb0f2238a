"""The shipped scenarios (``python/fshv/scenario/builtin/*.toml``), built from the presets
and the Rust core's defaults, never typed in by hand.

``python scripts/builtin_scenarios.py`` says whether the shipped files are these;
``--write`` writes them. ``tests/test_scenario.py`` checks that ``fshv.Scenario.builtin``
gives what :func:`build` builds.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from typing import Callable, Dict

import fshv
from fshv.model.presets import (
    PAPER_HS,
    PAPER_WAVE_DIRECTION_DEG,
    SERVO_DISTURBANCE,
    perturbed_plant,
)
from fshv.studies.paper.realistic import realistic_settings

BUILTIN = pathlib.Path(fshv.scenario.__file__).resolve().parent / "builtin"
#: Wave components of the paper's sea (``fshv.studies.paper.reproduce``'s default).
PAPER_COMPONENTS = 50
#: The realistic scenario's swell [assumed]: no Rust preset has one. A moderate swell
#: under the Hs 1.5 m wind sea, long-crested, from 30°–90° off it.
REALISTIC_SWELL = dict(hs=(0.5, 1.0), tp=(10.0, 14.0), direction_deg=(30.0, 90.0))


def paper() -> fshv.Scenario:
    """The paper's §4 study as :mod:`fshv.studies.paper` runs its perturbed cases."""
    pv, ps = perturbed_plant()
    return fshv.Scenario(
        name="paper",
        description=(
            "the paper's §4 study (fshv.studies.paper, fshv demo): the perturbed plant with "
            "the servo bias d2, the controllers on Table 1, an Hs 1.5 m ITTC sea towards 30°, "
            "ideal flaps and sensors"
        ),
        plant_vessel=pv,
        plant_servo=ps,
        servo_disturbance=SERVO_DISTURBANCE,
        sea=fshv.SeaDistribution(
            hs=PAPER_HS, direction_deg=PAPER_WAVE_DIRECTION_DEG, n_components=PAPER_COMPONENTS
        ),
    )


def realistic() -> fshv.Scenario:
    """The paper's set-up on the realistic plant of docs/realistic.md, in a short-crested
    sea with a swell."""
    p = paper()
    swell = fshv.SwellDistribution(**REALISTIC_SWELL)
    return fshv.Scenario.from_simulator(
        p.simulator().replace(**realistic_settings()),
        sea=p.sea.replace(spreading="cos2", swell=swell),
        servo_disturbance=p.servo_disturbance,
        name="realistic",
        description=(
            "the paper's set-up on the realistic plant (docs/realistic.md): typical flap "
            "limits, sensors, estimator and turn limits, the controllers' limits at the stops, "
            "a cos2 sea with a swell of Hs 0.5–1 m, Tp 10–14 s, 30–90° off the wind sea"
        ),
    )


#: Every shipped scenario, by name.
BUILDERS: Dict[str, Callable[[], fshv.Scenario]] = {"paper": paper, "realistic": realistic}


def build(name: str) -> fshv.Scenario:
    """The scenario ``name`` as the presets make it."""
    return BUILDERS[name]()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--write", action="store_true", help="write the files")
    a = p.parse_args()
    stale = []
    for name in BUILDERS:
        path = BUILTIN / f"{name}.toml"
        text = build(name).to_toml()
        if a.write:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
        elif not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(name)
    if stale:
        print(f"stale: {', '.join(stale)} (python scripts/builtin_scenarios.py --write)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
