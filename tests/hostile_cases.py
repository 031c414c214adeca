"""The hostile inputs of ``tests/data/hostile`` and the commands a hostile tester ran, with what
each must do (exit status, and for some a phrase of the one line on stderr or of the output).

Every case runs in a fresh process in a scratch copy of the folder, so that a file written
there that the command was not asked to write is seen.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

#: exit statuses: 0 done, 1 no result, 2 bad input, 3 internal error
OK, NO_RESULT, BAD = 0, 1, 2

_ROOT = Path(__file__).resolve().parents[1]
PARKING = str(_ROOT / "maps" / "parking.yaml")

# check MAP: maps that are valid (everything else must be refused with one line)
VALID_MAPS = {"angles-rad", "at1e9", "at1e9b", "bigyaw", "bom", "dupvert", "outside", "poly1e3", "rect-yawhuge",
              "startgoal-wrap", "startgoal", "thinslot", "thinslot2", "thinwall-diag", "thinwall",
              "tinycircle", "huge1e5", "upper"}
# and what a refusal says, where the problem is a specific one
MAP_WORDS = {
    "bomb-desc": "aliases", "bomb-name": "aliases", "bomb-name2": "aliases", "bomb-start": "aliases",
    "deep10000": "nest", "deep500": "nest", "deepmap": "nest",   # libyaml may stop it first ("nesting depth")
    "hugeint": "number too large", "huge1e300": "coordinates up to", "at1e15": "coordinates up to",
    "mergekey": "not accepted", "qname-slash": "query names may hold", "qname-list": "expected a name",
    "disc-corner": "touches obstacle", "edge-touch": "touches obstacle", "edge-corner": "touches obstacle",
    "garbage": "not a text", "latin1": "not a text", "utf16": "not a text", "pytag": "constructor",
    "noext": "unknown map format", "dupkey": "duplicate key", "tiny1e-3": "leaves the bounds",
    "tiny1e-3-point": "between 0.01",
}
VALID_FORMATS = {"arena.map": BAD, "case1.csv": OK, "mai-weird.map": OK, "mai-wide.map": OK, "scen-dir.map": BAD,
                 "scen-nan.map": OK, "scen-same.map": OK, "scen-text.map": OK, "scen-trunc.map": OK,
                 "tp-1e9.csv": OK, "tp-bowtie.csv": OK, "tp-n0.csv": OK, "ros-i32.yaml": OK, "ros-ok.yaml": OK,
                 "ros-one.yaml": OK, "ros-origin1e9.yaml": OK, "ros-originyaw.yaml": OK, "ros-rgba.yaml": OK,
                 "ros-thresh-eq.yaml": OK, "ros-thresh-inv.yaml": OK, "ros-u16.yaml": OK}
FORMAT_WORDS = {"mai-latin1.map": "not a text", "scen-latin1.map": "not a text", "tp-latin1.csv": "not a text",
                "mai-zero.map": "at least 1", "mai-huge.map": "cells; at most", "tp-c0.csv": "at least 3 vertices",
                "tp-c1.csv": "at least 3 vertices", "tp-c2.csv": "at least 3 vertices",
                "tp-zeroarea.csv": "zero area", "ros-hugeres.yaml": "metres per cell", "scen-dir.map": "directory",
                "ros-tinyres.yaml": "metres per cell", "ros-noise3000.yaml": "row runs",
                "ros-white20000.yaml": "pixels"}
VALID_SYSTEMS = {"singular", "zero-fields"}
SYSTEM_WORDS = {"evil": "is not allowed in a formula", "huge-expr": "too large", "statename-weird": "not a valid name",
                "param-str": "expected a number", "point-str": "expected a number", "badexpr": "cannot read formula"}
VALID_VEHICLES = {"cs89"}
VEHICLE_WORDS = {"rhuge": "between 0.01 and 10000", "r1e20": "between 0.01 and 10000", "d1e20": "between 0.01",
                 "mstiny": "turning radius", "ms8999": "turning radius", "tiny": "between 0.01 and 1000",
                 "hitchtiny": "between 0.01", "wbtiny": "between 0.01", "dup": "duplicate key"}


def _z(n):
    return ",".join(["0"] * n)


def _ones(n):
    return ",".join(["1"] * n)


def commands(folder: Path) -> list[tuple[str, list[str], set[int], str | None, list[str]]]:
    """(id, argv after ``nhplan``, allowed exit statuses, a phrase the stderr line must hold,
    files the command may write) for every hostile input in ``folder``."""
    out = []
    for p in sorted((folder / "maps").iterdir()):
        stem = p.name.rsplit(".", 1)[0] if "." in p.name else p.name
        code = OK if stem in VALID_MAPS else BAD
        out.append((f"check-{p.name}", ["check", f"maps/{p.name}"], {code}, MAP_WORDS.get(stem), []))
    for p in sorted((folder / "fmt").iterdir()):
        if p.suffix not in (".map", ".csv", ".yaml"):
            continue
        code = VALID_FORMATS.get(p.name, BAD)
        out.append((f"check-fmt-{p.name}", ["check", f"fmt/{p.name}"], {code}, FORMAT_WORDS.get(p.name), []))
    for p in sorted((folder / "sys").iterdir()):
        code = OK if p.stem in VALID_SYSTEMS else BAD
        out.append((f"analyze-{p.name}", ["analyze", "--system", f"sys/{p.name}"], {code},
                    SYSTEM_WORDS.get(p.stem), []))
    for p in sorted((folder / "veh").iterdir()):
        code = OK if p.stem in VALID_VEHICLES else BAD
        out.append((f"vehicle-{p.name}", ["check", PARKING, "--vehicle", f"veh/{p.name}"], {code},
                    VEHICLE_WORDS.get(p.stem), []))
    # planning on the hostile maps that are valid: a status within the budget, never a traceback
    for stem in sorted(VALID_MAPS - {"upper"}):
        out.append((f"plan-{stem}", ["plan", "--map", f"maps/{stem}.yaml", "--time", "2", "--restarts", "0"],
                    {OK, NO_RESULT, BAD}, None, []))
    # the commands of the hostile report
    P = PARKING
    out += [
        ("plan-start-is-goal", ["plan", "--map", "maps/startgoal.yaml", "--json", "sg.json"], {OK}, None, ["sg.json"]),
        ("plan-start-is-goal-wrapped", ["plan", "--map", "maps/startgoal-wrap.yaml"], {OK}, None, []),
        ("plan-bigyaw", ["plan", "--map", "maps/bigyaw.yaml", "--time", "3"], {OK}, None, []),
        ("plan-far-1e9", ["plan", "--map", "maps/at1e9b.yaml", "--time", "3"], {OK}, None, []),
        ("plan-qname-slash", ["plan", "--map", "maps/qname-slash.yaml", "--json", "q.json"], {BAD},
         "query names", []),
        ("steer-radius-1e20", ["steer", "--from", "0,0,0", "--to", "5,0,0", "--radius", "1e20", "--json", "o.json"],
         {BAD}, "--radius", []),
        ("steer-dubins-1e14", ["steer", "--model", "dubins", "--from", "0,0,0", "--to", "5,0,0", "--radius", "1e14"],
         {BAD}, "--radius", []),
        ("steer-radius-1e12", ["steer", "--from", "0,0,0", "--to", "0,2,0", "--radius", "1e12"], {BAD}, "--radius", []),
        ("steer-chained-30", ["steer", "--system", "chained:30", "--from", _z(30), "--to", _ones(30), "--json",
                              "c.json"], {NO_RESULT}, "not converged", ["c.json"]),
        ("steer-chained-15", ["steer", "--system", "chained:15", "--from", _z(15), "--to", _ones(15)], {NO_RESULT},
         "not converged", []),
        ("steer-chained-100", ["steer", "--system", "chained:100", "--from", _z(100), "--to", _ones(100)],
         {BAD}, "states", []),
        ("steer-chained-canonical-2-8", ["steer", "--system", "chained-canonical:2,8", "--from", _z(17), "--to",
                                         _ones(17), "--time", "5"], {NO_RESULT}, None, []),
        ("steer-brockett-20", ["steer", "--system", "brockett:20", "--from", _z(210), "--to", _ones(210),
                               "--time", "3"], {BAD}, "states", []),
        ("steer-brockett-10-time", ["steer", "--system", "brockett:10", "--from", _z(55), "--to", _ones(55),
                                    "--time", "0.5"], {OK, NO_RESULT}, None, []),
        ("steer-from-1e308", ["steer", "--from", "1e308,0,0", "--to", "0,2,0", "--json", "o.json"], {BAD},
         "--from", []),
        ("steer-yaw-1e308", ["steer", "--from", "0,0,1e308", "--to", "0,2,0"], {OK}, None, []),
        ("steer-from-1e7", ["steer", "--from", "1e7,0,0", "--to", "0,2,0"], {BAD}, "--step", []),
        ("steer-step-1e-9", ["steer", "--from", "0,0,0", "--to", "0,2,0", "--step", "1e-9"], {BAD}, "--step", []),
        ("steer-sphere-small", ["steer", "--system", "rolling-sphere", "--from", _z(5), "--to", "0,0,0.1,0,0"],
         {OK}, None, []),
        ("steer-sphere-0.3", ["steer", "--system", "rolling-sphere", "--from", _z(5), "--to", "0,0,0.3,0.2,0",
                              "--method", "sinusoid", "--json", "-"], {OK}, None, []),
        ("steer-sphere-3-2", ["steer", "--system", "rolling-sphere", "--from", _z(5), "--to", "0,0,3,2,0"], {OK},
         None, []),
        ("steer-json-proc", ["steer", "--from", "0,0,0", "--to", "0,2,0", "--json", "/proc/x.json"], {BAD},
         "cannot write", []),
        ("plan-cusp-cost-negative", ["plan", "--map", P, "--query", "park", "--cusp-cost", "-100", "--time", "5"],
         {BAD}, "--cusp-cost", []),
        ("plan-cusp-cost-nan", ["plan", "--map", P, "--query", "park", "--cusp-cost", "nan"], {BAD}, "--cusp-cost", []),
        ("plan-cusp-cost-inf", ["plan", "--map", P, "--query", "park", "--cusp-cost", "inf"], {BAD}, "--cusp-cost", []),
        ("plan-seed-negative", ["plan", "--map", P, "--query", "park", "--seed", "-1"], {BAD}, "--seed", []),
        ("plan-seed-text", ["plan", "--map", P, "--query", "park", "--seed", "abc"], {BAD}, "--seed", []),
        ("plan-resolution-tiny", ["plan", "--map", P, "--query", "park", "--resolution", "1e-9"], {BAD},
         "--resolution", []),
        ("plan-json-proc", ["plan", "--map", P, "--query", "park", "--json", "/proc/x.json"], {BAD}, "cannot write", []),
        ("plan-csv-proc", ["plan", "--map", P, "--query", "park", "--csv", "/proc/x.csv"], {BAD}, "cannot write", []),
        ("plan-svg-proc", ["plan", "--map", P, "--query", "park", "--svg", "/proc/x.svg"], {BAD}, "cannot write", []),
        ("plan-animate-proc", ["plan", "--map", P, "--query", "park", "--animate", "/proc/x.gif"], {BAD},
         "cannot write", []),
        ("plan-json-directory", ["plan", "--map", P, "--query", "park", "--json", "maps"], {BAD}, "directory", []),
        ("plan-same-file-twice", ["plan", "--map", P, "--query", "park", "--json", "f.png", "--png", "f.png"], {BAD},
         "own file", []),
        ("plan-json-csv-same", ["plan", "--map", P, "--query", "park", "--json", "f.txt", "--csv", "f.txt"], {BAD},
         "own file", []),
        ("plan-vehicle-empty", ["plan", "--map", P, "--query", "park", "--vehicle", ""], {BAD}, "empty name", []),
        ("plan-vehicle-passwd", ["plan", "--map", P, "--vehicle", "/etc/passwd"], {BAD}, "vehicle mapping", []),
        ("plan-start-4-numbers", ["plan", "--map", P, "--start", "3,6,0,0", "--goal", "10,6,0"], {BAD}, "--start", []),
        ("plan-quiet-after", ["plan", "--map", P, "--query", "park", "--time", "3", "--quiet"], {OK}, None, []),
        ("plan-quiet-after-error", ["plan", "--map", P, "--query", "nope", "-q"], {BAD}, "no query named", []),
        ("plan-no-map", ["plan"], {BAD}, "--map", []),
        ("plan-map-directory", ["plan", "--map", "maps"], {BAD}, None, []),
        ("check-png-proc", ["check", P, "--png", "/proc/x.png"], {BAD}, "cannot write", []),
        ("check-fifo", ["check", "fifo.yaml"], {BAD}, "not a regular file", []),
        ("check-dev-zero-link", ["check", "zero.yaml"], {BAD}, "not a regular file", []),
        ("check-50mb-circles", ["check", "circles50mb.yaml"], {BAD}, "YAML up to", []),
        ("check-movingai-3000", ["check", "big3000.map"], {OK}, None, []),
        ("check-movingai-noise-3000", ["check", "noise3000.map"], {BAD}, "row runs", []),
        ("analyze-trailers-1000", ["analyze", "--system", "trailers:1000"], {BAD}, "states", []),
        ("analyze-chained-100", ["analyze", "--system", "chained:100"], {BAD}, "states", []),
        ("analyze-brockett-30", ["analyze", "--system", "brockett:30"], {BAD}, "states", []),
        ("analyze-nilpotent-50", ["analyze", "--system", "nilpotent:50"], {BAD}, "states", []),
        ("analyze-nilpotent-10", ["analyze", "--system", "nilpotent:10"], {BAD}, "states", []),
        ("analyze-canonical-9-9", ["analyze", "--system", "chained-canonical:9,9"], {BAD}, "states", []),
        ("analyze-trailers-steer-50", ["analyze", "--system", "trailers-steer:50", "--time", "3"], {NO_RESULT},
         "--time", []),
        ("analyze-chained-20", ["analyze", "--system", "chained:20", "--time", "3"], {NO_RESULT, BAD}, None, []),
        ("analyze-trailers-8", ["analyze", "--system", "trailers:8", "--time", "3"], {NO_RESULT}, "--time", []),
        ("analyze-trailers-3-symbolic", ["analyze", "--system", "trailers:3", "--symbolic", "--time", "3"],
         {NO_RESULT}, "--time", []),
        ("analyze-hall-9-12", ["analyze", "--hall", "9", "12"], {BAD}, "--hall", []),
        ("analyze-hall-9-8", ["analyze", "--hall", "9", "8"], {BAD}, "--hall", []),
        ("analyze-hall-5-12", ["analyze", "--hall", "5", "12"], {BAD}, "--hall", []),
    ]
    return out


def make_generated(folder: Path) -> None:
    """The inputs too large to ship, made in ``folder``: a 3000 x 3000 noise image (ROS), a PNG
    header claiming 20000 x 20000 pixels, a 60 MB map of a million circles, 3000 x 3000 MovingAI
    maps (a city of blocks, and noise), a named pipe, a link to /dev/zero and a ``.scen`` that is
    a directory."""
    import numpy as np
    from PIL import Image
    rng = np.random.default_rng(0)
    fmt = folder / "fmt"
    Image.fromarray(((rng.random((3000, 3000)) > 0.5) * 255).astype(np.uint8)).save(fmt / "noise3000.png")
    ihdr = struct.pack(">IIBBBBB", 20000, 20000, 8, 0, 0, 0, 0)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    (fmt / "white20000.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
    line = "  - circle: {center: [5000.123456, 5000.654321], radius: 0.5}\n"
    (folder / "circles50mb.yaml").write_text("nhplan: 1\nbounds: [0, 0, 10000, 10000]\nobstacles:\n" + line * 1_000_000)
    H = W = 3000
    block = np.full((60, W), ord("."), dtype=np.uint8)
    block[:40, :] = ord("@")
    for j in range(40, W, 60):
        block[:40, j:j + 20] = ord(".")
    g = np.tile(block, (H // 60, 1))
    _write_movingai(folder / "big3000.map", g)
    _write_movingai(folder / "noise3000.map", np.where(rng.random((H, W)) > 0.7, ord("@"), ord(".")).astype(np.uint8))
    os.mkfifo(folder / "fifo.yaml")
    os.symlink("/dev/zero", folder / "zero.yaml")
    d = fmt / "scen-dir.map.scen"
    if not d.exists():
        d.mkdir()


def _write_movingai(path: Path, g) -> None:
    H, W = g.shape
    rows = b"\n".join(bytes(r) for r in g)
    path.write_bytes(f"type octile\nheight {H}\nwidth {W}\nmap\n".encode() + rows + b"\n")
