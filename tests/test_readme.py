from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text().strip().splitlines()[-1]
    readme = (ROOT / "README.md").read_text()
    assert "pytest" in ci
    assert f"\n{ci}\n" in readme


def test_the_readme_main_job_is_the_design_study():
    readme = (ROOT / "README.md").read_text()
    main_job = next(line for line in readme.splitlines()
                    if line.startswith("python3 -m venv") and "pytest" not in line)
    assert main_job.endswith(".venv/bin/pmwm study")


def test_every_example_command_of_the_readme_parses():
    """The examples of the README's Use section name flags the parser knows."""
    import shlex

    from pmwm_pin.cli.parser import build_parser

    readme = (ROOT / "README.md").read_text()
    lines = [line.split("  #")[0] for line in readme.splitlines() if line.startswith("pmwm ")]
    assert len(lines) >= 10 and any("optimize" in line for line in lines)
    parser = build_parser()
    for line in lines:
        parser.parse_args(shlex.split(line)[1:])  # raises UsageError on an unknown flag
