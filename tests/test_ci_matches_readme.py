"""CI runs the test command written in README.md."""

import re

from drake_cassie.paths import REPOSITORY_ROOT


def test_ci_runs_the_readme_test_command():
    """The pytest line of README's "Tests" block appears verbatim in .ci/run."""
    readme = (REPOSITORY_ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", readme, flags=re.S)
    test_commands = [b.strip() for b in blocks if "pytest" in b]
    assert test_commands, "README has no pytest command block"
    ci = (REPOSITORY_ROOT / ".ci" / "run").read_text()
    assert test_commands[0] in ci
