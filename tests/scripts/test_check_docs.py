"""scripts/check_docs.py: the repository's docs pass, and each kind of problem is found."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import check_docs  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def test_the_repository_docs_have_no_problem(capsys):
    assert check_docs.main(["check_docs", ROOT]) == 0, capsys.readouterr().out


def test_a_missing_image_and_link_are_found_relative_to_their_file(tmp_path):
    write(tmp_path / "docs" / "figures" / "a.png", "")
    write(tmp_path / "docs" / "experiments" / "x.md",
          "ok ![a](../figures/a.png) [up](../../README.md)\n"
          "bad ![b](figures/a.png) and [c](missing.md#part)\n")
    write(tmp_path / "README.md", "[x](docs/experiments/x.md) [web](https://example.org/y)\n")
    found = check_docs.problems_of(str(tmp_path / "docs" / "experiments" / "x.md"))
    assert found == [(2, "link to a missing file: figures/a.png"), (2, "link to a missing file: missing.md")]
    assert check_docs.problems_of(str(tmp_path / "README.md")) == []
    assert check_docs.main(["check_docs", str(tmp_path)]) == 1


def test_a_heading_titled_by_a_session_is_found_but_not_in_code_or_prose(tmp_path):
    write(tmp_path / "docs" / "d.md",
          "# Design\n\nA later session resumed it.\n\n```\n# session 3 output\n```\n## Results of Session 12\n")
    assert check_docs.problems_of(str(tmp_path / "docs" / "d.md")) == [
        (8, "heading titled by a session: ## Results of Session 12")]
