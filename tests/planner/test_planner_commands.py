"""The closed-loop experiments CLI and the decision benchmark run end to end on the tiny weights."""
from __future__ import annotations

import json

import pytest

from push_learning.evaluation import benchmark_decision, closed_loop


def test_closed_loop_cli_prints_the_table(weights_dir, tmp_path, capsys):
    out = tmp_path / "results.json"
    assert closed_loop.main(["--trials", "1", "--shapes", "dev_wedge", "--weights", str(weights_dir),
                             "--processes", "1", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("full/proposed-n50 (")
    assert lines[1].split() == ["shape", "trials", "success", "steps", "p10/med/p90", "stage1"]
    row = lines[2].split()
    assert row[:2] == ["dev_wedge", "1"] and len(lines) == 3 and row[2] in ("0.00", "1.00")
    document = json.loads(out.read_text())
    (result,) = document["experiments"]["full/proposed-n50"]["results"]
    assert document["provenance"]["command"].startswith("python -m push_learning.evaluation.closed_loop --trials 1")
    assert document["split"] == "dev" and document["planner"]["full/proposed-n50"]["proposal"] == "cap"
    assert result["shape"] == "dev_wedge" and result["stage2_steps"] <= 20
    assert result["stage1_steps"] == float(row[-1])
    assert (row[2] == "1.00") == result["success"]


def test_closed_loop_cli_rejects_unknown_shapes(weights_dir, capsys):
    with pytest.raises(SystemExit):
        closed_loop.main(["--shapes", "square", "--weights", str(weights_dir)])
    assert "unknown ['square']" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--shapes", "object1"], "unknown ['object1'] in the dev split"),   # novel shapes are the test split's
    (["--seed", "9000"], "reserved for the test split"),
    (["--split", "test", "--seed", "0"], "is not a test seed"),
])
def test_closed_loop_cli_keeps_the_test_split_apart(weights_dir, capsys, args, message):
    with pytest.raises(SystemExit):
        closed_loop.main([*args, "--weights", str(weights_dir)])
    assert message in capsys.readouterr().err


def test_benchmark_runs_and_prints_its_table(weights_dir, capsys, tmp_path):
    out = tmp_path / "benchmark_decision.json"
    results = benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "2", "--warmup", "1",
                                       "--samples", "50", "120", "--out", str(out)])
    assert sorted(results) == [50, 120]
    for row in results.values():
        assert 0 < row["median_ms"] <= row["p90_ms"] and sum(row["stages_ms"].values()) > 0
        assert set(row["stages_ms"]) == set(benchmark_decision.STAGES) and all(v > 0 for v in row["stages_ms"].values())
        assert sum(row["stages_ms"].values()) < 2 * row["p90_ms"] + 1.0
    text = capsys.readouterr().out
    assert "median ms" in text and "target <= 2 ms at N=50" in text
    assert [line.split()[0] for line in text.splitlines()[2:4]] == ["50", "120"]
    # The JSON carries the same figures and its provenance; the model card's section renders it.
    document = json.loads(out.read_text())
    assert document["results"]["50"] == results[50] and document["provenance"]["weights_sha256"]
    configuration = document["configuration"]
    assert configuration["planner"]["proposal"] == "cap" and configuration["world"]["image_size"] > 0
    from push_learning.evaluation.model_card import decision_benchmark_section
    section = "\n".join(decision_benchmark_section(tmp_path))
    assert "Stage-2 decision time" in section and f"| 120 | {results[120]['median_ms']:.2f} |" in section


def test_the_decision_section_tables_repeated_runs_and_counts_those_within_the_target(weights_dir, tmp_path):
    out = tmp_path / "benchmark_decision.json"
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "2", "--warmup", "1", "--samples", "50",
                             "--out", str(out)])
    from push_learning.evaluation.model_card import DECISION_RUNS, decision_benchmark_section
    runs = tmp_path / DECISION_RUNS
    runs.mkdir()
    document = json.loads(out.read_text())
    for name, median, started in (("late", 2.4, "2026-01-01T12:00:00+00:00"), ("early", 1.5, "2026-01-01T09:00:00+00:00")):
        document["results"]["50"]["median_ms"] = median
        document["provenance"]["started"] = started
        (runs / f"{name}.json").write_text(json.dumps(document))
    section = "\n".join(decision_benchmark_section(tmp_path))
    assert "2 runs of `python -m push_learning.evaluation.benchmark_decision --weights" in section
    assert "1.50-2.40 ms (median of the runs 1.95 ms), within 2 ms in 1 of 2 runs" in section
    assert "--out" not in section.split("2 runs of")[1].split("(`--out` left out)")[0]
    rows = [line for line in section.splitlines() if line.startswith("| 2026-01-01")]
    assert [row.split(" | ")[2] for row in rows] == ["1.50", "2.40"]    # in the order they started


def test_benchmark_times_other_weights_interleaved_on_the_same_calls(weights_dir, capsys, tmp_path):
    out = tmp_path / "benchmark_decision.json"
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "6", "--warmup", "1", "--samples", "50",
                             "--against", str(weights_dir), "--out", str(out)])
    row = json.loads(out.read_text())["against"]["results"]["50"]
    assert row["median_ms"] > 0 and row["against_median_ms"] > 0
    # the paired difference is a median of per-call differences, so it lies within their spread
    assert abs(row["paired_difference_ms"]) < row["median_ms"] + row["against_median_ms"]
    assert f"against {weights_dir}, N=50, interleaved" in capsys.readouterr().out
    from push_learning.evaluation.model_card import decision_benchmark_section
    assert f"paired difference {row['paired_difference_ms']:+.2f} ms" in "\n".join(decision_benchmark_section(tmp_path))


def test_benchmark_times_onnxruntime_against_torch_and_counts_the_same_choices(weights_dir, capsys, tmp_path):
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "2", "--warmup", "1", "--samples", "50",
                             "--out", str(tmp_path / "benchmark_decision.json")])
    out = tmp_path / "benchmark_decision_onnxruntime.json"
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "6", "--warmup", "1", "--samples", "50",
                             "--runtime", "onnxruntime", "--against-runtime", "torch", "--out", str(out)])
    document = json.loads(out.read_text())
    assert document["configuration"]["planner"]["inference_runtime"] == "onnxruntime"
    against = document["against"]
    assert against["runtime"] == "torch" and against["weights"] is None
    row = against["results"]["50"]
    # The same graphs to float32 rounding: on this scene every call picks the same push.
    assert row["same_choice_fraction"] == 1.0
    printed = capsys.readouterr().out
    assert "runtime onnxruntime" in printed and "against runtime torch, N=50" in printed
    from push_learning.evaluation.model_card import decision_benchmark_section
    section = "\n".join(decision_benchmark_section(tmp_path))
    assert "forward passes in `torch`" in section and "forward passes in `onnxruntime`" in section
    assert "Beside runtime `torch` (`--against-runtime`)" in section
    assert "the same push chosen on 100% of the calls" in section


def test_closed_loop_runs_and_records_the_planner_configuration_of_a_graph_file(weights_dir, tmp_path):
    config = tmp_path / "graph.yaml"
    config.write_text("planner:\n  ros__parameters:\n    planner.stage1_travel: 0.03\n    planner.candidate_gap: -1.0\n")
    out = tmp_path / "results.json"
    assert closed_loop.main(["--trials", "1", "--shapes", "dev_wedge", "--weights", str(weights_dir),
                             "--processes", "1", "--config", str(config), "--out", str(out)]) == 0
    planner = json.loads(out.read_text())["planner"]["full/proposed-n50"]
    assert planner["stage1_travel"] == 0.03 and planner["candidate_gap"] is None


@pytest.mark.parametrize("module", ["closed_loop", "reproduce", "diagnose"])
def test_the_evaluation_commands_refuse_a_bad_configuration_file_naming_it(tmp_path, capsys, module):
    import importlib
    main = importlib.import_module(f"push_learning.evaluation.{module}").main
    config = tmp_path / "graph.yaml"
    config.write_text("planner:\n  ros__parameters:\n    planner.push_length: 3.0\n")
    required = {"reproduce": ["--out", str(tmp_path / "r"), "--split", "dev"]}.get(module, [])
    with pytest.raises(SystemExit) as exit_info:
        main(["--config", str(config), *required])
    assert exit_info.value.code == 2
    assert f"{config}: planner: push_length: 3.0, expected a number in [0.005, 0.1]" in capsys.readouterr().err


def test_closed_loop_pushes_the_objects_of_a_user_shape_set(weights_dir, tmp_path, capsys):
    """A user's JSON set runs through the in-process loop (the world spawns the polygon)
    and the result file records the set with its hash."""
    shape_file = tmp_path / 'workshop.json'
    shape_file.write_text(json.dumps({'name': 'workshop', 'units': 'cm',
                                      'shapes': {'block': [[0, 0], [6, 0], [6, 3], [0, 3]]}}))
    out = tmp_path / 'user.json'
    assert closed_loop.main(['--shape-set', str(shape_file), '--experiment', 'rotate', '--trials', '1',
                             '--processes', '1', '--samples', '10', '--weights', str(weights_dir), '--out', str(out)]) == 0
    document = json.loads(out.read_text())
    (result,) = document['experiments']['rotate/proposed-n10']['results']
    assert result['shape'] == 'block' and result['stage2_steps'] >= 1
    assert document['task']['shape_set']['name'] == 'workshop' and len(document['task']['shape_set']['sha256']) == 64
    with pytest.raises(SystemExit):
        closed_loop.main(['--shape-set', str(shape_file), '--shapes', 'object1', '--trials', '1'])
    assert "unknown ['object1'] in the dev split's shape set 'workshop'" in capsys.readouterr().err


def test_benchmark_times_a_refining_step_against_the_planner_without_it(weights_dir, capsys, tmp_path, monkeypatch):
    from push_planner import pcom_refinement
    counts = {"refine": 0, "add_push": 0}
    for name in counts:
        original = getattr(pcom_refinement.PcomRefiner, name)

        def counted(self, *args, _original=original, _name=name):
            counts[_name] += 1
            return _original(self, *args)
        monkeypatch.setattr(pcom_refinement.PcomRefiner, name, counted)
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "2", "--warmup", "1", "--samples", "50",
                             "--out", str(tmp_path / "benchmark_decision.json")])
    assert counts == {"refine": 0, "add_push": 0}
    out = tmp_path / "benchmark_decision_refined_pcom.json"
    benchmark_decision.main(["--weights", str(weights_dir), "--repeats", "4", "--warmup", "1", "--samples", "50",
                             "--refine-pcom", "--out", str(out)])
    document = json.loads(out.read_text())
    assert document["configuration"]["planner"]["refine_pcom"] is True
    assert document["refined_history"] == benchmark_decision.REFINED_HISTORY
    assert document["against"]["refine_pcom"] is False and document["against"]["runtime"] == "torch"
    # Every timed call of the refining planner refined and ran FDE for its push; the other never.
    calls = counts["refine"]
    assert calls >= 2 * (4 + 1) and counts["add_push"] == calls + benchmark_decision.REFINED_HISTORY
    printed = capsys.readouterr().out
    assert "choose_push + PCOM refinement" in printed and "without the refinement" in printed
    from push_learning.evaluation.model_card import decision_benchmark_section
    section = "\n".join(decision_benchmark_section(tmp_path))
    assert "with the PCOM refined by FDE" in section and "the same planner without the refinement" in section
