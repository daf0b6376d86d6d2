"""Every script in benchmarks/ runs, with tiny sizes, and prints its numbers.

The scripts run in this process as `__main__` (runpy), so numpy and scipy are imported once
for all of them; the timings they print are not checked (speed targets are the scripts' own
business), only that each ran to the end and printed what it measures. Exit status 1 means
"a target was missed" for the scripts that check one, which tiny sizes on a loaded machine
may do; anything else is a failure."""
from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCHMARKS = ROOT / "benchmarks"

#: script: (arguments, what stdout must show, exit statuses that mean it ran)
CASES = {
    "arms.py": (["--arms", "irb1200-5/0.9", "--points", "20", "--per-ball", "0"],
                [r"irb1200-5/0.9 +tracker, 20 points: 32 identified, worst error \d\.\de-\d+ mm/deg"], (0, 1)),
    "bridge.py": (["--reads", "30", "--appends", "10"],
                  [r"overhead beyond serial\s+median\s+-?\d+\.\d{3} ms\s+p99", r"journal appends \(fsync\)\s+\d+ /s"],
                  (0,)),
    # bridge_attack.py: its fuzz phase only (the kill, storm, serial and disk phases take minutes)
    "bridge_attack.py": (["--only", "fuzz", "--fuzz", "20"],
                         [r"fuzz: 20 requests, \d+ replies, all in the protocol", r"0 problems"], (0,)),
    "collision.py": (["--repeat", "1", "--per-ball", "2", "--validation", "10"],
                     [r"calibration: \d+ configurations, \d+ moves", r"validation: \d+ configurations"], (0,)),
    "compensate.py": (["--targets", "30", "--repeat", "1"], [r"compensate: 30 robtargets .* targets/s"], (0, 1)),
    "crossval.py": (["--seeds", "1", "--per-ball", "8", "-k", "3", "--n-target", "20"],
                    [r"estimate: ratio to the true RMS median \d+\.\d\d", r"90 % interval: \d+ of 1 seeds"], (0,)),
    "demo.py": (["--seeds", "0", "--per-ball", "4", "--n-target", "5", "--n-workspace", "5", "--repeat-cycles", "2",
                 "--workdir", "{tmp}"],
                [r"median over 1 seeds: wall \d+\.\d s", r"target-sphere max after \d\.\d{4} mm"], (0,)),
    "demo_seeds.py": (["--seeds", "3", "--per-ball", "4", "--repeat-cycles", "2", "--workdir", "{tmp}", "--explain"],
                      [r"seed   3: ok in +\d+\.\d s, target-sphere max after \d\.\d{4} mm", r"1 of 1 seeds completed",
                       r"split \(first order, max \d\.\d{4}\): device systematic", r"predicted for its plan \(\d+ rows\)"],
                      (0,)),
    "geometry_cost.py": (["--draws", "200", "--pool", "150", "--n", "12"],
                         [r"seed 0: 200 limits-only candidates, \d+ pass every check",
                          r"relax links - platform +\d+ +\d+\.\d{4} +\d+\.\d{4}"], (0,)),
    "identify.py": (["--repeat", "1", "--large", "36", "--configs", "200"],
                    [r"\b45 measurements: +\d+\.\d ms", r"\b36 measurements", r"throughput on 200 configurations"],
                    (0, 1)),
    # random cell 3 (one obstacle; cell 0 has three and its demo takes longer) and the swept check
    # at 5 mm steps (a fifth of the 1 mm samples): the same lines printed
    "random_cells.py": (["--cells", "1", "--first", "3", "--per-ball", "4", "--repeat-cycles", "2", "--step", "5",
                         "--workdir", "{tmp}"],
                        [r"cell +3: (completed|FAILED) .*smallest clearance +-?\d+\.\d\d mm \(", r"\d+ of 1 cells completed"],
                        (0, 1)),
    # one pose: the script's per-cell line and its summary are the same for any count
    "setup_turns.py": (["--cells", "0", "--poses", "1"],
                       [r"paper cell: 1 poses on ball 1; today's turns clear on \d", r"all: 1 poses; today's turns smallest"],
                       (0,)),
    "plan_share.py": (["--seeds", "0", "--pool", "150", "--n", "15", "--n-target", "20", "--samples", "1",
                       "--draws", "3"],
                      [r"seed 0 pool 150 \(\d+\.\d s\) n 15: select \d+\.\d s, predicted max median \d\.\d{4}",
                       r"pool 150 n 15 \(rounds 3, n_target 20\): mean share \d\.\d{3} over 1 seeds"], (0,)),
    "rapid_parse.py": (["--lines", "200", "--repeat", "1"], [r"[\d,]+ lines/s"], (0,)),
    "selection.py": (["--pool", "150", "--n", "15", "--repeat", "1"],
                  [r"candidate pool of 150: \d+\.\d\d s", r"select 15 of 150 \(target\): \d+\.\d\d s",
                   r"evaluate a 15-row plan: \d+\.\d{3} s"], (0,)),
    "simulation_study.py": (["--seeds", "1", "--n", "12", "--select", "random,target", "--pool", "150"],
                            [r"random 12: target sphere \(400 mm\)\s+\d+\.\d{4}",
                             r"target 12: target sphere \(400 mm\)\s+\d+\.\d{4}", r"whole workspace\s+\d+\.\d{4}"],
                            (0,)),
    "tracker.py": (["--points", "200", "--repeat", "1"],
                   [r"tracker identification, 200 points, 31 parameters: \d+\.\d ms"], (0,)),
    "tracker_accuracy.py": (["--seeds", "1", "--poses", "40", "--per-session", "30"],
                            [r"held-out RMS after re-registration, 1 seeds .* ours mean \d\.\d{4}",
                             r"baseline MDH \+ Hayati mean \d\.\d{4}"], (0, 1)),
    "startup.py": (["--repeat", "1", "--no-bytecode"],
                   [r"python -c pass\s+\d+\.\d{3}", r"trical --help\s+\d+\.\d{3}",
                    r"trical bridge \(to listening\)\s+\d+\.\d{3}", r"trical rapid check\s+\d+\.\d{3}"], (0,)),
}


def test_every_benchmark_has_a_smoke_run():
    assert sorted(p.name for p in BENCHMARKS.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_benchmark_runs_with_tiny_sizes(script: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    args, patterns, codes = CASES[script]
    monkeypatch.setattr(sys, "argv", [str(BENCHMARKS / script)] + [a.format(tmp=tmp_path / "w") for a in args])
    monkeypatch.setattr(sys, "path", list(sys.path))  # the scripts put the repository first
    try:
        runpy.run_path(str(BENCHMARKS / script), run_name="__main__")
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    out = capsys.readouterr().out
    assert code in codes, out
    for pattern in patterns:
        assert re.search(pattern, out), (pattern, out)
