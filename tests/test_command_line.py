"""The command line as a newcomer meets it: ``--version``, a mistyped key
named with the nearest valid one, shipped parameter files by name from any
directory, both names of the floor section, and ``fixed-point --all``
saying how many orbits it found."""

import json
import os
import subprocess
import sys

from tests.command_line import REPO, run_cli


def test_version():
    """``dribble --version`` prints the installed version and exits 0."""
    out = run_cli("--version")
    assert out.returncode == 0
    assert out.stdout.strip().startswith("dribble ") and out.stdout.strip() != "dribble"


def test_a_mistyped_key_names_the_nearest():
    """One line on stderr naming the key and the nearest valid one, not the
    ~110 keys of the schema; exit 2. The same in a parameter file."""
    out = run_cli("params", "--set", "trajectory.amplitud=0.3")
    assert out.returncode == 2
    assert out.stderr.strip() == ("error: trajectory.amplitud: unknown key; "
                                  "did you mean trajectory.amplitude?")
    far = run_cli("params", "--set", "trajectory.zzz=1")
    assert far.returncode == 2
    assert "allowed in [trajectory]: shape, file, amplitude, period, offset" in far.stderr
    assert len(run_cli("params", "--set", "nothing=1").stderr) < 200


def test_a_mistyped_key_in_a_file(tmp_path):
    """A parameter file with a mistyped key: named with the nearest one."""
    bad = tmp_path / "bad.toml"
    bad.write_text("[ball]\nradiu = 0.1\n")
    out = run_cli("params", "--params", str(bad))
    assert out.returncode == 2
    assert "ball.radiu: unknown key; did you mean ball.radius?" in out.stderr


def test_a_shipped_parameter_file_by_name_from_another_directory(tmp_path):
    """``--params lwr-task`` from a directory outside the repository is the
    shipped file's set; ``params --list`` names it; a wrong name lists the
    shipped ones."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(REPO))
    def run(*args):
        return subprocess.run([sys.executable, "-m", "cli.main", *args], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=300)
    listed = json.loads(run("params", "--list", "--json").stdout)["files"]
    assert "lwr-task" in listed and os.path.isfile(listed["lwr-task"])
    # One a line: the name, then what it is.
    assert run("params", "--list").stdout.splitlines()[0].startswith(
        "lwr-task: A task the LWR 4 can dribble")
    by_name = json.loads(run("params", "--params", "lwr-task", "--json").stdout)
    by_path = json.loads(run_cli("params", "--params", listed["lwr-task"], "--json").stdout)
    assert by_name == by_path
    wrong = run("params", "--params", "lwr-tsk")
    assert wrong.returncode == 2 and "shipped files by name: lwr-task" in wrong.stderr


def test_the_floor_section_answers_to_touchdown_too():
    """``--section touchdown`` is ``--section floor``."""
    floor = json.loads(run_cli("fixed-point", "--section", "floor", "--json").stdout)
    touchdown = json.loads(run_cli("fixed-point", "--section", "touchdown", "--json").stdout)
    assert touchdown == floor and floor["section"] == "floor"


def test_all_orbits_are_counted():
    """``fixed-point --all`` starts with how many distinct orbits it found,
    as many as its JSON lists."""
    text = run_cli("fixed-point", "--all").stdout
    orbits = json.loads(run_cli("fixed-point", "--all", "--json").stdout)["orbits"]
    count = sum(o["state"] is not None for o in orbits)
    assert text.splitlines()[0] == f"{count} distinct dribbling orbit" + \
        ("s" if count != 1 else "") + " found"


def test_a_mistyped_option_names_the_nearest():
    """An option the subcommand does not have: one line naming it and the
    nearest one the subcommand has (or where to look), exit 2."""
    out = run_cli("fixed-point", "--sectoin", "floor")
    assert out.returncode == 2
    assert out.stderr.strip() == ("error: dribble fixed-point: unrecognized arguments: "
                                  "--sectoin floor; did you mean --section?")
    far = run_cli("fixed-point", "--zzz")
    assert far.returncode == 2 and "see dribble fixed-point --help" in far.stderr


def test_results_are_printed_with_their_units():
    """The text output of ``fixed-point`` gives each metric its unit."""
    text = run_cli("fixed-point").stdout
    assert "peak_hand_force: " in text
    line = next(l for l in text.splitlines() if "peak_hand_force:" in l)
    assert line.endswith(" N")
    assert next(l for l in text.splitlines() if "apex_height:" in l).endswith(" m")


def test_the_report_workflow_runs_make_targets_that_exist():
    """``.github/workflows/report.yml`` parses, sets up Python 3.11, and each
    ``run`` step is ``make TARGET`` for a target the Makefile has: setup,
    test, report and docs, with the report and the site kept as artifacts."""
    import re

    import yaml
    workflow = yaml.safe_load((REPO / ".github" / "workflows" / "report.yml").read_text())
    steps = workflow["jobs"]["report"]["steps"]
    python = [s for s in steps if s.get("uses", "").startswith("actions/setup-python")]
    assert python and str(python[0]["with"]["python-version"]) == "3.11"
    makefile = (REPO / "Makefile").read_text()
    targets = set(re.findall(r"^([A-Za-z][\w-]*):", makefile, flags=re.M))
    run = [s["run"].split() for s in steps if "run" in s]
    assert all(cmd[0] == "make" and cmd[1] in targets for cmd in run), run
    assert [cmd[1] for cmd in run] == ["setup", "test", "report", "docs"]
    kept = {s["with"]["path"] for s in steps if s.get("uses", "").startswith("actions/upload")}
    assert kept == {"report/", "docs/_build/html/"}


def test_every_subcommand_help_has_a_description_and_examples_that_parse():
    """``dribble NAME --help``: a paragraph, the defaults, and examples after
    the options, each of which the parser accepts."""
    import shlex

    from cli.main import _DESCRIPTIONS, _parser
    parser = _parser()
    for name, (description, examples) in _DESCRIPTIONS.items():
        text = run_cli(name, "--help").stdout
        assert description.split()[0] in text and "examples:" in text, name
        for example in examples:
            words = shlex.split(example)
            assert words[:2] == ["dribble", name], example
            parser.parse_args(words[1:])  # raises on an option that does not exist
    import re
    assert re.search(r"\(default:\s+optimum\)", run_cli("optimize", "--help").stdout)


def test_optimize_draws_its_cycle_beside_the_trajectory_file(tmp_path):
    """``optimize`` writes trajectory.png and forces.png next to
    trajectory.json, names them in its JSON, and the drawn cycle is the
    verified playback's (its ball apex the task's)."""
    out = run_cli("optimize", "--objective", "peak-force", "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["figures"] == ["trajectory.png", "forces.png"]
    for name in data["figures"] + ["trajectory.json"]:
        assert (tmp_path / name).stat().st_size > 1000
    assert "WARNING" not in out.stderr


def test_simulate_prints_the_observer_error_the_verdict_judges(tmp_path):
    """One observer error per run: the text's is the verdict's check value
    (every cycle after the first)."""
    common = ("simulate", "--scenario", "regulation", "--no-animation", "--out", str(tmp_path))
    check = json.loads(run_cli(*common, "--json").stdout)["checks"]["observer_error"]["value"]
    text = run_cli(*common).stdout
    assert text.count("observer error") == 1
    assert f"observer error {check:.4f} m (after the first cycle)" in text
