"""The README's Python example runs as written (the thor.npy line needs the blueprints)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_library_example(blueprint_dir, monkeypatch):
    block = re.search(r"## Library\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    monkeypatch.chdir(blueprint_dir)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    assert (len(namespace["pyramid"]), namespace["pyramid"].dims) == (316, (10, 10, 5))
    assert len(namespace["thor"]) == 443
    climb, run = namespace["climb"], namespace["run"]
    assert namespace["motor"].name == "JX PDI-HV5932MG"
    assert climb.path.inching == 4
    # the numbers the README states
    assert (run.success, run.blocks_placed, round(run.makespan_s / 3600, 1)) == (True, 316, 25.0)
    assert namespace["replay"](run.events).ok


def test_readme_commands_are_the_ci_commands():
    ci = (README.parent / ".ci" / "run").read_text()
    first_lines = README.read_text().split("```bash\n", 1)[1].splitlines()[:2]
    assert "smac demo" in first_lines[0]
    for step in first_lines[1].split(" && ")[1:]:
        assert step in ci, step
