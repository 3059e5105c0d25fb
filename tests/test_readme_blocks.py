"""Generated Markdown blocks (experiments/blocks.py): one block rewritten, the rest untouched, no markers refused;
each block lives in the page that shows it (nothing includes the README); the scripts that write a block go
through the one writer."""

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
from blocks import markers, replace_block  # noqa: E402


def test_replace_block_rewrites_only_its_block(tmp_path):
    path = tmp_path / "README.md"
    path.write_text(
        "a\n<!-- speed:start (old note) -->\nold\n<!-- speed:end -->\nb\n<!-- rl:start -->\nkeep\n<!-- rl:end -->\n"
    )
    replace_block(path, "speed", "new table\n", command="python x.py")
    assert path.read_text() == (
        "a\n<!-- speed:start (written by python x.py) -->\nnew table\n<!-- speed:end -->\nb\n"
        "<!-- rl:start -->\nkeep\n<!-- rl:end -->\n"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["README.md"]  # no temporary file left


def test_replace_block_refuses_a_file_without_the_markers(tmp_path):
    path = tmp_path / "README.md"
    path.write_text("no block here\n")
    with pytest.raises(ValueError, match="no 'speed' block"):
        replace_block(path, "speed", "x")
    assert path.read_text() == "no block here\n"
    assert markers("speed") == ("<!-- speed:start -->", "<!-- speed:end -->")


def test_a_block_name_that_prefixes_another_is_not_confused(tmp_path):
    path = tmp_path / "README.md"
    path.write_text(
        "<!-- rl-residual:start -->\nkeep\n<!-- rl-residual:end -->\n<!-- rl:start -->\nold\n<!-- rl:end -->\n"
    )
    replace_block(path, "rl", "new")
    assert path.read_text() == (
        "<!-- rl-residual:start -->\nkeep\n<!-- rl-residual:end -->\n<!-- rl:start -->\nnew\n<!-- rl:end -->\n"
    )


def test_nothing_includes_the_readme():
    """docs/ is the one source: no page pulls a README section in, and no hook or snippet would."""
    import re

    for page in (ROOT / "docs").rglob("*.md"):
        text = page.read_text()
        assert not re.search(r"<!-- readme: ", text), page
        assert "README.md" not in re.sub(r"`[^`]*`", "", text), page  # a command in code quotes may name it
    config = (ROOT / "mkdocs.yml").read_text()
    assert "hooks:" not in config and "snippets" not in config
    assert not (ROOT / "docs" / "hooks.py").exists()


@pytest.mark.parametrize(
    ("page", "block", "script"), [("speed.md", "speed", "benchmark.py"), ("rl.md", "rl-residual", "train_residual.py")]
)
def test_each_generated_block_lives_in_its_page(page, block, script):
    text = (ROOT / "docs" / page).read_text()
    start = f"<!-- {block}:start (written by python experiments/{script} "
    assert start in text and f"<!-- {block}:end -->" in text
    assert f"--readme docs/{page})" in text[text.index(start) :].split("\n")[0]  # the command writes this page


@pytest.mark.parametrize("script", ["benchmark.py", "train_residual.py"])
def test_the_block_writing_scripts_use_the_one_writer(script):
    tree = ast.parse((ROOT / "experiments" / script).read_text())
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module == "blocks"]
    assert [a.name for n in imports for a in n.names] == ["replace_block"]
    assert "README_START" not in (ROOT / "experiments" / script).read_text()  # no marker handling of its own


def test_train_residual_writes_its_readme_block(tmp_path):
    import train_residual

    path = tmp_path / "README.md"
    path.write_text(f"x\n<!-- {train_residual.BLOCK}:start -->\nold\n<!-- {train_residual.BLOCK}:end -->\ny\n")
    replace_block(path, train_residual.BLOCK, "| t |", train_residual.BLOCK_COMMAND)
    head = f"<!-- rl-residual:start (written by {train_residual.BLOCK_COMMAND}) -->"
    assert path.read_text() == f"x\n{head}\n| t |\n<!-- rl-residual:end -->\ny\n"
    page = (ROOT / "docs" / "rl.md").read_text()
    assert head in page  # the marker the RL page carries is the one the script writes
