"""The LASA benchmark's table of the skill at other training seeds counts each seed's
per-motion medians against the peers' (runs made up, counts worked out by hand)."""

import pytest

from benchmarks.lasa import Results, Run, SkillMethod, main, seed_protocol, seed_rows


def runs(motion, method, protocol, dtws_mm, final=0.0):
    return [Run(motion, method, protocol, final=final, dtw=d * 1e-3) for d in dtws_mm]


def test_each_seed_is_counted_against_the_peers_medians():
    results = Results()
    for motion, dmp in (("A", [1.0, 1.0, 1.2]), ("B", [2.0, 1.8, 2.2])):
        results.runs += runs(motion, "DMP", "loo", dmp)
    # seed 0: A median 0.9 (at or below 1.0), B median 2.5 (above 2.0): 1 of 2
    results.runs += runs("A", SkillMethod.name, "loo", [0.9, 0.8, 3.0])
    results.runs += runs("B", SkillMethod.name, "loo", [2.5, 2.4, 2.6])
    # seed 4: A median 1.1 (above), B 1.9 (below); one run short of the goal
    results.runs += runs("A", SkillMethod.name, seed_protocol(4), [1.1, 1.1, 1.1])
    results.runs += runs("B", SkillMethod.name, seed_protocol(4), [1.9, 1.9], final=0.0)
    results.runs += runs("B", SkillMethod.name, seed_protocol(4), [1.9], final=0.01)
    rows = seed_rows(results, ["ngpca", "dmp"], [4])
    assert rows == [["0", "6/6", "2.45", "1 of 2"], ["4", "5/6", "1.50", "1 of 2"]]


def test_training_seeds_need_the_skills_leave_one_out(capsys):
    with pytest.raises(SystemExit):
        main(["--protocol", "ring", "--training-seeds", "1"])
    assert "needs the loo protocol" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--training-seeds", "one"])
    assert "takes integers" in capsys.readouterr().err
