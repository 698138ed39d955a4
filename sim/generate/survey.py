"""Survey of the hospital generator: check_hospital over many seeds of both styles, and what the worlds hold.

``python -m sim.generate.survey --seeds 0:300`` generates every seed in the
empty and the furnished style, proves each legal with :func:`check_hospital`
(the fine grid by default) and prints per style: the worlds legal, the
problems found (none expected), and the furnished worlds' furniture (pieces by
kind, pieces per room, the sides drawn) and doors at the hallway's corners
(by corner, flush or not). ``--bound`` adds the median lower bound
(:func:`sim.lowerbound.hospital_lower_bound`, a few tenths of a second a world).
"""
from __future__ import annotations

import argparse
import re
import time
from collections import Counter

import numpy as np

from sim.generate.checks import CheckConfig
from sim.generate.furniture import HALLWAY_KIND, KINDS
from sim.generate.hospital import HospitalRules, check_hospital, generate_hospital
from sim.geometry import points_in_polygon

FAST = CheckConfig(cell_m=0.1, leak_clearance_m=0.08)


def survey(seeds: range, furnished: bool, config: CheckConfig = CheckConfig(), bound: bool = False) -> dict:
    """Counts over ``seeds`` of one style (see the module docstring)."""
    rules = HospitalRules()
    problems: dict[int, list[str]] = {}
    kinds: Counter = Counter()
    per_room: Counter = Counter()
    corners: Counter = Counter()
    sides: list[float] = []
    offsets: list[float] = []
    bounds: list[float] = []
    for seed in seeds:
        world = generate_hospital(seed, furnished=furnished)
        found = check_hospital(world, config=config)
        if found:
            problems[seed] = found
        if bound:
            from sim.lowerbound import hospital_lower_bound
            bounds.append(hospital_lower_bound(world))
        if not furnished:
            continue
        pieces = re.search(r"furnished: \d+ pieces \(([^)]*)\)", world.description).group(1)
        for part in pieces.split(", "):
            count, kind = part.split(" ")
            kinds[kind] += int(count)
        listed = re.search(r"corner doors: (.*)$", world.description).group(1)
        corners.update(k for k in listed.split(", ") if k != "none")
        homes = [next(r.name for r in world.rooms if points_in_polygon(c.mean(axis=0), r.polygon)[0])
                 for c in world.cabinets]
        per_room.update(homes.count(r.name) for r in world.rooms if r.name != "hallway")
        sides += [float(s) for c in world.cabinets for s in np.hypot(*(np.roll(c, -1, axis=0) - c).T)]
        hall = next(r.polygon for r in world.rooms if r.name == "hallway")
        for d in world.doors:
            if "hallway" in d.rooms:
                gap = float(np.min(np.hypot(*(d.segment[:, None, :] - hall[None]).reshape(-1, 2).T)))
                if gap <= rules.corner_door_offset_m[1] + 1e-6:
                    offsets.append(gap)
    out = {"worlds": len(seeds), "legal": len(seeds) - len(problems), "problems": problems}
    if furnished:
        out.update(pieces={k: kinds[k] for k in (*KINDS, HALLWAY_KIND)},
                   pieces_per_room={k: per_room[k] for k in sorted(per_room)},
                   side_m=(round(min(sides), 3), round(max(sides), 3)) if sides else None,
                   corner_doors={k: corners[k] for k in ("parking", "inner", "far")},
                   corner_doors_flush=sum(o <= 1e-9 for o in offsets),
                   corner_door_offset_max_m=round(max(offsets), 3) if offsets else None)
    if bound:
        out["median_lower_bound_s"] = round(float(np.median(bounds)), 1)
    return out


def _seed_range(text: str) -> range:
    a, b = text.split(":")
    return range(int(a), int(b))


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(prog="python -m sim.generate.survey", description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=_seed_range, default=range(0, 300), help="A:B, B excluded (default 0:300)")
    p.add_argument("--fast", action="store_true", help="the tests' coarse grid (0.1 m cells) instead of 0.05 m")
    p.add_argument("--bound", action="store_true", help="also the median hospital lower bound [s]")
    args = p.parse_args(argv)
    config = FAST if args.fast else CheckConfig()
    results = {}
    for furnished in (False, True):
        t0 = time.perf_counter()
        s = survey(args.seeds, furnished, config, args.bound)
        style = "furnished" if furnished else "empty"
        results[style] = s
        print(f"{style}: seeds {args.seeds.start}:{args.seeds.stop}, cell {config.cell_m} m: "
              f"{s['legal']}/{s['worlds']} legal ({time.perf_counter() - t0:.0f} s)")
        for seed, found in s["problems"].items():
            print(f"  seed {seed}: {'; '.join(found)}")
        for key in ("pieces", "pieces_per_room", "side_m", "corner_doors", "corner_doors_flush",
                    "corner_door_offset_max_m", "median_lower_bound_s"):
            if key in s:
                print(f"  {key}: {s[key]}")
    return results


if __name__ == "__main__":
    main()
