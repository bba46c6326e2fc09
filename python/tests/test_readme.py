"""The README's Python example: it is there, and it runs as it is from the repository root."""

import os
import pathlib
import re
import subprocess
import sys

from conftest import README


def python_example():
    text = README.read_text()
    section = re.search(r"^## Python\n(.*?)(?=^## )", text, re.S | re.M)
    assert section, "README.md has no '## Python' section"
    block = re.search(r"^```python\n(.*?)^```", section.group(1), re.S | re.M)
    assert block, "README.md's Python section has no ```python block"
    return block.group(1)


def test_readme_example_runs_from_the_repository_root():
    code = python_example()
    assert "import navmap" in code and "sena_telecom_one_loop.rawlog" in code
    root = README.parent
    env = dict(os.environ)
    done = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    out = done.stdout
    assert re.search(r"225 scans", out), out
    print(out)
