"""Malformed input to every command: exit 2, one line naming the argument and what is allowed,
no traceback, nothing written. Run with -s to see the table (case, exit code, message)."""

import os
import re
import time

import pytest

from conftest import FLAT, FLAT_WALK, ROOT
from cpg_mujoco import cli
from cpg_mujoco.simulation import MEMORY_LIMIT_ENV

S = str(FLAT_WALK)
SEARCH = f"""[search]
scenario = "{(ROOT / 'scenarios' / 'taga1991_start_no_stability.toml').as_posix()}"
generations = 1
population = 2
workers = 1
[objective]
duration = 0.05
[parameters]
"neurons.u0" = [2.0, 8.0]
"""


def _scenario(tmp, name, extra):
    p = tmp / name
    p.write_text(f'base = "{FLAT_WALK.as_posix()}"\n{extra}')
    return str(p)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """Inputs of every case, made once: good and bad files, a bundle, a foreign folder."""
    t = tmp_path_factory.mktemp("bad")
    (t / "latin1.toml").write_bytes("[meta]\nname = 'caf\xe9'\n".encode("latin-1"))
    (t / "not_xml.xml").write_text("this is not XML\n")
    _scenario(t, "model_not_xml.toml", '[body]\nmodel = "not_xml.xml"\n')
    _scenario(t, "model_folder.toml", f'[body]\nmodel = "{t.as_posix()}"\n')
    _scenario(t, "huge.toml", "[simulation]\ntimestep = 1e-5\nrecord_interval = 1e-4\nduration = 7200.0\n")
    _scenario(t, "stiff_ground.toml", '[ground]\nmodel = "spring_damper"\nstiffness = 1e7\n')
    _scenario(t, "unknown_key.toml", "[neurons]\nbogus = 1\n")
    _scenario(t, "out_of_range.toml", "[neurons]\nbeta = -1.0\n")
    (t / "not_toml.toml").write_text("[[[\n")
    (t / "file").write_text("a regular file\n")
    (t / "folder").mkdir()
    (t / "thesis").mkdir()
    (t / "thesis" / "thesis.txt").write_text("years of work\n")
    (t / "search.toml").write_text(SEARCH)
    (t / "search_latin1.toml").write_bytes(SEARCH.replace("]\n", "]\n# \xe9\n", 1).encode("latin-1"))
    (t / "nonempty").mkdir()
    (t / "nonempty" / "x").write_text("x")
    assert cli.main(["run", str(FLAT), "--out", str(t / "bundle"), "--duration", "0.05", "--quiet",
                     "--no-figures"]) == 0
    (t / "broken").mkdir()
    for f in ("metrics.json", "scenario.json", "trajectory.npz"):
        (t / "broken" / f).write_text("{truncated")
    if os.geteuid() == 0:  # root writes anywhere: use a file system nobody can write
        unwritable = "/proc/cpg-walk-test/run"
    else:
        (t / "readonly").mkdir(mode=0o555)
        unwritable = str(t / "readonly" / "run")
    return t, unwritable


T, U = "{T}", "{U}"  # placeholders for the work folder and the unwritable path
CASES = [  # (case, argv, message regex); every case exits 2
    # unreadable or malformed files
    ("scenario not UTF-8", ["run", f"{T}/latin1.toml", "--out", f"{T}/o"], r"not UTF-8"),
    ("body.model not XML", ["run", f"{T}/model_not_xml.toml", "--out", f"{T}/o"],
     r"body\.model: .*not_xml\.xml is not a usable MJCF model"),
    ("scenario path is a folder", ["run", f"{T}/folder", "--out", f"{T}/o"], r"is a folder; allowed: a scenario TOML"),
    ("run memory cannot hold", ["run", f"{T}/huge.toml", "--out", f"{T}/o"],
     r"needs 52\.6 GiB of trajectory .* above the memory limit of 16\.0 GiB"),
    ("--out below a regular file", ["run", S, "--out", f"{T}/file/run"], r"--out .*file is a file, not a folder"),
    ("--out in an unwritable folder", ["run", S, "--out", U], r"--out .*cannot write in"),
    ("starts --n 0", ["starts", S, "--n", "0"], r"argument --n: 0 is out of range; allowed: an integer in \[1, 10000\]"),
    ("starts --duration -5", ["starts", S, "--duration", "-5"], r"argument --duration: -5 is out of range; allowed: a number > 0"),
    ("analyze a folder that is not a bundle", ["analyze", f"{T}/folder"], r"is not a result bundle: no metrics\.json"),
    ("--overwrite a foreign folder", ["run", S, "--out", f"{T}/thesis", "--overwrite", "--duration", "0.05"],
     r"not a cpg-walk bundle .*replaces only bundles"),
    ("--overwrite a regular file", ["run", S, "--out", f"{T}/file", "--overwrite", "--duration", "0.05"],
     r"--out .*file is a file .*replaces only bundles"),
    ("identify --generations 0", ["identify", f"{T}/search.toml", "--out", f"{T}/s", "--generations", "0"],
     r"argument --generations: 0 is out of range; allowed: an integer in \[1, 100000\]"),
    ("run --duration 1e-9", ["run", S, "--out", f"{T}/o", "--duration", "1e-9"],
     r"--duration: simulation\.duration: 1e-09 s is shorter than simulation\.record_interval"),
    ("existing --out, --duration 600", ["run", S, "--out", f"{T}/bundle", "--duration", "600"],
     r"--out .*bundle exists; pass --overwrite"),
    ("spring ground 1e7 N/m", ["run", f"{T}/stiff_ground.toml", "--out", f"{T}/o"],
     r"ground\.stiffness: 1e\+07 N/m is too stiff for simulation\.timestep 0\.0005 s.*allowed here: below"),
    # more
    ("scenario missing", ["run", f"{T}/nope.toml", "--out", f"{T}/o"], r"scenario file not found"),
    ("scenario not TOML", ["run", f"{T}/not_toml.toml", "--out", f"{T}/o"], r"not valid TOML"),
    ("unknown scenario key", ["run", f"{T}/unknown_key.toml", "--out", f"{T}/o"], r"neurons\.bogus: unknown key"),
    ("scenario value out of range", ["run", f"{T}/out_of_range.toml", "--out", f"{T}/o"],
     r"neurons\.beta: -1\.0 is out of range; allowed: a number in \[0, 100\]"),
    ("body.model a folder", ["run", f"{T}/model_folder.toml", "--out", f"{T}/o"], r"body\.model: .* is not a file"),
    ("run --duration abc", ["run", S, "--out", f"{T}/o", "--duration", "abc"], r"argument --duration: 'abc' is not a number"),
    ("run --duration nan", ["run", S, "--out", f"{T}/o", "--duration", "nan"], r"argument --duration: nan is out of range"),
    ("run --duration 1e6", ["run", S, "--out", f"{T}/o", "--duration", "1e6"],
     r"--duration: simulation\.duration: 1000000\.0 is out of range; allowed: a number in \(0, 7200\] s"),
    ("run --seed -1", ["run", S, "--out", f"{T}/o", "--seed", "-1"], r"argument --seed: -1 is out of range"),
    ("run --memory-limit 0", ["run", S, "--out", f"{T}/o", "--memory-limit", "0"], r"argument --memory-limit: 0 is out of range"),
    ("run without --out", ["run", S], r"required: --out"),
    ("unknown command", ["walk", S], r"invalid choice: 'walk'"),
    ("identify search not UTF-8", ["identify", f"{T}/search_latin1.toml", "--out", f"{T}/s"], r"not UTF-8"),
    ("identify search is a folder", ["identify", f"{T}/folder", "--out", f"{T}/s"], r"is a folder; allowed: a search TOML"),
    ("identify --workers -1", ["identify", f"{T}/search.toml", "--out", f"{T}/s", "--workers", "-1"], r"argument --workers"),
    ("identify --out a file", ["identify", f"{T}/search.toml", "--out", f"{T}/file"], r"--out .*file is a file"),
    ("identify --out not empty", ["identify", f"{T}/search.toml", "--out", f"{T}/nonempty"], r"is not empty; use --resume"),
    ("identify --resume, no checkpoint", ["identify", f"{T}/search.toml", "--out", f"{T}/folder", "--resume"],
     r"--resume: no checkpoint\.pkl"),
    ("identify --out unwritable", ["identify", f"{T}/search.toml", "--out", U], r"--out .*cannot write in"),
    ("render --fps 0", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--fps", "0"], r"argument --fps: 0 is out of range"),
    ("render --width 0", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--width", "0"], r"argument --width"),
    ("render --out not .mp4", ["render", f"{T}/bundle", "--out", f"{T}/v.avi"], r"allowed: a file ending in \.mp4"),
    ("render a non-bundle folder", ["render", f"{T}/folder", "--out", f"{T}/v.mp4"], r"is not a result bundle"),
    ("render --end before --start", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--start", "0.04", "--end", "0.02"],
     r"--end 0\.02 is not after --start 0\.04"),
    ("render --start after the run", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--start", "3"],
     r"--start 3 is not before the end of the run \(0\.0\d+ s\)"),
    ("render --start -1", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--start", "-1"], r"argument --start: -1 is out of range"),
    ("render --workers 0", ["render", f"{T}/bundle", "--out", f"{T}/v.mp4", "--workers", "0"], r"argument --workers: 0 is out of range"),
    ("render --out .mov", ["render", f"{T}/bundle", "--out", f"{T}/v.mov"], r"allowed: a file ending in \.mp4 or \.webm or \.gif"),
    ("render --out a folder", ["render", f"{T}/bundle", "--out", f"{T}/folder"], r"is a folder; allowed: a file path"),
    ("compare --states 0", ["compare", S, "--out", f"{T}/c", "--states", "0"], r"argument --states"),
    ("compare --duration 0", ["compare", S, "--out", f"{T}/c", "--duration", "0"], r"argument --duration"),
    ("compare --out a file", ["compare", S, "--out", f"{T}/file"], r"--out .*file is a file"),
    ("analyze --last 0", ["analyze", f"{T}/bundle", "--last", "0"], r"argument --last"),
    ("analyze a file", ["analyze", f"{T}/file"], r"is not a folder; allowed: a result bundle"),
    ("analyze a truncated bundle", ["analyze", f"{T}/broken"], r"cannot read the bundle"),
    ("figure a non-bundle", ["figure", f"{T}/folder", f"{T}/bundle", "--out", f"{T}/f.png"], r"is not a result bundle"),
    ("figure --out a folder", ["figure", f"{T}/bundle", f"{T}/bundle", "--out", f"{T}/folder"], r"is a folder"),
    ("export --format xls", ["export", f"{T}/bundle", "--format", "xls"], r"argument --format: invalid choice: 'xls'"),
    ("export without --format", ["export", f"{T}/bundle"], r"required: --format"),
    ("export a non-bundle", ["export", f"{T}/folder", "--format", "csv"], r"is not a result bundle"),
    ("export --out wrong suffix", ["export", f"{T}/bundle", "--format", "mot", "--out", f"{T}/m.csv"],
     r"--out .*m\.csv: allowed: a file ending in \.mot"),
    ("export --out a folder", ["export", f"{T}/bundle", "--format", "csv", "--out", f"{T}/folder"], r"is a folder"),
    ("export --out unwritable", ["export", f"{T}/bundle", "--format", "csv", "--out", f"{U}.csv"], r"--out .*cannot write in"),
    ("starts --sigma 2", ["starts", S, "--sigma", "2"], r"argument --sigma: 2 is out of range; allowed: a number in \[0, 0\.5\]"),
    ("starts --out below a file", ["starts", S, "--n", "1", "--duration", "0.05", "--out", f"{T}/file/s.json"],
     r"--out .*is a file, not a folder"),
    ("starts --rise on flat ground", ["starts", S, "--rise", "0.1"],
     r"--rise: .* has ground\.terrain 'flat'; allowed only with stairs scenarios"),
    ("starts --stair-shift on flat ground", ["starts", S, "--stair-shift", "0.4"],
     r"--stair-shift: .* has ground\.terrain 'flat'; allowed only with stairs scenarios"),
    ("starts --stair-shift too far", ["starts", "stairs", "--stair-shift", "2"],
     r"argument --stair-shift: 2 is out of range; allowed: a number in \[0, 1\]"),
    ("starts --rise too high", ["starts", "stairs", "--rise", "0.9"],
     r"--rise: ground\.stairs\.rise: 0\.9 is out of range; allowed: a number in \(0, 0\.5\] m"),
]


def _tree(root):
    return {str(p.relative_to(root)): (p.stat().st_size if p.is_file() else None)
            for p in root.rglob("*")}


@pytest.mark.parametrize("case,argv,msg", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(work, case, argv, msg, capsys,
                                                            monkeypatch):
    t, unwritable = work
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "16")  # the same limit on every machine
    argv = [a.replace(T, str(t)).replace(U, unwritable) for a in argv]
    before = _tree(t)
    capsys.readouterr()
    t0 = time.perf_counter()
    code = cli.main(argv)
    wall = time.perf_counter() - t0
    err = capsys.readouterr().err
    print(f"\n| {case} | {code} | {err.strip()} |")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith("cpg-walk: ") and re.search(msg, err), err
    assert _tree(t) == before, "something was written"
    assert wall < 3.0, f"{case}: {wall:.1f} s before the error"  # checked before any work
    assert (t / "thesis" / "thesis.txt").read_text() == "years of work\n"
