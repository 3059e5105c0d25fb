"""Generated Markdown blocks (hexa_gym.readme): one block rewritten, the rest untouched, no markers refused."""

import pytest

from hexa_gym.readme import markers, replace_block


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
