"""Build-time pages (mkdocs-gen-files): the API reference of every public module, and the report.

The reference is generated from the package tree, so a module that is added, moved or renamed
appears without editing the docs; ``results/report.md`` and its figures are copied in as written
by ``python experiments/compare.py``, each figure with its caption as its alternative text.
"""

from pathlib import Path

import mkdocs_gen_files

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hexa_gym"

nav = mkdocs_gen_files.Nav()
for path in sorted(PACKAGE.rglob("*.py")):
    module = path.relative_to(ROOT).with_suffix("")
    parts = tuple(module.parts)
    package = parts[-1] == "__init__"
    if package:
        parts = parts[:-1]
    if any(p.startswith("_") for p in parts):
        continue
    doc_path = Path("reference", *parts).with_suffix(".md")
    nav[parts] = Path(*parts).with_suffix(".md").as_posix()
    with mkdocs_gen_files.open(doc_path, "w") as fd:
        fd.write(f"::: {'.'.join(parts)}\n")
        if package:  # its members are documented on their modules' pages
            fd.write("    options:\n      members: false\n")
    mkdocs_gen_files.set_edit_path(doc_path, path.relative_to(ROOT))

with mkdocs_gen_files.open("reference/SUMMARY.md", "w") as fd:
    fd.writelines(nav.build_literate_nav())

# the evaluation report, with the figures it links to (figures/<name>.png beside it)
RESULTS = ROOT / "results"


def with_captions(report: str) -> str:
    """The report with each figure's caption (:func:`hexa_gym.evaluation.plots.caption`, for the run's policies) as
    its alternative text; the PNG itself shows the caption under the plot."""
    import json
    import re

    from hexa_gym.evaluation.plots import CAPTIONS, caption

    summary = RESULTS / "summary.json"
    runs = json.loads(summary.read_text())["runs"] if summary.is_file() else []
    policies = list(dict.fromkeys(r["policy"] for r in runs))

    def alt(match: re.Match) -> str:
        name = match.group(2)
        text = caption(name, policies) if name in CAPTIONS else match.group(1)
        return f"![{text.replace('[', '(').replace(']', ')')}](figures/{name})"

    return re.sub(r"!\[([^\]]*)\]\(figures/([\w.-]+\.png)\)", alt, report)


with mkdocs_gen_files.open("report.md", "w") as fd:
    fd.write(with_captions((RESULTS / "report.md").read_text()))
# the figures and data it links to: its own figures/ and the companion studies' folders beside it
for path in sorted(
    [*(RESULTS / "figures").glob("*.png"), *(RESULTS / "sensing").rglob("*.*"), *(RESULTS / "robustness").glob("*.*")]
):
    with mkdocs_gen_files.open(path.relative_to(RESULTS).as_posix(), "wb") as fd:
        fd.write(path.read_bytes())
