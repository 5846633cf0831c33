"""docs/API.md: every example runs; bad input raises the command line's message; `import
evaluator` stays cheap."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from evaluator.cli import main
from evaluator.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "API.md").read_text(encoding="utf-8"), re.S)


def test_the_page_has_its_examples():
    assert len(EXAMPLES) == 4


@pytest.mark.parametrize("index", range(len(EXAMPLES)))
def test_api_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(EXAMPLES[index], f"docs/API.md example {index + 1}", "exec"), {})


@pytest.mark.parametrize("options, cli", [
    ({"controller": "nope"}, ["--controller", "nope"]),
    ({"controller": "smc", "mu": 3.0}, ["--controller", "smc", "--mu", "3.0"]),
    ({"controller": "smc", "plugins": ["./absent.py"]}, ["--controller", "smc", "--plugin", "./absent.py"]),
])
def test_bad_input_raises_the_message_the_command_line_prints(options, cli, capsys, tmp_path, monkeypatch):
    from evaluator import simulate

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as raised:
        simulate("straight", **options)
    assert main(["run", "straight", *cli]) == 2
    assert capsys.readouterr().err == f"error: {raised.value}\n"


def test_an_unknown_option_lists_the_allowed_ones():
    from evaluator import simulate

    with pytest.raises(ConfigError, match="simulate: unknown option 'sped'; allowed: speed, mu, seed"):
        simulate("straight", controller="smc", sped=3.0)


def test_import_evaluator_loads_neither_numpy_nor_pandas():
    code = "import sys, evaluator; print(sorted(m for m in ('numpy', 'pandas', 'numba', 'libsumo') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True).stdout
    assert out.strip() == "[]"
